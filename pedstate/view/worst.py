"""The clips an evaluation gets most wrong, drawn as ``python -m pedstate.view`` draws them:
``python -m pedstate.evaluate ... worst_clips=N`` writes ``worst_clips/<rank>_<clip>.png``
(contact sheets; with ``worst_clips_video=mp4|gif`` the whole clip too) into its run directory
and the sheets to TensorBoard as images ``worst_clips/<rank>_<clip>``.

A clip's error is the fraction of its labelled, predicted frames whose state (p_walking at the
threshold) is not the label.

Example:
    >>> import numpy as np
    >>> from pedstate.view.track import TrackView
    >>> kp = np.zeros((4, 17, 3), np.float32)
    >>> good = TrackView("1", np.arange(4), kp, np.full(4, 0.9), np.ones(4, bool), np.ones(4, np.int8))
    >>> bad = TrackView("1", np.arange(4), kp, np.full(4, 0.9), np.ones(4, bool), np.array([0, 0, 0, 1], np.int8))
    >>> [(c, round(e, 2)) for c, e, _ in ranked({"a": [good], "b": [bad]}, 0.5)]
    [('b', 0.75), ('a', 0.0)]
"""

from __future__ import annotations

import importlib.util
import logging
import re
from pathlib import Path

import numpy as np

from pedstate.view.track import TrackView

log = logging.getLogger(__name__)


def ranked(clips: dict[str, list[TrackView]], threshold: float) -> list[tuple[str, float, int]]:
    """(clip, error, labelled predicted frames) of every clip with such frames, worst first
    (ties: more frames, then the name)."""
    rows = []
    for clip, tracks in clips.items():
        wrong = scored = 0
        for t in tracks:
            keep = (t.labels >= 0) & np.isfinite(t.p_walking) if t.labels is not None else np.zeros(len(t.frames), bool)
            scored += int(keep.sum())
            wrong += int(((t.p_walking[keep] >= threshold).astype(int) != t.labels[keep]).sum())
        if scored:
            rows.append((clip, wrong / scored, scored))
    return sorted(rows, key=lambda r: (-r[1], -r[2], r[0]))


def write_worst(clips: dict[str, list[TrackView]], n: int, out_dir: Path, threshold: float = 0.5,
                canvas: tuple[int, int] = (1920, 1080), video: str | None = None, writer=None) -> list[dict]:
    """Sheets (and ``video`` "mp4" / "gif") of the ``n`` worst clips under ``out_dir/worst_clips``,
    the sheets as images to the TensorBoard ``writer`` (a SummaryWriter); metrics.json's entries."""
    if n <= 0:
        return []
    if importlib.util.find_spec("PIL") is None:
        log.warning("Pillow is not installed (pip install 'pedstate[plots]'): no worst clips drawn")
        return []
    from PIL import Image

    from pedstate.view.clip import write_clip

    if video not in (None, "mp4", "gif"):
        from pedstate.errors import InputError

        raise InputError("config", "worst_clips_video", f"must be null, mp4 or gif, got {video!r}",
                         "pass worst_clips_video=mp4, worst_clips_video=gif or leave it out")
    entries = []
    for rank, (clip, error, frames) in enumerate(ranked(clips, threshold)[:n], 1):
        name = f"{rank:02d}_{re.sub(r'[^A-Za-z0-9_.-]+', '_', clip)}"
        base = Path(out_dir) / "worst_clips" / name
        paths = write_clip(clips[clip], f"{clip}: {error:.0%} of {frames} frames wrong",
                           base.with_suffix(f".{video}") if video else None, base.with_suffix(".png"), canvas)
        entries.append({"rank": rank, "clip": clip, "error": error, "frames": frames, "files": [str(p) for p in paths]})
        if writer is not None:
            writer.add_image(f"worst_clips/{name}", np.asarray(Image.open(base.with_suffix(".png")).convert("RGB")),
                             0, dataformats="HWC")
    if writer is not None:
        writer.flush()
    log.info("worst clips: %s", "; ".join(f"{e['clip']} ({e['error']:.0%} of {e['frames']})" for e in entries))
    return entries


def evaluation_worst(cfg, out_dir: Path, clips: dict[str, list[TrackView]], writer=None) -> list[dict]:
    """``write_worst`` with evaluate's settings (``worst_clips``, ``worst_clips_video``, ``threshold``,
    ``image_width``), into its run directory and TensorBoard (``writer``, else its own into
    ``<out_dir>/tensorboard``)."""
    n = int(cfg.get("worst_clips") or 0)
    if n <= 0 or not cfg.get("plots", True):  # figures, so plots=false turns them off too
        return []
    canvas = (int(cfg.image_width), int(round(cfg.image_width * 9 / 16)))  # the 16:9 of dashcams and JAAD
    if writer is not None:
        return write_worst(clips, n, out_dir, cfg.threshold, canvas, cfg.get("worst_clips_video"), writer)
    from torch.utils.tensorboard import SummaryWriter

    own = SummaryWriter(str(Path(out_dir) / "tensorboard"))
    try:
        return write_worst(clips, n, out_dir, cfg.threshold, canvas, cfg.get("worst_clips_video"), own)
    finally:
        own.close()
