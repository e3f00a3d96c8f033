"""Video in and out for the viewer: frames read from a video file and MP4 written through
imageio-ffmpeg (its own ffmpeg binary; the ``view`` extra), GIF through Pillow.

Example (needs the ``view`` extra)::

    with writer("clip.mp4", (960, 540), fps=30) as write:
        for image in images:        # (540, 960, 3) uint8
            write(image)
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from pedstate.errors import InputError

FORMATS = (".mp4", ".gif")
INSTALL = "pip install 'pedstate[view]'"


def ffmpeg(key: str, path):
    """imageio_ffmpeg, or an InputError naming the extra that installs it."""
    try:
        import imageio_ffmpeg
    except ImportError:
        raise InputError(path, key, "reading or writing video needs imageio-ffmpeg, which is not installed",
                         f"{INSTALL} (or write a GIF: output=<name>.gif, on a blank canvas: no video=)") from None
    return imageio_ffmpeg


def video_size(path: Path) -> tuple[int, int]:
    """(width, height) of a video file; an InputError naming it where it cannot be read."""
    size, raw = _start(path)
    raw.close()  # stops ffmpeg
    return size


def open_frames(path: Path):
    """((width, height), generator of (H, W, 3) uint8 frames) of a video file."""
    (w, h), raw = _start(path)

    def frames():
        try:
            for data in raw:
                yield np.frombuffer(data, np.uint8).reshape(h, w, 3)
        finally:
            raw.close()

    return (w, h), frames()


def _start(path: Path):
    """imageio-ffmpeg's frame generator, started: ((width, height), the generator of raw frames)."""
    iio = ffmpeg("video", path)
    if not Path(path).is_file():
        raise InputError(path, "video", "not found", "pass video=<the clip's video file>, or leave it out")
    raw = iio.read_frames(str(path))
    try:
        meta = next(raw)
    except (OSError, RuntimeError, StopIteration) as err:
        raise InputError(path, "video", f"cannot be read as a video ({str(err).splitlines()[0] if str(err) else err})",
                         "pass a video file ffmpeg reads (mp4, avi, mkv, ...)") from None
    return tuple(meta["size"]), raw


def frames_at(path: Path, wanted: list[int]) -> Iterator[np.ndarray | None]:
    """The video's frame for each of ``wanted`` (increasing frame indices, 0 the first), read in one
    pass; None for one past the video's end."""
    if not wanted:
        return
    _, frames = open_frames(path)
    try:
        index, image = -1, None
        for f in wanted:
            while index < f:
                image = next(frames, None)
                index += 1
                if image is None:
                    index = float("inf")  # type: ignore[assignment]  # the video ended
            yield image if index == f else None
    finally:
        frames.close()


@contextmanager
def writer(path: Path, size: tuple[int, int], fps: float = 30.0):
    """A function taking (H, W, 3) uint8 frames, written to ``path`` (.mp4: H.264; .gif: Pillow)
    under a temporary name, renamed onto ``path`` when the block completes."""
    path = Path(path)
    if path.suffix.lower() not in FORMATS:
        raise InputError(path, "output", f"unknown video format {path.suffix!r}", "name it <name>.mp4 or <name>.gif")
    from pedstate.atomic import writable

    path = writable(path)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")  # ffmpeg picks the format by suffix
    try:
        if path.suffix.lower() == ".gif":
            images = []
            yield lambda image: images.append(_palette(image))
            if images:
                images[0].save(tmp, save_all=True, append_images=images[1:], duration=round(1000 / fps), loop=0)
        else:
            iio = ffmpeg("output", path)
            gen = iio.write_frames(str(tmp), size, fps=fps, macro_block_size=2, quality=6)
            gen.send(None)
            try:
                yield lambda image: gen.send(np.ascontiguousarray(image))
            finally:
                gen.close()
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def _palette(image: np.ndarray):
    from PIL import Image

    # Pillow's fast octree: 7x faster than median cut here, a colour moves by a level or two; 1 byte a pixel
    return Image.fromarray(image).quantize(colors=255, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE)
