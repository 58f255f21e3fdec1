"""Costs per metre with 95 % intervals: the per-terrain table, the best gait of each terrain.

- :func:`ratio_interval`: the mission rule's cost, ``sum(energy) / sum(delivered metres)`` over
  walks (or missions), and its 95 % bootstrap interval (resampling the walks, seeded).
- :func:`poisson_interval`: a count per exposure (falls per 100 m) with its exact (Garwood) 95 %
  interval.
- :func:`summarise`: one row per terrain and gait of :func:`~.walks.walk_batch` metrics: cost
  (kJ per delivered metre, the electrical energy), the mechanical cost beside it, speed, Froude
  number, falls and foot slip per 100 m, with intervals.
- :func:`best_per_terrain`, :func:`distinct_best`: the cheapest gait of each terrain against
  the runner-up, and how many gaits are each the clear best on two terrains or more.
- :func:`choice_gain`: what walking each terrain's gait saves against one fixed gait on courses
  that spend equal distance on every terrain, with its interval (from the long walks: far less
  noisy than a few mission courses, which a single rough patch or a failed mission dominates).
"""

from __future__ import annotations

import zlib

import numpy as np
import pandas as pd
from scipy import stats as sps

__all__ = [
    "G",
    "LEG_LENGTH",
    "BOOTSTRAP",
    "ratio_interval",
    "poisson_interval",
    "summarise",
    "best_per_terrain",
    "distinct_best",
    "choice_gain",
]

G = 9.81  # m/s^2
#: m, AMOS II's hip height standing (the model's ``home`` pose: trunk centre 0.1 m above the
#: ground, the legs attached 0.0325 m above it): the leg length of the Froude number v^2 / (g L)
LEG_LENGTH = 0.1325
BOOTSTRAP = 2000  # resamples of every bootstrap interval
_BOOT_SEED = 24


def _rng(*key) -> np.random.Generator:
    return np.random.default_rng([_BOOT_SEED, zlib.crc32("/".join(map(str, key)).encode())])


def _check_frame(frame, name: str, need: set, source: str) -> None:
    if not isinstance(frame, pd.DataFrame) or not need <= set(frame.columns) or frame.empty:
        got = type(frame).__name__
        if isinstance(frame, pd.DataFrame):
            got += f" with columns {list(frame.columns)} and {len(frame)} rows"
        raise ValueError(f"{name} must be {source}'s non-empty DataFrame (columns "
                         f"{sorted(need)}), got {got}")  # fmt: skip


def ratio_interval(num, den, key=(), level: float = 0.95) -> tuple[float, float, float]:
    """``sum(num) / sum(den)`` and its percentile bootstrap interval over the items.

    ``den`` is 0 for an item that delivered nothing (a failed walk); a resample without any
    delivered metre has an infinite cost. ``key`` seeds the resampling (the same key, the same
    interval). Returns ``(estimate, low, high)``.
    """
    num = np.asarray(num, dtype=float)
    den = np.asarray(den, dtype=float)
    if num.shape != den.shape or num.ndim != 1 or len(num) == 0:
        raise ValueError(
            f"num and den must be equal non-empty 1-D arrays, got {num.shape}, {den.shape}"
        )
    if not (np.isfinite(num).all() and np.isfinite(den).all()) or (den < 0).any():
        raise ValueError("num must be finite and den finite and >= 0")
    est = num.sum() / den.sum() if den.sum() > 0 else np.inf
    idx = _rng(*key).integers(len(num), size=(BOOTSTRAP, len(num)))
    d = den[idx].sum(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(d > 0, num[idx].sum(axis=1) / np.where(d > 0, d, 1.0), np.inf)
    a = (1 - level) / 2
    big = np.where(np.isfinite(r), r, np.finfo(float).max)
    lo, hi = np.quantile(big, a, method="lower"), np.quantile(big, 1 - a, method="higher")
    fix = lambda v: np.inf if v >= np.finfo(float).max else float(v)  # noqa: E731
    return float(est), fix(lo), fix(hi)


def poisson_interval(
    count: int, exposure: float, level: float = 0.95
) -> tuple[float, float, float]:
    """``count / exposure`` and its exact (Garwood) interval: chi-square quantiles of a Poisson
    count. Returns ``(rate, low, high)``; an exposure of 0 gives NaN."""
    if count < 0 or int(count) != count:
        raise ValueError(f"count must be a non-negative integer, got {count!r}")
    if not exposure > 0:
        return np.nan, np.nan, np.nan
    a = 1 - level
    lo = 0.0 if count == 0 else sps.chi2.ppf(a / 2, 2 * count) / 2
    hi = sps.chi2.ppf(1 - a / 2, 2 * count + 2) / 2
    return count / exposure, lo / exposure, hi / exposure


def summarise(metrics: pd.DataFrame, mass: float) -> pd.DataFrame:
    """One row per (terrain, gait) of per-walk ``metrics`` (:func:`~.walks.walk_batch`).

    Columns: ``walks, falls, failures``; ``cost, cost_lo, cost_hi`` (kJ per delivered metre,
    electrical; a failed walk's energy counts, its metres do not; metres are progress along the
    walk's start heading); ``copper_share`` (of the
    electrical energy); ``mech_cost`` (J per delivered metre, absolute mechanical work) and
    ``mech_cot`` (over ``mass`` x g); ``speed`` (m/s, delivered metres over the time of the walks
    that did not fail), ``froude`` (``speed^2 / (g`` :data:`LEG_LENGTH` ``)``); ``falls_100m,
    falls_100m_lo, falls_100m_hi`` (per 100 m of the trunk's path, up to each walk's end); ``slip_100m,
    slip_100m_lo, slip_100m_hi`` (metres slid by the feet per 100 m walked); ``beyond`` (share of
    joint-steps beyond the servo's envelope); ``tau_p99`` (N m, the largest walk's).
    """
    _check_frame(metrics, "metrics", {"terrain", "gait"}, "walk_batch().metrics")
    rows = []
    for (terrain, gait), d in metrics.groupby(["terrain", "gait"], sort=False):
        ok = ~d.failed.to_numpy(bool)
        delivered = np.where(ok, d.distance, 0.0)
        cost = ratio_interval(d.electrical, delivered, ("cost", terrain, gait))
        slip = ratio_interval(d.slip, d.walked, ("slip", terrain, gait))
        falls = poisson_interval(int(d.fell.sum()), float(d.walked.sum()) / 100.0)
        mech = d.mechanical.sum() / delivered.sum() if delivered.sum() > 0 else np.inf
        speed = delivered.sum() / d.time[ok].sum() if ok.any() else 0.0
        rows.append(
            {
                "terrain": terrain,
                "gait": gait,
                "walks": len(d),
                "falls": int(d.fell.sum()),
                "failures": int(d.failed.sum()),
                "cost": cost[0] / 1e3,
                "cost_lo": cost[1] / 1e3,
                "cost_hi": cost[2] / 1e3,
                "copper_share": float(d.copper.sum() / d.electrical.sum()),
                "mech_cost": float(mech),
                "mech_cot": float(mech / (mass * G)),
                "speed": float(speed),
                "froude": float(speed**2 / (G * LEG_LENGTH)),
                "falls_100m": falls[0],
                "falls_100m_lo": falls[1],
                "falls_100m_hi": falls[2],
                "slip_100m": 100 * slip[0],
                "slip_100m_lo": 100 * slip[1],
                "slip_100m_hi": 100 * slip[2],
                "beyond": float(d.beyond.mean()),
                "tau_p99": float(d.tau_p99.max()),
            }
        )
    return pd.DataFrame(rows)


def best_per_terrain(summary: pd.DataFrame, default: str) -> pd.DataFrame:
    """Per terrain: the gait of lowest cost with its interval, the runner-up with its interval,
    ``separated`` (the best's upper bound below the runner-up's lower bound), the ``default``
    gait's cost and the saving ``1 - best / default``."""
    _check_frame(summary, "summary", {"terrain", "gait", "cost"}, "summarise()")
    rows = []
    for terrain, d in summary.groupby("terrain", sort=False):
        d = d.sort_values(["cost", "cost_hi"])
        best = d.iloc[0]
        second = d.iloc[1] if len(d) > 1 else None
        ref = d[d.gait == default]
        ref_cost = float(ref.cost.iloc[0]) if len(ref) else np.nan
        rows.append(
            {
                "terrain": terrain,
                "best_gait": best.gait,
                "cost": best.cost,
                "cost_lo": best.cost_lo,
                "cost_hi": best.cost_hi,
                "runner_up": None if second is None else second.gait,
                "runner_up_cost": np.nan if second is None else second.cost,
                "runner_up_lo": np.nan if second is None else second.cost_lo,
                "separated": bool(second is not None and best.cost_hi < second.cost_lo),
                "default_cost": ref_cost,
                "saving_vs_default": 1.0 - best.cost / ref_cost if ref_cost > 0 else np.nan,
                "falls": int(best.falls),
                "speed": best.speed,
            }
        )
    return pd.DataFrame(rows).set_index("terrain")


def distinct_best(summary: pd.DataFrame, min_terrains: int = 2) -> tuple[int, dict]:
    """How many gaits are each the best on ``min_terrains`` terrains or more, clearly.

    Start from the gaits that are the cheapest on at least ``min_terrains`` terrains; a terrain
    counts for its best gait only when that gait's 95 % interval lies below the intervals of
    every other gait of the set there (no overlap); drop the gaits left with fewer than
    ``min_terrains`` such terrains and repeat until the set holds. Returns ``(K, {gait:
    [terrains]})`` of the final set.
    """
    best = summary.loc[summary.groupby("terrain", sort=False).cost.idxmin()]
    counts = best.gait.value_counts()
    group = set(counts[counts >= min_terrains].index)
    while True:
        wins: dict = {g: [] for g in group}
        for _, row in best[best.gait.isin(group)].iterrows():
            others = summary[
                (summary.terrain == row.terrain) & summary.gait.isin(group - {row.gait})
            ]
            if (others.cost_lo > row.cost_hi).all():
                wins[row.gait].append(row.terrain)
        keep = {g for g, t in wins.items() if len(t) >= min_terrains}
        if keep == group:
            return len(group), {g: wins[g] for g in sorted(group)}
        group = keep


def choice_gain(metrics: pd.DataFrame, table: dict, fixed: str, level: float = 0.95) -> dict:
    """Expected saving of the per-terrain choice against one fixed gait.

    On a course that spends the same distance on every terrain of ``table`` (terrain -> gait),
    the energy per delivered metre is the mean of the terrains' costs. Returns ``table_cost``
    and ``fixed_cost`` (kJ/m, those means for the table's gaits and for ``fixed``), ``gain``
    (``1 - table / fixed``) and its percentile bootstrap interval ``gain_lo, gain_hi`` (each
    terrain's and gait's walks resampled, the same resample where the table walks ``fixed``).
    The table is taken as given: choosing it on the same walks makes the gain a little
    optimistic.
    """
    draws = {}
    for t, g in {(t, g) for t, g in table.items()} | {(t, fixed) for t in table}:
        d = metrics[(metrics.terrain == t) & (metrics.gait == g)]
        if d.empty:
            raise ValueError(f"no walks of gait {g!r} on terrain {t!r}")
        e = d.electrical.to_numpy(float)
        m = np.where(d.failed.to_numpy(bool), 0.0, d.distance.to_numpy(float))
        idx = _rng("gain", t, g).integers(len(e), size=(BOOTSTRAP, len(e)))
        with np.errstate(divide="ignore", invalid="ignore"):
            boot = e[idx].sum(axis=1) / m[idx].sum(axis=1)
        est = e.sum() / m.sum() if m.sum() > 0 else np.inf
        draws[t, g] = (est, np.where(np.isfinite(boot), boot, np.inf))
    tab = np.mean([draws[t, g][0] for t, g in table.items()])
    fix = np.mean([draws[t, fixed][0] for t in table])
    tb = np.mean([draws[t, g][1] for t, g in table.items()], axis=0)
    fb = np.mean([draws[t, fixed][1] for t in table], axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        gains = np.nan_to_num(1.0 - tb / fb, nan=0.0, neginf=-np.inf)
    a = (1 - level) / 2
    lo, hi = np.quantile(gains, [a, 1 - a])
    return {
        "table_cost": float(tab) / 1e3,
        "fixed_cost": float(fix) / 1e3,
        "gain": float(1.0 - tab / fix),
        "gain_lo": float(lo),
        "gain_hi": float(hi),
    }
