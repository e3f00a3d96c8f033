"""``python -m pedstate.link_quality``: its paths are arguments, a wrong one is one line and exit code 2
(the table itself on the real sample: tests/unit/tracks/test_linking.py)."""

from __future__ import annotations

import json

import pytest

from pedstate.link_quality import main


def test_the_paths_are_required(capsys):
    with pytest.raises(SystemExit) as stop:
        main([])
    assert stop.value.code == 2 and "the following arguments are required: sample, --annotations" in capsys.readouterr().err


def test_a_missing_sample_is_one_line(tmp_path, capsys):
    with pytest.raises(SystemExit) as stop:
        main([str(tmp_path / "nowhere"), "--annotations", str(tmp_path)])
    assert stop.value.code == 2
    assert capsys.readouterr().err.splitlines() == [
        f"error: {tmp_path / 'nowhere'}: sample: no such directory (fix: pass the JAAD_openpose_sample path)"]


def test_a_malformed_annotation_file_is_one_line_naming_it(tmp_path, capsys):
    video = tmp_path / "sample" / "video_0001"
    video.mkdir(parents=True)
    person = [v for j in range(25) for v in (100.0 + j, 200.0 + 10 * j, 0.9)]  # BODY_25, x y confidence
    (video / "video_0001_000000000000_keypoints.json").write_text(json.dumps({"people": [{"pose_keypoints_2d": person}]}))
    (tmp_path / "ann").mkdir()
    (tmp_path / "ann" / "video_0001.xml").write_text("<annotations><track")
    with pytest.raises(SystemExit) as stop:
        main([str(tmp_path / "sample"), "--annotations", str(tmp_path / "ann")])
    err = capsys.readouterr().err
    assert stop.value.code == 2 and err.startswith(f"error: {tmp_path / 'ann' / 'video_0001.xml'}: line 1") \
        and "malformed XML" in err and len(err.splitlines()) == 1


def test_labels_are_the_annotated_actions_of_predicts_own_tracks(tmp_path, capsys):
    from omegaconf import OmegaConf

    from pedstate.prediction.stream import clip_tracks
    from pedstate.tracks.openpose import read_openpose
    from tests.helpers.files import person, write_frame

    video = tmp_path / "sample" / "video_0001"
    video.parent.mkdir()
    for f in range(6):  # a walker annotated with its action, and a pedestrian annotated without one
        write_frame(video, f, [person(x=100.0 + 4 * f), person(x=600.0)])
    detections = read_openpose(video)
    xml = {"pedestrian": "", "ped": ""}
    for d in detections:
        label, action = ("pedestrian", "<attribute name='action'>walking</attribute>") if d.box[0] < 400 else ("ped", "")
        x0, y0, x1, y1 = d.box
        xml[label] += (f'<box frame="{d.frame}" outside="0" occluded="0" xtl="{x0}" ytl="{y0}" xbr="{x1}" ybr="{y1}">'
                       f"<attribute name='id'>0_1_{label}</attribute>{action}</box>")
    (tmp_path / "ann").mkdir()
    (tmp_path / "ann" / "video_0001.xml").write_text(
        "<annotations>" + "".join(f'<track label="{k}">{v}</track>' for k, v in xml.items()) + "</annotations>")
    assert main([str(tmp_path / "sample"), "--annotations", str(tmp_path / "ann"),
                 "--labels", str(tmp_path / "labels.csv")]) == 0
    linking = OmegaConf.create({"max_gap": 12, "min_similarity": 0.3, "min_length": 1})  # predict's defaults
    walker = next(t for t in clip_tracks(detections, "video_0001", linking)[0] if t.boxes[0, 0] < 400)
    assert (tmp_path / "labels.csv").read_text().splitlines() == [
        "clip,track,frame,action", *(f"video_0001,{walker.track_id},{f},walking" for f in range(6))]
    assert "wrote 6 labelled frames of 1 linked tracks" in capsys.readouterr().out


def test_labels_inside_the_sample_are_refused(tmp_path, capsys):
    (tmp_path / "sample" / "video_0001").mkdir(parents=True)
    with pytest.raises(SystemExit) as stop:
        main([str(tmp_path / "sample"), "--annotations", str(tmp_path), "--labels", str(tmp_path / "sample" / "l.csv")])
    assert stop.value.code == 2 and "--labels: is inside the sample" in capsys.readouterr().err
