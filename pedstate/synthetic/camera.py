"""Dashcam: pinhole camera on a moving car, and the ego-vehicle actions JAAD annotates.

JAAD was filmed at 1920x1080, 30 fps from cameras behind the windscreen (Rasouli, Kotseruba &
Tsotsos 2017, "Are they going to cross?", ICCV workshops). The camera sits 1.2-1.5 m above the
road; focal lengths of 950-1250 px put a 1.75 m adult between ~500 px (4 m away) and ~40 px
(45 m away), the box-height range seen in JAAD. Ego-motion moves the camera, never the
pedestrian's body: it changes depth (box scale) and bearing (box position) only. Braking pitches
the car nose-down by roughly 0.5 deg per m/s^2 of deceleration (suspension pitch gradients of
passenger cars are ~0.3-0.7 deg/g per 0.1 g; Gillespie 1992, "Fundamentals of Vehicle
Dynamics"), and the road adds small 1-3 Hz pitch vibration. A quarter of the videos include a
turn at a junction, which pans the view sideways at up to 10-25 deg/s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pedstate.synthetic import signals

ACTIONS = ("stopped", "moving_slow", "moving_fast", "decelerating", "accelerating")


@dataclass
class Camera:
    """Per-frame camera pose (world: x right, y forward at yaw 0, z up) and intrinsics."""

    f: float
    cx: float
    cy: float
    width: int
    height: int
    pos: np.ndarray    # (N, 3) camera centre
    yaw: np.ndarray    # (N,) left turn positive
    pitch: np.ndarray  # (N,) nose-down positive
    speed: np.ndarray  # (N,) m/s
    accel: np.ndarray  # (N,) m/s^2


def ego_speed(rng: np.random.Generator, n: int, fps: float) -> np.ndarray:
    """Speed profile (m/s): min-jerk changes between stopped, slow and faster driving with
    gentle accelerations of 0.5-2 m/s^2.

    JAAD was filmed mostly while slowing for, waiting at and pulling away from crossings: 48% of
    its frames are 'decelerating', 32% 'accelerating', 14% 'stopped', ~6% steady driving. This
    profile drives steadily more often (``dataset_stats``' ``ego_actions``). A profile with JAAD's
    shares and phase lengths was tried and made box-only models transfer worse to JAAD, not
    better, while the car's speed does not depend on how near the pedestrians are (JAAD's car
    slows for them): see docs/synthetic.md."""
    def levels(k):
        u = rng.random(k)
        return np.where(u < 0.3, 0.0, np.where(u < 0.85, rng.uniform(1.0, 6.0, k), rng.uniform(6.0, 11.0, k)))

    v0 = float(levels(1)[0])
    k = int(rng.integers(2, 7))
    times = np.sort(rng.uniform(-3.0, n / fps, size=k))
    targets = levels(k)
    deltas = np.diff(np.r_[v0, targets])
    durs = np.maximum(np.abs(deltas) / rng.uniform(0.5, 2.0, size=k), 1.0)
    t = np.arange(n) / fps
    return np.maximum(v0 + signals.steps(t, times, deltas, durs), 0.0)


def sample_camera(rng: np.random.Generator, n: int, fps: float, width: int = 1920,
                  height: int = 1080, parked: bool = False) -> Camera:
    """``parked``: the car stands throughout (no speed, so no yaw or turn either); the speed
    profile is drawn all the same, so that the video's other draws are those of its moving twin."""
    t = np.arange(n) / fps
    v = ego_speed(rng, n, fps) * (0.0 if parked else 1.0)
    acc = np.gradient(v) * fps if n > 1 else np.zeros(n)
    yaw_rate = np.deg2rad(1.5) * signals.lowfreq_noise(rng, t, 0.02, 0.2)[:, 0] * np.minimum(v / 5, 1)
    # a turn at a junction in some videos: the view pans at up to ~10-25 deg/s for 2-5 s
    k = int(rng.random() < 0.25)
    turn = signals.bumps(t, rng.uniform(0, t[-1] + 1e-9, k), np.deg2rad(rng.uniform(10, 25, k)) * rng.choice([-1, 1], k),
                         rng.uniform(2.0, 5.0, k))
    yaw_rate = yaw_rate + turn * np.minimum(v / 3, 1)
    yaw = np.cumsum(yaw_rate) / fps
    fwd = np.stack([-np.sin(yaw), np.cos(yaw)], 1)
    xy = np.cumsum(fwd * v[:, None], 0) / fps
    xy -= xy[0]
    h = rng.uniform(1.2, 1.5)
    pitch = (np.deg2rad(rng.uniform(-1.5, 2.0)) - np.deg2rad(0.5) * acc
             + np.deg2rad(0.15) * np.minimum(v / 8, 1) * signals.lowfreq_noise(rng, t, 1.0, 3.0)[:, 0])  # fmt: skip
    pos = np.concatenate([xy, np.full((n, 1), h)], 1)
    return Camera(f=rng.uniform(950, 1250), cx=width / 2 + rng.normal(0, 8), cy=height / 2 + rng.normal(0, 8),
                  width=width, height=height, pos=pos, yaw=yaw, pitch=pitch, speed=v, accel=acc)  # fmt: skip


def project(cam: Camera, frames: np.ndarray, pts: np.ndarray):
    """World points (T,K,3) seen at video frames (T,) -> pixels (T,K,2) and depth (T,K)."""
    yaw, pitch = cam.yaw[frames][:, None], cam.pitch[frames][:, None]
    d = pts - cam.pos[frames][:, None, :]
    fx, fy = -np.sin(yaw), np.cos(yaw)  # horizontal forward
    rxv, ryv = np.cos(yaw), np.sin(yaw)  # right
    fwd_h = d[..., 0] * fx + d[..., 1] * fy
    right = d[..., 0] * rxv + d[..., 1] * ryv
    up = d[..., 2]
    depth = fwd_h * np.cos(pitch) - up * np.sin(pitch)
    down = -(up * np.cos(pitch) + fwd_h * np.sin(pitch))
    z = np.maximum(depth, 1e-3)
    uv = np.stack([cam.cx + cam.f * right / z, cam.cy + cam.f * down / z], -1)
    return uv, depth


def to_world(cam: Camera, frame: int, u: float, depth: float) -> np.ndarray:
    """Ground-plane (x, y) point at image column u and horizontal depth, seen at frame."""
    yaw = cam.yaw[frame]
    right = (u - cam.cx) / cam.f * depth
    return cam.pos[frame, :2] + depth * np.array([-np.sin(yaw), np.cos(yaw)]) + right * np.array(
        [np.cos(yaw), np.sin(yaw)])


def vehicle_actions(cam: Camera) -> list:
    """JAAD ego-vehicle action per frame, consistent with the simulated speed/acceleration."""
    v, a = cam.speed, cam.accel
    act = np.where(v > 8.0, 1, 0) + 1  # moving_slow / moving_fast
    act = np.where(a < -0.3, 3, np.where(a > 0.3, 4, act))
    act = np.where(v < 0.2, 0, act)
    return [ACTIONS[i] for i in act]
