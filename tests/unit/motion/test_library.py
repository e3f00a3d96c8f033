"""The motion library: built and extended by the import command, and the one the package ships."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pedstate.errors import InputError
from pedstate.motion import Library, labels, maps
from pedstate.motion.__main__ import main
from pedstate.motion.library import LIBRARY_DIR, convert, import_bvh
from tests.helpers.motion import figure_bvh


def test_a_walking_figure_is_labelled_walking_and_a_still_one_standing(tmp_path):
    (tmp_path / "walk.bvh").write_text(figure_bvh(3.0, 120.0, 25.0))
    (tmp_path / "still.bvh").write_text(figure_bvh(3.0, 0.0, 0.0))
    walk, still = convert(tmp_path / "walk.bvh", maps.CMU), convert(tmp_path / "still.bvh", maps.CMU)
    assert len(walk.points) == len(still.points) == 87  # 30 fps after the 0.1 s blend-in
    assert (walk.labels == labels.WALKING).mean() > 0.9 and walk.meta["kind"] == "walk"
    assert (still.labels == labels.STANDING).all() and still.meta["performer"] == "cmu_still"


def test_import_builds_and_extends_a_library_and_bad_input_is_one_line(tmp_path, capsys):
    src = tmp_path / "bvh"
    src.mkdir()
    (src / "07_walk.bvh").write_text(figure_bvh(2.0, 130.0, 25.0))
    out = tmp_path / "lib"
    assert main(["import", str(src), "--output", str(out)]) == 0
    (src / "08_still.bvh").write_text(figure_bvh(2.0, 0.0, 0.0))
    main(["import", str(src / "08_still.bvh"), "--map", "cmu", "--output", str(out)])
    lib = Library(out)
    assert [m["name"] for m in lib.meta] == ["cmu_07_walk", "cmu_08_still"]
    rec = lib.recording(0)
    np.testing.assert_allclose(rec.points, convert(src / "07_walk.bvh", maps.CMU).points, atol=1.1e-3)  # 2 x 0.5 mm
    assert {r[3] for r in lib.runs} == {0, 1} and "cmu: 2 recordings" in capsys.readouterr().out
    (tmp_path / "bad.bvh").write_text("HIERARCHY\nROOT a\n")
    for argv in (["import", str(tmp_path / "bad.bvh")], ["import", str(src), "--map", "nope"],
                 ["show", str(tmp_path)]):
        with pytest.raises(SystemExit) as stop:
            main(argv)
        err = capsys.readouterr().err
        assert stop.value.code == 2 and err.startswith("error: ") and err.count("\n") == 1, err


def test_a_json_map_names_a_users_rig(tmp_path):
    f = tmp_path / "walk.bvh"
    f.write_text(figure_bvh(1.5, 120.0, 25.0).replace("lShldr", "LeftArm"))
    with pytest.raises(InputError, match="fits no shipped map"):
        import_bvh([f], tmp_path / "lib")
    mine = tmp_path / "mine.json"
    mine.write_text(json.dumps({"joints": {**maps.CMU.joints, "left_shoulder": "LeftArm"}, "head": "head",
                                "head_centre": [0, 8, 8], "scale": 0.01}))
    lib = import_bvh([f], tmp_path / "lib", str(mine))
    assert lib.meta[0]["name"] == "mine_walk" and lib.meta[0]["map"] == "mine"


def test_the_shipped_library_holds_labelled_real_motion_with_its_notices():
    lib = Library()
    assert lib.directory == LIBRARY_DIR and len(lib) >= 30
    s = lib.summary()
    assert s["cmu"]["walking"] > 1500 and s["reactidle"]["standing"] > 40000 and s["cmu"]["standing"] > 1000
    notice = (LIBRARY_DIR / "NOTICE.md").read_text()
    assert "The data used in this project was obtained from mocap.cs.cmu.edu. The database\nwas created with " \
           "funding from NSF EIA-0196217." in notice and "Copyright (c) 2025 [RSAIT]" in notice
    for r in (lib.recording(0), lib.recording(len(lib) - 1)):  # bones keep their length through a recording
        thigh = np.linalg.norm(r.points[:, 13] - r.points[:, 11], axis=1)
        assert thigh.std() < 0.003 and 0.3 < thigh.mean() < 0.55
        assert len(r.labels) == r.meta["frames"] and not (r.labels[r.glitch] != labels.UNLABELLED).any()
