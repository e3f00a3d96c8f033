"""Smooth random time series, the building blocks of natural-looking motion.

Why these shapes:
- Voluntary movements between postures follow minimum-jerk trajectories (Flash & Hogan 1985,
  J. Neurosci. 5:1688), so posture changes (a head turn, a weight shift, raising an arm) are
  written as sums of quintic min-jerk steps.
- Quiet-standing sway is a low-frequency process with almost all power below ~1 Hz (Collins &
  De Luca 1993, Exp. Brain Res. 95:308; Winter 1995, Gait & Posture 3:193), written as a sum of
  a few random low-frequency sinusoids.
Everything is vectorised over frames: one call per signal, no per-frame Python loop.
"""

from __future__ import annotations

import numpy as np


def min_jerk(u: np.ndarray) -> np.ndarray:
    """Minimum-jerk position profile s(u) = 10u^3 - 15u^4 + 6u^5 for u clipped to [0, 1]."""
    u = np.clip(u, 0.0, 1.0)
    return u * u * u * (10.0 + u * (-15.0 + 6.0 * u))


def steps(t: np.ndarray, times, deltas, durations) -> np.ndarray:
    """Sum of min-jerk steps: step i adds deltas[i] over [times[i], times[i] + durations[i]].

    deltas may be (E,) or (E, C); the result is (T,) or (T, C).
    """
    times = np.asarray(times, dtype=float)
    if times.size == 0:
        d = np.asarray(deltas, dtype=float)
        return np.zeros((len(t),) + d.shape[1:])
    u = (t[:, None] - times[None, :]) / np.maximum(np.asarray(durations, float), 1e-6)[None, :]
    s = min_jerk(u)  # (T, E)
    return s @ np.asarray(deltas, dtype=float)


def bumps(t: np.ndarray, times, heights, durations) -> np.ndarray:
    """Sum of smooth up-and-down bumps (sin^2 windows): a foot lifted and set down, a reach."""
    times = np.asarray(times, dtype=float)
    if times.size == 0:
        return np.zeros(len(t))
    u = (t[:, None] - times[None, :]) / np.maximum(np.asarray(durations, float), 1e-6)[None, :]
    w = np.where((u > 0) & (u < 1), np.sin(np.pi * np.clip(u, 0, 1)) ** 2, 0.0)
    return w @ np.asarray(heights, dtype=float)


def lowfreq_noise(rng: np.random.Generator, t: np.ndarray, f_lo: float, f_hi: float,
                  n: int = 6, channels: int = 1) -> np.ndarray:
    """Unit-RMS sum of n sinusoids with random frequencies in [f_lo, f_hi] Hz, shape (T, channels)."""
    f = rng.uniform(f_lo, f_hi, size=(n, channels))
    ph = rng.uniform(0, 2 * np.pi, size=(n, channels))
    amp = rng.uniform(0.5, 1.0, size=(n, channels))
    x = np.einsum("nc,tnc->tc", amp, np.sin(2 * np.pi * f[None] * t[:, None, None] + ph[None]))
    return x / np.sqrt(0.5 * (amp**2).sum(axis=0))[None]


def renewal_events(rng: np.random.Generator, duration: float, mean_gap: float,
                   min_gap: float = 0.5) -> np.ndarray:
    """Event times of a renewal process on [0, duration) with exponential gaps (>= min_gap)."""
    n = int(duration / max(mean_gap, 1e-3) * 2) + 4
    gaps = min_gap + rng.exponential(max(mean_gap - min_gap, 1e-3), size=n)
    times = np.cumsum(gaps) - rng.uniform(0, gaps[0])
    return times[(times >= 0) & (times < duration)]


def ar1(rng: np.random.Generator, shape: tuple, rho: float) -> np.ndarray:
    """Unit-variance AR(1)-like noise along axis 0 (temporally correlated detector error).

    Computed as white noise filtered by the truncated impulse response rho^k, with an FFT
    along time, so it is vectorised over frames and channels alike.
    """
    T = shape[0]
    if rho <= 1e-3 or T < 2:
        return rng.standard_normal(shape)
    K = int(min(T, np.ceil(np.log(1e-3) / np.log(rho)) + 1))
    e = rng.standard_normal((T + K,) + tuple(shape[1:]))  # K frames of burn-in
    h = rho ** np.arange(K)
    h /= np.sqrt((h**2).sum())
    n = 1 << int(np.ceil(np.log2(T + 2 * K)))
    H = np.fft.rfft(h, n).reshape((-1,) + (1,) * (len(shape) - 1))
    y = np.fft.irfft(np.fft.rfft(e, n, axis=0) * H, n, axis=0)
    return y[K : T + K]
