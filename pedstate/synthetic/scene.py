"""One video: a moving dashcam, the pedestrians it sees, their annotations and detections.

Where pedestrians are and which way they go follows JAAD's setting (street scenes filmed while
driving; Rasouli et al. 2017): many cross the road (side view), many walk along the pavement
towards or away from the car (frontal/back view, the hard case for leg-based cues), the rest at
any angle. Distances are log-uniform over ~3.5-22 m (more near ones leave the view early), so box heights spread over ~30-500 px.
Body height: adults ~N(1.70, 0.09) m; about 12% children of 1.0-1.5 m. Steady walking speed
~N(1.35, 0.2) m/s clipped to 0.8-1.8 (Bohannon 1997, Age Ageing 26:15: comfortable gait speed
1.3-1.46 m/s in adults), and for one walker in four a stroll of 0.5-0.9 m/s: in the street many
walk well below a laboratory's comfortable speed (looking at a phone or a shop window, waiting
for a gap, the old, in company), and a slow walker is still walking.
With ``library_fraction`` > 0, that share of the pedestrians move as recorded people do (the
motion library, filmed on drawn bodies: ``pedstate.synthetic.filmed``); the rest, and every
pedestrian by default, move by the procedural model (``behaviour``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pedstate.synthetic import annotator, behaviour, camera, detector, filmed, occlusion, signals
from pedstate.synthetic.skeleton import Body

FALSE_POSITIVE_TEMPLATE = np.array([
    (0.5, 0.07), (0.53, 0.05), (0.47, 0.05), (0.57, 0.06), (0.43, 0.06), (0.7, 0.2), (0.3, 0.2),
    (0.75, 0.37), (0.25, 0.37), (0.75, 0.5), (0.25, 0.5), (0.6, 0.52), (0.4, 0.52), (0.6, 0.73),
    (0.4, 0.73), (0.6, 0.95), (0.4, 0.95)])  # fmt: skip


@dataclass
class TrackOut:
    label: str            # "pedestrian" (behaviour track) or "ped" (bystander)
    num: int              # pedestrian number within the video
    frames: np.ndarray    # (T,) video frames
    box: np.ndarray       # (T,4) annotation xyxy
    attrs: dict           # per-frame attribute name -> (T,) str array
    det: dict             # detector output (keypoints, mask, box, score)


@dataclass
class VideoOut:
    name: str
    n_frames: int
    tracks: list = field(default_factory=list)
    false_pos: list = field(default_factory=list)  # (frame, keypoints (17,3), box xywh, score, id)
    vehicle: list = field(default_factory=list)


def _track_length(rng, p_short, n):
    if rng.random() < p_short:
        return int(rng.integers(15, 61))
    return int(np.clip(np.exp(rng.normal(np.log(210), 0.55)), 61, n))


def walking_speed(rng) -> float:
    """A person's steady walking speed (m/s): comfortable, or for one in four a stroll."""
    if rng.random() < 0.25:
        return float(rng.uniform(0.5, 0.9))
    return float(np.clip(rng.normal(1.35, 0.2), 0.8, 1.8))


def _heading(rng):
    """(heading, kind): crossing the road, along a pavement, or any way.

    JAAD was filmed to study crossing: 67% of its walking frames are annotated crossing
    (../shared/JAAD). Driving at large, most pedestrians walk along the road, seen head-on or from
    behind, the views in which walking is hardest to tell from standing; so half of all headings
    here run along the road, 30% cross it.
    """
    r = rng.random()
    if r < 0.3:  # crossing the road
        return rng.choice([0.0, np.pi]) + rng.normal(0, np.deg2rad(15)), "cross"
    if r < 0.8:  # along the pavement, towards or away from the car, roughly parallel to the kerb
        return rng.choice([-np.pi / 2, np.pi / 2]) + rng.normal(0, np.deg2rad(6)), "along"
    return rng.uniform(-np.pi, np.pi), "any"


def _column(rng, cam, kind: str, depth: float) -> float:
    """Image column of a pedestrian at this depth. People walking along the road do so 0.5-8 m to
    either side of the camera's line of sight: on pavements beyond the lane (lane widths ~3-3.5 m),
    or at the road's edge and in streets without pavements, nearly in the car's path; so far ones
    and those near the line of sight are seen head-on or from behind, near ones on a pavement
    obliquely. Others stand anywhere across the image."""
    u = rng.uniform(150, cam.width - 150)
    if kind == "along":
        u = cam.cx + cam.f * rng.choice([-1.0, 1.0]) * rng.uniform(0.5, 8.0) / depth
    return float(np.clip(u, 150, cam.width - 150))


def _longest_run(ok):
    """(start, stop) of the longest run of True."""
    d = np.diff(np.r_[0, ok.astype(np.int8), 0])
    starts, stops = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    if len(starts) == 0:
        return 0, 0
    k = int(np.argmax(stops - starts))
    return int(starts[k]), int(stops[k])


def simulate_pedestrian(rng, cam, n, fps, p, u_kind, label="pedestrian"):
    """Place and simulate one pedestrian; None when no placement keeps it in view long enough."""
    L = _track_length(rng, p["short_track_fraction"], n)
    H = rng.uniform(1.0, 1.5) if rng.random() < 0.12 else float(np.clip(rng.normal(1.70, 0.09), 1.5, 1.95))
    body = Body.sample(rng, H)
    speed = walking_speed(rng)
    heading, way = _heading(rng)
    crossing = way == "cross"
    kind = behaviour.sample_kind(u_kind, p["transition_fraction"], p["standing_fraction"])
    m, step_width = None, p.get("step_width", behaviour.NARROW)
    if p.get("library_fraction", 0.0) > 0 and rng.random() < p["library_fraction"]:
        # real motion from the library (pedstate.synthetic.filmed): a walker where the planned
        # behaviour starts walking, else a stander; one state per track, the run's length at most
        walking = kind.startswith("walk")
        m = filmed.simulate_library_person(rng, L, fps, body, heading, walking, p.get("motion_library"), step_width)
        if m is not None:
            kind, L = ("walk" if walking else "stand"), len(m["coco"])
    if m is None:
        m = behaviour.simulate_person(rng, L, fps, body, speed, heading, (0.0, 0.0), kind, step_width=step_width)
    for _ in range(8):  # new placements of the same person until it stays in view long enough
        s = int(rng.integers(0, n - L + 1))
        mid = L // 2
        depth = float(np.exp(rng.uniform(np.log(3.5), np.log(22))))
        target = camera.to_world(cam, s + mid, _column(rng, cam, way, depth), depth)
        off = np.r_[target - m["coco"][mid, 11:13, :2].mean(0), 0.0]
        pts = np.concatenate([m["coco"], m["extra"]], 1) + off
        frames = np.arange(s, s + L)
        uv, depth = camera.project(cam, frames, pts)
        x0, y0 = uv[..., 0].min(1), uv[..., 1].min(1)
        x1, y1 = uv[..., 0].max(1), uv[..., 1].max(1)
        # a body cut off at the image edge stays in the track while most of it is in view
        seen_h = (np.minimum(y1, cam.height - 1) - np.maximum(y0, 0)) / np.maximum(y1 - y0, 1e-6)
        seen_w = (np.minimum(x1, cam.width - 1) - np.maximum(x0, 0)) / np.maximum(x1 - x0, 1e-6)
        ok = (depth.min(1) > 2.5) & (seen_h >= 0.6) & (seen_w >= 0.5)
        a, b = _longest_run(ok)
        lab = m["label"][a:b]
        # keep the planned behaviour: a transition track must show its transition in view
        if b - a >= 15 and (kind in ("walk", "stand") or (lab[1:] != lab[:-1]).any()):
            break
    else:
        return None
    sl = slice(a, b)
    T = b - a
    hpx = (y1 - y0)[sl]
    margin = np.array([-0.045, -0.01, 0.045, 0.01]) * hpx[:, None]
    jitter = 0.008 * hpx[:, None] * signals.lowfreq_noise(rng, np.arange(T) / fps, 0.1, 1.0, 4, 4)
    inside = [cam.width - 1, cam.height - 1, cam.width - 1, cam.height - 1]
    extent = np.clip(np.stack([x0[sl], y0[sl], x1[sl], y1[sl]], 1) + margin + jitter, 0, inside)
    # the annotator's own draws (a spawned stream): the poses stay those of the same seed without it
    box = np.clip(annotator.annotate(rng.spawn(1)[0], extent), 0, inside)
    # viewing geometry for the detector's self-occlusion and face visibility
    cam_xy = cam.pos[frames[sl], :2]
    ray = m["coco"][sl, 0, :2] + off[:2] - cam_xy
    ray /= np.linalg.norm(ray, axis=1, keepdims=True)
    hf = m["head_fwd"][sl, :2] / np.maximum(np.linalg.norm(m["head_fwd"][sl, :2], axis=1, keepdims=True), 1e-6)
    facing = -(hf * ray).sum(1)
    bf = m["body_fwd"][sl, :2]
    side_view = np.sqrt(np.clip(1 - (bf * ray).sum(1) ** 2, 0, 1))
    far_left = ((np.stack([-bf[:, 1], bf[:, 0]], 1) * ray).sum(1) > 0).astype(float)
    occ = occlusion.sample_occlusion(rng, T, fps)
    det = detector.detect(rng, uv[sl, :17], extent, facing, side_view, far_left, occ.hidden_frac,
                          occ.full, detector.sample_quality(rng, p["noise_scale"]))
    detector.cut_at_image_edge(rng, det["keypoints"], uv[sl, :17], cam.width, cam.height)
    lab = m["label"][sl]
    standing = m["a"][sl] < 0.5
    attrs = {
        "action": np.where(lab == 1, "walking", "standing"),
        "occlusion": occ.attribute(),
        "look": np.where(facing > 0.82, "looking", "not-looking"),
        "cross": np.where(crossing & (lab == 1), "crossing", "not-crossing"),
        "hand_gesture": np.where(standing, m["gesture"][sl], "__undefined__"),
        "reaction": np.full(T, "__undefined__"),
        "nod": np.full(T, "__undefined__"),
    }
    return TrackOut(label, 0, frames[sl], box, attrs, det)


def false_positives(rng, tracks, n, k, width, height):
    """k spurious person detections (a pole, a bin) in frames where they overlap no pedestrian."""
    out = []
    for j in range(k):
        h = rng.uniform(40, 250)
        w = 0.4 * h
        x, y = rng.uniform(0, width - w), rng.uniform(0.3 * height, height - h)
        f0 = int(rng.integers(0, n))
        for f in range(f0, min(f0 + int(rng.integers(1, 9)), n)):
            clash = False
            for tr in tracks:
                i = np.searchsorted(tr.frames, f)
                if i < len(tr.frames) and tr.frames[i] == f:
                    bx = tr.box[i]
                    clash |= not (x + w < bx[0] or x > bx[2] or y + h < bx[1] or y > bx[3])
            if clash:
                continue
            xy = FALSE_POSITIVE_TEMPLATE * [w, h] + [x, y] + rng.normal(0, 0.08 * h, (17, 2))
            conf = rng.uniform(0.05, 0.45, 17)
            score = conf.mean() + rng.uniform(0.3, 0.6) + 1.25 * conf.max()
            out.append((f, np.c_[xy, conf], np.array([x, y, w, h]), float(score), j))
    return out


GOLDEN = (np.sqrt(5.0) - 1) / 2


def simulate_video(rng: np.random.Generator, name: str, p: dict, index: int = 0) -> VideoOut:
    """index: the video's position in the dataset; pedestrian k of video i draws its behaviour
    kind from the Weyl sequence frac(GOLDEN * (16 i + k) + offset), stratified across videos."""
    fps = p["fps"]
    n = int(rng.integers(p["min_frames"], p["max_frames"] + 1))
    # a parked car's share of the videos, spread evenly over them (no draw: the others are unchanged)
    parked = (GOLDEN * index + 0.5) % 1.0 < p.get("parked_fraction", 0.0)
    cam = camera.sample_camera(rng, n, fps, p["width"], p["height"], parked)
    video = VideoOut(name, n, vehicle=camera.vehicle_actions(cam))
    n_ped = int(np.clip(rng.poisson(p["pedestrians_per_video"]), 1, 12))
    n_bys = min(int(rng.poisson(p["bystanders_per_video"])), 3)
    for i in range(n_ped + n_bys):
        u = (GOLDEN * (16 * index + i) + p["seed"] * GOLDEN**2) % 1.0
        tr = simulate_pedestrian(rng, cam, n, fps, p, u, "pedestrian" if i < n_ped else "ped")
        if tr is not None:
            tr.num = len(video.tracks) + 1
            video.tracks.append(tr)
    video.false_pos = false_positives(rng, video.tracks, n, rng.poisson(p["false_positives"]),
                                      p["width"], p["height"])
    return video
