"""The package as users install it: configs from any install and cwd, one shared cache, light start-up."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from pedstate import locations
from tests.helpers.checkpoints import CONFIGS, save_checkpoint
from tests.helpers.cli import ROOT, TINY, cli_env
from tests.helpers.files import people, read_csv, write_alphapose

HEAVY = {"torch", "lightning", "matplotlib"}


def user_env(xdg: Path) -> dict:
    """The environment of a user who set no PEDSTATE_CACHE: the cache follows XDG_CACHE_HOME."""
    env = cli_env(xdg)
    env.pop("PEDSTATE_CACHE")
    env.pop("NUMBA_CACHE_DIR", None)
    return {**env, "XDG_CACHE_HOME": str(xdg)}


def imported(stderr: str) -> set[str]:
    """Top-level modules named in ``python -X importtime`` output."""
    return {line.rsplit("|", 1)[1].strip().split(".")[0] for line in stderr.splitlines() if line.startswith("import time:")}


def test_cache_dir_follows_xdg_and_pedstate_cache_overrides(monkeypatch, tmp_path):
    monkeypatch.delenv("PEDSTATE_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    if sys.platform.startswith("linux"):
        assert locations.cache_dir() == tmp_path / "xdg" / "pedstate"
    monkeypatch.setenv("PEDSTATE_CACHE", str(tmp_path / "mine"))
    assert locations.cache_dir() == tmp_path / "mine"


def test_kernel_cache_is_keyed_and_none_where_unwritable(monkeypatch, tmp_path):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setenv("PEDSTATE_CACHE", str(tmp_path))
    path = locations.kernel_cache_dir()
    assert path.parent == tmp_path / "numba" and path.is_dir() and path.name == locations.kernel_sources_key()
    (tmp_path / "a_file").write_text("")
    monkeypatch.setenv("PEDSTATE_CACHE", str(tmp_path / "a_file"))  # a directory cannot be made there
    assert locations.kernel_cache_dir() is None


def test_two_directories_share_one_generated_default(tmp_path):
    """Runs started in two directories find the first one's dataset and parse in the user cache."""
    xdg, logs = tmp_path / "xdg", []
    for name in ("project_a", "project_b"):
        cwd = tmp_path / name
        cwd.mkdir()
        proc = subprocess.run([sys.executable, "-m", "pedstate.train", *TINY, "test=false"],
                              cwd=cwd, env=user_env(xdg), capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr[-3000:]
        logs.append(proc.stderr + proc.stdout)
        assert not (cwd / ".cache").exists()  # nothing cached under the working directory
        if name == "project_a":
            (dataset,) = (xdg / "pedstate" / "synthetic").iterdir()
            done = (dataset / "DONE").stat().st_mtime_ns
            parsed = sorted((xdg / "pedstate" / "jaad").rglob("*"))
    assert f"synthetic dataset: {dataset}" in logs[0] and f"synthetic dataset: {dataset}" in logs[1]
    assert list((xdg / "pedstate" / "synthetic").iterdir()) == [dataset]  # not generated twice
    assert (dataset / "DONE").stat().st_mtime_ns == done
    assert sorted((xdg / "pedstate" / "jaad").rglob("*")) == parsed  # nor parsed twice


@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> Path:
    from pedstate.online.export import export

    d = tmp_path_factory.mktemp("export")
    export(save_checkpoint(d / "last.ckpt", CONFIGS["all"]), d / "model.onnx")
    return d / "model.onnx"


def predict(model: Path, clip: Path, out: Path, cache: Path, **env) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-X", "importtime", "-m", "pedstate.predict", f"ckpt_path={model}", f"input={clip}",
           f"output={out}", "backend=fast"]
    proc = subprocess.run(cmd, cwd=out.parent, env={**cli_env(cache), "NUMBA_DEBUG_CACHE": "1", **env},
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc


def test_predict_from_an_export_caches_its_kernels_and_imports_no_torch(exported, tmp_path):
    pytest.importorskip("numba")
    clip = write_alphapose(tmp_path / "clip.json", people())
    first = predict(exported, clip, tmp_path / "first.csv", tmp_path / "cache")
    assert not imported(first.stderr) & HEAVY
    assert "[cache] data saved to" in first.stdout  # numba's NUMBA_DEBUG_CACHE report
    assert any((tmp_path / "cache" / "numba").rglob("*.nbi"))
    again = predict(exported, clip, tmp_path / "again.csv", tmp_path / "cache")
    assert "[cache] data loaded from" in again.stdout and "[cache] data saved to" not in again.stdout
    # A cache that cannot be written: the kernels compile in the process, the answers are the same.
    (tmp_path / "a_file").write_text("")
    unwritable = predict(exported, clip, tmp_path / "unwritable.csv", tmp_path / "a_file")
    assert "[cache]" not in unwritable.stdout
    rows = read_csv(tmp_path / "first.csv")
    assert rows[1] and read_csv(tmp_path / "again.csv") == rows == read_csv(tmp_path / "unwritable.csv")


def test_predict_through_the_frame_graph_imports_no_torch_numba_or_scipy(exported, tmp_path):
    """predict's default on an export (and on the shipped model): the graph alone, nothing compiled."""
    clip = write_alphapose(tmp_path / "clip.json", people())
    for model in ([f"ckpt_path={exported}"], []):  # an export, then the shipped model
        out = tmp_path / f"preds{len(model)}.csv"
        proc = subprocess.run([sys.executable, "-X", "importtime", "-m", "pedstate.predict", *model, f"input={clip}",
                               f"output={out}"], cwd=tmp_path, env=cli_env(tmp_path / "cache"), capture_output=True,
                              text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr[-3000:]
        assert not imported(proc.stderr) & (HEAVY | {"numba", "scipy"}) and "onnxruntime" in imported(proc.stderr)
        assert len(read_csv(out)[1]) == sum(len(t) for t in people().values())
    assert not (tmp_path / "cache" / "numba").exists()


def test_train_help_imports_neither_torch_nor_lightning(tmp_path):
    proc = subprocess.run([sys.executable, "-X", "importtime", "-m", "pedstate.train", "--help"], cwd=tmp_path,
                          env=cli_env(tmp_path), capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and "Powered by Hydra" in proc.stdout
    assert "hydra" in imported(proc.stderr) and not imported(proc.stderr) & HEAVY


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel ``pip wheel .`` builds, unpacked: what a non-editable install puts in site-packages."""
    d, src = tmp_path_factory.mktemp("wheel"), tmp_path_factory.mktemp("src")
    for name in ("setup.py", "pyproject.toml", "README.md"):  # a copy: the build writes build/ beside them
        shutil.copy(ROOT / name, src)
    for name in ("pedstate", "conf", "sweeps"):
        shutil.copytree(ROOT / name, src / name, ignore=shutil.ignore_patterns("__pycache__"))
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", str(src),
                           "-w", str(d)], capture_output=True, text=True, timeout=300, cwd=d)
    if proc.returncode != 0:
        pytest.skip(f"no wheel could be built here: {proc.stderr[-500:]}")
    (whl,) = d.glob("pedstate-*.whl")
    zipfile.ZipFile(whl).extractall(d / "site")
    return d / "site"


def test_the_wheel_ships_every_config_and_sweep_the_pretrained_model_and_the_motion_library(wheel):
    for top in ("conf", "sweeps"):
        shipped = sorted(p.relative_to(wheel / "pedstate" / top) for p in (wheel / "pedstate" / top).rglob("*.yaml"))
        assert shipped == sorted(p.relative_to(ROOT / top) for p in (ROOT / top).rglob("*.yaml")) != []
    pretrained = ROOT / "pedstate" / "pretrained"
    if pretrained.is_dir():  # the shipped default model, where the checkout has one
        files = sorted(p.name for p in pretrained.iterdir() if p.is_file() and p.suffix != ".pyc")
        assert files and all((wheel / "pedstate" / "pretrained" / f).is_file() for f in files)
    library = sorted(p.name for p in (ROOT / "pedstate" / "motion" / "library").iterdir() if p.is_file())
    assert library and all((wheel / "pedstate" / "motion" / "library" / f).is_file() for f in library)


def test_installed_configs_are_found_from_any_cwd_beside_the_users_own(wheel, tmp_path):
    """The unpacked wheel alone on the path (no checkout), run from an empty directory; a user's
    --config-dir adds a group option of their own."""
    mine = tmp_path / "my_conf" / "experiment"
    mine.mkdir(parents=True)
    (mine / "short.yaml").write_text("# @package _global_\ntrainer:\n  max_epochs: 3\n")
    others = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p and Path(p).resolve() != ROOT]
    env = {**cli_env(tmp_path), "PYTHONPATH": os.pathsep.join([str(wheel), *others])}
    cwd = tmp_path / "empty"
    cwd.mkdir()
    proc = subprocess.run([sys.executable, "-m", "pedstate.train", "--cfg", "job", "--config-dir",
                           str(tmp_path / "my_conf"), "experiment=short", "sweep=cv"], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "max_epochs: 3" in proc.stdout and "holdout_every: 5" in proc.stdout
    where = subprocess.run([sys.executable, "-c", "import pedstate.cli as c; print(c.CONFIG_PATH)"], cwd=cwd,
                           env=env, capture_output=True, text=True, timeout=60)
    assert where.stdout.strip() == str(wheel / "pedstate" / "conf")


def test_the_installed_package_trains_on_its_own_motion_library(wheel, tmp_path):
    """motion=library from the unpacked wheel alone, from an empty directory: the library is the wheel's."""
    others = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p and Path(p).resolve() != ROOT]
    env = {**cli_env(tmp_path / "cache"), "PYTHONPATH": os.pathsep.join([str(wheel), *others])}
    cwd = tmp_path / "empty"
    cwd.mkdir()
    proc = subprocess.run([sys.executable, "-m", "pedstate.train", *TINY, "data.num_videos=6", "motion=library",
                           "test=false", "hydra.run.dir=run"], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert (cwd / "run" / "metrics.json").is_file()
    where = subprocess.run([sys.executable, "-c", "from pedstate.motion import Library; l = Library(); "
                            "print(l.directory, l.digest)"], cwd=cwd, env=env, capture_output=True, text=True, timeout=60)
    directory, digest = where.stdout.split()
    assert Path(directory) == wheel / "pedstate" / "motion" / "library"
    (params,) = (tmp_path / "cache" / "synthetic").glob("*/params.json")
    assert json.loads(params.read_text())["motion_digest"] == digest


def test_the_wheel_allows_the_same_run_config_targets_as_the_checkout(wheel, tmp_path):
    """A run directory's config.yaml is checked against the targets of the shipped configs, which a
    wheel has in pedstate/conf and pedstate/sweeps."""
    from pedstate.run_config import allowed_targets

    others = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p and Path(p).resolve() != ROOT]
    env = {**cli_env(tmp_path), "PYTHONPATH": os.pathsep.join([str(wheel), *others])}
    proc = subprocess.run([sys.executable, "-c", "import pedstate.run_config as r; print(r.__file__); "
                           "print(*sorted(r.allowed_targets()))"], cwd=tmp_path, env=env, capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr[-3000:]
    where, targets = proc.stdout.splitlines()
    assert where.startswith(str(wheel)) and targets.split() == sorted(allowed_targets())
