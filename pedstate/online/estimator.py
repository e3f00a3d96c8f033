"""The streaming estimator: per-track state for many pedestrians, one frame per call.

A track is a slot in preallocated arrays (recurrent state, feature history; ``slots.SlotTable``
keeps which), so a frame of N pedestrians is one slot lookup, one feature pass and one network
step, whatever N is.

Missing frames: a track absent from a call has no step that frame; its state and feature
history wait unchanged, and its next step differences against its last observed frame. That is
exactly the batch model on the track's observed frames only. A track unseen for more than
``max_age`` frames is dropped; if its id comes back it starts afresh. Missing joints are
confidence 0 (below ``conf_threshold``); a missing pose is all-zero confidence.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from pedstate.errors import InputError
from pedstate.features import FeatureConfig
from pedstate.features.groups import POSE_GROUPS
from pedstate.online.hysteresis import Hysteresis
from pedstate.online.slots import SlotTable
from pedstate.tracks.track import MAX_COORD, guard_keypoints

FORMAT = "pedstate.online/2"  # an export whose model.onnx is the frame graph
BACKENDS = ("fast", "numpy", "onnx", "torch")  # onnx: the frame graph (features and network, one ONNX graph)


def default_backend() -> str:
    """``fast`` (compiled kernels) where numba is importable, else ``numpy``."""
    from pedstate.online import kernels

    return "fast" if kernels.AVAILABLE else "numpy"


class OnlineEstimator:
    """Args:
        net: a backend with ``step(x (N, D), state (N, S)) -> (p (N,), state)`` and ``state_size``;
            one with ``step_slots`` (``FastNet``) updates the slot rows in place instead, and one
            with ``jit = True`` gets the compiled feature pass.
        features: the feature configuration the network was trained with.
        groups: the network's group order (its input columns); defaults to ``features.groups``.
        max_age: frames a track may go unseen before it is dropped.
        image_width: the camera image's width in pixels (the box and drift groups read position in the image).
        hysteresis: a ``Hysteresis``: keep each track's debounced state, read with ``walking(ids)``.

    Example:
        >>> import torch
        >>> from pedstate.features import group_dims
        >>> from pedstate.model import MotionStateNet
        >>> from pedstate.online.step import TorchBackend
        >>> cfg = FeatureConfig(groups=["box"])
        >>> est = OnlineEstimator(TorchBackend(MotionStateNet(group_dims(cfg))), cfg)
        >>> p = est.update(0, {}, boxes={7: [10, 10, 30, 70], 9: [50, 10, 70, 70]})
        >>> sorted(p), all(0 <= v <= 1 for v in p.values())
        ([7, 9], True)
    """

    def __init__(self, net, features: FeatureConfig, groups: list[str] | None = None, max_age: int = 30,
                 capacity: int = 64, image_width: float = 1920.0, hysteresis: Hysteresis | None = None):
        self.slots = SlotTable(max_age, capacity)
        self.hysteresis = hysteresis
        self.net, self.cfg = net, features
        self.groups = list(groups or features.groups)
        self.image_width = image_width
        self._graph = getattr(net, "frame_graph", False)  # features inside the graph: no FeatureStream
        if not self._graph:  # imported here: the frame graph's path loads neither numba nor the feature code
            from pedstate.online.feature_stream import FeatureStream
        self.stream = None if self._graph else FeatureStream(features, 0, self.groups, jit=getattr(net, "jit", False),
                                                            image_width=image_width)
        self.history = np.zeros((0, getattr(net, "history_size", 0)), np.float64)  # the graph's feature history
        self._in_place = hasattr(net, "step_slots")  # updates the slot rows itself: no gather/scatter here
        self.needs_pose = any(g in POSE_GROUPS for g in self.groups)
        self.needs_box = "box" in self.groups
        self.capacity, self.frame = 0, None
        self.state = np.zeros((0, net.state_size), np.float32)
        self._walking = np.zeros(0, bool)  # each slot's debounced state
        self._grow(capacity)

    @classmethod
    def from_checkpoint(cls, path: str | Path, backend: str = "auto", max_age: int = 30,
                        image_width: float = 1920.0, hysteresis: Hysteresis | None = None) -> OnlineEstimator:
        """From a training checkpoint (``.ckpt``), or an exported ``.onnx`` (see ``from_export``).

        ``backend``: one of ``BACKENDS``, or ``auto`` (a checkpoint: ``default_backend()``; an export:
        the frame graph, see ``from_export``)."""
        if Path(path).suffix == ".onnx":
            return cls.from_export(path, backend, max_age, image_width, hysteresis)
        backend = default_backend() if backend == "auto" else backend
        from pedstate.model.checkpoint import load_checkpoint
        from pedstate.online import frame_graph, step
        from pedstate.online.fast_net import FastNet
        from pedstate.online.graph_net import GraphNet
        from pedstate.online.numpy_net import NumpyNet

        net, cfg, _ = load_checkpoint(path)
        make = {"torch": lambda: step.TorchBackend(net), "onnx": lambda: GraphNet(frame_graph.to_onnx(net, cfg)),
                "numpy": lambda: NumpyNet(step.fold_weights(net), net.config.rnn),
                "fast": lambda: FastNet(step.fold_weights(net), net.config.rnn)}
        if backend not in make:
            raise InputError("config", "backend", f"must be one of {BACKENDS}, got {backend!r}", "e.g. backend=auto")
        return cls(make[backend](), cfg, list(net.config.group_dims), max_age, image_width=image_width,
                   hysteresis=hysteresis)

    @classmethod
    def from_pretrained(cls, backend: str = "auto", max_age: int = 30, image_width: float = 1920.0,
                        hysteresis: Hysteresis | None = None) -> OnlineEstimator:
        """The model shipped with pedstate (``pedstate.pretrained``), from its export: no torch.

        Example:
            >>> est = OnlineEstimator.from_pretrained(backend="numpy")
            >>> sorted(est.groups)
            ['age', 'angle', 'angle_dynamic', 'distance', 'position', 'scale']
        """
        from pedstate.locations import pretrained_export

        return cls.from_export(pretrained_export(), backend, max_age, image_width, hysteresis)

    @classmethod
    def from_export(cls, path: str | Path, backend: str = "onnx", max_age: int = 30,
                    image_width: float = 1920.0, hysteresis: Hysteresis | None = None) -> OnlineEstimator:
        """From ``pedstate.export`` output: model.onnx (the frame graph) with model.json (and model.npz
        for numpy/fast); no torch. ``auto``: the frame graph where onnxruntime imports (no compile
        step), else ``default_backend()``."""

        path = Path(path)
        meta_path = path.with_suffix(".json")
        if not path.is_file() or not meta_path.is_file():
            raise InputError(path, "export", f"needs {path.name} and {meta_path.name} side by side",
                             "run python -m pedstate.export ckpt_path=... output=<this path>")
        meta = json.loads(meta_path.read_text())
        check_export_files(path, meta)
        if backend == "auto":
            import importlib.util

            graph = meta.get("format") == FORMAT and importlib.util.find_spec("onnxruntime") is not None
            backend = "onnx" if graph else default_backend()  # an export of the network alone: numpy/fast
        if backend == "onnx":
            from pedstate.online.graph_net import GraphNet

            if meta.get("format") != FORMAT:
                raise InputError(path.with_suffix(".json"), "format", f"{meta.get('format')!r} is an export of the "
                                 f"network alone; backend onnx runs the frame graph ({FORMAT})",
                                 f"export again: python -m pedstate.export ckpt_path=... output={path}")
            net = GraphNet(path)
        elif backend in ("numpy", "fast"):
            from pedstate.online.fast_net import FastNet
            from pedstate.online.numpy_net import NumpyNet

            load = FastNet.load if backend == "fast" else NumpyNet.load
            net = load(export_file(path, meta.get("numpy_weights"), "numpy_weights"))
        else:
            raise InputError("config", "backend",
                             f"an export runs on backend 'onnx', 'fast', 'numpy' or 'auto', got {backend!r}",
                             "e.g. backend=auto")
        return cls(net, FeatureConfig(**meta["features"]), meta["groups"], max_age, image_width=image_width,
                   hysteresis=hysteresis)

    def _grow(self, n: int) -> None:
        """Arrays for ``n`` slots (the slot table grows first, when new tracks need it)."""
        old = self.capacity
        if n <= old:
            return
        if self.stream is not None:
            self.stream.resize(n)
        self.history = np.concatenate([self.history, np.zeros((n - old, self.history.shape[1]), np.float64)])
        self.state = np.concatenate([self.state, np.zeros((n - old, self.state.shape[1]), np.float32)])
        self._walking = np.concatenate([self._walking, np.zeros(n - old, bool)])
        self.capacity = n

    def reset(self) -> None:
        """Forget every track (e.g. between clips); capacity and buffers are kept."""
        self.slots.reset()
        self.frame = None

    @property
    def max_age(self) -> int:
        """Frames a track may go unseen before it is dropped."""
        return self.slots.max_age

    @property
    def tracks(self) -> np.ndarray:
        """Ids of the tracks currently held."""
        return self.slots.ids.copy()

    def update_arrays(self, frame: int, ids, keypoints: np.ndarray | None = None,
                      boxes: np.ndarray | None = None, ego: np.ndarray | None = None) -> np.ndarray:
        """One frame: ids (N,) unique, keypoints (N, 17, 3), boxes (N, 4) xyxy -> p_walking (N,).

        ``ego`` (N,) ego-vehicle state codes (``tracks.track.EGO``) feed the box group; None = unknown.
        """
        ids = np.asarray(ids)
        n = len(ids)
        keypoints, boxes = self._check(frame, ids, keypoints, boxes)
        slots, new = self.slots.assign(frame, ids)
        self.frame = frame
        self._grow(self.slots.capacity)
        if n == 0:
            return np.zeros(0, np.float32)
        if self._graph:
            p = self._graph_step(keypoints, boxes, ego, slots, new)
        elif self._in_place:
            x = self.stream.step(keypoints, boxes, new, slots, ego)
            p = self.net.step_slots(x, self.state, slots, new)
        else:
            x = self.stream.step(keypoints, boxes, new, slots, ego)
            state = self.state[slots]
            state[new] = 0.0
            p, state = self.net.step(x, state)
            self.state[slots] = state
        if self.hysteresis is not None:
            self._walking[slots] = self.hysteresis.step(self._walking[slots], p, new)
        self.slots.seen(frame, ids, slots)
        return p

    def _graph_step(self, keypoints, boxes, ego, slots, new) -> np.ndarray:
        """The frame graph on the tracks' rows: a new track starts from zero rows (the graph's rule)."""
        n = len(slots)
        # Slots a, a+1, ... (a tracker's usual frame): the rows as views, no gather (the graph copies its outputs).
        first = int(slots[0])
        rows = slice(first, first + n) if slots[-1] - first == n - 1 and (n < 3 or (np.diff(slots) == 1).all()) \
            else slots
        state, history = self.state[rows], self.history[rows]
        if np.count_nonzero(new):  # a quarter of new.any()'s cost at one pedestrian
            if isinstance(rows, slice):  # views: copies first, the carried rows stay as they were until the step
                state, history = state.copy(), history.copy()
            state[new], history[new] = 0.0, 0.0
        p, self.state[rows], self.history[rows] = self.net.run(keypoints, boxes, ego, state, history, self.image_width)
        return p

    def walking(self, ids) -> np.ndarray:
        """The debounced states (``hysteresis``) of tracks held now, after their last step: (N,) bool."""
        if self.hysteresis is None:
            raise ValueError("walking() needs the estimator built with hysteresis=Hysteresis(enter, leave)")
        ids = np.asarray(ids)
        slots, found = self.slots.find(ids)
        if not found.all():
            raise KeyError(f"not held (never seen, or dropped after max_age frames): {ids[~found][:5].tolist()}")
        return self._walking[slots]

    def update(self, frame: int, poses: dict, boxes: dict | None = None) -> dict:
        """One frame as dicts: poses {track_id: keypoints (17, 3)}, boxes {track_id: xyxy} -> {track_id: p}.

        With only the box group, poses may be empty and the tracks are those of ``boxes``.
        """
        ids = list(poses) if poses or not boxes else list(boxes)
        kp = np.asarray([poses[i] for i in ids], np.float32).reshape(-1, 17, 3) if poses else None
        try:
            bx = None if boxes is None else np.asarray([boxes[i] for i in ids], np.float32).reshape(-1, 4)
        except KeyError as err:
            raise KeyError(f"frame {frame}: track {err} has a pose but no box") from None
        p = self.update_arrays(frame, np.asarray(ids) if ids else np.zeros(0, np.int64), kp, bx)
        return dict(zip(ids, p.tolist()))

    @staticmethod
    def _clean(keypoints) -> bool:
        from pedstate.online import kernels

        return kernels.clean(keypoints, MAX_COORD)

    def _check(self, frame, ids, keypoints, boxes):
        n = len(ids)
        if self.frame is not None and frame <= self.frame:
            raise ValueError(f"frame {frame} after frame {self.frame}: frames must increase")
        if self.needs_pose:
            if keypoints is None:
                raise ValueError(f"frame {frame}: groups {self.groups} need keypoints")
            keypoints = np.ascontiguousarray(keypoints, np.float32)  # no copy for the usual C float32 array
            if keypoints.shape != (n, 17, 3):
                raise ValueError(f"frame {frame}: keypoints must be (N, 17, 3) for N={n} ids, got {keypoints.shape}")
            if self._graph:  # the graph only compares confidences with the threshold: finite and in range will do
                if not np.abs(keypoints).max(initial=0.0) <= MAX_COORD:  # NaN fails the comparison
                    keypoints = guard_keypoints(keypoints)
            elif not (self.stream.jit and self._clean(keypoints)):  # compiled: no temporaries
                keypoints = guard_keypoints(keypoints)
        if self.needs_box:
            if boxes is None:
                raise ValueError(f"frame {frame}: the box group needs boxes")
            boxes = np.asarray(boxes, np.float32)
            if boxes.shape != (n, 4):
                raise ValueError(f"frame {frame}: boxes must be (N, 4) for N={n} ids, got {boxes.shape}")
            if n and not np.abs(boxes).max() <= MAX_COORD:  # NaN fails the comparison too
                bad = ids[~(np.abs(boxes) <= MAX_COORD).all(axis=1)]
                raise ValueError(f"frame {frame}: non-finite or out-of-range boxes for tracks {bad.tolist()}")
        return keypoints, boxes


def export_file(path: Path, name, key: str) -> Path:
    """The file ``name`` that an export's .json names, beside it: a plain file name in the export's
    folder, never a path out of it (``../x.npz``, ``/etc/x``, a link that leads elsewhere).

    >>> export_file(Path("/models/model.onnx"), "model.npz", "numpy_weights")
    PosixPath('/models/model.npz')
    >>> export_file(Path("/models/model.onnx"), "../other/model.npz", "numpy_weights")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pedstate.errors.InputError: /models/model.json: numpy_weights: '../other/model.npz' is not a file name in ...
    """
    folder = path.parent
    plain = isinstance(name, str) and name not in ("", ".", "..") and Path(name).name == name and "\\" not in name
    if not plain or (folder / name).resolve().parent != folder.resolve():
        raise InputError(path.with_suffix(".json"), key, f"{name!r} is not a file name in the export's folder "
                         f"{folder}", f"export again: python -m pedstate.export ckpt_path=... output={path}")
    return folder / name


def check_export_files(path: Path, meta: dict) -> None:
    """The .onnx and .npz beside an export's .json are the ones it was written with (their
    hashes), and the weights are finite: a half-replaced or damaged export is refused."""
    for name, digest in meta.get("sha256", {}).items():
        file = export_file(path, name, "sha256")
        if not file.is_file() or hashlib.sha256(file.read_bytes()).hexdigest() != digest:
            raise InputError(file, "export", f"does not belong to {path.with_suffix('.json').name} (missing, "
                             "replaced or damaged)", "export again: python -m pedstate.export ckpt_path=... "
                             f"output={path}")
    npz = export_file(path, meta.get("numpy_weights", path.with_suffix(".npz").name), "numpy_weights")
    if npz.is_file():
        with np.load(npz, allow_pickle=False) as z:
            bad = [k for k in z.files if z[k].dtype.kind == "f" and not np.isfinite(z[k]).all()]
        if bad:
            raise InputError(npz, f"weights {bad[:3]}", "non-finite values (NaN or infinite)",
                             "export a checkpoint of a healthy run")
