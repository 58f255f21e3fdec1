"""Fusing the legs' terrain likelihoods with what the robot knows of its own geometry.

The legs of AMOS II stand at three places along its body: the front legs 0.15 m ahead of the
middle ones, the hind legs 0.19 m behind them (:data:`ROW_OFFSET`; lpzrobots' amosIIconf.cpp,
field notes). Walking forward at speed ``v``, a front foot stands now where the middle feet
will stand ``0.15 / v`` seconds later, and a hind foot where they stood ``0.19 / v`` seconds
ago. The robot is on a new patch once 4 of its 6 feet are (the front and the middle ones), so
the terrain to decide is the one under the middle legs, and the front legs see it first.

:class:`LegFusionFilter` is a hidden Markov model over the terrain along the middle legs' path,
in steps of ``step_ticks`` ticks (the terrain switches to any other with the *hazard* of
:func:`~.filtering.hazard_per_tick`, from the expected changes per minute, per step). Each
stride of each leg is evidence about the step its middle-row time falls in: the stride's centre
tick plus the leg's lead (front, ``+0.15 / v``), nothing (middle) or its lag (hind,
``-0.19 / v``), its likelihoods raised to the evidence weight ``evidence`` (strides of
neighbouring legs on the same ground are not independent). The belief at tick ``t`` is the
*smoothed* probability of the terrain at ``t``'s step given every stride so far: forward over
all steps with evidence, backward from the latest (the front legs' strides about the next few
seconds). So a boundary is decided when the middle legs reach it, on evidence the front legs
gathered before. ``geometry=False`` gives the baseline that ignores the legs' places: every
stride is evidence about its own centre, and the belief is the filtered one at ``t``.

The work per tick is a few vector operations, a forward pass over the steps a new stride
changed and a backward pass over the steps ahead of ``t`` (cached between strides).
"""

from __future__ import annotations

import math

import numpy as np

from ...checks import check_count, check_number
from ...features.strides import N_LEGS, STRIDE_TICKS, check_leg
from ...sim.course import NOMINAL_SPEED
from .filtering import HAZARD_PER_MIN, TICK, hazard_per_tick

__all__ = [
    "ROW_OFFSET",
    "FUSION_EVIDENCE",
    "FUSION_STEP",
    "leg_lead_ticks",
    "LegFusionFilter",
]

#: Each leg's place along the body relative to the middle legs (m, forward positive; LEGS
#: order Rf, Rm, Rh, Lf, Lm, Lh): middle to front 0.15 m, hind to middle 0.19 m
#: (lpzrobots' amosIIconf.cpp, field notes).
ROW_OFFSET = np.array([0.15, 0.0, -0.19, 0.15, 0.0, -0.19])
ROW_OFFSET.setflags(write=False)
#: Default evidence weight of one stride's likelihoods (chosen among 0.3, 0.5, 0.7 and 1 on 8
#: tuning courses of outdoor strips, seeds 70,000-70,007, that no table or bench walks: 1 detects
#: fastest, 1.6 s median, at 1.8 false switches per minute; 0.5: 2.8 s at 0.56; notebook 11's
#: fusion table shows the same trade-off on its own courses).
FUSION_EVIDENCE = 0.5
#: Default step of the filter's path, in ticks (0.5 s).
FUSION_STEP = 5
_LONGEST_STRIDE = 1.5 * STRIDE_TICKS  # ticks: no future stride started longer ago than this


def leg_lead_ticks(speed: float = NOMINAL_SPEED, tick: float = TICK) -> np.ndarray:
    """How many ticks each leg's foot stands ahead of the middle legs' (6,): ``ROW_OFFSET /
    speed / tick`` (front legs positive, hind legs negative)."""
    speed = check_number(speed, "speed", above=0.0, hint="the robot's forward speed in m/s")
    tick = check_number(tick, "tick", above=0.0, hint="seconds per tick")
    return ROW_OFFSET / speed / tick


class LegFusionFilter:
    """An HMM over the terrain under the middle legs, fed by every leg's strides (module
    docstring).

    Parameters
    ----------
    n_classes : int
    per_minute : float
        Expected terrain changes per minute (the hazard).
    evidence : float
        Exponent on each stride's likelihoods, in (0, 1].
    speed : float
        Forward speed (m/s) that turns the legs' places into leads and lags in time.
    step_ticks : int
        Ticks per step of the path.
    geometry : bool
        Use the legs' places (default); False: every stride about its own centre, the filtered
        belief (the baseline).
    floor : float
        Likelihood shares below it count as it.
    """

    def __init__(
        self,
        n_classes: int = 14,
        per_minute: float = HAZARD_PER_MIN,
        evidence: float = FUSION_EVIDENCE,
        speed: float = NOMINAL_SPEED,
        step_ticks: int = FUSION_STEP,
        geometry: bool = True,
        floor: float = 1e-3,
    ):
        self.n_classes = check_count(n_classes, "n_classes", minimum=2)
        self.step_ticks = check_count(step_ticks, "step_ticks", hint="ticks per step")
        self.per_minute = check_number(per_minute, "per_minute", above=0.0)
        self.hazard = hazard_per_tick(per_minute, TICK * self.step_ticks)
        self.evidence = check_number(evidence, "evidence", maximum=1.0, above=0.0)
        self.floor = check_number(floor, "floor", maximum=1.0, above=0.0)
        if not isinstance(geometry, bool):
            raise ValueError(f"geometry must be True or False, got {geometry!r}")
        self.geometry = geometry
        self.speed = check_number(speed, "speed", above=0.0, hint="m/s")
        self.lead = leg_lead_ticks(speed) if geometry else np.zeros(N_LEGS)
        n, h = self.n_classes, self.hazard
        self._stay = 1.0 - h - h / (n - 1)
        self._move = h / (n - 1)
        self.reset()

    def reset(self) -> None:
        """Forget every stride."""
        self._E: dict[int, np.ndarray] = {}  # step -> summed weighted log likelihoods
        self._L: dict[int, np.ndarray] = {}  # step -> exp(E - max E), made when first needed
        self._alpha: dict[int, np.ndarray] = {}  # step -> filtered belief (evidence <= step)
        self._base_k: int | None = None  # every step <= it is final; its belief is _base
        self._base = np.full(self.n_classes, 1.0 / self.n_classes)
        self._dirty: int | None = None  # first step whose filtered belief is out of date
        self._top_e: int | None = None  # the latest step with evidence
        self._top_a: int | None = None  # the latest step with a filtered belief
        self._last_k = None
        self._cached = None  # (t_step, belief)

    def _step(self, tick: float) -> int:
        return int(math.floor(tick / self.step_ticks))

    def add_strides(self, tick: int, likelihoods, legs, start) -> None:
        """Strides of ``legs`` that ended with tick ``tick`` (exclusive) and started at ``start``
        (one tick, or one per stride), with their likelihoods (k, n_classes) (rows >= 0, not all
        0). Bad shapes, NaN, negative values or a leg outside 0-5 raise ``ValueError``."""
        P = np.asarray(likelihoods, dtype=float)
        if P.ndim != 2 or P.shape[1] != self.n_classes:
            raise ValueError(
                f"per-leg likelihoods must have shape (k, {self.n_classes}), got {P.shape}"
            )
        if not np.isfinite(P).all():
            raise ValueError("per-leg likelihoods contain NaN or infinite entries")
        if (P < 0).any() or (P.sum(axis=1) <= 0).any():
            raise ValueError("per-leg likelihoods must be >= 0 with a positive sum per row")
        legs = check_leg(legs, "legs")
        if legs.shape != (len(P),):
            raise ValueError(f"legs must be ({len(P)},), one per likelihood row, got {legs.shape}")
        start = np.broadcast_to(np.asarray(start, dtype=float), legs.shape)
        if not np.isfinite(start).all() or (start >= tick).any():
            raise ValueError(f"a stride must start before it ends (tick {tick}), got {start}")
        self.add_checked_strides(tick, P, legs, start)

    def add_checked_strides(self, tick: int, P: np.ndarray, legs: np.ndarray, start) -> None:
        """:meth:`add_strides` without its checks, for inputs already known good (the sensor's
        own networks' outputs, rows summing to 1): a robot's tick skips the checks' cost."""
        logp = np.log(np.maximum(P / P.sum(axis=1, keepdims=True), self.floor))
        logp *= self.evidence
        centre = (start + tick) * 0.5 + self.lead[legs]
        for c, row in zip(centre.tolist(), logp, strict=True):
            self._add(c, row)

    def add_window(self, tick: int, outputs, window: int, weight: float) -> None:
        """A window classifier's outputs (n_classes,) for the ``window`` ticks ending with
        ``tick`` (inclusive), all legs pooled: evidence about the middle legs' path at the
        window's centre, its likelihoods raised to ``weight`` (e.g. the evidence weight times
        the ticks it stands for over ``window``, as overlapping windows share their ticks)."""
        p = np.asarray(outputs, dtype=float)
        if p.shape != (self.n_classes,) or not np.isfinite(p).all() or (p < 0).any():
            raise ValueError(
                f"window outputs must be {self.n_classes} finite values >= 0, got shape {p.shape}"
            )
        window = check_count(window, "window", hint="ticks per window")
        weight = check_number(weight, "weight", 0.0, hint="the exponent on the outputs")
        if p.sum() <= 0 or weight == 0:
            return
        self.add_checked_window(tick, p, window, weight)

    def add_checked_window(self, tick: int, p: np.ndarray, window: int, weight: float) -> None:
        """:meth:`add_window` without its checks (outputs known good, summing to more than 0)."""
        row = np.log(np.maximum(p * (1.0 / p.sum()), self.floor))
        row *= weight
        self._add(tick - (window - 1) / 2.0, row)

    def _add(self, centre: float, row: np.ndarray) -> None:
        k = self._step(centre)
        if self._base_k is None:
            self._base_k = k - 1
        if k <= self._base_k:  # about a step already final (a very slow walk): dropped
            return
        e = self._E.get(k)
        self._E[k] = row if e is None else e + row
        self._L.pop(k, None)
        self._dirty = k if self._dirty is None else min(self._dirty, k)
        self._top_e = k if self._top_e is None else max(self._top_e, k)
        self._cached = None

    def _predict(self, a: np.ndarray) -> np.ndarray:
        return a * self._stay + self._move

    def _like(self, k: int) -> np.ndarray | None:
        """exp(E - max E) of step ``k`` (None without evidence), cached until E changes."""
        out = self._L.get(k)
        if out is None:
            e = self._E.get(k)
            if e is None:
                return None
            out = np.exp(e - e.max())
            self._L[k] = out
        return out

    def _forward(self, upto: int) -> None:
        """Bring the filtered beliefs of steps up to ``upto`` up to date."""
        top = self._base_k if self._top_a is None else self._top_a
        k0 = top + 1 if self._dirty is None else min(self._dirty, top + 1)
        k0 = max(k0, self._base_k + 1)
        if k0 > upto:
            return
        prev = self._base if k0 == self._base_k + 1 else self._alpha[k0 - 1]
        for k in range(k0, upto + 1):
            a = self._predict(prev)
            lk = self._like(k)
            if lk is not None:
                a *= lk
                a *= 1.0 / a.sum()
            self._alpha[k] = a
            prev = a
        self._top_a = max(top, upto)
        self._dirty = upto + 1 if upto < top else None

    def _freeze(self, tick: int) -> None:
        lag = max(0.0, -float(self.lead.min()))
        final = self._step(tick - _LONGEST_STRIDE - lag) - 1
        if final <= self._base_k:
            return
        self._forward(final)
        self._base = self._alpha[final]
        for k in range(self._base_k + 1, final + 1):
            self._alpha.pop(k, None)
            self._E.pop(k, None)
            self._L.pop(k, None)
        self._base_k = final
        if self._top_a is not None and self._top_a <= final:
            self._top_a = None
        if self._top_e is not None and self._top_e <= final:
            self._top_e = None

    def belief(self, tick: int) -> np.ndarray | None:
        """The belief (n_classes,) about the terrain under the middle legs at ``tick`` (ticks
        never go back), None before the first stride."""
        if self._base_k is None:
            return None
        kt = tick // self.step_ticks
        if self._cached is not None and self._cached[0] == kt:
            return self._cached[1]
        kt = int(kt)
        self._freeze(tick)
        last = kt if self._top_e is None else max(self._top_e, kt)
        self._forward(last)
        a = self._alpha[kt] if kt > self._base_k else self._base
        if self.geometry and last > kt:
            beta = np.ones(self.n_classes)
            for k in range(last, kt, -1):
                lk = self._like(k)
                v = beta * lk if lk is not None else beta
                beta = v * self._stay
                beta += self._move * v.sum()
                beta *= 1.0 / beta.sum()
            a = a * beta
            a = a / a.sum()
        self._cached = (kt, a)
        return a

    def run(self, n_ticks: int, likelihoods, legs, bounds) -> np.ndarray:
        """Beliefs (n_ticks, n_classes) of one walk whose strides (``bounds`` (k, 2) ``[start,
        end)`` ticks, ordered by ``end``) have ``likelihoods`` (k, n_classes) and ``legs``
        (k,): what :meth:`add_strides` and :meth:`belief` give tick by tick (a stride counts
        from tick ``end``). NaN rows before the first stride. Resets first."""
        n_ticks = check_count(n_ticks, "n_ticks")
        P = np.asarray(likelihoods, dtype=float)
        B = np.asarray(bounds, dtype=int).reshape(-1, 2)
        legs = np.asarray(legs)
        if len(B) != len(P) or len(legs) != len(P):
            raise ValueError(
                f"likelihoods, legs and bounds must have one row per stride, got {len(P)}, "
                f"{len(legs)}, {len(B)}"
            )
        self.reset()
        out = np.full((n_ticks, self.n_classes), np.nan)
        ends = B[:, 1]
        i = 0
        for t in range(n_ticks):
            j = i
            while j < len(ends) and ends[j] <= t:
                j += 1
            if j > i:
                for e in np.unique(ends[i:j]):
                    m = np.flatnonzero(ends[i:j] == e) + i
                    self.add_strides(int(e), P[m], legs[m], B[m, 0])
                i = j
            b = self.belief(t)
            if b is not None:
                out[t] = b
        return out
