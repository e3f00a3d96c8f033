"""Annotation and pose files written for tests: JAAD trees, AlphaPose and OpenPose output, and
predict's config and output."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf

from pedstate.tracks.track import Track
from tests.helpers.tracks import make_track


def people() -> dict:
    """Two pedestrians: one over frames 0-39, one born at frame 12 with a 3-frame gap."""
    a, b = make_track(40, walking=True, seed=1), make_track(40, walking=False, seed=2, offset=(1200.0, 320.0))
    keep = np.r_[12:25, 28:40]
    b = Track(b.video, b.track_id, keep, b.keypoints[keep], b.boxes[keep], b.labels[keep], b.pose_mask[keep])
    return {3: a, 8: b}


def write_alphapose(path: Path, tracks: dict, with_ids: bool = True) -> Path:
    items = []
    for tid, tr in tracks.items():
        for f, kp, box in zip(tr.frames, tr.keypoints, tr.boxes):
            item = {"image_id": f"{int(f):06d}.jpg", "category_id": 1, "keypoints": kp.ravel().tolist(),
                    "score": 2.8, "box": [float(box[0]), float(box[1]), float(box[2] - box[0]), float(box[3] - box[1])]}
            if with_ids:
                item["idx"] = tid
            items.append(item)
    path.write_text(json.dumps(items))
    return path


def read_csv(path: Path) -> tuple[list[str], list[dict]]:
    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], [dict(zip(rows[0], r)) for r in rows[1:]]


def config(ckpt, input, output, **kw):
    base = OmegaConf.load(Path(__file__).parents[2] / "conf" / "predict.yaml")
    base.pop("hydra")
    base.pop("defaults", None)  # the engine group: engine=local unless a test sets engine
    return OmegaConf.merge(base, {"ckpt_path": str(ckpt), "input": str(input), "output": str(output), **kw})


def write_frame(directory, frame, people):
    directory.mkdir(exist_ok=True)
    (directory / f"video_0001_{frame:012d}_keypoints.json").write_text(json.dumps({"version": 1.3, "people": people}))


def person(n=25, x=100.0, nan=False):
    kp = np.array([[x + 3 * (k % 5), 200.0 + 10 * k, 0.8] for k in range(n)])
    if nan:
        kp[0, :2] = np.nan
    return {"pose_keypoints_2d": [None if np.isnan(v) else float(v) for v in kp.ravel()]}


def alphapose_entry(frame=3, **kw):
    kp = [[100 + k, 200 + 10 * k, 0.9] for k in range(17)]
    return {"image_id": f"{frame}.jpg", "category_id": 1, "keypoints": sum(kp, []), "score": 2.8,
            "box": [95, 195, 30, 180], "idx": [4], **kw}


def box(frame, x=100, action="walking", occlusion="none", w=40, h=100, y=200):
    return (f'<box frame="{frame}" keyframe="1" occluded="0" outside="0" xtl="{x}" ytl="{y}" xbr="{x + w}" '
            f'ybr="{y + h}"><attribute name="id">0_1_{frame // 1000}b</attribute>'
            f'<attribute name="action">{action}</attribute><attribute name="occlusion">{occlusion}</attribute></box>')


def write_tree(root, videos=("video_0001", "video_0002", "video_0003"), boxes=None, splits=None):
    """A tiny JAAD-shaped tree: one behaviour track and one "ped" track per video."""
    (root / "annotations").mkdir(parents=True, exist_ok=True)
    (root / "annotations_vehicle").mkdir(exist_ok=True)
    for v in videos:
        body = boxes or "".join(box(f, 100 + 2 * f, "standing" if f >= 6 else "walking") for f in range(10))
        (root / "annotations" / f"{v}.xml").write_text(
            f"<annotations><meta><task><name>{v}</name><original_size><width>1920</width></original_size></task></meta>"
            f'<track label="pedestrian">{body}</track><track label="ped">{box(0)}</track></annotations>')
        actions = ["moving_fast"] * 5 + ["stopped"] * 3
        (root / "annotations_vehicle" / f"{v}_vehicle.xml").write_text(
            "<vehicle_info>" + "".join(f'<frame action="{a}" id="{i}" />' for i, a in enumerate(actions)) + "</vehicle_info>")
    for split, files in (splits or {"default": {"train": videos[:2], "val": [], "test": videos[2:]}}).items():
        (root / "split_ids" / split).mkdir(parents=True, exist_ok=True)
        for name, vids in files.items():
            (root / "split_ids" / split / f"{name}.txt").write_text("".join(f"{v}\n" for v in vids))
    return root
