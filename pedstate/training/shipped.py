"""The shipped model rebuilt (``python -m pedstate.pretrained [--output DIR] [--seeds ...] [override ...]``).

Runs the default training with the ``scale`` and ``age`` groups, windows from each track's start
and averaged weights (``RECIPE``; then the overrides given) once per member of ``MEMBERS`` (the
default data, and the same with walkers' feet spaced as standers' are) and per seed in ``SEEDS``
(one by default), merges the runs' best checkpoints
into one network whose logits are their mean (``pedstate.model.ensemble``),
fits its temperature on the validation split and drifted copies of it, scores it on the test
split, exports it, and writes the six files of ``pedstate.pretrained`` into a temporary
directory, then puts them in place of the old ones only when all are written. Training on CPU
is deterministic, so the same command gives the same files (tested on a small run). ``--run``
takes finished runs of the recipe instead of training them again.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from omegaconf import OmegaConf

from pedstate.errors import InputError
from pedstate.locations import PRETRAINED_FILES
from pedstate.rundir import RunDir, write_json, write_text
from pedstate.run_config import moved

# The default run, with the scale group (approach and retreat show where the legs move mostly in
# depth: better on real people than the paper's four alone in 5 of 6 runs, within 0.01 on the
# generated test), the age group and windows from each track's start (a new track's first second
# learned, not read as a still body: the OpenPose sample's track starts up on three seeds of
# three, keypoint jitter from behind costing less) and averaged weights (steadier calls head-on),
# on the default data, whose pedestrians move four in five as recorded people do (motion=mixed),
# half of its videos filmed from a parked car (data.parked_fraction=0.5: where the car moves, a
# pedestrian's growth in the image is mostly the car's approach, so a model trained on driving
# alone does not read a walker's own approach or retreat; fixed cameras and a car waiting at a
# crossing are common); docs/synthetic.md.
RECIPE = ("features=pose_age", "loader.windows_from_start=true", "callbacks=averaged", "data.parked_fraction=0.5")
# Two members: the recipe on the default data, whose walkers set their feet down close together,
# and on data whose walkers' feet are spaced as standers' are (data.step_width=drawn). Head-on,
# the first reads walking partly from feet close together, the second from the legs' apparent
# length; the mean of their logits leans on neither alone (docs/synthetic.md).
MEMBERS = ((), ("data.step_width=drawn",))
# One seed; several (--seeds 0,1,2) train every member once per seed (docs/synthetic.md: seeds
# alone merge as good as their average on realdev, not better).
SEEDS = (0,)
# What may differ between the runs of one ensemble (and data.step_width between its members: recipe_of).
PER_RUN = ("seed", "paths", "resume", "ckpt_path")


def train_runs(tmp: Path, overrides: list[str], seeds: tuple[int, ...]) -> list[Path]:
    runs = []
    for seed in seeds:
        for i, member in enumerate(MEMBERS):
            runs.append(tmp / f"run-seed{seed}-member{i}")
            run_module("pedstate.train", *RECIPE, *member, *overrides, f"seed={seed}", f"hydra.run.dir={runs[-1]}")
    return runs


def recipe_of(cfg: dict) -> dict:
    """A run's config less what may differ between the members of one ensemble."""
    out = {k: v for k, v in cfg.items() if k not in PER_RUN}
    if isinstance(out.get("data"), dict):
        out["data"] = {k: v for k, v in out["data"].items() if k != "step_width"}
    return out


def check_one_recipe(runs: list[Path]) -> None:
    """Runs to merge must differ only by seed and step width (and where they were written)."""
    # each run's own directory named alike, so that the paths under it compare equal
    configs = [OmegaConf.to_container(RunDir(r).read_config(own_path_as="<run>")) for r in runs]
    first = recipe_of(configs[0])
    for run, cfg in zip(runs[1:], configs[1:]):
        other = recipe_of(cfg)
        if other != first:
            keys = sorted(k for k in first.keys() | other.keys() if first.get(k) != other.get(k))
            raise InputError(RunDir(run).config, "--run", f"its config differs from {runs[0]}'s in {keys}",
                             "merge runs of one recipe")


def run_module(module: str, *args: str) -> None:
    cmd = [sys.executable, "-m", module, *args]
    print("+", " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True)


def build_shipped(output: Path, overrides: list[str], seeds: tuple[int, ...] = SEEDS,
                  runs: list[Path] | None = None) -> dict:
    """Train (or take ``runs``), merge, calibrate, test, export; write PRETRAINED_FILES into
    ``output``; returns the metrics written."""
    from pedstate.model.ensemble import merge_checkpoints
    from pedstate.online.export import export

    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=".pretrained-", dir=output.parent) as tmp:
        tmp, runs_given = Path(tmp), bool(runs)
        runs = [Path(r).resolve() for r in runs] if runs else train_runs(tmp, overrides, seeds)
        check_one_recipe(runs)
        members = [best_checkpoint(run) for run in runs]
        records = [member_record(run, best) for run, best in zip(runs, members)]
        first = RunDir(runs[0])
        # the shipped model's files beside each other, config.yaml and metrics.json named as a run's
        new = RunDir(tmp / "model")
        new.path.mkdir()
        # laid out as a run (checkpoints/ beside config.yaml): calibrate and evaluate then use the runs' data
        ens = RunDir(tmp / "ensemble")
        ckpt = ens.checkpoints / "model.ckpt"
        merge_checkpoints(members, ckpt, labels=[f"seed {r['seed']}, step width {r['step_width']}, {r['checkpoint']}"
                                                 for r in records])
        ens.write_config(first.config.read_text())
        # fitted on the validation tracks and their drifted copies: P(walking) for cameras and bodies not trained on
        run_module("pedstate.calibrate", f"ckpt_path={ckpt}", f"output={ckpt}", "drift=true",
                   f"hydra.run.dir={tmp / 'calibrate'}")
        run_module("pedstate.evaluate", f"ckpt_path={ckpt}", "plots=false", f"hydra.run.dir={tmp / 'evaluate'}")
        os.replace(ckpt, new.path / "model.ckpt")
        new.write_config(shipped_config(first))
        export(new.path / "model.ckpt", new.path / "model.onnx")
        meta = json.loads((new.path / "model.json").read_text())
        meta["checkpoint"] = "model.ckpt"  # not the temporary path it was exported from
        write_json(new.path / "model.json", meta, "model.json")
        tested = RunDir(tmp / "evaluate").read_metrics()
        calibration = RunDir(tmp / "calibrate").read_metrics()
        metrics = {"test": tested["metrics"], "majority_baseline": tested["majority_baseline"],
                   "calibration": {k: v for k, v in calibration.items() if k not in ("checkpoint", "output", "data")},
                   "evaluation": {k: v for k, v in tested.items()
                                  if k not in ("checkpoint", "data", "metrics", "majority_baseline")},
                   "members": records,
                   "trained_by": " ".join(["python -m pedstate.pretrained", *(
                       [f"--run <run{i}>" for i in range(1, len(runs) + 1)] if runs_given
                       else [f"--seeds {','.join(map(str, seeds))}"]),
                       *overrides])}
        write_text(new.metrics, json.dumps(metrics, indent=2).replace(str(tmp), "<build>"), "metrics")
        output.mkdir(exist_ok=True)
        for name in PRETRAINED_FILES:  # all six written: only now replace the old ones, each rename atomic
            os.replace(new.path / name, output / name)
    return metrics


def shipped_config(run: RunDir) -> str:
    """The run's config.yaml as shipped, with no path of the machine that built it: the run's own
    directory written "<run>", its working directory "<cwd>" and its cache "<cache>" (a reader
    moves the cache to its own: ``trusted_run_config``)."""
    cfg = OmegaConf.to_container(run.read_config(own_path_as="<run>"))
    paths = cfg.get("paths", {})
    cfg = moved(cfg, {str(paths[k]).rstrip("/"): f"<{name}>" for k, name in (("root_dir", "cwd"), ("cache_dir", "cache"))
                      if paths.get(k)})
    return OmegaConf.to_yaml(OmegaConf.create(cfg))


def best_checkpoint(run: Path) -> Path:
    best = RunDir(run).best_checkpoints()
    if not best:
        raise RuntimeError(f"{run}: the training run wrote no best checkpoint")
    return best[-1]


def member_record(run: Path, best: Path) -> dict:
    """What one member's run says of itself: its seed, best checkpoint and epoch, validation and test scores."""
    m = RunDir(run).read_metrics()
    if m is None:
        raise RuntimeError(f"{run}: the training run wrote no metrics.json (it did not finish)")
    cfg = RunDir(run).read_config()
    return {"seed": cfg.get("seed"), "step_width": cfg.get("data", {}).get("step_width", "narrow"),
            "checkpoint": best.name,
            "best_epoch": m.get("best_epoch"), "best_val": m.get("best_val"),
            "test": {k: m.get("test", {}).get(k) for k in ("balanced_accuracy", "macro_f1", "loss")}}
