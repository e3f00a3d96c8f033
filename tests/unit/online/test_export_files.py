"""The files an export's model.json names stay inside the export's folder: numpy_weights or a
hashed file pointing elsewhere (``../``, an absolute path, a link out) is refused by key."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from pedstate.errors import InputError
from pedstate.locations import pretrained_export
from pedstate.online import OnlineEstimator
from pedstate.online.estimator import export_file


@pytest.fixture
def export(tmp_path) -> Path:
    """A copy of the shipped export in ``tmp_path/export``, and a copy of its weights beside that folder."""
    src = pretrained_export()
    folder = tmp_path / "export"
    folder.mkdir()
    for suffix in (".onnx", ".json", ".npz"):
        shutil.copy(src.with_suffix(suffix), folder / f"model{suffix}")
    shutil.copy(src.with_suffix(".npz"), tmp_path / "elsewhere.npz")
    return folder / "model.onnx"


def edit(export: Path, **fields) -> None:
    meta = json.loads(export.with_suffix(".json").read_text())
    export.with_suffix(".json").write_text(json.dumps(meta | fields))


def test_the_export_as_written_loads(export):
    assert OnlineEstimator.from_export(export, backend="numpy").groups


@pytest.mark.parametrize("name", ["../elsewhere.npz", "{tmp}/elsewhere.npz", "sub/../../elsewhere.npz", "..", "",
                                  None, 3])
def test_numpy_weights_outside_the_export_folder_are_refused(export, name):
    edit(export, numpy_weights=name.format(tmp=export.parent.parent) if isinstance(name, str) else name)
    for backend in ("numpy", "onnx"):
        with pytest.raises(InputError) as err:
            OnlineEstimator.from_export(export, backend=backend)
        assert err.value.entry == "numpy_weights" and err.value.path == str(export.with_suffix(".json"))


def test_a_link_out_of_the_export_folder_is_refused(export):
    (export.parent / "linked.npz").symlink_to(export.parent.parent / "elsewhere.npz")
    edit(export, numpy_weights="linked.npz")
    with pytest.raises(InputError, match="not a file name in the export's folder"):
        OnlineEstimator.from_export(export, backend="numpy")


def test_a_hashed_file_outside_the_export_folder_is_refused(export):
    meta = json.loads(export.with_suffix(".json").read_text())
    edit(export, sha256={**meta["sha256"], "../elsewhere.npz": "0" * 64})
    with pytest.raises(InputError) as err:
        OnlineEstimator.from_export(export, backend="onnx")
    assert err.value.entry == "sha256" and "'../elsewhere.npz'" in err.value.problem


def test_a_plain_name_is_the_file_beside_the_json():
    assert export_file(Path("/m/model.onnx"), "weights.npz", "numpy_weights") == Path("/m/weights.npz")


def test_auto_runs_the_frame_graph_and_an_export_of_the_network_alone_falls_back(export):
    assert OnlineEstimator.from_export(export, backend="auto").net.name == "graph"
    edit(export, format="pedstate.online/1")  # an export from before the frame graph
    assert OnlineEstimator.from_export(export, backend="auto").net.name in ("fast", "numpy")
    with pytest.raises(InputError, match="model.json: format: 'pedstate.online/1' is an export of the network alone"):
        OnlineEstimator.from_export(export, backend="onnx")
