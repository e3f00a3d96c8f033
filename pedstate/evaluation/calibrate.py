"""Calibrating a network's P(walking): temperature scaling fitted on validation frames.

The network trains on class-balanced windows, so its probabilities are not those of the frames it
meets. One scalar ``temperature`` T divides its logits (``MotionStateNet.temperature``), fitted by
the negative log-likelihood of the validation frames (``fit_temperature``). Dividing both logits by
T keeps their order, so every thresholded metric at 0.5 and the ranking (AUROC) stay as they are;
what changes is how far P(walking) sits from 0.5, i.e. the loss and the calibration error (ECE).

Example:
    >>> import torch
    >>> from pedstate.model import MotionStateNet
    >>> net = MotionStateNet({"position": 3}).eval()
    >>> feats = [{"position": np.random.default_rng(i).normal(size=(40, 3)).astype(np.float32)} for i in range(4)]
    >>> labels = [np.arange(40) % 2 for _ in range(4)]
    >>> result = calibrate_net(net, feats, labels)
    >>> result["temperature"] == float(net.temperature) > 0, result["frames"]
    (True, 160)
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import torch

from pedstate.atomic import replacing
from pedstate.metrics.calibration import expected_calibration_error, fit_temperature, nll
from pedstate.prediction.batch import predict_margins

log = logging.getLogger(__name__)


def drifted(tracks: list, seed: int = 0, jitter: tuple[float, float] = (1.0, 2.5)) -> list:
    """Copies of ``tracks`` as another camera, body and pose estimator would show them: each with
    a build redrawn (``BodyShape``'s defaults: hip and shoulder spacing, limb and torso lengths)
    and its keypoint noise multiplied by a factor drawn log-uniform in ``jitter``.

    A temperature fitted on the validation tracks alone is fitted to the generator's own cameras
    and detector; the frames a deployed model meets differ from them, and it is right less often
    there. Fitted on these copies beside the originals, the temperature is that of a model that
    meets data unlike its training (post-hoc calibration under domain drift, as in Tomani et al.
    2021, "Post-hoc Uncertainty Calibration for Domain Drift Scenarios", CVPR).

    >>> from pedstate.tracks.track import Track
    >>> kp = np.random.default_rng(0).normal(100, 5, (30, 17, 3)).astype(np.float32); kp[..., 2] = 1
    >>> t = Track("v", "1", list(range(30)), kp, [[0, 0, 50, 200]] * 30, [1] * 30, [True] * 30)
    >>> [d] = drifted([t])
    >>> d.keypoints.shape == t.keypoints.shape and not np.allclose(d.keypoints, t.keypoints)
    True
    """
    from dataclasses import replace

    from pedstate.sequences.body_shape import BodyShape
    from pedstate.tracks.perturb import jittered

    rng, shape = np.random.default_rng([seed, 11]), BodyShape()
    out = []
    for track in tracks:
        track = shape(track, rng)
        factor = float(np.exp(rng.uniform(np.log(jitter[0]), np.log(jitter[1]))))
        kp = jittered(np.asarray(track.frames), track.keypoints.astype(np.float64), factor, rng)
        out.append(replace(track, keypoints=kp.astype(track.keypoints.dtype)))
    return out


def labelled_margins(net, feats, labels, batch_size: int = 64) -> tuple[np.ndarray, np.ndarray]:
    """(margin, y) of every labelled frame: the walking-minus-standing logit before any temperature
    (the net's own is multiplied back out), and 1 walking / 0 standing."""
    t = float(net.temperature)
    margin = np.concatenate(predict_margins(net, feats, batch_size)) * t
    y = np.concatenate([np.asarray(lab) for lab in labels])
    keep = y >= 0
    return margin[keep], y[keep].astype(np.int64)


def scores(margin: np.ndarray, y: np.ndarray, temperature: float) -> dict:
    """NLL and ECE at T = 1 (before) and at ``temperature`` (after)."""
    p = lambda t: 1.0 / (1.0 + np.exp(-margin / t))  # noqa: E731
    return {"frames": len(y), "nll_before": nll(margin, y), "nll_after": nll(margin, y, temperature),
            "ece_before": expected_calibration_error(p(1.0), y),
            "ece_after": expected_calibration_error(p(temperature), y)}


def calibrate_net(net, feats, labels, batch_size: int = 64, also: dict | None = None) -> dict:
    """Fit ``net.temperature`` on featurised tracks (``feats`` {group: (T_i, d)}, ``labels`` (T_i,)
    with -1 unlabelled) and set it. Returns the temperature and, on those frames, NLL and ECE
    before and after; ``also`` = {name: (feats, labels)} adds the same for other subsets (e.g. the
    test tracks, not fitted on)."""
    margin, y = labelled_margins(net, feats, labels, batch_size)
    temperature = float(np.float32(fit_temperature(margin, y)))  # as the float32 buffer holds it
    out = {"temperature": temperature, **scores(margin, y, temperature)}
    for name, (f, lab) in (also or {}).items():
        m, yy = labelled_margins(net, f, lab, batch_size)
        if len(yy):
            out[name] = scores(m, yy, temperature)
    net.temperature.fill_(temperature)
    return out


def write_temperature(ckpt_path: str | Path, temperature: float, output: str | Path | None = None) -> Path:
    """Store ``temperature`` as ``net.temperature`` in a checkpoint (``output``, default: in place),
    written whole or not at all; everything else in it is kept as it was."""
    ckpt = torch.load(ckpt_path, map_location="cpu", weights_only=True)
    ckpt["state_dict"]["net.temperature"] = torch.tensor(float(temperature))
    out = Path(output or ckpt_path)
    with replacing(out) as (tmp,):
        torch.save(ckpt, tmp)
    return out


def calibrate_checkpoint(ckpt_path: str | Path, tracks, batch_size: int = 64, also: dict | None = None,
                         output: str | Path | None = None) -> dict:
    """Fit the temperature of a checkpoint's network on featurised ``tracks`` (``.features``,
    ``.labels``) and write it into the checkpoint (``output``, default: in place). ``also`` =
    {name: tracks} reports NLL and ECE on other subsets too. Returns ``calibrate_net``'s dict."""
    from pedstate.model.checkpoint import load_checkpoint

    net, _, _ = load_checkpoint(ckpt_path)
    split = lambda ts: ([t.features for t in ts], [t.labels for t in ts])  # noqa: E731
    result = calibrate_net(net, *split(tracks), batch_size, {k: split(v) for k, v in (also or {}).items() if v})
    result["checkpoint"] = str(write_temperature(ckpt_path, result["temperature"], output))
    return result


def describe(result: dict, fitted_on: str = "val") -> str:
    """One line: the temperature and the calibration error before -> after on each subset.

    >>> describe({"temperature": 1.5, "frames": 900, "ece_before": 0.08, "ece_after": 0.02,
    ...           "test": {"frames": 1000, "ece_before": 0.07, "ece_after": 0.03}})
    'temperature 1.500 fitted on 900 val frames; ECE val 0.080 -> 0.020, test 0.070 -> 0.030'
    """
    parts = [f"{fitted_on} {result['ece_before']:.3f} -> {result['ece_after']:.3f}"]
    parts += [f"{k} {v['ece_before']:.3f} -> {v['ece_after']:.3f}" for k, v in result.items() if isinstance(v, dict)]
    return (f"temperature {result['temperature']:.3f} fitted on {result['frames']:,} {fitted_on} frames; "
            f"ECE {', '.join(parts)}")
