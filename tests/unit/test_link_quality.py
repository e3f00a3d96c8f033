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
