"""Per-leg, per-stride evidence for online terrain classification (beyond the thesis).

A window of all 24 sensors folded by the CPG phase (:mod:`thesislib.features.online`) averages
stance and swing together, and mixes the legs that stand on an old patch with those that
already stand on a new one. A robot knows each leg's phase and contact, so it can describe
every step of every leg on its own (Best et al. 2013 did this for a hexapod: features per step
cycle). Here:

- a leg's phase is the CPG phase (``atan2(o2, o1)``, which *decreases* over time) shifted by
  pi for the tripod ``LF, RM, LH`` (:data:`~thesislib.robot.cpg.TRIPOD_SIGN`,
  :func:`leg_phase`);
- a **stride** of a leg runs from one mid-swing to the next: it starts where the leg's phase
  passes :data:`STRIDE_PHASE` (the foot is then highest above the ground), so one stride holds
  the second half of a swing, one whole stance and the first half of the next swing
  (:func:`stride_progress`, :func:`stride_bounds`);
- per stride and leg, from that leg's TC, CTr and FTi angles and its foot contact
  (:data:`LEG_CHANNELS`), :func:`stride_features` computes :data:`N_STRIDE_FEATURES` values
  (:func:`stride_feature_labels`): the four channels' profile over the stride (means in
  :data:`N_STRIDE_BINS` bins of progress), their mean and std, the stance duration and duty
  factor, the progress and the three angles at touchdown and at liftoff, the FTi deflection
  under load (stance minus swing), the contact depth at mid-stance and over the stance, and the
  swing's clearance (how far the CTr joint lowers the leg from mid-swing to touchdown);
- :func:`walk_strides` cuts every complete stride of every leg out of a walk;
  :class:`StrideTracker` does the same tick by tick (what a robot runs at 10 Hz) and gives the
  same features byte for byte.

Bad input is refused with a ``ValueError`` naming it: a leg index outside 0-5, a walk or window
shorter than one stride, NaN values, phases beyond pi.
"""

from __future__ import annotations

import math

import numpy as np

from ..checks import check_count
from ..robot.cpg import TABLE_4_2, TRIPOD_SIGN, cpg_period
from ..robot.sensors import N_ANGLES, SENSOR_NAMES
from .online import check_phase

__all__ = [
    "N_LEGS",
    "LEG_CHANNELS",
    "STRIDE_PHASE",
    "CONTACT_THRESHOLD",
    "N_STRIDE_BINS",
    "N_STRIDE_FEATURES",
    "STRIDE_TICKS",
    "MIN_STRIDE_TICKS",
    "check_leg",
    "leg_phase",
    "stride_progress",
    "stride_bounds",
    "stride_features",
    "stride_feature_labels",
    "walk_strides",
    "StrideTracker",
]

N_LEGS = 6
#: Columns of Table 4.1's 24 sensors per leg (rows in LEGS order Rf, Rm, Rh, Lf, Lm, Lh): the
#: leg's TC, CTr and FTi angles and its foot contact.
LEG_CHANNELS = np.array([[leg, 6 + leg, 12 + leg, N_ANGLES + leg] for leg in range(N_LEGS)])
LEG_CHANNELS.setflags(write=False)
#: Leg phase (rad) at which a stride starts: mid-swing. Measured on realistic runs: a foot is off
#: the ground from leg phase about -0.5 to 2.1 rad (the contact's minimum lies at pi / 4).
STRIDE_PHASE = math.pi / 4
#: A foot stands on the ground while its contact sensor reads more than this (lpzrobots' units,
#: 0-1: a penetration of a few millimetres saturates it; soft terrains read 0.4-0.7 in stance).
CONTACT_THRESHOLD = 0.3
#: Bins of stride progress for the channels' profile.
N_STRIDE_BINS = 8
#: Ticks of the default tripod's stride (Table 4.2's CPG: about 26.5 ticks at 10 Hz).
STRIDE_TICKS = cpg_period(TABLE_4_2)
#: A stride needs at least this many ticks (three quarters of the default stride): shorter
#: pieces (a walk's first and last, a phase that jumps) are not strides.
MIN_STRIDE_TICKS = int(math.ceil(0.75 * STRIDE_TICKS))
_TICK = 0.1  # s at 10 Hz
_TWO_PI = 2 * math.pi
_PHASE_LIMIT = math.pi + 1e-6  # as check_phase
_LABELS_PER_CHANNEL = ("TC", "CTr", "FTi", "foot")
N_STRIDE_FEATURES = 4 * N_STRIDE_BINS + 8 + 2 + 2 * 4 + 1 + 2 + 1


def check_leg(leg, name: str = "leg") -> np.ndarray:
    """``leg`` as an int array of leg indices in 0-5 (LEGS order Rf, Rm, Rh, Lf, Lm, Lh), else a
    ``ValueError`` naming ``name`` and the value."""
    try:
        a = np.asarray(leg)
    except (TypeError, ValueError):
        a = np.array(["?"])
    if a.dtype.kind not in "iu" or (a.size and (a.min() < 0 or a.max() >= N_LEGS)):
        bad = a.flat[0] if a.dtype.kind not in "iu" or not a.size else a[(a < 0) | (a >= 6)][0]
        raise ValueError(
            f"{name} must be leg indices 0-5 (Rf, Rm, Rh, Lf, Lm, Lh), got {bad!r}"
            + (f" (dtype {a.dtype})" if a.dtype.kind not in "iu" else "")
        )
    return a.astype(int)


def leg_phase(phase, leg) -> np.ndarray:
    """The phase (rad, [-pi, pi)) of leg ``leg`` (0-5): the CPG phase, shifted by pi for the
    tripod whose :data:`~thesislib.robot.cpg.TRIPOD_SIGN` is -1."""
    p = check_phase(phase)
    leg = check_leg(leg)
    shift = np.where(TRIPOD_SIGN[leg] > 0, 0.0, np.pi)
    return np.mod(p + shift + np.pi, 2 * np.pi) - np.pi


def stride_progress(phase, leg) -> np.ndarray:
    """How far each tick lies into its stride, in [0, 1) (0 at mid-swing,
    :data:`STRIDE_PHASE`; the CPG phase decreases as the gait moves on)."""
    lp = leg_phase(phase, leg)
    return np.mod(STRIDE_PHASE - lp, 2 * np.pi) / (2 * np.pi)


def stride_bounds(progress) -> np.ndarray:
    """``(start, end)`` tick pairs (k, 2) of the complete strides in a walk's ``progress``
    (n_ticks,) (:func:`stride_progress`): ``start`` is the first tick of a stride, ``end`` the
    first of the next (a stride is ``[start, end)``), at least :data:`MIN_STRIDE_TICKS` long."""
    q = np.asarray(progress, dtype=float)
    starts = np.flatnonzero(q[1:] < q[:-1] - 0.5) + 1
    pairs = np.stack([starts[:-1], starts[1:]], axis=1) if len(starts) > 1 else np.zeros((0, 2))
    pairs = pairs.astype(int)
    return pairs[(pairs[:, 1] - pairs[:, 0]) >= MIN_STRIDE_TICKS]


def stride_features(x, progress) -> np.ndarray:
    """Features of one stride of one or more legs.

    Parameters
    ----------
    x : ndarray, shape (m, n_legs, 4) or (m, 4)
        Per tick of the stride and leg: TC, CTr, FTi angle and foot contact (Table 4.1 units,
        :data:`LEG_CHANNELS`); ``m`` >= :data:`MIN_STRIDE_TICKS`.
    progress : ndarray, shape (m,)
        Stride progress of each tick (:func:`stride_progress`, in [0, 1)).

    Returns
    -------
    ndarray, shape (n_legs, N_STRIDE_FEATURES) or (N_STRIDE_FEATURES,)
        In the order of :func:`stride_feature_labels`.
    """
    x = np.asarray(x, dtype=float)
    single = x.ndim == 2
    if single:
        x = x[:, None, :]
    q = np.asarray(progress, dtype=float)
    if x.ndim != 3 or x.shape[2] != 4 or q.shape != x.shape[:1]:
        raise ValueError(
            f"a stride needs x (ticks, legs, 4) and progress (ticks,), got {x.shape} and {q.shape}"
        )
    m, n_legs = x.shape[0], x.shape[1]
    if m < MIN_STRIDE_TICKS:
        raise ValueError(
            f"a stride needs at least {MIN_STRIDE_TICKS} ticks (3/4 of the gait's "
            f"{STRIDE_TICKS:.1f}-tick stride), got a window of {m}"
        )
    total = x.sum(axis=0)  # (L, 4)
    if not math.isfinite(total.sum()):
        raise ValueError("stride values contain NaN or infinite entries")
    k = N_STRIDE_BINS
    out = np.empty((n_legs, N_STRIDE_FEATURES))
    mean = total * (1.0 / m)
    b = np.minimum((q * k).astype(np.intp), k - 1)
    first = np.flatnonzero(np.diff(b, prepend=-1))  # progress grows within a stride
    prof = out[:, : 4 * k].reshape(n_legs, 4, k)
    if len(first) == k and (b[first] == np.arange(k)).all():
        counts = np.diff(np.append(first, m))
        sums = np.add.reduceat(x, first, axis=0)  # (k, L, 4)
        prof[...] = (sums / counts[:, None, None]).transpose(1, 2, 0)
    else:  # a bin without a tick (a short or uneven stride): it takes the stride's mean
        onehot = (b[:, None] == np.arange(k)).astype(float)
        counts = onehot.sum(axis=0)
        sums = np.einsum("mk,mlc->lck", onehot, x)
        prof[...] = np.where(counts > 0, sums / np.maximum(counts, 1), mean[:, :, None])
    i = 4 * k
    out[:, i : i + 4] = mean
    var = (x * x).sum(axis=0) * (1.0 / m) - mean * mean
    out[:, i + 4 : i + 8] = np.sqrt(np.maximum(var, 0.0))
    i += 8
    foot = x[:, :, 3]
    contact = foot > CONTACT_THRESHOLD  # (m, L)
    n_st = contact.sum(axis=0)  # (L,)
    has = n_st > 0
    i0 = np.where(has, contact.argmax(axis=0), m // 2)
    i1 = np.where(has, m - 1 - contact[::-1].argmax(axis=0), m // 2)
    legs = np.arange(n_legs)
    td = x[i0, legs, :3]
    lo = x[i1, legs, :3]
    if not has.all():  # a leg that never touched the ground: its stride's means
        td[~has] = mean[~has, :3]
        lo[~has] = mean[~has, :3]
    out[:, i] = n_st * _TICK
    out[:, i + 1] = n_st * (1.0 / m)
    out[:, i + 2] = np.where(has, q[i0], 0.5)
    out[:, i + 3 : i + 6] = td
    out[:, i + 6] = np.where(has, q[i1], 0.5)
    out[:, i + 7 : i + 10] = lo
    i += 10
    fti = x[:, :, 2]
    n_sw = m - n_st
    st_fti = (fti * contact).sum(axis=0) / np.maximum(n_st, 1)
    sw_fti = (total[:, 2] - st_fti * n_st) / np.maximum(n_sw, 1)
    out[:, i] = np.where(has & (n_sw > 0), st_fti - sw_fti, 0.0)
    out[:, i + 1] = np.where(has, x[(i0 + i1) // 2, legs, 3], 0.0)
    out[:, i + 2] = (foot * contact).sum(axis=0) / np.maximum(n_st, 1)
    out[:, i + 3] = x[0, :, 1] - td[:, 1]
    return out[0] if single else out


def stride_feature_labels() -> list[str]:
    """Names of :func:`stride_features`' columns."""
    out = [f"{c}@bin{i}" for c in _LABELS_PER_CHANNEL for i in range(N_STRIDE_BINS)]
    out += [f"{c}:mean" for c in _LABELS_PER_CHANNEL] + [f"{c}:std" for c in _LABELS_PER_CHANNEL]
    out += ["stance s", "duty"]
    out += ["touchdown progress", "TC@touchdown", "CTr@touchdown", "FTi@touchdown"]
    out += ["liftoff progress", "TC@liftoff", "CTr@liftoff", "FTi@liftoff"]
    out += ["FTi deflection under load", "contact depth mid-stance", "contact depth stance"]
    out += ["swing clearance (CTr)"]
    assert len(out) == N_STRIDE_FEATURES
    return out


def _check_walk(values, phase) -> tuple[np.ndarray, np.ndarray]:
    try:
        v = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"values must be numbers (ticks, 24), got {values!r:.80}") from None
    if v.ndim != 2 or v.shape[1] != len(SENSOR_NAMES):
        raise ValueError(f"values must be (ticks, {len(SENSOR_NAMES)}), got shape {v.shape}")
    p = check_phase(phase)
    if p.shape != v.shape[:1]:
        raise ValueError(f"phase must be (ticks,) = ({len(v)},), got {p.shape}")
    if len(v) < STRIDE_TICKS:
        raise ValueError(
            f"a window of {len(v)} ticks is shorter than one stride ({STRIDE_TICKS:.1f} ticks "
            "of the tripod's CPG): per-stride features need at least one whole stride"
        )
    if not np.isfinite(v).all():
        raise ValueError("values contain NaN or infinite entries")
    return v, p


def walk_strides(values, phase, first_tick: int = 0):
    """Every complete stride of every leg in one walk, as features.

    Parameters
    ----------
    values : ndarray, shape (n_ticks, 24)
        Table 4.1's sensors (n_ticks >= one stride).
    phase : ndarray, shape (n_ticks,)
        CPG phase of each tick (rad).
    first_tick : int
        Strides that start before this tick are left out (a run's start-up transient).

    Returns
    -------
    features : ndarray, shape (k, N_STRIDE_FEATURES)
    leg : ndarray, shape (k,), int
    bounds : ndarray, shape (k, 2), int
        ``[start, end)`` ticks of each stride; its features are known at tick ``end`` (the
        first tick of the next stride, when :class:`StrideTracker` emits them).

    Rows are ordered by ``end``, then by leg.
    """
    v, p = _check_walk(values, phase)
    first_tick = check_count(first_tick, "first_tick", minimum=0)
    feats, legs, bounds = [], [], []
    for group in (0, 1):  # the two tripods share their phase
        members = np.flatnonzero((TRIPOD_SIGN > 0) == (group == 0))
        q = stride_progress(p, members[0])
        for s, e in stride_bounds(q):
            if s < first_tick:
                continue
            x = v[s:e][:, LEG_CHANNELS[members]]  # (m, 3, 4)
            feats.append(stride_features(x, q[s:e]))
            legs.append(members)
            bounds.append(np.tile([s, e], (len(members), 1)))
    if not feats:
        return np.zeros((0, N_STRIDE_FEATURES)), np.zeros(0, int), np.zeros((0, 2), int)
    F, L, B = np.concatenate(feats), np.concatenate(legs), np.concatenate(bounds)
    order = np.lexsort((L, B[:, 1]))
    return F[order], L[order], B[order]


class StrideTracker:
    """:func:`walk_strides` tick by tick: :meth:`update` adds one tick and returns the strides
    that ended with it (the same features as :func:`walk_strides`, byte for byte).

    Keeps the ticks of the current strides in a ring buffer; the work per tick is a few
    comparisons, and one :func:`stride_features` call for the three legs of a tripod when their
    stride ends (twice per gait period).
    """

    def __init__(self, capacity: int = 4 * int(math.ceil(STRIDE_TICKS))):
        self.capacity = check_count(capacity, "capacity", minimum=2 * MIN_STRIDE_TICKS)
        self._members = [np.flatnonzero(TRIPOD_SIGN > 0), np.flatnonzero(TRIPOD_SIGN < 0)]
        self._cols = [LEG_CHANNELS[m] for m in self._members]
        self._shift = [0.0 if TRIPOD_SIGN[m[0]] > 0 else math.pi for m in self._members]
        self.reset()

    def reset(self) -> None:
        """Forget every tick."""
        self._buf = np.zeros((self.capacity, len(SENSOR_NAMES)))
        self._q = np.zeros((self.capacity, 2))
        self._phase = np.zeros(self.capacity)
        self._t = 0
        self._start = [-1, -1]  # first tick of each tripod's current stride (-1: none yet)
        self._last = [None, None]  # progress of the previous tick

    @property
    def tick(self) -> int:
        """Ticks seen since the last reset."""
        return self._t

    def recent(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """The last ``n`` ticks' values (n, 24) and CPG phases (n,), oldest first (``n`` at most
        the ticks seen and the capacity)."""
        n = check_count(n, "n", maximum=min(self._t, self.capacity), hint="ticks to return")
        idx = np.arange(self._t - n, self._t) % self.capacity
        return self._buf[idx], self._phase[idx]

    def update(self, values, phase: float) -> list[tuple[np.ndarray, np.ndarray, int]]:
        """Add one tick (``values`` (24,), CPG ``phase`` in rad); returns ``[(legs (3,),
        features (3, N_STRIDE_FEATURES), start_tick)]`` for each tripod whose stride ended with
        the previous tick (usually an empty list). A bad tick raises ``ValueError`` and changes
        nothing."""
        try:
            v = np.asarray(values, dtype=float)
        except (TypeError, ValueError):
            v = None
        if v is None or v.shape != (len(SENSOR_NAMES),) or not math.isfinite(v.sum()):
            raise ValueError(
                f"a tick needs {len(SENSOR_NAMES)} finite values (Table 4.1's sensors), got "
                + ("no numbers" if v is None else f"shape {v.shape}")
            )
        ph = float(phase) if isinstance(phase, float) else float(check_phase(phase))
        if not -_PHASE_LIMIT <= ph <= _PHASE_LIMIT:  # NaN fails too
            check_phase(ph)
        t = self._t
        out = []
        # the same operations as stride_progress (Python's float % is numpy's mod)
        q_now = [
            ((STRIDE_PHASE - (((ph + s + math.pi) % _TWO_PI) - math.pi)) % _TWO_PI) / _TWO_PI
            for s in self._shift
        ]
        for g in (0, 1):
            last = self._last[g]
            if last is not None and q_now[g] < last - 0.5:  # a new stride starts at tick t
                s = self._start[g]
                if s >= 0 and t - s >= MIN_STRIDE_TICKS and t - s <= self.capacity:
                    idx = np.arange(s, t) % self.capacity
                    x = self._buf[idx][:, self._cols[g]]
                    out.append((self._members[g], stride_features(x, self._q[idx, g]), s))
                self._start[g] = t
        row = t % self.capacity
        self._buf[row] = v
        self._q[row] = q_now
        self._phase[row] = ph
        self._last = q_now
        self._t = t + 1
        return out
