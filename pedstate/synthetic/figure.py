"""Figure of sample skeletons, to check by eye that the simulated people look like people.

Rows: walking in side view, walking towards the camera (frontal), standing, a stander waving
to the driver, and one talking with the hands (busy arms, still legs). Each row is a film strip of the noise-free projected COCO-17 skeleton every few
frames (left limbs blue, right limbs red), seen by a static camera 1.35 m above the road.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pedstate.synthetic import behaviour, camera
from pedstate.synthetic.skeleton import Body

BONES = [(5, 7), (7, 9), (6, 8), (8, 10), (11, 13), (13, 15), (12, 14), (14, 16), (5, 6),
         (11, 12), (5, 11), (6, 12), (0, 1), (0, 2), (1, 3), (2, 4)]  # fmt: skip
ROWS = (
    ("walking, side view", "walk", 0.0, None),
    ("walking, frontal view", "walk", -np.pi / 2, None),
    ("standing (sway, weight shift, head turns)", "stand", -np.pi / 2 + 0.5, "rest"),
    ("standing, waving to the driver", "stand", -np.pi / 2 + 0.3, "wave"),
    ("standing, oblique view, talking with the hands", "stand", -np.pi / 4, "talk"),
)


def _static_camera(n):
    z = np.zeros(n)
    return camera.Camera(f=1100.0, cx=960.0, cy=540.0, width=1920, height=1080,
                         pos=np.c_[z, z, z + 1.35], yaw=z, pitch=z, speed=z, accel=z)  # fmt: skip


def _color(bone):
    """Left limbs blue, right limbs red (COCO: odd indices are left, even > 0 right)."""
    a, b = bone
    if a % 2 == 1 and b % 2 == 1:
        return "tab:blue"
    if a % 2 == 0 and b % 2 == 0 and a > 0:
        return "tab:red"
    return "0.3"


def plot_samples(path, frames: int = 8, step: int = 4, seed: int = 3) -> Path:
    """Draw the sample skeletons and save a PNG at path; returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    rng = np.random.default_rng(seed)
    T = frames * step + 1
    fig, axes = plt.subplots(len(ROWS), 1, figsize=(frames * 1.5, len(ROWS) * 2.9))
    for ax, (title, kind, heading, act) in zip(axes, ROWS):
        m = behaviour.simulate_person(rng, T, 30.0, Body.from_height(1.75), 1.35, heading, (0.0, 6.0),
                                      kind, arm_activity=act)  # fmt: skip
        uv, _ = camera.project(_static_camera(T), np.arange(T), m["coco"])
        for k, i in enumerate(range(0, T - 1, step)):
            p = uv[i] - uv[i, 11:13].mean(0) + [k * 230.0, 0.0]  # film strip, hips aligned
            for bone in BONES:
                ax.plot(p[list(bone), 0], p[list(bone), 1], "-", color=_color(bone), lw=2)
            ax.plot(p[:, 0], p[:, 1], "k.", ms=3)
            ax.plot([k * 230.0 - 90, k * 230.0 + 90], [p[15:, 1].max() + 6] * 2, color="0.75", lw=1)
            ax.text(k * 230.0, p[15:, 1].max() + 30, f"t={i / 30:.2f}s", ha="center", fontsize=8)
        ax.set_title(title, fontsize=10)
        ax.set_aspect("equal")
        ax.invert_yaxis()
        ax.axis("off")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
