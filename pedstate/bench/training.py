"""Training speed: one step in Lightning vs a plain PyTorch loop, data-loader wait, and the
paper's full recipe (80 epochs) on JAAD-sized data, validation included.

Everything runs on the real configuration (conf/, composed with Hydra's compose API) with
``torch.set_num_threads(1)``: on a shared 2-core machine two threads collapse under
contention, and one thread is what a sweep of parallel jobs gets per job.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import lightning as L
import numpy as np
import torch
from hydra import compose, initialize_config_dir
from hydra.utils import instantiate
from omegaconf import OmegaConf

from pedstate.cli import register_resolvers
from pedstate.locations import config_dir
from pedstate.synthetic.workload import JAAD_TRAIN_FRAMES
from pedstate.training.run import datamodule_and_module

# CPU time of this process (all its threads): on a shared machine wall time measures the
# neighbours too. Wall-clock figures are reported beside it.
clock = time.process_time
SOURCE = "pedstate.synthetic.workload.GaitTracks"


class StepTimer(L.Callback):
    """Per training step: compute time (batch start -> end) and the wait before it (data + loop)."""

    def __init__(self, clock=time.process_time):
        self.clock, self.steps, self.waits, self.epochs, self._end = clock, [], [], [], None

    def on_train_epoch_start(self, trainer, module):
        self._epoch, self._end = self.clock(), None

    def on_train_batch_start(self, trainer, module, batch, i):
        self._start = self.clock()
        self.waits.append(np.nan if self._end is None else self._start - self._end)

    def on_train_batch_end(self, trainer, module, outputs, batch, i):
        self._end = self.clock()
        self.steps.append(self._end - self._start)

    def iterations(self, skip: int) -> tuple[np.ndarray, np.ndarray]:
        """(wait + step, wait) per step after ``skip`` warm-up steps; epochs' first steps left out."""
        wait, step = np.array(self.waits[skip:]), np.array(self.steps[skip:])
        keep = ~np.isnan(wait)
        return wait[keep] + step[keep], wait[keep]

    def on_validation_epoch_end(self, trainer, module):
        if not trainer.sanity_checking:  # an epoch = its training and its validation
            self.epochs.append(self.clock() - self._epoch)


def config(out: Path, data: dict, *overrides: str):
    """The run's composed config, its data source swapped for generated tracks of these sizes."""
    register_resolvers()
    with initialize_config_dir(str(config_dir()), version_base=None):
        cfg = compose("train", overrides=[f"paths.root_dir={out}", f"paths.output_dir={out}",
                                          f"paths.cache_dir={out}/cache", *overrides])
    cfg.data = OmegaConf.create({"_target_": SOURCE, **data})
    return cfg


def trainer(cfg, *timers: StepTimer, **kw) -> L.Trainer:
    loggers = list(instantiate(cfg.logger).values())
    callbacks = [*(instantiate(cfg.callbacks).values() if cfg.get("callbacks") else []), *timers]
    return instantiate(cfg.trainer, logger=loggers, callbacks=callbacks, enable_progress_bar=False,
                       enable_model_summary=False, **kw)


def plain_loop(dm, module, steps: int) -> tuple[list[float], list[float]]:
    """The same model, loss, optimiser, scheduler and batches, without Lightning."""
    module.train()
    opt = module.optimizer(params=module.parameters())
    sched = module.scheduler(optimizer=opt) if module.scheduler else None
    times, waits = [], []
    while len(times) < steps:
        it, t0 = iter(dm.train_dataloader()), clock()
        for batch in it:
            t1 = clock()
            loss = module.loss(module(batch), batch["labels"])
            opt.zero_grad()
            loss.backward()
            opt.step()
            if sched is not None:
                sched.step()
            t2 = clock()
            times.append(t2 - t0)
            waits.append(t1 - t0)
            t0 = t2
            if len(times) >= steps:
                break
    return times, waits


def step_rows(tmp: Path, quick: bool) -> list[dict]:
    steps, rounds, skip = (80, 1, 10) if quick else (150, 2, 10)  # skip: warm-up steps
    cfg = config(tmp / "step", {"train_frames": 20_000 if quick else JAAD_TRAIN_FRAMES, "val_frames": 2000},
                 "~callbacks", "trainer.max_epochs=1000", f"+trainer.max_steps={steps}",
                 "+trainer.limit_val_batches=0", "+trainer.num_sanity_val_steps=0",
                 "+trainer.enable_checkpointing=false")
    plain, plain_w, lit, lit_w = [], [], [], []
    for _ in range(rounds):  # alternated, so drifting load on a shared machine hits both alike
        t, w = plain_loop(*datamodule_and_module(cfg), steps)
        plain += t[skip:]
        plain_w += w[skip:]
        dm, module = datamodule_and_module(cfg)
        timer = StepTimer()
        trainer(cfg, timer).fit(module, datamodule=dm)
        t, w = timer.iterations(skip)
        lit += list(t)
        lit_w += list(w)
    lit_it, plain_it = np.median(lit), np.median(plain)
    wait_frac = np.median(lit_w) / lit_it
    base = {"batch": cfg.loader.batch_size, "max_len": cfg.loader.max_len, "threads": torch.get_num_threads()}
    return [
        {"case": "train step: plain PyTorch loop", **base, "ms_per_step": 1e3 * plain_it,
         "wait_frac": float(np.median(plain_w) / plain_it)},
        {"case": "train step: Lightning + TensorBoard logging", **base, "ms_per_step": 1e3 * lit_it,
         "overhead_vs_plain": float(lit_it / plain_it - 1), "target": "<= 10% over plain",
         "met": bool(lit_it <= 1.1 * plain_it)},
        {"case": "train step: data-loader wait (Lightning)", **base, "wait_frac": float(wait_frac),
         "target": "< 10% of step", "met": bool(wait_frac < 0.1)},
    ]


def recipe_row(tmp: Path, quick: bool) -> dict:
    epochs = 5 if quick else 80
    train = 20_000 if quick else JAAD_TRAIN_FRAMES
    cfg = config(tmp / "recipe", {"train_frames": train}, "experiment=paper", f"trainer.max_epochs={epochs}")
    wall, cpu = time.perf_counter(), clock()
    dm, module = datamodule_and_module(cfg)
    setup = time.perf_counter() - wall
    timers = StepTimer(time.perf_counter), StepTimer(clock)
    trainer(cfg, *timers).fit(module, datamodule=dm)
    wall, cpu = time.perf_counter() - wall, clock() - cpu
    row = {"case": f"paper recipe: {epochs} epochs + val each epoch", "threads": torch.get_num_threads(),
           "train_frames": sum(len(t) for t in dm.tracks["train"]), "val_frames": sum(len(t) for t in dm.tracks["val"]),
           "steps": len(timers[0].steps), "setup_s": setup, "s_per_epoch": float(np.median(timers[0].epochs)),
           "cpu_s_per_epoch": float(np.median(timers[1].epochs)), "total_s": wall, "cpu_s": cpu}
    if not quick:
        row.update(target="< 180 s wall", met=wall < 180)
    print(f"[bench] recipe: {row['s_per_epoch']:.2f} s/epoch wall ({row['cpu_s_per_epoch']:.2f} s CPU), "
          f"{wall:.1f} s total", file=sys.stderr)
    return row


# The terminal table's columns (the JSON has every figure).
TABLE_COLUMNS = ("case", "ms_per_step", "overhead_vs_plain", "wait_frac", "s_per_epoch", "total_s")


def run(quick: bool = False) -> list[dict]:
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        with tempfile.TemporaryDirectory() as tmp:
            return step_rows(Path(tmp), quick) + [recipe_row(Path(tmp), quick)]
    finally:
        torch.set_num_threads(threads)
