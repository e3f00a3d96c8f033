"""The viewer's pixels: each track's colour where its joints are, the labels and cursor on the
timeline, and the same read back from the GIF, MP4 and contact sheet it writes."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from pedstate.errors import InputError
from pedstate.view import video as vio
from pedstate.view.clip import write_clip
from pedstate.view.render import (CANVAS_RGB, NO_PREDICTION_RGB, STANDING_RGB, TEXT_RGB, WALKING_RGB, ClipRenderer,
                                  frame_x)
from pedstate.view.track import TrackView
from tests.helpers.tracks import make_track

L_HIP, R_KNEE = 11, 14


def view_of(track, p, labels=None) -> TrackView:
    p = np.asarray(p, np.float64)
    return TrackView(track.track_id, track.frames, track.keypoints, p, p >= 0.5, labels)


@pytest.fixture
def clip() -> list[TrackView]:
    """A walker (p 0.9) left, a stander (p 0.1) right, a third track with no predictions."""
    walker, stander = make_track(20, True, seed=1), make_track(20, False, seed=2, offset=(1100.0, 300.0))
    unknown = make_track(20, False, seed=3, offset=(1500.0, 600.0))
    labels = np.r_[np.ones(10), np.zeros(10)].astype(np.int8)  # half the walker's frames labelled standing
    return [view_of(walker, np.full(20, 0.9), labels), view_of(stander, np.full(20, 0.1)),
            view_of(unknown, np.full(20, np.nan))]


def rgb(img, xy) -> tuple[int, ...]:
    return tuple(int(v) for v in img[xy[1], xy[0]])


def test_each_track_is_drawn_in_its_state_colour_where_its_joints_are(clip):
    r = ClipRenderer(clip, canvas=(1920, 1080), width=960, crop=False)
    img = r.frame(5)
    for track, colour in zip(clip, (WALKING_RGB, STANDING_RGB, NO_PREDICTION_RGB)):
        for joint in (L_HIP, R_KNEE):
            assert rgb(img, r.to_pixels(track.keypoints[5, joint, :2])) == colour
    assert rgb(img, r.to_pixels(np.array([100.0, 1000.0]))) == CANVAS_RGB  # far from everyone: the canvas


def test_a_state_change_changes_the_colour_and_a_missing_joint_is_not_drawn(clip):
    walker = clip[0]
    walker.walking[8:] = False  # standing from frame 8
    walker.keypoints[12, R_KNEE, 2] = 0.0  # the knee missing in frame 12
    r = ClipRenderer([walker], canvas=(1920, 1080), width=960, crop=False)
    assert rgb(r.frame(7), r.to_pixels(walker.keypoints[7, L_HIP, :2])) == WALKING_RGB
    assert rgb(r.frame(9), r.to_pixels(walker.keypoints[9, L_HIP, :2])) == STANDING_RGB
    knee = r.to_pixels(walker.keypoints[12, R_KNEE, :2])
    # the knee's limbs are gone too; where it would be there is canvas (or at most the other leg)
    assert rgb(r.frame(12), knee) in {CANVAS_RGB, STANDING_RGB}
    assert rgb(r.frame(12), knee) == CANVAS_RGB or rgb(r.frame(11), knee) == STANDING_RGB


def test_crop_enlarges_the_people_and_keeps_the_colours(clip):
    full = ClipRenderer(clip[:1], canvas=(1920, 1080), width=960, crop=False)
    cropped = ClipRenderer(clip[:1], canvas=(1920, 1080), width=960, crop=True)
    assert cropped.scale > 2 * full.scale
    assert cropped.size[0] / cropped.size[1] == pytest.approx(16 / 9, abs=0.01)
    img = cropped.frame(3)
    assert rgb(img, cropped.to_pixels(clip[0].keypoints[3, L_HIP, :2])) == WALKING_RGB


def test_timeline_shows_labels_state_and_cursor(clip):
    r = ClipRenderer(clip, canvas=(1920, 1080), width=960, crop=False)
    img = r.frame(5)
    lanes = img[r.size[1]:]
    lane = lanes.shape[0] // 3  # roughly: three lanes, then the axis
    walker_lane = lanes[: lane]
    x_walk, x_stand = frame_x(2, r.frame_range, 960), frame_x(15, r.frame_range, 960)
    colours_at = lambda x: {tuple(c) for c in walker_lane[:, x]}  # noqa: E731
    assert WALKING_RGB in colours_at(x_walk) and STANDING_RGB not in colours_at(x_walk)  # curve and label: walking
    assert STANDING_RGB in colours_at(x_stand)  # frames 10-19 labelled standing, strip under the walking curve
    assert rgb(lanes, (frame_x(5, r.frame_range, 960), 5)) == TEXT_RGB  # the cursor at frame 5
    assert rgb(r.frame(15)[r.size[1]:], (frame_x(5, r.frame_range, 960), 5)) != TEXT_RGB


def test_gif_and_sheet_hold_the_colours(clip, tmp_path):
    gif, sheet = tmp_path / "clip.gif", tmp_path / "clip.png"
    assert write_clip(clip, "test", gif, sheet, crop=False, width=480, tiles=4) == [gif, sheet]
    r = ClipRenderer(clip, canvas=(1920, 1080), width=480, crop=False)
    with Image.open(gif) as im:
        assert im.n_frames == 20
        im.seek(6)
        frame = np.asarray(im.convert("RGB"))
    # GIF's palette (Pillow's fast octree) moves a colour by a level or two
    assert np.abs(np.subtract(rgb(frame, r.to_pixels(clip[0].keypoints[6, L_HIP, :2])), WALKING_RGB)).max() <= 4
    assert np.abs(np.subtract(rgb(frame, r.to_pixels(clip[1].keypoints[6, L_HIP, :2])), STANDING_RGB)).max() <= 4
    img = np.asarray(Image.open(sheet).convert("RGB"))
    tiles = ClipRenderer(clip, canvas=(1920, 1080), width=240, crop=False)  # the sheet's tiles: half the width
    x, y = tiles.to_pixels(clip[1].keypoints[0, L_HIP, :2])
    assert rgb(img, (x, 22 + y)) == STANDING_RGB  # the first tile (frame 0), under the 22-pixel header
    assert not list(tmp_path.glob(".*"))  # no temporary file left


def test_mp4_over_a_video_keeps_the_video_and_draws_on_it(clip, tmp_path):
    green = np.zeros((1080, 1920, 3), np.uint8)
    green[..., 1] = 160
    source = tmp_path / "source.mp4"
    with vio.writer(source, (1920, 1080), fps=30) as write:
        for _ in range(25):
            write(green)
    assert vio.video_size(source) == (1920, 1080)
    out = tmp_path / "over.mp4"
    write_clip(clip[:1], "test", out, None, canvas=(1920, 1080), width=960, crop=True, source=source)
    r = ClipRenderer(clip[:1], canvas=(1920, 1080), width=960, crop=True)
    (w, h), frames = vio.open_frames(out)
    assert (w, h) == (r.size[0], r.size[1] + r.timeline.shape[0])
    images = list(frames)
    assert len(images) == 20
    img = images[10].astype(int)
    hip = rgb(img, r.to_pixels(clip[0].keypoints[10, L_HIP, :2]))
    assert np.abs(np.subtract(hip, WALKING_RGB)).max() < 40  # H.264 is lossy
    assert np.abs(np.subtract(rgb(img, (r.size[0] - 20, r.size[1] // 2)), (0, 160, 0))).max() < 25  # the video


def test_video_past_its_end_gives_blank_frames_and_bad_files_are_named(tmp_path):
    source = tmp_path / "short.mp4"
    with vio.writer(source, (64, 48)) as write:
        for k in range(3):
            write(np.full((48, 64, 3), 50 * k, np.uint8))
    got = list(vio.frames_at(source, [0, 2, 5]))
    assert got[0] is not None and got[1] is not None and got[2] is None
    assert abs(int(got[1].mean()) - 100) < 10
    (tmp_path / "junk.mp4").write_text("no video")
    with pytest.raises(InputError, match="junk.mp4: video: cannot be read"):
        vio.video_size(tmp_path / "junk.mp4")
    with pytest.raises(InputError, match="output: unknown video format '.avi'"):
        with vio.writer(tmp_path / "x.avi", (64, 48)):
            pass


def test_video_without_the_view_extra_is_an_error_naming_it(clip, tmp_path, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # as if not installed
    with pytest.raises(InputError, match=r"out.mp4: output: .*imageio-ffmpeg.*pip install 'pedstate\[view\]'"):
        write_clip(clip, "test", tmp_path / "out.mp4", None)
    with pytest.raises(InputError, match=r"in.mp4: video: .*pip install 'pedstate\[view\]'"):
        vio.video_size(tmp_path / "in.mp4")
    assert write_clip(clip, "test", tmp_path / "out.gif", None, width=240) == [tmp_path / "out.gif"]  # Pillow only


def test_people_beyond_the_video_frame_are_drawn_over_black_there(tmp_path):
    track = make_track(5, True, seed=1, offset=(1850.0, 300.0))  # the right arm and more beyond x = 1920
    view = view_of(track, np.full(5, 0.9))
    r = ClipRenderer([view], canvas=(1920, 1080), width=480, crop=True)
    assert r.region[2] > 1920
    grey = np.full((1080, 1920, 3), 200, np.uint8)
    img = r.frame(2, grey)
    assert rgb(img, r.to_pixels(track.keypoints[2, L_HIP, :2])) == WALKING_RGB
    assert rgb(img, (r.size[0] - 2, r.size[1] - 2)) == (0, 0, 0)  # past the video's right edge
    assert rgb(img, r.to_pixels(np.array([1800.0, r.region[3] - 5]))) == (200, 200, 200)  # inside: the video
