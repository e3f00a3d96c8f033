"""The Lightning DataModule: tracks -> features -> training windows / whole eval tracks."""

from __future__ import annotations

import logging
import math

import lightning as L
import numpy as np
import torch
from lightning.pytorch.overrides.distributed import UnrepeatedDistributedSampler
from torch.utils.data import DataLoader

from pedstate.data.sources import label_counts
from pedstate.errors import InputError
from pedstate.features import FeatureConfig, group_dims
from pedstate.locations import cache_dir
from pedstate.sequences import TrackDataset, TrackFeatures, WindowDataset, collate
from pedstate.sequences.body_shape import BodyShape
from pedstate.sequences.on_disk import load_or_build
from pedstate.sequences.sampler import EpochSampler

log = logging.getLogger(__name__)
BALANCE = ("subsample", "weight", "none")


class PoseDataModule(L.LightningDataModule):
    """Args:
        source: a track source (``JaadSource``, ``SyntheticSource``) with ``load()``.
        features: which feature groups to compute.
        balance: "subsample" the over-represented class's windows, "weight" the loss by
            inverse class frequency, or "none".
        feature_cache: keep features on disk per track, memory-mapped, under
            ``feature_cache_dir`` (``pedstate.sequences.on_disk``): datasets larger than RAM
            train, and later runs skip loading the source. False: features in RAM.
        body_shape: train on copies of each track with another apparent build as well
            (``pedstate.sequences.body_shape.BodyShape``); None: the tracks as they are.
        windows_from_start: every training track's first frames begin a window.
    """

    def __init__(self, source, features: FeatureConfig, batch_size: int = 32, eval_batch_size: int = 64,
                 max_len: int = 64, min_len: int = 30, flip: bool = True, balance: str = "subsample",
                 num_workers: int = 0, seed: int = 0, feature_cache: bool = False,
                 feature_cache_dir: str | None = None, body_shape: BodyShape | None = None,
                 windows_from_start: bool = False):
        super().__init__()
        if balance not in BALANCE:
            raise InputError("config", "loader", f"loader.balance must be one of {BALANCE}, got {balance!r}",
                             f"choose one of {BALANCE}")
        sizes = {"batch_size": batch_size, "eval_batch_size": eval_batch_size, "max_len": max_len, "min_len": min_len}
        for key, value in sizes.items():  # torch's own message would not name the key
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise InputError("config", "loader", f"loader.{key} must be a positive integer, got {value!r}",
                                 f"e.g. loader.{key}=32")
        if min_len > max_len:
            raise InputError("config", "loader",
                             f"loader.min_len ({min_len}) must not exceed loader.max_len ({max_len})",
                             "lower loader.min_len")
        if body_shape is not None and feature_cache:
            raise InputError("config", "loader", "loader.body_shape keeps its reshaped copies in RAM",
                             "set loader.feature_cache=false or loader.body_shape=null")
        self.body_shape, self.windows_from_start = body_shape, bool(windows_from_start)
        self.source, self.features = source, features
        self.batch_size, self.eval_batch_size = batch_size, eval_batch_size
        self.max_len, self.min_len, self.flip, self.balance = max_len, min_len, flip, balance
        self.num_workers, self.seed = num_workers, seed
        self.feature_cache = feature_cache
        self.feature_cache_dir = feature_cache_dir or str(cache_dir() / "features")  # shared by every cwd
        self.tracks: dict[str, list[TrackFeatures]] | None = None
        self._resume_at: dict[int, int] = {}  # {epoch: batches done} from a checkpoint (load_state_dict)

    @property
    def group_dims(self) -> dict[str, int]:
        return group_dims(self.features)

    def setup(self, stage: str | None = None) -> None:
        if self.tracks is not None:
            return
        if self.feature_cache:
            self.tracks = load_or_build(self.feature_cache_dir, self.source, self.features,
                                        flip={"train"} if self.flip else set())
        else:
            self.tracks = {k: TrackFeatures.many(v, self.features, flip=self.flip and k == "train",
                                                 body_shape=self.body_shape if k == "train" else None, seed=self.seed)
                           for k, v in self.source.load().items()}
        if not self.tracks.get("train"):
            raise InputError("config", "data", "the data source yielded no training tracks",
                             "check data.root and the train subset")
        self.counts = {k: label_counts(v) for k, v in self.tracks.items()}
        short = sum(len(t) < self.min_len for t in self.tracks["train"])
        if short == len(self.tracks["train"]):
            longest = max(len(t) for t in self.tracks["train"])
            raise InputError("config", "loader",
                             f"loader.min_len={self.min_len} is above every training track (the longest "
                             f"has {longest} frames): no training window", "lower loader.min_len")
        if short:
            log.info("train: %d tracks shorter than min_len=%d are not cut into windows", short, self.min_len)

    @property
    def majority_class(self) -> int:
        return int(np.argmax(self.counts["train"]))

    def class_weights(self) -> torch.Tensor | None:
        if self.balance != "weight":
            return None
        c = self.counts["train"].astype(np.float64)
        weights = c.sum() / (2 * np.maximum(c, 1))
        log.info("loss weights, standing %.6f / walking %.6f (train frames %d / %d)", *weights, *c)
        return torch.tensor(weights, dtype=torch.float32)

    def train_dataloader(self):
        trainer = self.trainer
        epoch = trainer.current_epoch if trainer is not None else 0
        ds = WindowDataset(self.tracks["train"], self.max_len, self.min_len, self.flip,
                           self.balance == "subsample", seed=self.seed * 100_003 + epoch,
                           from_start=self.windows_from_start)
        world, rank = (trainer.world_size, trainer.global_rank) if trainer is not None else (1, 0)
        sampler = EpochSampler(ds, seed=self.seed, num_replicas=world, rank=rank)
        sampler.set_epoch(epoch)
        done, self._resume_at = self._resume_at.get(epoch, 0), {}
        if 0 < done < math.ceil(len(sampler) / self.batch_size):  # a resumed epoch: on from where it stopped
            sampler.skip = done * self.batch_size
        # Windows and their order are functions of (seed, epoch); the loader's own generator keeps
        # iter() from drawing on torch's global one (dropout's, restored from checkpoints).
        return DataLoader(ds, self.batch_size, sampler=sampler, collate_fn=collate, num_workers=self.num_workers,
                          generator=torch.Generator().manual_seed(self.seed), drop_last=False)

    def state_dict(self) -> dict:
        """Where training stands in its epoch, in checkpoints: ``{"epoch": e, "batches": done}``."""
        trainer = self.trainer
        if trainer is None:
            return {}
        return {"epoch": trainer.current_epoch, "batches": trainer.fit_loop.epoch_loop.batch_progress.current.completed}

    def load_state_dict(self, state: dict) -> None:
        self._resume_at = {state["epoch"]: state["batches"]} if state else {}

    def eval_loader(self, subset: str):
        # Sorted by length, each padded batch holds tracks of similar length: less padding computed.
        ds = TrackDataset(sorted(self.tracks[subset], key=len))
        sampler = None
        if self.trainer is not None and self.trainer.world_size > 1:
            if len(ds) < self.trainer.world_size:  # a process without a batch would hang the others
                raise InputError("config", "trainer.devices", f"{subset}: {len(ds)} tracks cannot be shared by "
                                 f"{self.trainer.world_size} processes", "use fewer devices or a larger subset")
            # Lightning's default DistributedSampler repeats tracks to even out the processes;
            # this one gives each track to exactly one process, so metrics count every frame once.
            sampler = UnrepeatedDistributedSampler(ds, num_replicas=self.trainer.world_size,
                                                   rank=self.trainer.global_rank, shuffle=False)
        return DataLoader(ds, self.eval_batch_size, shuffle=False, sampler=sampler, collate_fn=collate,
                          num_workers=self.num_workers, generator=torch.Generator().manual_seed(self.seed))

    def val_dataloader(self):
        return self.eval_loader("val")

    def test_dataloader(self):
        return self.eval_loader("test")
