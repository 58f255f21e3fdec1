"""Predictions a robot can act on: filters over the classifier's per-tick outputs (notebook 11).

A classifier scores the window that ends at each tick; a robot that switched its gait on every
tick's winner would switch on every flicker. Three ways to turn the outputs into a decision:

- :func:`debounce`: switch only after ``k`` equal winners in a row (DogSurf's rule, k = 3);
- :func:`majority`: the most frequent winner of the last ``window`` ticks;
- :class:`TerrainFilter`: a recursive Bayes (HMM forward) filter. The terrain under the robot
  is a Markov chain that switches with probability ``h`` per tick to any other terrain (the
  *hazard*, from one physical parameter: the expected terrain changes per minute, converted at
  the tick rate); each tick multiplies the predicted belief by the classifier's output raised to
  an *evidence weight* ``kappa``. Successive windows overlap by all but one tick, so a window's
  output is not new evidence every tick: ``kappa = 1 / (window ticks)`` counts each tick's data
  once (:func:`evidence_weight`). The decision is the belief's most probable terrain.

Default hazard (:data:`HAZARD_PER_MIN` = 2 changes per minute): AMOS II walks about 0.05 m/s
(3 m a minute) and a ground cover that calls for another gait (a lawn, a gravel path, a concrete
floor) extends for several body lengths (0.43 m); one change every 1.5 m, 3.5 body lengths, is
already a densely varied ground. It is not taken from the evaluation courses (their 0.6-0.9 m
strips change 3-5 times a minute); notebook 11 reports the sensitivity to it.

:func:`switches_per_minute` counts how often a decision changes, the false switches of a walk on
one terrain.
"""

from __future__ import annotations

import numpy as np

from ...checks import check_array, check_count, check_number

__all__ = [
    "HAZARD_PER_MIN",
    "TICK",
    "hazard_per_tick",
    "evidence_weight",
    "TerrainFilter",
    "debounce",
    "majority",
    "winners",
    "switches_per_minute",
    "DECISIONS",
    "decide",
]

HAZARD_PER_MIN = 2.0  # expected terrain changes per minute (module docstring)
TICK = 0.1  # s, the controller's tick (10 Hz)


def hazard_per_tick(per_minute: float, tick: float = TICK) -> float:
    """The per-tick switching probability of ``per_minute`` expected changes (``ValueError``
    unless it lies strictly between 0 and 1 per tick)."""
    for name, v in (("per_minute", per_minute), ("tick", tick)):
        if isinstance(v, bool) or not isinstance(v, int | float | np.number) or not np.isfinite(v):
            raise TypeError(f"{name} must be a finite number, got {v!r}")
    if tick <= 0:
        raise ValueError(f"tick must be > 0 s, got {tick!r}")
    h = float(per_minute) * float(tick) / 60.0
    if not 0.0 < h < 1.0:
        raise ValueError(
            f"hazard must be strictly between 0 and 1 per tick: {per_minute!r} changes per "
            f"minute at a {tick} s tick is {h!r} per tick"
        )
    return h


def _positive_integer(value, name: str) -> int:
    """``value`` as an int >= 1 (an integral float such as 3.0 too), else a ``ValueError``
    naming ``name`` (None, strings, bools, NaN, 2.5)."""
    v = check_number(value, name, minimum=1.0)
    if not v.is_integer():
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(v)


def evidence_weight(window_ticks: int) -> float:
    """``1 / window_ticks``: each tick's data counted once across the overlapping windows."""
    return 1.0 / _positive_integer(window_ticks, "window_ticks")


_sum, _min = np.add.reduce, np.minimum.reduce


class TerrainFilter:
    """Recursive Bayes (HMM forward) filter over per-tick class outputs (module docstring).

    Parameters
    ----------
    n_classes : int
    hazard : float
        Switching probability per tick, strictly in (0, 1) (:func:`hazard_per_tick`).
    evidence : float
        Exponent on each tick's outputs, in (0, 1] (:func:`evidence_weight`).
    floor : float
        Outputs below it count as it (an overconfident 0 must not veto a terrain forever).

    Attributes
    ----------
    belief_ : ndarray, shape (n_classes,)
        The current belief (uniform until the first update). One set from outside must be a
        distribution (finite, >= 0, summing to 1): anything else is a ``ValueError`` naming it,
        when set or, for one changed in place, at the next :meth:`update`.
    """

    def __init__(self, n_classes: int, hazard: float, evidence: float = 1.0, floor: float = 1e-3):
        self.n_classes = check_count(n_classes, "n_classes", 2, hint="the classifier's classes")
        self.hazard = check_number(hazard, "hazard", above=0.0, below=1.0,
                                   hint="the switching probability per tick")  # fmt: skip
        self.evidence = check_number(evidence, "evidence", maximum=1.0, above=0.0)
        self.floor = check_number(floor, "floor", above=0.0, below=1.0)
        self.reset()

    def reset(self) -> None:
        self._belief = np.full(self.n_classes, 1.0 / self.n_classes)

    @property
    def belief_(self) -> np.ndarray:
        return self._belief

    @belief_.setter
    def belief_(self, value) -> None:
        """A belief set from outside must be a distribution over the classes (checked here)."""
        b = check_array(value, "belief_", shape=(self.n_classes,), minimum=0.0,
                        hint="a probability per class")  # fmt: skip
        if not abs(float(b.sum()) - 1.0) <= 1e-6:
            raise ValueError(
                f"belief_ must sum to 1 (a probability per class), got sum {float(b.sum())!r}"
            )
        self._belief = b.copy()

    def update(self, outputs) -> np.ndarray:
        """One tick: predict with the hazard, weigh by ``outputs`` (n_classes,), renormalise.
        Returns the belief (a view; copy it to keep it)."""
        p = outputs
        if type(p) is not np.ndarray or p.dtype != np.float64:
            p = check_array(p, "outputs", shape=(self.n_classes,))
        if p.shape != (self.n_classes,):
            raise ValueError(f"outputs must have shape ({self.n_classes},), got {p.shape}")
        total = _sum(p)  # the ufuncs' reduce: a third of .sum()'s call overhead on 14 values
        if not (_min(p) >= 0.0 and total < np.inf):  # NaN fails both comparisons
            if not np.isfinite(p).all():
                what = "finite"
            elif _min(p) < 0.0:
                what = ">= 0"
            else:
                what = "small enough to sum to a finite number (scores, not huge values)"
            raise ValueError(f"outputs must be {what}, got {p}")
        b, h, n = self._belief, self.hazard, self.n_classes
        # prior (1 - h) b + h (1 - b) / (n - 1), as one scale and one shift
        post = b * (1.0 - h - h / (n - 1))
        post += h / (n - 1)
        # likelihood max(p / sum, floor) ** evidence; the constant 1 / sum ** evidence cancels
        # in the normalisation, so the outputs are floored at floor x sum instead
        like = np.maximum(p, self.floor * max(float(total), 1e-300))
        if self.evidence != 1.0:
            np.power(like, self.evidence, out=like)
        post *= like
        norm = _sum(post)
        if not (0.0 < norm < np.inf and _min(b) >= 0.0):  # a NaN or negative belief_ (in place)
            raise ValueError(
                f"belief_ must be a probability per class (finite, >= 0, summing to 1), got "
                f"{b}; call reset() to start from the uniform belief"
            )
        post *= 1.0 / norm
        self._belief = post
        return post

    def filter(self, outputs) -> np.ndarray:
        """Beliefs (n_ticks, n_classes) of a whole walk's outputs (n_ticks, n_classes); rows of
        NaN (no full window yet) leave the belief as it is and give NaN. Resets first."""
        P = np.asarray(outputs, dtype=float)
        if P.ndim != 2 or P.shape[1] != self.n_classes:
            raise ValueError(f"outputs must have shape (n, {self.n_classes}), got {P.shape}")
        self.reset()
        out = np.full(P.shape, np.nan)
        for i, row in enumerate(P):
            if np.isnan(row).all():
                continue
            out[i] = self.update(row)
        return out


def winners(outputs) -> np.ndarray:
    """Each tick's most probable class (n_ticks,), -1 where the row is NaN (no window yet)."""
    P = np.asarray(outputs, dtype=float)
    if P.ndim != 2:
        raise ValueError(f"outputs must be 2-D (n_ticks, n_classes), got {P.shape}")
    ok = np.isfinite(P).all(axis=1)
    out = np.full(len(P), -1, dtype=int)
    out[ok] = P[ok].argmax(axis=1)
    return out


def _check_pred(pred) -> np.ndarray:
    pred = np.asarray(pred)
    if pred.ndim != 1 or not np.issubdtype(pred.dtype, np.integer):
        raise ValueError(f"pred must be a 1-D integer array, got {pred.dtype} {pred.shape}")
    return pred


def debounce(pred, k: int = 3) -> np.ndarray:
    """Hold the decision until ``k`` equal winners in a row name another class (-1 before the
    first run of ``k``)."""
    pred = _check_pred(pred)
    k = _positive_integer(k, "k")
    out = np.full(len(pred), -1, dtype=int)
    cur, run, last = -1, 0, None
    for i, p in enumerate(pred):
        run = run + 1 if p == last else 1
        last = p
        if p >= 0 and run >= k:
            cur = int(p)
        out[i] = cur
    return out


def majority(pred, window: int = 10) -> np.ndarray:
    """The most frequent winner of the last ``window`` ticks (ties: the most recent of them;
    -1 ticks ignored; -1 while there is none)."""
    pred = _check_pred(pred)
    window = _positive_integer(window, "window")
    out = np.full(len(pred), -1, dtype=int)
    for i in range(len(pred)):
        w = pred[max(0, i - window + 1) : i + 1]
        w = w[w >= 0]
        if len(w) == 0:
            continue
        vals, counts = np.unique(w, return_counts=True)
        best = vals[counts == counts.max()]
        out[i] = int(next(p for p in w[::-1] if p in best))
    return out


def switches_per_minute(pred, tick: float = TICK) -> float:
    """Changes of a decision per minute, counted from its first decision (-1 ignored)."""
    pred = _check_pred(pred)
    d = pred[pred >= 0]
    if len(d) < 2:
        return 0.0
    minutes = len(d) * float(tick) / 60.0
    return float((d[1:] != d[:-1]).sum() / minutes)


#: Decision rules over a walk's outputs (n_ticks, n_classes) -> decisions (n_ticks,), by name:
#: ``raw`` (each tick's winner), ``debounce`` (``k`` equal winners in a row, default 3),
#: ``majority`` (the last ``window`` ticks' most frequent winner, default 10), ``filter``
#: (:class:`TerrainFilter` with ``per_minute`` changes, default :data:`HAZARD_PER_MIN`, and the
#: evidence weight of ``window_ticks``, the classifier's window).
DECISIONS: tuple[str, ...] = ("raw", "debounce", "majority", "filter")


def decide(outputs, rule: str = "filter", *, window_ticks: int | None = None, **params):
    """Decisions (n_ticks,) of one walk's outputs (n_ticks, n_classes) by a rule of
    :data:`DECISIONS` (-1 before the first decision). For ``filter`` also the beliefs:
    returns ``(decisions, beliefs)``; the others return ``(decisions, None)``."""
    if rule not in DECISIONS:
        raise ValueError(f"unknown decision rule {rule!r}; known: {', '.join(DECISIONS)}")
    P = np.asarray(outputs, dtype=float)
    raw = winners(P)
    if rule == "raw":
        return raw, None
    if rule == "debounce":
        return debounce(raw, params.get("k", 3)), None
    if rule == "majority":
        return majority(raw, params.get("window", 10)), None
    if window_ticks is None:
        raise ValueError("the filter needs window_ticks (the classifier's window, in ticks)")
    f = TerrainFilter(
        P.shape[1],
        hazard_per_tick(params.get("per_minute", HAZARD_PER_MIN), params.get("tick", TICK)),
        params.get("evidence", evidence_weight(window_ticks)),
    )
    beliefs = f.filter(P)
    return winners(beliefs), beliefs
