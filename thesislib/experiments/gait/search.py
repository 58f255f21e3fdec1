"""Gaits tuned per terrain: a seeded search over the CPG's frequency, p1, p2 and pattern.

The gait space (:data:`SPACE`): the frequency multiplier in the CPG's range (below 0.6 it does
not oscillate; 2.5 is :class:`~thesislib.robot.gaits.Gait`'s upper bound, a period of 9 control
steps), the TC and CTr amplitudes p1, p2, and the leg pattern (:data:`PATTERNS`). Parameters are
rounded to 0.01, so a gait's name is its parameters (:func:`make_gait`).

:func:`search` (every walk cached through :func:`~.walks.walk_batch`):

1. an initial population, a Latin-hypercube sample of the space (patterns in turn) plus the
   named gaits of the budget, walked on every terrain, one walk each with the terrain's search
   seed (common random numbers: every candidate of a terrain walks the same ground, noise and
   start);
2. per objective, a (mu + lambda) evolution strategy: the ``parents`` cheapest candidates, each
   generation ``children`` Gaussian mutants (step :data:`SIGMA` of each range, shrinking by
   :data:`DECAY`, the pattern changed with probability :data:`PATTERN_FLIP`), seeded by the
   objective and the generation. The objectives are the cost on each terrain and the mean cost
   over the terrains (the one gait for every terrain, what a robot that does not classify walks);
3. each terrain's winner walked once on the other terrains;
4. **screening**: the terrains' winners and the best single gaits so far (``budget.screen``
   gaits) walk ``budget.screen_seeds`` more walks on every terrain (one search walk is noisy:
   a lucky walk must not pick a candidate); :func:`candidates` then picks, among the screened
   gaits, the gaits to walk long.

A search walk's cost is its electrical energy per delivered metre (the mission rule of
:mod:`.walks`: a failed walk's energy counts, its metres do not); a gait's cost on a terrain
over several walks is their energy over their delivered metres.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ...checks import check_number, check_type
from ...robot.gaits import GAITS, TETRAPOD_OFFSETS, TRIPOD_OFFSETS, WAVE_OFFSETS, Gait
from ...sim import REALISTIC_OPTIONS, RunOptions
from ...terrains import TERRAIN_NAMES
from .budget import DEFAULT_GAIT, SEARCH_SEED, GaitBudget
from .walks import walk_batch

__all__ = [
    "SPACE",
    "PATTERNS",
    "SIGMA",
    "DECAY",
    "PATTERN_FLIP",
    "ALL",
    "make_gait",
    "pattern_of",
    "initial_population",
    "SearchResult",
    "search",
    "candidates",
]

#: Bounds of the searched parameters (all within :class:`~thesislib.robot.gaits.Gait`'s).
SPACE: dict[str, tuple[float, float]] = {
    "frequency": (0.6, 2.5),
    "p1": (0.1, 1.0),
    "p2": (0.1, 1.0),
}
PATTERNS: dict[str, tuple] = {
    "tripod": TRIPOD_OFFSETS,
    "tetrapod": TETRAPOD_OFFSETS,
    "wave": WAVE_OFFSETS,
}
SIGMA = 0.15  # mutation step, a share of each parameter's range
DECAY = 0.7  # the step shrinks by this each generation
PATTERN_FLIP = 0.25  # probability that a mutant takes another pattern
ALL = "all terrains"  # the objective of one gait for every terrain


def make_gait(frequency: float, p1: float, p2: float, pattern: str) -> Gait:
    """The gait of these parameters (rounded to 0.01), named by them.

    Raises ``ValueError`` for an unknown pattern or a parameter outside :data:`SPACE` (a
    frequency below 0.6 stops the CPG's oscillation).
    """
    if pattern not in PATTERNS:
        raise ValueError(f"unknown pattern {pattern!r}; known: {', '.join(PATTERNS)}")
    vals = {"frequency": frequency, "p1": p1, "p2": p2}
    for k, v in vals.items():  # (a bool is no number: frequency=True is not 1)
        lo, hi = SPACE[k]
        check_number(v, k, lo, hi, hint="the searched gait space; the CPG oscillates for "
                     "frequency >= 0.6")  # fmt: skip
    f, a, b = (round(float(vals[k]), 2) for k in ("frequency", "p1", "p2"))
    return Gait(f"{pattern}-f{f:.2f}-a{a:.2f}-l{b:.2f}", f, a, b, PATTERNS[pattern])


def pattern_of(gait: Gait) -> str:
    """The name of the gait's leg pattern (``"other"`` for offsets not in :data:`PATTERNS`)."""
    for name, off in PATTERNS.items():
        if np.allclose(gait.offsets, off):
            return name
    return "other"


def initial_population(budget: GaitBudget) -> list[Gait]:
    """The budget's named gaits, then ``budget.initial`` Latin-hypercube samples (seeded)."""
    rng = np.random.default_rng([SEARCH_SEED, 0])
    n = budget.initial
    cols = []
    for k in ("frequency", "p1", "p2"):
        lo, hi = SPACE[k]
        u = (rng.permutation(n) + rng.uniform(size=n)) / n
        cols.append(lo + u * (hi - lo))
    pats = list(PATTERNS)
    out = [GAITS[g] for g in budget.named_gaits]
    names = {g.name for g in out}
    for i in range(n):
        g = make_gait(*(float(c[i]) for c in cols), pats[i % len(pats)])
        if g.name not in names:
            out.append(g)
            names.add(g.name)
    return out


def _mutants(parents: list[Gait], count: int, seen: set, rng, step: float) -> list[Gait]:
    out = []
    pats = list(PATTERNS)
    for i in range(count):
        p = parents[i % len(parents)]
        for _ in range(50):  # a new gait, not one already walked
            vals = []
            for k in ("frequency", "p1", "p2"):
                lo, hi = SPACE[k]
                x = getattr(p, k) + step * (hi - lo) * rng.standard_normal()
                vals.append(float(np.clip(x, lo, hi)))
            pat = pattern_of(p)
            if pat not in PATTERNS or rng.uniform() < PATTERN_FLIP:
                pat = pats[int(rng.integers(len(pats)))] if pat not in PATTERNS else str(
                    rng.choice([q for q in pats if q != pat]))  # fmt: skip
            g = make_gait(*vals, pat)
            if g.name not in seen:
                break
        seen.add(g.name)
        out.append(g)
    return out


@dataclass
class SearchResult:
    """What :func:`search` found.

    Attributes
    ----------
    walks : DataFrame
        One row per search walk: ``terrain, gait, cost`` (J/m, inf when failed), ``electrical``
        (J), ``delivered`` (m), ``speed`` (m/s), ``failed``, ``stage`` (``"initial"``, ``"es"``,
        ``"cross"`` or ``"screen"``), ``objective``
        (the terrain or :data:`ALL` the walk was searched for; the initial population's rows
        name every terrain) and ``generation``.
    gaits : dict of str -> Gait
        Every gait walked, by name.
    winners : dict of str -> str
        The cheapest gait of each objective (terrain, and :data:`ALL` among the screened gaits).
    terrains : tuple of str
    screened : tuple of str
        The screened gaits (the candidates' pool).
    """

    walks: pd.DataFrame
    gaits: dict = field(repr=False)
    winners: dict
    terrains: tuple
    screened: tuple = ()

    def costs(self, gaits=None) -> pd.DataFrame:
        """gait x terrain cost (J per delivered metre over all of a gait's walks there) of the
        gaits walked on every terrain (or of ``gaits``)."""
        return _costs(self.walks, self.terrains, gaits)


def _costs(walks: pd.DataFrame, terrains, gaits=None) -> pd.DataFrame:
    w = walks if gaits is None else walks[walks.gait.isin(list(gaits))]
    e = w.pivot_table(index="gait", columns="terrain", values="electrical", aggfunc="sum")
    d = w.pivot_table(index="gait", columns="terrain", values="delivered", aggfunc="sum")
    e, d = e.reindex(columns=list(terrains)), d.reindex(columns=list(terrains))
    c = pd.DataFrame(np.where(d > 0, e / d.where(d > 0, 1.0), np.inf), e.index, e.columns)
    return c[e.notna().all(axis=1)]


def _walk(gaits, terrain, budget, stage, objective, generation, replicate=0,
          options: RunOptions = REALISTIC_OPTIONS) -> pd.DataFrame:  # fmt: skip
    seed = SEARCH_SEED + 100 * TERRAIN_NAMES.index(terrain) + replicate
    m = walk_batch(list(gaits), terrain, [seed] * len(gaits), budget.search_duration,
                   options).metrics  # fmt: skip
    delivered = np.where(m.failed, 0.0, m.distance)
    cost = np.where(delivered > 0, m.electrical / np.where(delivered > 0, delivered, 1), np.inf)
    return pd.DataFrame(
        {
            "terrain": terrain,
            "gait": m.gait,
            "cost": cost,
            "electrical": m.electrical,
            "delivered": delivered,
            "speed": m.distance / m.time,
            "failed": m.failed,
            "stage": stage,
            "objective": objective,
            "generation": generation,
        }
    )


def search(
    budget: GaitBudget, *, options: RunOptions = REALISTIC_OPTIONS, progress: bool = False
) -> SearchResult:
    """Run the search of the module docstring on ``budget.terrains`` (cached walk by walk), the
    walks under ``options`` (the realistic protocol; its ``physics``: the physics profile)."""
    check_type(budget, "budget", GaitBudget, "a GaitBudget (gait_budget(scale))")
    check_type(options, "options", RunOptions)
    terrains = tuple(budget.terrains)
    pop = initial_population(budget)
    gaits = {g.name: g for g in pop}
    seen = set(gaits)
    parts = []
    it = terrains
    if progress:
        from tqdm.auto import tqdm

        it = tqdm(terrains, desc="gait search: initial population", unit="terrain")
    for t in it:
        parts.append(_walk(pop, t, budget, "initial", t, 0, options=options))
    walks = pd.concat(parts, ignore_index=True)
    objectives = [*terrains, ALL]
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(objectives) * budget.generations, desc="gait search: evolution")
    for oi, obj in enumerate(objectives):
        for gen in range(1, budget.generations + 1):
            score = _scores(walks, obj, terrains)
            finite = score[np.isfinite(score.to_numpy())]
            parents = [gaits[n] for n in finite.nsmallest(budget.parents).index]
            if not parents:  # every candidate failed: start from the default gait
                parents = [GAITS[DEFAULT_GAIT]]
            rng = np.random.default_rng([SEARCH_SEED, 1, oi, gen])
            step = SIGMA * DECAY ** (gen - 1)
            kids = _mutants(parents, budget.children, seen, rng, step)
            gaits |= {g.name: g for g in kids}
            for t in terrains if obj == ALL else (obj,):
                walks = pd.concat(
                    [walks, _walk(kids, t, budget, "es", obj, gen, options=options)],
                    ignore_index=True,
                )
            if bar is not None:
                bar.update()
    if bar is not None:
        bar.close()
    winners = {obj: str(_scores(walks, obj, terrains).idxmin()) for obj in terrains}
    for t in terrains:
        missing = sorted(set(winners.values()) - set(walks[walks.terrain == t].gait))
        if missing:
            walks = pd.concat(
                [
                    walks,
                    _walk([gaits[n] for n in missing], t, budget, "cross", t, 0, options=options),
                ],
                ignore_index=True,
            )
    # screening: the terrains' winners, then the best single gaits so far, more walks each
    pool = list(dict.fromkeys(winners[t] for t in terrains))
    for g in _scores(walks, ALL, terrains).sort_values().index:
        if len(pool) >= budget.screen:
            break
        if g not in pool:
            pool.append(g)
    pool = pool[: budget.screen]
    it = [(t, r) for t in terrains for r in range(1, budget.screen_seeds + 1)]
    if progress:
        from tqdm.auto import tqdm

        it = tqdm(it, desc="gait search: screening", unit="walk batch")
    for t, r in it:
        part = _walk([gaits[n] for n in pool], t, budget, "screen", t, 0, r, options)
        walks = pd.concat([walks, part], ignore_index=True)
    screened = _costs(walks, terrains, pool)
    winners[ALL] = str(screened.mean(axis=1).idxmin())
    return SearchResult(walks, gaits, winners, terrains, tuple(pool))


def _scores(walks: pd.DataFrame, objective: str, terrains) -> pd.Series:
    """Each gait's score for ``objective``: its cost on that terrain, or for :data:`ALL` its
    mean cost over the terrains (gaits not walked on all of them left out)."""
    if objective != ALL:
        return walks[walks.terrain == objective].groupby("gait").cost.mean()
    c = walks.pivot_table(index="gait", columns="terrain", values="cost", aggfunc="mean")
    c = c.reindex(columns=list(terrains)).dropna()
    return c.mean(axis=1)


def candidates(result: SearchResult, budget: GaitBudget) -> list[str]:
    """The gaits to walk long: the default tripod, the best single gait (:data:`ALL`), then,
    greedily, the screened gait that lowers the per-terrain choice's summed cost most, until
    ``budget.candidates`` gaits or no gain."""
    c = result.costs([DEFAULT_GAIT, *result.screened])
    chosen = [DEFAULT_GAIT]
    if result.winners[ALL] not in chosen:
        chosen.append(result.winners[ALL])
    chosen = chosen[: budget.candidates]

    def total(names):
        best = c.loc[names].min(axis=0).to_numpy()
        return float(np.where(np.isfinite(best), best, 1e12).sum())

    while len(chosen) < budget.candidates:
        base = total(chosen)
        gains = {g: base - total([*chosen, g]) for g in c.index if g not in chosen}
        if not gains or max(gains.values()) <= 0:
            break
        chosen.append(max(gains, key=lambda g: (gains[g], g)))
    return chosen
