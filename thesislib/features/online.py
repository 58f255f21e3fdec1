"""Phase-folded window features for online terrain classification (beyond the thesis).

Under the thesis's protocol every run starts the CPG in the same state, so a raw window of 40
steps (Fig 4.14) always sees the gait at the same phase. A walking robot does not, but its
controller knows the phase of its own CPG. The features here use it:

- the phase of a tick is ``atan2(o2, o1)`` of the CPG outputs behind its command
  (:func:`cpg_phase`), binned into ``n_bins`` equal sectors (:func:`phase_bins`);
- a window's features are, per channel, the mean of its values in each phase bin (a stride
  profile averaged over the strides in the window; an empty bin takes the window's mean), then
  the window's mean and standard deviation: ``n_channels * (n_bins + 2)`` values, channel
  after channel (:func:`window_features`, :func:`feature_labels`).

:class:`OnlineFeatures` keeps running sums over the most recent ``window`` ticks and gives the
same vector as :func:`window_features` at every tick for O(channels) work per tick (no
recomputation over the window): what a robot would run at 10 Hz.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..checks import check_count

__all__ = [
    "N_PHASE_BINS",
    "check_phase",
    "cpg_phase",
    "phase_bins",
    "window_features",
    "fold_window",
    "feature_labels",
    "sliding_features",
    "OnlineFeatures",
]

#: Phase bins per CPG period (measured: 8 bins gave 0.86 against 0.79 for phase-free window
#: statistics with a random forest on 40-step realistic windows; notebook 11).
N_PHASE_BINS = 8
#: A phase is radians in [-pi, pi] (``atan2``); one beyond it by more than this (float32
#: rounding is 1e-7) is refused: degrees, or not a CPG phase.
_PHASE_SLACK = 1e-6
_PHASE_MAX = math.pi + _PHASE_SLACK


def check_phase(phase, name: str = "phase") -> np.ndarray:
    """``phase`` as a float array of finite CPG phases in radians, ``[-pi, pi]``
    (:func:`cpg_phase`), else a ``ValueError`` naming ``name`` (NaN, inf, strings, None and
    phases beyond pi, e.g. degrees, are refused)."""
    bad = phase is None or isinstance(phase, str | bytes)
    try:
        p = np.asarray(phase, dtype=float) if not bad else None
    except (TypeError, ValueError):
        p = None
    if p is None:
        raise ValueError(
            f"{name} must be CPG phases in radians in [-pi, pi] (atan2(o2, o1)), got "
            f"{type(phase).__name__} {phase!r:.80}"
        )
    if not np.isfinite(p).all():
        raise ValueError(f"{name} must be finite (radians in [-pi, pi]), got NaN or inf entries")
    if p.size and float(np.abs(p).max()) > _PHASE_MAX:
        raise ValueError(
            f"{name} must lie in [-pi, pi] (radians, atan2(o2, o1) of the CPG outputs), got "
            f"{float(p.flat[np.abs(p).argmax()]):g}: degrees?"
        )
    return p


def cpg_phase(cpg: np.ndarray) -> np.ndarray:
    """Phase ``atan2(o2, o1)`` (rad, in [-pi, pi]) of CPG outputs ``(..., 2)`` -> ``(...)``."""
    cpg = np.asarray(cpg, dtype=float)
    if cpg.shape[-1:] != (2,):
        raise ValueError(f"cpg outputs must have a last axis of 2 (o1, o2), got {cpg.shape}")
    return np.arctan2(cpg[..., 1], cpg[..., 0])


def phase_bins(phase: np.ndarray, n_bins: int = N_PHASE_BINS) -> np.ndarray:
    """Bin index in ``[0, n_bins)`` of each phase (rad)."""
    n_bins = _check_bins(n_bins)
    phase = check_phase(phase)
    b = np.floor((phase + np.pi) / (2 * np.pi) * n_bins).astype(int)
    return np.mod(b, n_bins)


def _check_bins(n_bins) -> int:
    return check_count(n_bins, "n_bins", hint="phase bins per CPG period")


def window_features(values, phase, n_bins: int = N_PHASE_BINS) -> np.ndarray:
    """Phase-folded features of windows.

    Parameters
    ----------
    values : ndarray, shape (n, window, n_channels) or (window, n_channels)
        The channels of each window (e.g. the 24 sensors of Table 4.1).
    phase : ndarray, shape (n, window) or (window,)
        CPG phase of each tick (rad, :func:`cpg_phase`).
    n_bins : int

    Returns
    -------
    ndarray, shape (n, n_channels * (n_bins + 2)) or (n_channels * (n_bins + 2),)
        Per channel: ``n_bins`` phase-bin means, the window mean, the window std.
    """
    v = _values(values)
    single = v.ndim == 2
    if single:
        v = v[None]
    p = check_phase(phase)
    if p.ndim == 1 and single:
        p = p[None]
    if v.ndim != 3 or p.shape != v.shape[:2]:
        raise ValueError(
            f"values must be (n, window, channels) and phase (n, window); got {v.shape} "
            f"and {np.shape(phase)}"
        )
    if not np.isfinite(v).all():
        raise ValueError("values contain NaN or infinite entries")
    n_bins = _check_bins(n_bins)
    b = phase_bins(p, n_bins)  # (n, w)
    onehot = (b[..., None] == np.arange(n_bins)).astype(float)  # (n, w, k)
    counts = onehot.sum(axis=1)  # (n, k)
    sums = np.einsum("nwk,nwc->nck", onehot, v)  # (n, c, k)
    mean = v.mean(axis=1)  # (n, c)
    std = v.std(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        binned = np.where(counts[:, None, :] > 0, sums / counts[:, None, :], mean[:, :, None])
    out = np.concatenate([binned, mean[:, :, None], std[:, :, None]], axis=2)
    out = out.reshape(len(v), -1)
    return out[0] if single else out


def fold_window(values: np.ndarray, phase: np.ndarray, n_bins: int = N_PHASE_BINS) -> np.ndarray:
    """:func:`window_features` of one window, lean (for a robot's tick: a matrix product in
    place of the batched sums; equal to it within rounding).

    ``values`` (window, n_channels) float64 and ``phase`` (window,) radians in [-pi, pi], both
    already checked (finite); returns (n_channels * (n_bins + 2),).
    """
    w, c = values.shape
    b = np.floor((phase + np.pi) * (n_bins / (2 * np.pi))).astype(np.intp) % n_bins
    onehot = np.zeros((n_bins, w))
    onehot[b, np.arange(w)] = 1.0
    counts = onehot.sum(axis=1)  # (k,)
    sums = onehot @ values  # (k, c)
    mean = values.sum(axis=0) * (1.0 / w)
    out = np.empty((c, n_bins + 2))
    if (counts > 0).all():
        out[:, :n_bins] = (sums / counts[:, None]).T
    else:
        out[:, :n_bins] = np.where(counts[:, None] > 0, sums / np.maximum(counts, 1)[:, None],
                                   mean[None, :]).T  # fmt: skip
    out[:, n_bins] = mean
    var = (values * values).sum(axis=0) * (1.0 / w) - mean * mean
    out[:, n_bins + 1] = np.sqrt(np.maximum(var, 0.0))
    return out.reshape(-1)


def feature_labels(channels: Sequence[str], n_bins: int = N_PHASE_BINS) -> list[str]:
    """Names of :func:`window_features`' columns: ``"ATRf@phase3"``, ``"ATRf:mean"``, ..."""
    n_bins = _check_bins(n_bins)
    if isinstance(channels, str) or not hasattr(channels, "__iter__"):
        raise ValueError(f"channels must be a sequence of channel names, got {channels!r}")
    out = []
    for c in channels:
        out += [f"{c}@phase{k}" for k in range(n_bins)] + [f"{c}:mean", f"{c}:std"]
    return out


def sliding_features(values, phase, window: int, n_bins: int = N_PHASE_BINS) -> np.ndarray:
    """Features of the window ending at every tick of one walk.

    ``values`` (n_ticks, channels), ``phase`` (n_ticks,). Returns (n_ticks, n_features); rows
    before the first full window (ticks ``< window - 1``) are NaN.
    """
    v = _values(values)
    p = check_phase(phase)
    window = check_count(window, "window", hint="ticks per window")
    if v.ndim != 2 or p.shape != v.shape[:1]:
        raise ValueError(
            f"values must be (ticks, channels), phase (ticks,); got {v.shape} and {p.shape}"
        )
    n, c = v.shape
    out = np.full((n, c * (_check_bins(n_bins) + 2)), np.nan)
    if n >= window:
        idx = np.arange(window)[None, :] + np.arange(n - window + 1)[:, None]
        out[window - 1 :] = window_features(v[idx], p[idx], n_bins)
    return out


def _values(values) -> np.ndarray:
    try:
        return np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(
            f"values must be an array of numbers (ticks, channels), got {values!r:.80}"
        ) from None


class OnlineFeatures:
    """:func:`window_features` of the most recent ``window`` ticks, updated once per tick.

    Keeps a ring buffer of the window and running per-bin sums, so an update costs O(channels).
    :meth:`update` returns the feature vector (None until the window is full).

    Parameters
    ----------
    n_channels : int
    window : int
        Ticks per window (thesis: 40).
    n_bins : int
    """

    def __init__(self, n_channels: int, window: int = 40, n_bins: int = N_PHASE_BINS):
        self.n_channels = check_count(n_channels, "n_channels")
        self.window = check_count(window, "window", hint="ticks per window")
        self.n_bins = _check_bins(n_bins)
        self.reset()

    def reset(self) -> None:
        """Forget every tick."""
        c, k = self.n_channels, self.n_bins
        self._buf = np.zeros((self.window, c))
        self._bins = np.zeros(self.window, dtype=np.intp)
        # running statistics, one column each: the k bin sums, the total, the sum of squares
        self._stats = np.zeros((c, k + 2))
        self._counts = np.zeros(k)
        self._cl = [0] * k  # the same counts as Python ints (cheap tests per tick)
        self._empty = k  # bins without a tick in the window
        self._n = 0
        self._pos = 0
        self._out = np.empty((c, k + 2))
        self._scale = 2 * np.pi / k

    def update(self, values, phase: float) -> np.ndarray | None:
        """Add one tick (``values`` (n_channels,), CPG ``phase`` in rad, [-pi, pi]); the
        features of the last ``window`` ticks, shape (n_channels * (n_bins + 2),), or None
        before it is full. A bad tick (wrong width, NaN, a phase beyond pi) raises
        ``ValueError`` and changes nothing."""
        try:
            v = np.asarray(values, dtype=float)
        except (TypeError, ValueError):
            v = None
        if v is None or v.shape != (self.n_channels,) or not math.isfinite(v.sum()):
            shape = "not numbers" if v is None else f"shape {v.shape}"
            raise ValueError(
                f"a tick needs {self.n_channels} finite values (one per channel), got "
                + shape
                + ("" if v is None or v.shape != (self.n_channels,) else " with NaN/inf")
            )
        ph = phase if type(phase) is float else _scalar_phase(phase)
        if not -_PHASE_MAX <= ph <= _PHASE_MAX:  # NaN fails too
            check_phase(ph)
        k = self.n_bins
        b = int((ph + np.pi) / self._scale) % k
        pos = self._pos
        st = self._stats
        if self._n >= self.window:  # drop the oldest tick
            old = self._buf[pos]
            ob = self._bins[pos]
            st[:, ob] -= old
            st[:, k] -= old
            st[:, k + 1] -= old * old
            self._counts[ob] -= 1
            self._cl[ob] -= 1
            self._empty += self._cl[ob] == 0
        else:
            self._n += 1
        self._buf[pos] = v
        self._bins[pos] = b
        st[:, b] += v
        st[:, k] += v
        st[:, k + 1] += v * v
        self._counts[b] += 1
        self._cl[b] += 1
        self._empty -= self._cl[b] == 1
        self._pos = (pos + 1) % self.window
        if self._n < self.window:
            return None
        out = self._out
        mean = st[:, k] * (1.0 / self.window)
        cnt = self._counts
        if self._empty:
            empty = cnt <= 0
            np.divide(st[:, :k], cnt, out=out[:, :k], where=~empty)
            out[:, :k][:, empty] = mean[:, None]
        else:
            np.divide(st[:, :k], cnt, out=out[:, :k])
        out[:, k] = mean
        var = st[:, k + 1] * (1.0 / self.window) - mean * mean
        np.sqrt(np.maximum(var, 0.0, out=var), out=out[:, k + 1])
        return out.reshape(-1).copy()


def _scalar_phase(phase) -> float:
    if isinstance(phase, str | bytes | bool | np.bool_) or phase is None:
        raise ValueError(f"phase must be one number (radians in [-pi, pi]), got {phase!r}")
    try:
        return float(phase)
    except (TypeError, ValueError):
        raise ValueError(
            f"phase must be one number (radians in [-pi, pi]), got {phase!r:.80}"
        ) from None
