"""Frames of a clip and its predictions: each track's skeleton coloured by its state, with its id
and p_walking, over the video frame or a blank canvas, and below it a timeline of p_walking per
track (the labels as a strip under each lane where they are known). numpy and Pillow only.

Example:
    >>> import numpy as np
    >>> kp = np.zeros((3, 17, 3), np.float32); kp[..., 0] = 500 + 10 * np.arange(17); kp[..., 1] = 300
    >>> kp[..., 1] += 20 * np.arange(17); kp[..., 2] = 0.9
    >>> track = TrackView("1", np.arange(3), kp, np.array([0.2, 0.7, 0.9]), np.array([False, True, True]))
    >>> r = ClipRenderer([track], canvas=(1920, 1080), width=480, crop=False)
    >>> img = r.frame(1)
    >>> img.shape, img.dtype
    ((320, 480, 3), dtype('uint8'))
    >>> x, y = r.to_pixels(kp[1, 11, :2])  # the left hip, drawn in the walking colour
    >>> tuple(int(v) for v in img[y, x]) == WALKING_RGB
    True
"""

from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from pedstate.view.track import TrackView

WALKING_RGB = (255, 140, 0)     # orange
STANDING_RGB = (30, 144, 255)   # blue
NO_PREDICTION_RGB = (150, 150, 150)
CANVAS_RGB = (32, 32, 32)
PANEL_RGB = (20, 20, 20)
TEXT_RGB = (235, 235, 235)
# COCO-17 limbs (pedstate.tracks.keypoints.COCO17 order): face, arms, torso, legs.
LIMBS = ((0, 1), (0, 2), (1, 3), (2, 4), (5, 6), (5, 7), (7, 9), (6, 8), (8, 10), (5, 11), (6, 12),
         (11, 12), (11, 13), (13, 15), (12, 14), (14, 16))
MIN_CONFIDENCE = 0.05  # a joint below it is missing (readers give missing joints confidence 0)
LANE_MARGIN = 64       # pixels left of the timeline for the track ids


def state_colour(p: float, walking: bool) -> tuple[int, int, int]:
    return NO_PREDICTION_RGB if not np.isfinite(p) else (WALKING_RGB if walking else STANDING_RGB)


def font(size: int):
    return ImageFont.load_default(size=size)


def crop_region(tracks: list[TrackView], canvas: tuple[int, int], pad: float = 0.15) -> tuple[float, ...]:
    """(x0, y0, x1, y1): every confident joint of the clip, padded, widened to the canvas's aspect
    and kept inside the canvas where it fits (the whole canvas where the clip has no joints)."""
    W, H = canvas
    pts = [t.keypoints[..., :2][t.keypoints[..., 2] > MIN_CONFIDENCE] for t in tracks]
    pts = np.concatenate(pts) if pts else np.zeros((0, 2))
    if not len(pts):
        return 0.0, 0.0, float(W), float(H)
    (x0, y0), (x1, y1) = pts.min(0), pts.max(0)
    w, h = (x1 - x0) * (1 + 2 * pad) + 1, (y1 - y0) * (1 + 2 * pad) + 1
    w = max(w, h * W / H)
    h = w * H / W  # the canvas's aspect
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    # inside the canvas where it fits, beyond it only as far as the joints go
    lo_x, hi_x = min(0.0, cx - w / 2), max(float(W), x1 + (w - (x1 - x0)) / 2)
    lo_y, hi_y = min(0.0, cy - h / 2), max(float(H), y1 + (h - (y1 - y0)) / 2)
    left = float(np.clip(cx - w / 2, lo_x, max(hi_x - w, lo_x)))
    top = float(np.clip(cy - h / 2, lo_y, max(hi_y - h, lo_y)))
    return left, top, left + w, top + h


class ClipRenderer:
    """Draws frames of one clip at ``width`` pixels: the scene (``region`` of the source, the
    whole ``canvas`` or, with ``crop``, the part its tracks use) over the timeline."""

    def __init__(self, tracks: list[TrackView], canvas: tuple[int, int] = (1920, 1080), width: int = 960,
                 crop: bool = True, title: str = "", frame_range: tuple[int, int] | None = None,
                 lane_height: int | None = None, region: tuple[float, ...] | None = None):
        self.tracks = sorted(tracks, key=lambda t: (int(t.frames[0]) if len(t.frames) else 0, t.track_id))
        self.canvas, self.title = canvas, title
        if region is None:
            region = crop_region(self.tracks, canvas) if crop else (0.0, 0.0, float(canvas[0]), float(canvas[1]))
        self.region = tuple(float(v) for v in region)
        x0, y0, x1, y1 = self.region
        self.scale = width / (x1 - x0)
        self.size = (even(width), even((y1 - y0) * self.scale))  # even: H.264 wants both even
        frames = [t.frames for t in self.tracks if len(t.frames)]
        self.frame_range = frame_range or ((int(min(f[0] for f in frames)), int(max(f[-1] for f in frames)))
                                           if frames else (0, 0))
        self.timeline = timeline(self.tracks, self.size[0], self.frame_range, lane_height)
        self.font, self.small = font(max(11, width // 60)), font(11)
        self.legend = True  # the title and the colours' meaning; a sheet's tiles show the frame only

    def to_pixels(self, xy: np.ndarray) -> tuple[int, int]:
        """Source pixels -> this renderer's scene pixels (ints)."""
        return int(round((xy[0] - self.region[0]) * self.scale)), int(round((xy[1] - self.region[1]) * self.scale))

    def background(self, image: np.ndarray | None) -> Image.Image:
        """The scene's backdrop: the video frame (cropped to the region and scaled), else the canvas."""
        if image is None:
            return Image.new("RGB", self.size, CANVAS_RGB)
        x0, y0, x1, y1 = self.region
        frame = Image.fromarray(image)
        if x0 < 0 or y0 < 0 or x1 > frame.width or y1 > frame.height:  # beyond the image: black there
            frame = frame.crop((int(np.floor(x0)), int(np.floor(y0)), int(np.ceil(x1)), int(np.ceil(y1))))
            x0, y0, x1, y1 = x0 - np.floor(x0), y0 - np.floor(y0), x1 - np.floor(self.region[0]), \
                y1 - np.floor(self.region[1])
        return frame.resize(self.size, Image.BILINEAR, box=(x0, y0, x1, y1))

    def scene(self, frame: int, image: np.ndarray | None = None) -> Image.Image:
        """The scene at ``frame``: skeletons, ids and p_walking, the frame number."""
        img = self.background(image)
        draw = ImageDraw.Draw(img)
        lw = int(np.clip(round(3 * self.scale), 1, 4))
        r = lw + 1
        for t in self.tracks:
            i = t.at(frame)
            if i is None:
                continue
            colour = state_colour(float(t.p_walking[i]), bool(t.walking[i]))
            kp = t.keypoints[i]
            ok = kp[:, 2] > MIN_CONFIDENCE
            xy = (kp[:, :2] - self.region[:2]) * self.scale
            for a, b in LIMBS:
                if ok[a] and ok[b]:
                    draw.line([tuple(xy[a]), tuple(xy[b])], fill=colour, width=lw)
            for j in np.flatnonzero(ok):
                draw.ellipse([xy[j, 0] - r, xy[j, 1] - r, xy[j, 0] + r, xy[j, 1] + r], fill=colour)
            if ok.any():
                p = float(t.p_walking[i])
                text = f"id {t.track_id}  p " + (f"{p:.2f}" if np.isfinite(p) else "n/a")
                x, y = xy[ok, 0].min(), xy[ok, 1].min() - r - 4
                box = draw.textbbox((x, y), text, font=self.font, anchor="lb")
                draw.rectangle(box, fill=PANEL_RGB)
                draw.text((x, y), text, fill=colour, font=self.font, anchor="lb")
        if self.legend:
            legend(draw, f"{self.title}  frame {frame}".strip(), self.font)
        else:
            label(draw, (6, 4), f"frame {frame}", TEXT_RGB, self.small)
        return img

    def frame(self, frame: int, image: np.ndarray | None = None) -> np.ndarray:
        """The scene over the timeline with its cursor at ``frame``: (H, W, 3) uint8."""
        scene = np.asarray(self.scene(frame, image))
        lanes = self.timeline.copy()
        x = frame_x(frame, self.frame_range, self.size[0])
        lanes[:, max(x - 1, 0):x + 1] = TEXT_RGB
        return np.concatenate([scene, lanes])

    def sheet(self, frames: list[int], images: list[np.ndarray | None] | None = None, columns: int = 3,
              tile_width: int | None = None) -> np.ndarray:
        """A contact sheet: the scene at each of ``frames`` in a grid, the whole timeline below with
        a mark at each tile's frame."""
        tile_width = tile_width or self.size[0] // 2
        tiles = ClipRenderer(self.tracks, self.canvas, tile_width, title=self.title, frame_range=self.frame_range,
                             region=self.region)
        tiles.legend = False
        images = images or [None] * len(frames)
        rows = -(-len(frames) // columns)
        W, H = tiles.size[0] * columns, tiles.size[1] * rows
        header = 22
        grid = Image.new("RGB", (W, H + header), PANEL_RGB)
        legend(ImageDraw.Draw(grid), self.title, self.font)
        for k, (f, im) in enumerate(zip(frames, images)):
            grid.paste(tiles.scene(f, im), ((k % columns) * tiles.size[0], header + (k // columns) * tiles.size[1]))
        lanes = timeline(self.tracks, W, self.frame_range)
        for f in frames:
            x = frame_x(f, self.frame_range, W)
            lanes[:, max(x - 1, 0):x + 1] = TEXT_RGB
        return np.concatenate([np.asarray(grid), lanes])


def legend(draw: ImageDraw.ImageDraw, text: str, fnt) -> None:
    """The title and frame top left, the state colours beside it."""
    x = 6
    for name, colour in ((text, TEXT_RGB), ("walking", WALKING_RGB), ("standing", STANDING_RGB),
                         ("no prediction", NO_PREDICTION_RGB)):
        x = label(draw, (x, 4), name, colour, fnt) + 12


def label(draw: ImageDraw.ImageDraw, xy, text: str, colour, fnt) -> int:
    """Text on a dark box (legible over a video); returns its right edge."""
    box = draw.textbbox(xy, text, font=fnt)
    draw.rectangle((box[0] - 3, box[1] - 2, box[2] + 3, box[3] + 2), fill=PANEL_RGB)
    draw.text(xy, text, fill=colour, font=fnt)
    return box[2]


def frame_x(frame: int, frame_range: tuple[int, int], width: int) -> int:
    """A frame's column in a timeline ``width`` wide."""
    f0, f1 = frame_range
    return int(round(LANE_MARGIN + (frame - f0) / max(f1 - f0, 1) * (width - LANE_MARGIN - 8)))


def timeline(tracks: list[TrackView], width: int, frame_range: tuple[int, int],
             lane_height: int | None = None) -> np.ndarray:
    """(H, width, 3) uint8: a lane per track, p_walking from 0 (bottom) to 1 (top) coloured by the
    state, the 0.5 line, and under it a strip of the labels (walking / standing colour, none:
    the panel's); the first and last frame numbers at the bottom."""
    n = max(len(tracks), 1)
    lane = lane_height or int(np.clip(200 // n, 14, 32))
    axis = 14
    img = Image.new("RGB", (width, n * lane + axis + 4), PANEL_RGB)
    draw = ImageDraw.Draw(img)
    fnt = font(min(12, lane - 2))
    strip = max(2, lane // 8)
    x_of = lambda f: LANE_MARGIN + (f - frame_range[0]) / max(frame_range[1] - frame_range[0], 1) * (  # noqa: E731
        width - LANE_MARGIN - 8)
    for k, t in enumerate(tracks):
        top = 2 + k * lane
        plot_top, plot_bottom = top + 3, top + lane - strip - 3
        draw.rectangle((LANE_MARGIN, plot_top, width - 8, plot_bottom), fill=(36, 36, 36))  # p from 0 to 1
        draw.text((4, top + lane / 2), f"id {t.track_id}", fill=TEXT_RGB, font=fnt, anchor="lm")
        draw.line([(LANE_MARGIN, (plot_top + plot_bottom) / 2), (width - 8, (plot_top + plot_bottom) / 2)],
                  fill=(70, 70, 70), width=1)
        xs = np.array([x_of(f) for f in t.frames])
        ys = plot_bottom - np.nan_to_num(t.p_walking, nan=0.5) * (plot_bottom - plot_top)
        if t.labels is not None:
            for x, y_true in zip(xs, t.labels):
                if y_true >= 0:
                    draw.rectangle((x - 0.5, top + lane - strip - 1, x + 0.5 + max(1, (width - LANE_MARGIN)
                                    / max(frame_range[1] - frame_range[0], 1)), top + lane - 1),
                                   fill=WALKING_RGB if y_true == 1 else STANDING_RGB)
        for i in range(len(xs)):
            colour = state_colour(float(t.p_walking[i]), bool(t.walking[i]))
            if i + 1 < len(xs) and t.frames[i + 1] == t.frames[i] + 1:  # a gap in the track is left open
                draw.line([(xs[i], ys[i]), (xs[i + 1], ys[i + 1])], fill=colour, width=2)
            else:
                draw.point((xs[i], ys[i]), fill=colour)
    y = n * lane + 3
    draw.text((LANE_MARGIN, y), str(frame_range[0]), fill=TEXT_RGB, font=font(11), anchor="lt")
    draw.text((width - 8, y), str(frame_range[1]), fill=TEXT_RGB, font=font(11), anchor="rt")
    draw.text((width // 2, y), "p_walking per track (label strip below each)", fill=(160, 160, 160),
              font=font(11), anchor="mt")
    return np.asarray(img).copy()


def even(x: float) -> int:
    return max(2, int(round(x / 2)) * 2)
