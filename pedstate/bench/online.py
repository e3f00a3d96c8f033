"""Online estimation speed: backend x pedestrians per step, on ONE thread (torch and BLAS).

Rows per backend (fast = the compiled numba path, when numba is installed; numpy; onnx-net = the
network alone as ONNX, features in NumPy; graph = the frame graph, features and network in one ONNX
graph, what ``pedstate.export`` writes; torch) and N in (1, 16, 256, 4096):
  api      OnlineEstimator.update_arrays: slot lookup + features + network (what a caller pays)
  network  the backend's step alone on ready features (for the graph: one session run on ready
           poses and state rows, the loop of ``examples/run_graph.py`` without its slot lookup;
           ``graph_nodes`` in the JSON: the nodes ONNX Runtime runs after its optimisation)
  network ort-floor  a 3-node graph with the frame graph's inputs and outputs: ONNX Runtime's cost
           per run before any feature, the bound under the graph's rows
and the reference, a torch eager GRUCell network (Linear+BatchNorm+tanh per group, GRUCell,
Linear, softmax) measured in the same run. Targets: one pedestrian through the API at
least 5x faster than the eager reference; 4096 pedestrians at most 1.0 us per pedestrian-step,
with the fraction of the compute floor (FLOPs at 147 GFLOP/s, i.e. 53 kFLOP in 0.36 us); the frame
graph's API within 1.5x of the fast backend's in the same run (per call at 1 pedestrian, per
pedestrian-step at 4096: ratios, as machines here differ by up to 2x from day to day). Times
are medians of wall clock (what targets use) and of this thread's CPU time (``cpu_us_per_ped_step``:
the cost on one core when other processes share it); ``compile_s`` is numba's one-off compile.
"""

from __future__ import annotations

import ctypes
import glob
import os
import time

import numpy as np

from pedstate.online.sample import walking_poses

PEAK_FLOPS = 53e3 / 0.36e-6  # one core's matmul peak as the design notes state it
SIZES = (1, 16, 256, 4096)


def blas_threads(n: int | None = None) -> int | None:
    """NumPy's OpenBLAS thread count, set to n first if given (threadpoolctl is not a dependency)."""
    for lib in glob.glob(os.path.join(os.path.dirname(np.__file__), "..", "numpy.libs", "*openblas*")):
        so = ctypes.CDLL(lib)
        for name in ("scipy_openblas", "openblas"):
            for suffix in ("64_", ""):
                if hasattr(so, f"{name}_set_num_threads{suffix}"):
                    if n is not None:
                        getattr(so, f"{name}_set_num_threads{suffix}")(n)
                    return getattr(so, f"{name}_get_num_threads{suffix}")()
    return None


def timeit(fn, seconds: float) -> tuple[float, float]:
    """Median seconds per call over 5 rounds of about ``seconds`` / 5 each: (wall clock, this thread's CPU).

    On a shared machine the wall clock also counts the time other processes hold the core; the
    CPU time is what the call costs on one core. Targets use the wall clock."""
    fn()
    t0, k = time.perf_counter(), 0
    while time.perf_counter() - t0 < 0.02:
        fn()
        k += 1
    per = max(1, int(seconds / 5 / ((time.perf_counter() - t0) / k)))
    wall, cpu = [], []
    for _ in range(5):
        t, c = time.perf_counter(), time.thread_time()
        for _ in range(per):
            fn()
        cpu.append((time.thread_time() - c) / per)
        wall.append((time.perf_counter() - t) / per)
    return float(np.median(wall)), float(np.median(cpu))


def eager_reference(net):
    """The torch eager GRUCell network with the trained net's weights, (x groups, h) -> (p, h)."""
    import torch

    cell = torch.nn.GRUCell(net.rnn.input_size, net.rnn.hidden_size)
    cell.load_state_dict({k.removesuffix("_l0"): v for k, v in net.rnn.state_dict().items()})
    cell.eval()

    def step(xs, h):
        with torch.inference_mode():
            e = torch.cat([torch.tanh(m.norm(m.linear(x))) for m, x in zip(net.embed.values(), xs)], dim=1)
            h = cell(e, h)
            return torch.softmax(net.head(h), dim=-1)[:, 1], h
    return step


def flops_per_step(net) -> float:
    c = net.config
    emb = sum(c.group_dims.values()) * c.embed_dim
    gates = 3 if c.rnn == "gru" else 4
    rnn = gates * c.hidden_size * (c.embed_dim * len(c.group_dims) + c.hidden_size)
    return 2.0 * (emb + rnn + c.hidden_size * c.num_classes)


# The terminal table's columns (the JSON has every figure: CPU time, calls/s, compile time).
TABLE_COLUMNS = ("case", "us_per_call", "us_per_ped_step", "floor_fraction", "vs_fast")
# What a column means, printed under the table.
TABLE_NOTES = {"floor_fraction": f"the compute floor's share of the time: the network's FLOPs per step at "
                                 f"{PEAK_FLOPS / 1e9:.0f} GFLOP/s (one core's matmul peak) / the time measured; "
                                 "1.0 would be the floor"}


def run(quick: bool = False) -> list[dict]:
    import torch

    before = (torch.get_num_threads(), blas_threads())
    try:
        return measure(quick)
    finally:  # later suites get the threads they had
        torch.set_num_threads(before[0])
        if before[1] is not None:
            blas_threads(before[1])


def measure(quick: bool) -> list[dict]:
    import torch

    from pedstate.features import FeatureConfig, group_dims
    from pedstate.model import MotionStateNet
    from pedstate.online import OnlineEstimator, frame_graph, kernels
    from pedstate.online.fast_net import FastNet
    from pedstate.online.graph_net import GraphNet
    from pedstate.online.numpy_net import NumpyNet
    from pedstate.online.onnx_net import OnnxNet, floor_graph, optimised_nodes, session
    from pedstate.online.step import TorchBackend, fold_weights, to_onnx

    torch.set_num_threads(1)
    blas = blas_threads(1)
    threads = f"torch 1, BLAS {blas if blas is not None else '?'}, ORT 1"
    cfg = FeatureConfig()  # the paper's four pose groups (conf/features/all.yaml)
    torch.manual_seed(0)
    net = MotionStateNet(group_dims(cfg)).eval()
    graph = frame_graph.to_onnx(net, cfg)
    backends = {"numpy": NumpyNet(fold_weights(net), "gru"), "onnx-net": OnnxNet(to_onnx(net)),
                "graph": GraphNet(graph), "torch": TorchBackend(net)}
    nodes = optimised_nodes(graph)  # what ONNX Runtime runs per frame, and its cost without them:
    floor = session(floor_graph(backends["graph"].state_size, backends["graph"].history_size))
    compile_s = {}
    if kernels.AVAILABLE:  # the compiled fast path (numba): first, and its compile time measured
        t = time.perf_counter()
        backends = {"fast": FastNet(fold_weights(net), "gru"), **backends}
        OnlineEstimator(backends["fast"], cfg)  # compiles the feature kernel
        compile_s["fast"] = time.perf_counter() - t
    floor_us = flops_per_step(net) / PEAK_FLOPS * 1e6
    seconds = 0.3 if quick else 1.5
    ref = eager_reference(net)
    rows, eager_us = [], {}
    for n in SIZES:
        D, S = sum(net.config.group_dims.values()), 64
        x = np.random.default_rng(0).normal(size=(n, D)).astype(np.float32)
        h = np.zeros((n, S), np.float32)
        xs, ht = torch.split(torch.from_numpy(x), list(net.config.group_dims.values()), dim=1), torch.from_numpy(h)
        t = timeit(lambda: ref(xs, ht), seconds)
        eager_us[n] = t[0] * 1e6
        rows.append(row("network", "torch eager GRUCell (reference)", n, t, floor_us, threads))
        kp, boxes = walking_poses(n, 64)
        ids = np.arange(n) * 7 + 3
        api_us = {}
        for name, b in backends.items():
            if name == "graph":
                hist = np.zeros((n, b.history_size))
                feed = {"keypoints": kp[0], "state": h, "history": hist}
                t = timeit(lambda: floor.run(None, feed), seconds)
                rows.append(row("network", "ort-floor (3 nodes, the graph's inputs and outputs)", n, t, floor_us,
                                threads))
                t = timeit(lambda: b.run(kp[0], boxes[0], None, h, hist, 1920.0), seconds)
                rows.append(row("network", name, n, t, floor_us, threads) | {"graph_nodes": nodes})
            else:
                t = timeit(lambda: b.step(x, h), seconds)
                rows.append(row("network", name, n, t, floor_us, threads))
            est = OnlineEstimator(b, cfg, capacity=n)
            clock = iter(range(10**9))

            def call():
                f = next(clock)
                est.update_arrays(f, ids, kp[f % 64], boxes[f % 64])
            r = row("api", name, n, timeit(call, seconds), floor_us, threads)
            if name in compile_s:
                r["compile_s"] = compile_s[name]
            api_us[name] = r
            rows.append(r | target(name, n, r, eager_us[1]) | graph_target(name, n, r, api_us.get("fast")))
    return rows


def graph_target(backend: str, n: int, r: dict, fast: dict | None) -> dict:
    """The frame graph's target: within 1.5x of the fast backend's API row of the same run
    (``fast`` measured first, so it is there when the graph's row comes).

    >>> graph_target("graph", 1, {"us_per_call": 30.0, "us_per_ped_step": 30.0}, {"us_per_call": 25.0})
    {'vs_fast': 1.2, 'target': '<= 1.5x fast', 'met': True}
    >>> graph_target("graph", 16, {"us_per_call": 90.0, "us_per_ped_step": 5.6}, {"us_per_call": 40.0})
    {'vs_fast': 2.25}
    """
    if backend != "graph" or fast is None:
        return {}
    ratio = round(r["us_per_call"] / fast["us_per_call"], 2)
    return {"vs_fast": ratio, **({"target": "<= 1.5x fast", "met": ratio <= 1.5} if n in (1, 4096) else {})}


def target(backend: str, n: int, r: dict, eager_us: float) -> dict:
    """The target of an API row, if it has one: they are the fast backend's (the others are
    measured beside it, for comparison).

    >>> target("fast", 1, {"us_per_call": 20.0}, 130.0)
    {'target': '<= eager/5 = 26.0 us', 'met': True}
    >>> target("fast", 4096, {"us_per_ped_step": 1.2}, 130.0), target("numpy", 4096, {"us_per_ped_step": 2.0}, 130.0)
    ({'target': '<= 1.0 us/ped-step', 'met': False}, {})
    """
    if backend != "fast":
        return {}
    if n == 1:
        return {"target": f"<= eager/5 = {eager_us / 5:.1f} us", "met": r["us_per_call"] <= eager_us / 5}
    if n == 4096:
        return {"target": "<= 1.0 us/ped-step", "met": r["us_per_ped_step"] <= 1.0}
    return {}


def row(kind: str, backend: str, n: int, t: tuple[float, float], floor_us: float, threads: str) -> dict:
    us, cpu_us = t[0] * 1e6, t[1] * 1e6
    return {"case": f"{kind} {backend} N={n}", "us_per_call": us, "us_per_ped_step": us / n,
            "cpu_us_per_ped_step": cpu_us / n, "calls_per_s": 1e6 / us, "ped_steps_per_s": 1e6 * n / us,
            "floor_fraction": floor_us * n / us, "threads": threads}
