"""One clip's views written to files: a video (MP4 or GIF) of every frame and a PNG contact sheet.

Used by ``python -m pedstate.view`` and by ``python -m pedstate.evaluate worst_clips=N``.

Example:
    >>> import tempfile, numpy as np
    >>> from pedstate.view.track import TrackView
    >>> kp = np.full((5, 17, 3), 0.9, np.float32)
    >>> kp[..., 0], kp[..., 1] = 900 + np.arange(17), 500 + 9 * np.arange(17)
    >>> t = TrackView("4", np.arange(5), kp, np.linspace(0, 1, 5), np.linspace(0, 1, 5) >= 0.5)
    >>> out = Path(tempfile.mkdtemp())
    >>> written = write_clip([t], "demo", sheet=out / "demo.png", tiles=4)
    >>> [p.name for p in written]
    ['demo.png']
"""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np

from pedstate.view.render import ClipRenderer
from pedstate.view.track import TrackView

log = logging.getLogger(__name__)


def sheet_frames(frame_range: tuple[int, int], tiles: int) -> list[int]:
    """``tiles`` frames spread evenly over the range, its first and last among them.

    >>> sheet_frames((10, 110), 5)
    [10, 35, 60, 85, 110]
    """
    f0, f1 = frame_range
    return sorted({int(round(f)) for f in np.linspace(f0, f1, max(tiles, 1))})


def write_clip(tracks: list[TrackView], title: str, video: Path | None = None, sheet: Path | None = None,
               canvas: tuple[int, int] = (1920, 1080), width: int = 960, fps: float = 30.0, crop: bool = True,
               source: Path | None = None, frame_range: tuple[int, int] | None = None, tiles: int = 6,
               columns: int = 3, still: int | None = None) -> list[Path]:
    """Write the clip's ``video`` (every frame of ``frame_range``; a .png: the frame ``still``, else
    the middle one) and contact ``sheet`` (``tiles`` frames), over the frames of the video file
    ``source`` where given (frame f of the poses is its frame f, 0 the first), else on a blank
    ``canvas``. Returns the paths written."""
    from pedstate.atomic import replacing
    from pedstate.view import video as vio

    renderer = ClipRenderer(tracks, canvas, width, crop, title, frame_range)
    f0, f1 = renderer.frame_range
    written = []
    if video is not None and Path(video).suffix.lower() == ".png":  # one frame
        from PIL import Image

        f = (f0 + f1) // 2 if still is None else int(still)
        image = next(vio.frames_at(source, [f])) if source else None
        with replacing(Path(video)) as (tmp,):
            Image.fromarray(renderer.frame(f, image)).save(tmp, format="PNG", optimize=True)
        log.info("%s: frame %d", video, f)
        written.append(Path(video))
    elif video is not None:
        start = time.perf_counter()
        frames = list(range(f0, f1 + 1))
        images = vio.frames_at(source, frames) if source else iter([None] * len(frames))
        size = (renderer.size[0], renderer.size[1] + renderer.timeline.shape[0])
        with vio.writer(video, size, fps) as write:
            for f, image in zip(frames, images):
                write(renderer.frame(f, image))
        log.info("%s: %d frames (%d-%d) in %.1f s", video, len(frames), f0, f1, time.perf_counter() - start)
        written.append(Path(video))
    if sheet is not None:
        from PIL import Image

        picked = sheet_frames((f0, f1), tiles)
        images = list(vio.frames_at(source, picked)) if source else None
        with replacing(Path(sheet)) as (tmp,):
            Image.fromarray(renderer.sheet(picked, images, columns)).save(tmp, format="PNG", optimize=True)
        log.info("%s: contact sheet of frames %s", sheet, ", ".join(map(str, picked)))
        written.append(Path(sheet))
    return written
