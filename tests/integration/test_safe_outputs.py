"""Nothing lost, nothing silently wrong: predict and export never destroy what was there, and a
broken checkpoint (NaN weights, no weights, weights that do not fit) is refused by name."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np
import pytest
import torch

from pedstate.errors import InputError
from pedstate.model.checkpoint import load_checkpoint
from pedstate.online import OnlineEstimator
from pedstate.online.export import check, export
from pedstate.prediction.stream import predict_files
from tests.helpers.checkpoints import CONFIGS, save_checkpoint
from tests.helpers.cli import run_cli
from tests.helpers.files import config, people, read_csv, write_alphapose


@pytest.fixture(scope="module")
def ckpt(tmp_path_factory) -> Path:
    return save_checkpoint(tmp_path_factory.mktemp("ckpt") / "last.ckpt", CONFIGS["no_dynamic"])


def edited(ckpt: Path, path: Path, edit) -> Path:
    """A copy of ``ckpt`` with ``edit(checkpoint dict)`` applied."""
    data = torch.load(ckpt, weights_only=True)
    edit(data)
    torch.save(data, path)
    return path


def nan_weight(data):
    key = next(k for k in data["state_dict"] if k.endswith("rnn.weight_hh_l0"))
    data["state_dict"][key][0, 0] = float("nan")


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


# --- predict: the output is written whole or not at all, never over the input ---------------


def test_output_equal_to_input_is_refused_and_the_poses_survive(ckpt, tmp_path):
    poses = write_alphapose(tmp_path / "clip.json", people())
    before = digest(poses)
    with pytest.raises(InputError, match="is the input") as err:
        predict_files(config(ckpt, poses, poses, backend="numpy"))
    assert err.value.entry == "output" and digest(poses) == before


def test_swapped_input_and_output_leave_the_poses_intact(ckpt, tmp_path):
    poses = write_alphapose(tmp_path / "clip.json", people())
    old_preds = tmp_path / "preds.csv"
    predict_files(config(ckpt, poses, old_preds, backend="numpy"))
    before = digest(poses)
    with pytest.raises(InputError, match="malformed JSON") as err:  # the CSV read as poses
        predict_files(config(ckpt, old_preds, poses, backend="numpy"))
    assert err.value.path == str(old_preds) and digest(poses) == before


def test_an_input_error_keeps_the_previous_output_and_leaves_no_partial_file(ckpt, tmp_path):
    poses = tmp_path / "poses"
    poses.mkdir()
    write_alphapose(poses / "a_good.json", people())
    out = tmp_path / "preds.csv"
    n = predict_files(config(ckpt, poses, out, backend="numpy"))
    before = out.read_bytes()
    (poses / "b_truncated.json").write_text('[{"image_id": 1, "keypoints": [')
    with pytest.raises(InputError, match="malformed JSON"):
        predict_files(config(ckpt, poses, out, backend="numpy", strict=True))
    assert out.read_bytes() == before and len(read_csv(out)[1]) == n  # not wiped, not half-replaced
    assert sorted(p.name for p in tmp_path.iterdir()) == ["poses", "preds.csv"]  # no temporary left


def test_nan_checkpoint_is_refused_by_predict_export_and_evaluate(ckpt, tmp_path):
    bad = edited(ckpt, tmp_path / "nan.ckpt", nan_weight)
    with pytest.raises(InputError, match="non-finite") as err:
        load_checkpoint(bad)  # what evaluate, export and predict all load through
    assert "rnn.weight_hh_l0" in err.value.entry
    poses = write_alphapose(tmp_path / "clip.json", people())
    for backend in ("numpy", "onnx", "torch"):
        with pytest.raises(InputError, match="non-finite"):
            predict_files(config(bad, poses, tmp_path / "preds.csv", backend=backend))
    with pytest.raises(InputError, match="non-finite"):
        export(bad, tmp_path / "model.onnx")
    assert not (tmp_path / "preds.csv").exists() and not (tmp_path / "model.onnx").exists()
    proc = run_cli("pedstate.evaluate", f"ckpt_path={bad}", "data=default", "data.num_videos=10",
                   f"hydra.run.dir={tmp_path / 'eval'}", cache=tmp_path / "cache", check=False)
    assert proc.returncode == 2 and "non-finite" in proc.stderr and "Traceback" not in proc.stderr


def test_non_finite_model_output_stops_predict_and_keeps_the_old_csv(ckpt, tmp_path, monkeypatch):
    poses = write_alphapose(tmp_path / "clip.json", people())
    out = tmp_path / "preds.csv"
    predict_files(config(ckpt, poses, out, backend="numpy"))
    before = out.read_bytes()
    build = OnlineEstimator.from_checkpoint

    def broken(*args, **kwargs):  # finite weights, NaN out: what a backend bug would look like
        est = build(*args, **kwargs)
        step = est.update_arrays
        est.update_arrays = lambda *a, **k: np.full_like(step(*a, **k), np.nan)
        return est

    monkeypatch.setattr(OnlineEstimator, "from_checkpoint", broken)
    with pytest.raises(InputError, match="non-finite p_walking on clip clip"):
        predict_files(config(ckpt, poses, out, backend="numpy"))
    assert out.read_bytes() == before


@pytest.mark.parametrize("edit, says", [
    (lambda d: d.pop("state_dict"), "state_dict: no weights stored"),
    (lambda d: d["hyper_parameters"]["net"].update(hidden_size=32), "do not fit the network"),
    (lambda d: d["hyper_parameters"]["features"].update(groups=["position", "distance"]), "the network takes"),
    (lambda d: d["hyper_parameters"]["net"].update(rnn="transformer"), "not a network/feature configuration"),
])  # fmt: skip
def test_checkpoint_without_weights_or_with_disagreeing_hyperparameters_is_named(ckpt, tmp_path, edit, says):
    bad = edited(ckpt, tmp_path / "bad.ckpt", edit)
    with pytest.raises(InputError, match=says) as err:
        load_checkpoint(bad)
    assert err.value.path == str(bad)


# --- export: the self-check fails on NaN; a failed export leaves the earlier one whole ------


class Constant:
    def __init__(self, value):
        self.value = value

    def step(self, x, s):
        return np.full(len(x), self.value, np.float32), np.full_like(s, self.value)


def test_self_check_fails_on_nan():
    with pytest.raises(ValueError, match="differs from torch by nan"):
        check(Constant(0.5), {"onnx": Constant(float("nan"))}, D=3, S=2, tolerance=1e-5)
    with pytest.raises(ValueError, match="not finite"):
        check(Constant(float("nan")), {"onnx": Constant(float("nan"))}, D=3, S=2, tolerance=1e-5)


def test_failed_export_leaves_the_earlier_export_whole(ckpt, tmp_path):
    out = tmp_path / "deploy" / "model.onnx"
    export(ckpt, out)
    files = [out, out.with_suffix(".json"), out.with_suffix(".npz")]
    before = [digest(f) for f in files]
    other = save_checkpoint(tmp_path / "other.ckpt", CONFIGS["no_dynamic"], seed=5)
    with pytest.raises(ValueError, match="differs from torch"):
        export(other, out, tolerance=-1.0)  # a self-check that cannot pass, after every file was written
    assert [digest(f) for f in files] == before
    assert sorted(p.name for p in out.parent.iterdir()) == sorted(f.name for f in files)
    OnlineEstimator.from_export(out, backend="numpy")  # still a working export


def test_export_files_of_two_exports_are_not_run_together(ckpt, tmp_path):
    a, b = tmp_path / "a" / "model.onnx", tmp_path / "b" / "model.onnx"
    export(ckpt, a)
    export(save_checkpoint(tmp_path / "other.ckpt", CONFIGS["no_dynamic"], seed=5), b)
    a.with_suffix(".npz").write_bytes(b.with_suffix(".npz").read_bytes())  # a half-replaced export
    for backend in ("numpy", "onnx"):
        with pytest.raises(InputError, match="does not belong to model.json"):
            OnlineEstimator.from_export(a, backend=backend)


# --- bare tracebacks that are one message and exit 2 now ------------------------------------


def cli_error(module, *overrides, cache):
    proc = run_cli(module, *overrides, cache=cache, check=False)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr[-3000:]
    return proc.stderr


@pytest.mark.parametrize("where", ["directory", "under_a_file"])
@pytest.mark.parametrize("module", ["pedstate.predict", "pedstate.export"])
def test_unwritable_output_is_one_message(ckpt, tmp_path, module, where):
    blocker = tmp_path / "blocker"
    blocker.write_text("a file")
    out = {"directory": tmp_path, "under_a_file": blocker / "out"}[where]
    out = out / "model.onnx" if module == "pedstate.export" and where == "under_a_file" else out
    extra = [f"input={write_alphapose(tmp_path / 'clip.json', people())}", "backend=numpy"] \
        if module == "pedstate.predict" else []
    if module == "pedstate.export" and where == "directory":
        out = tmp_path / "model.onnx"
        out.mkdir()
    err = cli_error(module, f"ckpt_path={ckpt}", f"output={out}", *extra, f"hydra.run.dir={tmp_path / 'run'}",
                    cache=tmp_path)
    assert "output" in err and str(out) in err and "fix:" in err


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only directories")
def test_read_only_output_directory_is_one_message(ckpt, tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    err = cli_error("pedstate.predict", f"ckpt_path={ckpt}", f"input={write_alphapose(tmp_path / 'c.json', people())}",
                    f"output={ro / 'preds.csv'}", f"hydra.run.dir={tmp_path / 'run'}", cache=tmp_path)
    assert "not writable" in err


@pytest.mark.parametrize("override, says", [
    ("format=yolo", "unknown pose format 'yolo'"),
    ("threshold=abc", "config: threshold: must be a number in [0, 1]"),
    ("hysteresis=abc", "config: hysteresis: must be a number in [0, 1]"),
    ("threshold=1.5", "hysteresis needs 0 <= leave <= enter <= 1"),
    (None, "input: Missing mandatory value"),
])  # fmt: skip
def test_bad_predict_options_are_one_message(ckpt, tmp_path, override, says):
    poses = write_alphapose(tmp_path / "clip.json", people())
    args = [f"ckpt_path={ckpt}", f"output={tmp_path / 'p.csv'}", f"hydra.run.dir={tmp_path / 'run'}"]
    args += [f"input={poses}", override] if override else []
    assert says in cli_error("pedstate.predict", *args, cache=tmp_path)


def test_evaluate_of_the_shipped_model_without_data_is_one_message(tmp_path):
    # no ckpt_path: the shipped model, which has no training run beside it to take the data from
    err = cli_error("pedstate.evaluate", f"hydra.run.dir={tmp_path / 'run'}", cache=tmp_path)
    assert "no data given" in err and "data=default" in err
