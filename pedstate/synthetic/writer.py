"""Write a simulated video in the real on-disk formats: JAAD/CVAT XML, JAAD vehicle XML,
JAAD split lists and AlphaPose results JSON, so the generated default goes through the very
loaders a real run uses. Strings are built directly (not via a DOM) to keep generation fast;
numbers are formatted with fixed precision so that output is byte-for-byte deterministic.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pedstate.synthetic.scene import VideoOut

_LABELS = (
    "<labels><label><name>pedestrian</name><attributes><attribute>@text=id:</attribute>"
    "<attribute>@text=old_id:</attribute><attribute>~select=action:standing,walking</attribute>"
    "<attribute>~select=nod:__undefined__,nodding</attribute>"
    "<attribute>~select=look:not-looking,looking</attribute>"
    "<attribute>~select=hand_gesture:__undefined__,greet,yield,rightofway,other</attribute>"
    "<attribute>~select=reaction:__undefined__,clear_path,speed_up,slow_down</attribute>"
    "<attribute>~select=cross:not-crossing,crossing</attribute>"
    "<attribute>~select=occlusion:none,part,full</attribute></attributes></label>"
    "<label><name>ped</name><attributes><attribute>@text=id:</attribute>"
    "<attribute>@text=old_id:</attribute><attribute>~select=occlusion:none,part,full</attribute>"
    "</attributes></label></labels>"
)
_STAMP = "2019-02-18 20:02:59.930671+03:00"
_BEHAVIOUR = ("look", "reaction", "action", "cross", "hand_gesture", "occlusion", "nod")


def video_number(name: str) -> int:
    return int(name.split("_")[-1])


def annotation_xml(v: VideoOut) -> str:
    num = video_number(v.name)
    head = (
        f"<annotations><version>1.1</version><meta><task><id>{num}</id><name>{v.name}</name>"
        f"<size>{v.n_frames}</size><mode>interpolation</mode><overlap>5</overlap><bugtracker />"
        f"<flipped>False</flipped><created>{_STAMP}</created><updated>{_STAMP}</updated>"
        f"<source>data/{v.name}.mp4</source>{_LABELS}<segments><segment><id>1</id><start>0</start>"
        f"<stop>{v.n_frames - 1}</stop><url>http://localhost:8080/?id={num}</url></segment>"
        f"</segments><owner><username>pedstate.synthetic</username><email /></owner>"
        f"<original_size><width>1920</width><height>1080</height></original_size>"
        f"<video_attributes><time_of_day>daytime</time_of_day><weather>clear</weather>"
        f"<location>street</location></video_attributes></task><dumped>{_STAMP}</dumped></meta>"
    )
    parts = [head]
    for tr in v.tracks:
        beh = tr.label == "pedestrian"
        tid = f"0_{num}_{tr.num}" + ("b" if beh else "")
        old = ("pedestrian" if beh else "ped") + str(tr.num)
        parts.append(f'<track label="{tr.label}">')
        names = _BEHAVIOUR if beh else ("occlusion",)
        tmpl = (
            '<box frame="%d" keyframe="1" occluded="%d" outside="0" xbr="%.1f" xtl="%.1f" '
            'ybr="%.1f" ytl="%.1f">'
            f'<attribute name="id">{tid}</attribute><attribute name="old_id">{old}</attribute>'
            + "".join(f'<attribute name="{k}">%s</attribute>' for k in names) + "</box>"
        )
        occl = (tr.attrs["occlusion"] != "none").astype(int).tolist()
        box = np.round(tr.box).tolist()
        cols = [list(tr.attrs[k]) for k in names]
        frames = tr.frames.tolist()
        parts += [tmpl % (f, o, b[2], b[0], b[3], b[1], *c)
                  for f, o, b, *c in zip(frames, occl, box, *cols)]
        parts.append("</track>")
    parts.append("</annotations>")
    return "".join(parts)


def vehicle_xml(v: VideoOut) -> str:
    rows = "".join(f'<frame action="{a}" id="{i}" />' for i, a in enumerate(v.vehicle))
    return f"<vehicle_info>{rows}</vehicle_info>"


_KP_FMT = ", ".join(["%.2f, %.2f, %.4f"] * 17)


_DET_FMT = ('{"image_id": "%d.jpg", "category_id": 1, "keypoints": [' + _KP_FMT
            + '], "score": %.4f, "box": [%.2f, %.2f, %.2f, %.2f], "idx": %d}')


def alphapose_json(v: VideoOut) -> str:
    """One detection per detected person per frame, in frame order, as AlphaPose writes them."""
    frames, idx, kps, boxes, scores = [], [], [], [], []
    for tr in v.tracks:
        d = tr.det
        m = d["mask"]
        frames.append(tr.frames[m])
        idx.append(np.full(int(m.sum()), tr.num))
        kps.append(d["keypoints"][m].reshape(-1, 51))
        boxes.append(d["box"][m])
        scores.append(d["score"][m])
    for f, kp, box, score, k in v.false_pos:
        frames.append([f]), idx.append([1000 + k]), kps.append(kp.reshape(1, 51))
        boxes.append(box.reshape(1, 4)), scores.append([score])
    if not frames:
        return "[]"
    frames, idx = np.concatenate(frames).astype(int), np.concatenate(idx).astype(int)
    order = np.lexsort((idx, frames))
    rows = np.concatenate([np.concatenate(kps), np.concatenate(scores)[:, None], np.concatenate(boxes)], 1)
    rows = rows[order].tolist()
    return "[" + ", ".join(_DET_FMT % (f, *r, i) for f, i, r in zip(frames[order].tolist(), idx[order].tolist(), rows)) + "]"


def write_video(v: VideoOut, root: Path) -> None:
    (root / "annotations" / f"{v.name}.xml").write_text(annotation_xml(v))
    (root / "annotations_vehicle" / f"{v.name}_vehicle.xml").write_text(vehicle_xml(v))
    (root / "poses" / "alphapose" / f"{v.name}.json").write_text(alphapose_json(v))


def make_dirs(root: Path) -> None:
    for d in ("annotations", "annotations_vehicle", "poses/alphapose"):
        (root / d).mkdir(parents=True, exist_ok=True)


def write_splits(names: list, root: Path, rng: np.random.Generator, frac=(0.7, 0.1)) -> None:
    """split_ids/{default,high_visibility,all_videos}/{train,val,test}.txt (same partition)."""
    order = [names[i] for i in rng.permutation(len(names))]
    n_tr = int(round(frac[0] * len(names)))
    n_va = max(int(round(frac[1] * len(names))), 1 if len(names) >= 3 else 0)
    parts = {"train": order[:n_tr], "val": order[n_tr : n_tr + n_va], "test": order[n_tr + n_va :]}
    for split in ("default", "high_visibility", "all_videos"):
        d = root / "split_ids" / split
        d.mkdir(parents=True, exist_ok=True)
        for k, vids in parts.items():
            (d / f"{k}.txt").write_text("".join(f"{n}\n" for n in sorted(vids)))
