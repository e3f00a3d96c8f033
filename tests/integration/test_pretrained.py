"""The shipped model: rebuilt by one command, reproducibly, and used where no checkpoint is given."""

from __future__ import annotations

import json

import numpy as np
import pytest
from omegaconf import OmegaConf

from pedstate.locations import PRETRAINED_FILES, pretrained_checkpoint, pretrained_files
from pedstate.online import OnlineEstimator
from pedstate.training.shipped import RECIPE
from tests.helpers.cli import TINY, run_cli
from tests.helpers.files import people, read_csv, write_alphapose


@pytest.mark.slow
def test_rebuilding_twice_gives_the_same_model(tmp_path):
    outs = [tmp_path / "a", tmp_path / "b"]
    for out in outs:  # one seed: the merge of the two members' runs (the merge of given runs: below)
        run_cli("pedstate.pretrained", "--output", str(out), "--seeds", "3", *TINY, cache=tmp_path / "cache")
    for out in outs:
        assert sorted(p.name for p in pretrained_files(out)) == sorted(PRETRAINED_FILES)
    a, b = (np.load(out / "model.npz") for out in outs)
    assert set(a.files) == set(b.files) and all(np.array_equal(a[k], b[k]) for k in a.files)
    ma, mb = (json.loads((out / "metrics.json").read_text()) for out in outs)
    assert ma["test"] == mb["test"] and "trained_by" in ma
    assert [(m["seed"], m["step_width"]) for m in ma["members"]] == [(3, "narrow"), (3, "drawn")]
    assert ma["calibration"]["temperature"] > 0
    assert json.loads((outs[0] / "model.json").read_text())["checkpoint"] == "model.ckpt"
    assert absolute_paths(outs[0]) == []


def absolute_paths(model_dir) -> list[str]:
    """The strings of a shipped model's config.yaml, metrics.json and model.json that name a
    path of the machine that built it."""
    docs = [OmegaConf.to_container(OmegaConf.load(model_dir / "config.yaml"))]
    docs += [json.loads((model_dir / name).read_text()) for name in ("metrics.json", "model.json")]
    return [s for s in strings(docs) if any(word.startswith("/") for word in s.split())]


def strings(node):
    if isinstance(node, dict):
        node = list(node.values())
    if isinstance(node, list):
        for value in node:
            yield from strings(value)
    elif isinstance(node, str):
        yield node


def test_the_shipped_files_name_no_path_of_the_machine_that_built_them():
    assert absolute_paths(pretrained_files()[0].parent) == []


@pytest.mark.slow
def test_runs_of_several_seeds_merge_into_the_mean_of_their_logits(tmp_path):
    cache = tmp_path / "cache"
    runs = [tmp_path / f"seed{s}" for s in (0, 1)]
    for seed, run in zip((0, 1), runs):
        run_cli("pedstate.train", *RECIPE, *TINY, f"seed={seed}", f"hydra.run.dir={run}", cache=cache)
    best = [sorted((r / "checkpoints").glob("best-*.ckpt"))[-1] for r in runs]
    merged = tmp_path / "merged.ckpt"
    run_cli("pedstate.ensemble", f"members=[{best[0]},{best[1]}]", f"output={merged}",
            f"hydra.run.dir={tmp_path / 'ens'}", cache=cache)
    clip = write_alphapose(tmp_path / "clip.json", people())
    p = {}
    for name, ckpt in (("a", best[0]), ("b", best[1]), ("merged", merged)):
        run_cli("pedstate.predict", f"input={clip}", f"output={tmp_path / name}.csv", f"ckpt_path={ckpt}",
                "backend=torch", cache=cache)
        p[name] = np.array([float(r["p_walking"]) for r in read_csv(tmp_path / f"{name}.csv")[1]])
    logit = lambda q: np.log(q) - np.log1p(-q)  # noqa: E731
    mean = 1 / (1 + np.exp(-(logit(p["a"]) + logit(p["b"])) / 2))
    assert not np.allclose(p["a"], p["b"], atol=1e-3)  # two different members
    np.testing.assert_allclose(p["merged"], mean, atol=2e-5)
    # the same runs, taken as they are by the shipped model's build
    run_cli("pedstate.pretrained", "--output", str(tmp_path / "shipped"), *(a for r in runs for a in ("--run", str(r))), cache=cache)
    shipped = json.loads((tmp_path / "shipped" / "metrics.json").read_text())
    assert [m["seed"] for m in shipped["members"]] == [0, 1] and 0 <= shipped["test"]["balanced_accuracy"] <= 1
    with pytest.raises(AssertionError, match="differs from"):  # not one recipe
        other = tmp_path / "other"
        run_cli("pedstate.train", *TINY, f"hydra.run.dir={other}", cache=cache)
        run_cli("pedstate.pretrained", "--output", str(tmp_path / "x"), "--run", str(runs[0]), "--run", str(other), cache=cache)


def test_predict_without_ckpt_path_uses_the_shipped_model(tmp_path):
    clip = write_alphapose(tmp_path / "clip.json", people())
    run_cli("pedstate.predict", f"input={clip}", f"output={tmp_path / 'shipped.csv'}", cache=tmp_path / "c")
    run_cli("pedstate.predict", f"input={clip}", f"output={tmp_path / 'torch.csv'}",
            f"ckpt_path={pretrained_checkpoint()}", "backend=torch", cache=tmp_path / "c")
    head, shipped = read_csv(tmp_path / "shipped.csv")
    _, ref = read_csv(tmp_path / "torch.csv")
    assert len(shipped) == len(ref) == sum(len(t) for t in people().values())
    np.testing.assert_allclose([float(r["p_walking"]) for r in shipped], [float(r["p_walking"]) for r in ref],
                               atol=1e-5)


def test_export_without_ckpt_path_exports_the_shipped_model(tmp_path):
    out = tmp_path / "model.onnx"
    run_cli("pedstate.export", f"output={out}", f"hydra.run.dir={tmp_path / 'run'}", cache=tmp_path / "c")
    ours, shipped = np.load(out.with_suffix(".npz")), np.load(pretrained_files()[2])
    assert set(ours.files) == set(shipped.files) and all(np.array_equal(ours[k], shipped[k]) for k in ours.files)


@pytest.mark.parametrize("backend", ["numpy", "onnx"])
def test_from_pretrained_runs_the_shipped_export(backend):
    est = OnlineEstimator.from_pretrained(backend=backend)
    track = people()[3]
    p = [est.update_arrays(int(f), np.array([0]), kp[None], box[None])[0]
         for f, kp, box in zip(track.frames, track.keypoints, track.boxes)]
    assert np.isfinite(p).all() and 0 <= min(p) and max(p) <= 1
