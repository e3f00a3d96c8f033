"""Changes that a body or a pose estimator makes to 2D poses and that must not change walking vs
standing, applied to what the pose readers return (before linking and prediction). The
robustness report (``python -m pedstate.evaluate ... perturb=default``) re-scores labelled
pose files under each of them.

Every perturbation is a pure function of one track's poses (frames, keypoints (T, 17, 3),
boxes, scores) and a random generator, with a size; at its ``none`` size it changes nothing.
"Present" below means a keypoint with confidence > 0; a rule that needs two keypoints acts only
in frames where both are present. Body changes (widths, lengths) move the box with the extent
of the present keypoints (each side by as much as the keypoints' extent moved); the estimator's
conventions and errors (outline hips, face, leg, jitter) leave the box as detected.

======================  =====================================================================
name                    rule
======================  =====================================================================
hip_narrow, hip_wide    both hips moved towards/away from their midpoint: spacing x0.7 / x1.3
shoulder_narrow, _wide  the same for the shoulders: spacing x0.75 / x1.3
both_narrow             hips x0.7 and shoulders x0.75
limbs_long, _short      each arm and leg segment (shoulder-elbow, elbow-wrist, hip-knee,
                        knee-ankle) scaled x1.15 / x0.85 about its proximal joint; the joints
                        below move with it
torso_long, _short      the hip-midpoint-to-shoulder-midpoint vector x1.15 / x0.85; shoulders,
                        arms and face move with the shoulder midpoint, hips and legs stay
hips_outline            hips placed as on the body's outline, not at the joint centres: moved
                        apart to x1.25 their spacing and up by 0.1 of the hip-to-shoulder
                        midpoint vector
no_face                 nose, eyes and ears: confidence 0
leg_missing             one leg (left or right, drawn) has knee and ankle confidence 0 over a
                        1 s window (start drawn uniformly within the track)
jitter_x2               Gaussian noise added to every present keypoint so that the track's own
                        frame-to-frame noise doubles: sd sqrt(2^2 - 1) x the joint's noise,
                        which is estimated as 1.4826 MAD(x_t - (x_t-1 + x_t+1) / 2) / sqrt(1.5)
mirrored                x -> image width - x, left and right joints swapped, boxes mirrored
fps_15, fps_25, fps_60  every track resampled in time from the source rate (``fps``, 30) to
                        15 / 25 / 60 fps: new frame n is source time n x fps / rate,
                        keypoints, confidences and boxes interpolated linearly between the
                        two source frames around it (none across a gap); labels follow the
                        nearest source frame (``relabelled``)
height_40, height_500   the whole track scaled (keypoints and boxes, about the track's median
                        box centre, as a zoom) so that its median box height is 40 / 500 px
======================  =====================================================================

Sets: ``default`` = the body and estimator changes (hip_narrow ... mirrored above, 14);
``fps`` and ``size`` = the time and size variants; ``all`` = every one.

Example:
    >>> poses = Poses(np.arange(3), np.ones((3, 17, 3), np.float32), np.zeros((3, 4), np.float32), np.ones(3))
    >>> kp = poses.keypoints.copy(); kp[:, J["l_hip"], 0] = 12.0; kp[:, J["r_hip"], 0] = 8.0
    >>> out = PERTURBATIONS["hip_narrow"](poses._replace(keypoints=kp), np.random.default_rng(0))
    >>> out.keypoints[0, [J["l_hip"], J["r_hip"]], 0].tolist()
    [11.399999618530273, 8.600000381469727]
    >>> names("default")[:3], len(names("all")), names(["fps", "mirrored"])
    (['hip_narrow', 'hip_wide', 'shoulder_narrow'], 19, ['fps_15', 'fps_25', 'fps_60', 'mirrored'])
"""

from __future__ import annotations

import zlib
from collections import defaultdict
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace
from typing import Any, NamedTuple

import numpy as np

from pedstate.tracks.detections import Detection
from pedstate.tracks.keypoints import FLIP_PERM, J

FACE = [J[n] for n in ("nose", "l_eye", "r_eye", "l_ear", "r_ear")]
UPPER = FACE + [J[f"{s}_{n}"] for s in "lr" for n in ("shoulder", "elbow", "wrist")]
LIMBS = [[J[f"{s}_{n}"] for n in chain] for s in "lr"
         for chain in (("shoulder", "elbow", "wrist"), ("hip", "knee", "ankle"))]
HIPS, SHOULDERS = (J["l_hip"], J["r_hip"]), (J["l_shoulder"], J["r_shoulder"])


class Poses(NamedTuple):
    """One track's detections in frame order: frames (T,), keypoints (T, 17, 3), boxes (T, 4)
    xyxy, scores (T,)."""

    frames: np.ndarray
    keypoints: np.ndarray
    boxes: np.ndarray
    scores: np.ndarray


@dataclass(frozen=True)
class Scene:
    """What a perturbation may need to know of the camera: image width (px), frame rate (fps)."""

    image_width: float = 1920.0
    fps: float = 30.0


def present(kp: np.ndarray) -> np.ndarray:
    return kp[..., 2] > 0


# --- the rules, on keypoints (T, 17, 3) float64 ---------------------------------------------------

def spread(kp: np.ndarray, pair: tuple[int, int], factor: float) -> np.ndarray:
    """The two keypoints of ``pair`` moved about their midpoint to ``factor`` x their spacing.

    >>> kp = np.zeros((1, 17, 3)); kp[..., 2] = 1; kp[0, HIPS, 0] = [4.0, -4.0]
    >>> spread(kp, HIPS, 0.5)[0, HIPS, 0].tolist()
    [2.0, -2.0]
    """
    a, b = pair
    out = kp.copy()
    both = (present(kp[:, a]) & present(kp[:, b]))[:, None]
    mid = (kp[:, a, :2] + kp[:, b, :2]) / 2
    out[:, a, :2] = np.where(both, mid + factor * (kp[:, a, :2] - mid), kp[:, a, :2])
    out[:, b, :2] = np.where(both, mid + factor * (kp[:, b, :2] - mid), kp[:, b, :2])
    return out


def limbs_scaled(kp: np.ndarray, factor: float) -> np.ndarray:
    """Each arm and leg segment x ``factor`` about its proximal joint, the joints below moved with it."""
    out = kp.copy()
    for a, b, c in LIMBS:
        upper = (present(kp[:, a]) & present(kp[:, b]))[:, None]
        lower = (present(kp[:, b]) & present(kp[:, c]))[:, None]
        moved_b = np.where(upper, (factor - 1) * (kp[:, b, :2] - kp[:, a, :2]), 0.0)
        out[:, b, :2] = kp[:, b, :2] + moved_b
        out[:, c, :2] = kp[:, c, :2] + moved_b + np.where(lower, (factor - 1) * (kp[:, c, :2] - kp[:, b, :2]), 0.0)
    return out


def torso_vector(kp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(T, 2) hip midpoint to shoulder midpoint, and (T,) where all four keypoints are present."""
    ok = present(kp[:, list(HIPS + SHOULDERS)]).all(axis=1)
    return kp[:, SHOULDERS, :2].mean(1) - kp[:, HIPS, :2].mean(1), ok


def torso_scaled(kp: np.ndarray, factor: float) -> np.ndarray:
    """The hip-to-shoulder midpoint vector x ``factor``: shoulders, arms and face moved with it."""
    v, ok = torso_vector(kp)
    out = kp.copy()
    out[:, UPPER, :2] += np.where(ok[:, None], (factor - 1) * v, 0.0)[:, None]
    return out


def outline_hips(kp: np.ndarray, amount: float) -> np.ndarray:
    """Hips on the body's outline: spacing x (1 + 0.25 ``amount``), then both moved up by
    0.1 ``amount`` of the hip-to-shoulder midpoint vector (``amount`` 1: the rule; 0: none)."""
    v, ok = torso_vector(kp)
    out = spread(kp, HIPS, 1 + 0.25 * amount)
    out[:, HIPS, :2] += np.where(ok[:, None], 0.1 * amount * v, 0.0)[:, None]
    return out


def faceless(kp: np.ndarray, amount: float) -> np.ndarray:
    """Nose, eyes and ears: confidence x (1 - ``amount``)."""
    out = kp.copy()
    out[:, FACE, 2] *= 1 - amount
    return out


def leg_dropped(frames: np.ndarray, kp: np.ndarray, seconds: float, fps: float, rng) -> np.ndarray:
    """Knee and ankle of one leg (drawn) at confidence 0 over ``seconds`` of frames (start drawn)."""
    window = int(round(seconds * fps))
    if window <= 0 or not len(frames):
        return kp
    side = "lr"[rng.integers(2)]
    start = rng.integers(frames[0], max(frames[0], frames[-1] - window + 1) + 1)
    out = kp.copy()
    rows = (frames >= start) & (frames < start + window)
    out[np.ix_(rows, [J[f"{side}_knee"], J[f"{side}_ankle"]], [2])] = 0.0
    return out


def noise_sd(frames: np.ndarray, kp: np.ndarray) -> np.ndarray:
    """(17,) each joint's frame-to-frame noise sd in px: 1.4826 MAD of x_t - (x_t-1 + x_t+1) / 2
    (x and y pooled, over runs of three consecutive frames where it is present) / sqrt(1.5),
    as white noise of sd s gives that residual sd s sqrt(1.5); 0 where there are none."""
    sd = np.zeros(kp.shape[1])
    if len(frames) < 3:
        return sd
    run = (frames[2:] - frames[:-2]) == 2
    for j in range(kp.shape[1]):
        ok = run & present(kp[:-2, j]) & present(kp[1:-1, j]) & present(kp[2:, j])
        r = kp[1:-1, j, :2] - (kp[:-2, j, :2] + kp[2:, j, :2]) / 2
        if ok.any():
            sd[j] = 1.4826 * np.median(np.abs(r[ok])) / np.sqrt(1.5)
    return sd


def jittered(frames: np.ndarray, kp: np.ndarray, factor: float, rng) -> np.ndarray:
    """Noise added to present keypoints so the track's own noise sd is x ``factor``."""
    if factor == 1:
        return kp
    sd = noise_sd(frames, kp) * np.sqrt(factor**2 - 1)
    out = kp.copy()
    noise = rng.normal(size=kp[..., :2].shape) * sd[None, :, None]
    out[..., :2] += np.where(present(kp)[..., None], noise, 0.0)
    return out


# --- perturbations of whole tracks (Poses -> Poses) ------------------------------------------------

def box_follows(boxes: np.ndarray, before: np.ndarray, after: np.ndarray) -> np.ndarray:
    """Boxes moved side by side as the extent of the keypoints present in both moved."""
    ok = present(before) & present(after)
    big = np.where(ok[..., None], 0.0, np.inf)
    with np.errstate(invalid="ignore"):  # inf - inf where no keypoint is present: not used
        lo_b, hi_b = (before[..., :2] + big).min(1), (before[..., :2] - big).max(1)
        lo_a, hi_a = (after[..., :2] + big).min(1), (after[..., :2] - big).max(1)
        shift = np.concatenate([lo_a - lo_b, hi_a - hi_b], axis=1)
    return np.where((ok.sum(1) >= 2)[:, None], boxes + shift, boxes)


def on_keypoints(rule: Callable, body: bool) -> Callable:
    """A rule on keypoints (float64) as a change of Poses; ``body``: the box follows the keypoints."""
    def change(poses: Poses, size, rng, scene: Scene) -> Poses:
        kp = poses.keypoints.astype(np.float64)
        out = rule(poses.frames, kp, size, rng, scene)
        boxes = box_follows(poses.boxes.astype(np.float64), kp, out) if body else poses.boxes
        return poses._replace(keypoints=out.astype(np.float32), boxes=np.asarray(boxes, np.float32))
    return change


def mirrored(poses: Poses, on, rng, scene: Scene) -> Poses:
    """x -> image width - x, left and right swapped (``on`` false: unchanged)."""
    if not on:
        return poses
    kp = poses.keypoints[:, FLIP_PERM].copy()
    kp[..., 0] = scene.image_width - kp[..., 0]
    boxes = poses.boxes.copy()
    boxes[:, [0, 2]] = scene.image_width - poses.boxes[:, [2, 0]]
    return poses._replace(keypoints=kp, boxes=boxes)


def rescaled(poses: Poses, height, rng, scene: Scene) -> Poses:
    """Keypoints and boxes scaled about the median box centre to a median box height of ``height`` px."""
    if height is None or not len(poses.frames):
        return poses
    boxes = poses.boxes.astype(np.float64)
    s = height / np.median(boxes[:, 3] - boxes[:, 1])
    centre = np.median((boxes[:, :2] + boxes[:, 2:]) / 2, axis=0)
    kp = poses.keypoints.astype(np.float64)
    kp[..., :2] = centre + s * (kp[..., :2] - centre)
    boxes = np.tile(centre, 2) + s * (boxes - np.tile(centre, 2))
    return poses._replace(keypoints=kp.astype(np.float32), boxes=boxes.astype(np.float32))


def source_time(frames: np.ndarray, rate: float, fps: float) -> np.ndarray:
    """Source frame time (fractional) of frames at ``rate``: n x fps / rate."""
    return np.asarray(frames, np.float64) * (fps / rate)


def resampled(poses: Poses, rate, rng, scene: Scene) -> Poses:
    """The track at ``rate`` fps: new frames n whose source time n x fps / rate lies within the
    track and not across a gap; keypoints, confidences and boxes interpolated linearly."""
    f = poses.frames
    if rate == scene.fps or not len(f):
        return poses
    first, last = np.ceil(f[0] * rate / scene.fps - 1e-9), np.floor(f[-1] * rate / scene.fps + 1e-9)
    n = np.arange(first, last + 1).astype(np.int64)
    s = source_time(n, rate, scene.fps)
    i = np.clip(np.searchsorted(f, np.floor(s + 1e-9), side="right") - 1, 0, len(f) - 1)
    w = np.clip(s - f[i], 0.0, None)
    exact = np.isclose(w, 0.0, atol=1e-9)
    j = np.minimum(i + 1, len(f) - 1)
    keep = exact | ((f[j] - f[i] == 1) & (w < 1))
    i, j, w, n = i[keep], j[keep], np.where(exact, 0.0, w)[keep], n[keep]

    def mix(a):
        a = a.astype(np.float64)
        shape = (-1,) + (1,) * (a.ndim - 1)
        return np.where(w.reshape(shape) == 0, a[i], (1 - w).reshape(shape) * a[i] + w.reshape(shape) * a[j])

    nearest = np.where(w < 0.5, i, j)
    return Poses(n, mix(poses.keypoints).astype(np.float32), mix(poses.boxes).astype(np.float32), poses.scores[nearest])


@dataclass(frozen=True)
class Perturbation:
    """A named change of one track's poses at a ``size``; ``none`` is the size that changes nothing.
    ``retimes``: it renumbers frames (labels then follow, ``relabelled``)."""

    name: str
    change: Callable[[Poses, Any, np.random.Generator, Scene], Poses]
    size: Any
    none: Any
    retimes: bool = False

    def __call__(self, poses: Poses, rng: np.random.Generator, scene: Scene = Scene()) -> Poses:
        return self.change(poses, self.size, rng, scene)

    def zero(self) -> Perturbation:
        """This perturbation at the size that changes nothing."""
        return replace(self, name=f"{self.name}@none", size=self.none)


def _kp(fn):  # a rule of (keypoints, size)
    return lambda frames, kp, size, rng, scene: fn(kp, size)


def _both_narrow(kp, amount):  # amount 1: hips x0.7 and shoulders x0.75
    return spread(spread(kp, HIPS, 1 - 0.3 * amount), SHOULDERS, 1 - 0.25 * amount)


_WIDTH = {"hip_narrow": (HIPS, 0.7), "hip_wide": (HIPS, 1.3),
          "shoulder_narrow": (SHOULDERS, 0.75), "shoulder_wide": (SHOULDERS, 1.3)}
PERTURBATIONS: dict[str, Perturbation] = {
    **{name: Perturbation(name, on_keypoints(_kp(lambda kp, f, pair=pair: spread(kp, pair, f)), body=True), f, 1.0)
       for name, (pair, f) in _WIDTH.items()},
    "both_narrow": Perturbation("both_narrow", on_keypoints(_kp(_both_narrow), body=True), 1.0, 0.0),
    "limbs_long": Perturbation("limbs_long", on_keypoints(_kp(limbs_scaled), body=True), 1.15, 1.0),
    "limbs_short": Perturbation("limbs_short", on_keypoints(_kp(limbs_scaled), body=True), 0.85, 1.0),
    "torso_long": Perturbation("torso_long", on_keypoints(_kp(torso_scaled), body=True), 1.15, 1.0),
    "torso_short": Perturbation("torso_short", on_keypoints(_kp(torso_scaled), body=True), 0.85, 1.0),
    "hips_outline": Perturbation("hips_outline", on_keypoints(_kp(outline_hips), body=False), 1.0, 0.0),
    "no_face": Perturbation("no_face", on_keypoints(_kp(faceless), body=False), 1.0, 0.0),
    "leg_missing": Perturbation("leg_missing", on_keypoints(
        lambda frames, kp, s, rng, scene: leg_dropped(frames, kp, s, scene.fps, rng), body=False), 1.0, 0.0),
    "jitter_x2": Perturbation("jitter_x2", on_keypoints(
        lambda frames, kp, s, rng, scene: jittered(frames, kp, s, rng), body=False), 2.0, 1.0),
    "mirrored": Perturbation("mirrored", mirrored, True, False),
    **{f"fps_{r}": Perturbation(f"fps_{r}", resampled, float(r), 30.0, retimes=True) for r in (15, 25, 60)},
    **{f"height_{h}": Perturbation(f"height_{h}", rescaled, float(h), None) for h in (40, 500)},
}
SETS = {"default": list(PERTURBATIONS)[:14], "fps": ["fps_15", "fps_25", "fps_60"],
        "size": ["height_40", "height_500"], "all": list(PERTURBATIONS)}


def names(spec: str | Iterable[str] | None) -> list[str]:
    """Perturbation names of ``perturb=``: None, a name or set name, or a list of them (in order,
    each once). An unknown name is a ValueError listing the known ones."""
    if spec is None:
        return []
    out: list[str] = []
    for item in [spec] if isinstance(spec, str) else list(spec):
        item = str(item).strip()
        if item not in PERTURBATIONS and item not in SETS:
            raise ValueError(f"unknown perturbation {item!r}: choose from sets {sorted(SETS)} or {list(PERTURBATIONS)}")
        out += [n for n in SETS.get(item, [item]) if n not in out]
    return out


def clip_rng(seed: int, perturbation: str, clip: str) -> np.random.Generator:
    """The generator of one perturbation on one clip: the same draws whatever else is scored."""
    return np.random.default_rng([seed, zlib.crc32(perturbation.encode()), zlib.crc32(clip.encode())])


def groups(detections: list[Detection], link: Callable | None = None) -> list[list[int]]:
    """Indices of each person's detections in frame order: by track id, and those without one as
    ``link`` (detections -> lists of them) groups them (default: the online linker's defaults)."""
    by_id: dict[Any, list[int]] = defaultdict(list)
    loose = []
    for i, d in enumerate(detections):
        (loose if d.track_id is None else by_id[d.track_id]).append(i)
    out = [sorted(idx, key=lambda i: detections[i].frame) for _, idx in sorted(by_id.items())]
    if loose:
        from pedstate.tracks.linking import link_members

        position = {id(detections[i]): i for i in loose}
        members = (link or link_members)([detections[i] for i in loose])
        out += [[position[id(d)] for d in m] for m in members]
    return out


def perturb_detections(detections: list[Detection], perturbation: Perturbation, rng: np.random.Generator,
                       scene: Scene = Scene(), link: Callable | None = None) -> list[Detection]:
    """The reader's detections, each person's changed by ``perturbation`` (track ids kept). The
    order is kept, but for one that ``retimes``: then new detections in frame order."""
    out: list[Detection | None] = [None] * len(detections)
    retimed = []
    for idx in groups(detections, link):
        dets = [detections[i] for i in idx]
        poses = Poses(np.array([d.frame for d in dets], np.int64), np.stack([d.keypoints for d in dets]),
                      np.stack([d.box for d in dets]), np.array([d.score for d in dets], np.float64))
        new = perturbation(poses, rng, scene)
        made = [Detection(int(f), b, k, float(s), dets[0].track_id)
                for f, k, b, s in zip(new.frames, new.keypoints, new.boxes, new.scores)]
        if perturbation.retimes:
            retimed += made
        else:
            for i, d in zip(idx, made):
                out[i] = d
    return sorted(retimed, key=lambda d: d.frame) if perturbation.retimes else out


def relabelled(labels: dict[tuple, int], perturbation: Perturbation, fps: float = 30.0) -> dict[tuple, int]:
    """{(clip, track, frame): label} at the perturbation's frame numbers: for one that retimes to
    a rate, a new frame whose source time lies between two labelled source frames (or on one)
    takes the label of the nearest (ties: the later one).

    >>> relabelled({("c", "1", 0): 1, ("c", "1", 1): 1, ("c", "1", 2): 0}, PERTURBATIONS["fps_60"])
    {('c', '1', 0): 1, ('c', '1', 1): 1, ('c', '1', 2): 1, ('c', '1', 3): 0, ('c', '1', 4): 0}
    """
    if not perturbation.retimes or perturbation.size == fps:
        return labels
    rate = perturbation.size
    frames = defaultdict(list)
    for clip, track, frame in labels:
        frames[clip, track].append(frame)
    out = {}
    for (clip, track), fs in sorted(frames.items()):
        n = np.arange(int(np.floor(min(fs) * rate / fps)) - 1, int(np.ceil(max(fs) * rate / fps)) + 2)
        s = source_time(n, rate, fps)
        nearest = np.floor(s + 0.5 + 1e-9).astype(np.int64)
        below, above = np.floor(s + 1e-9).astype(np.int64), np.ceil(s - 1e-9).astype(np.int64)
        for a, b, lo, hi in zip(n.tolist(), nearest.tolist(), below.tolist(), above.tolist()):
            if a >= 0 and (clip, track, lo) in labels and (clip, track, hi) in labels:
                out[clip, track, a] = labels[clip, track, b]
    return out
