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
        cols = [tr.attrs[k] for k in names]
        occl = tr.attrs["occlusion"] != "none"
        box = np.round(tr.box)
        for i, f in enumerate(tr.frames):
            x0, y0, x1, y1 = box[i]
            attr = "".join(f'<attribute name="{k}">{c[i]}</attribute>' for k, c in zip(names, cols))
            parts.append(
                f'<box frame="{f}" keyframe="1" occluded="{int(occl[i])}" outside="0" '
                f'xbr="{x1:.1f}" xtl="{x0:.1f}" ybr="{y1:.1f}" ytl="{y0:.1f}">'
                f'<attribute name="id">{tid}</attribute><attribute name="old_id">{old}</attribute>'
                f"{attr}</box>"
            )
        parts.append("</track>")
    parts.append("</annotations>")
    return "".join(parts)


def vehicle_xml(v: VideoOut) -> str:
    rows = "".join(f'<frame action="{a}" id="{i}" />' for i, a in enumerate(v.vehicle))
    return f"<vehicle_info>{rows}</vehicle_info>"


_KP_FMT = ", ".join(["%.2f, %.2f, %.4f"] * 17)


def _detection(frame, kp, box, score, idx):
    return (
        f'{{"image_id": "{frame}.jpg", "category_id": 1, "keypoints": [{_KP_FMT % tuple(kp.ravel())}], '
        f'"score": {score:.4f}, "box": [{box[0]:.2f}, {box[1]:.2f}, {box[2]:.2f}, {box[3]:.2f}], '
        f'"idx": {idx}}}'
    )


def alphapose_json(v: VideoOut) -> str:
    """One detection per detected person per frame, in frame order, as AlphaPose writes them."""
    rows = []
    for tr in v.tracks:
        d = tr.det
        for i in np.flatnonzero(d["mask"]):
            rows.append((int(tr.frames[i]), tr.num, d["keypoints"][i], d["box"][i], float(d["score"][i])))
    for k, (f, kp, box, score) in enumerate(v.false_pos):
        rows.append((int(f), 1000 + k, kp, box, score))
    rows.sort(key=lambda r: (r[0], r[1]))
    return "[" + ", ".join(_detection(f, kp, box, s, idx) for f, idx, kp, box, s in rows) + "]"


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
