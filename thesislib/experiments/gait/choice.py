"""Choosing the gait by terrain (beyond the thesis; section 4.2.3's reason to classify at all).

The study, stage by stage (every walk cached in the store; notebook 12 and ``bench/gait.py``):

1. :func:`~.search.search`: the CPG's gait parameters searched per terrain on the mission cost
   (electrical energy per delivered metre, :mod:`thesislib.robot.servo`);
2. :func:`~.search.candidates`: the gaits to walk long (the default tripod, the best single gait,
   the gaits that lower the per-terrain choice's cost most);
3. :func:`long_walks`: every candidate on every terrain, ``budget.seeds`` walks of
   ``budget.duration`` s each (>= 10 x 60 s at full scale), summarised with 95 % intervals
   (:func:`~.stats.summarise`): the best gait of each terrain (:func:`~.stats.best_per_terrain`),
   the best single fixed gait (lowest mean cost over the terrains: a mixed course spends about
   equal distance on each), and the walks cut into pieces as each gait's classifier's training
   runs;
4. :func:`fit_classifiers`: one online classifier per gait of the table
   (:func:`~thesislib.experiments.online.classifier.fit_online`);
5. :func:`~.mission.run_missions`: the switching controller on the filtered classifier, the
   oracle, the best fixed gait and the default tripod on the same seeded missions.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd

from ...checks import check_type
from ...robot.gaits import Gait
from ...sim import REALISTIC_OPTIONS, RunOptions
from ...sim.model import robot_mass
from ...terrains import TERRAIN_NAMES
from ..online.data import RealisticRuns
from .budget import DEFAULT_GAIT, LONG_SEED, GaitBudget
from .search import SearchResult, candidates, search
from .stats import best_per_terrain, choice_gain, distinct_best, summarise
from .walks import walk_batch

__all__ = ["GaitStudy", "long_walks", "gait_study", "fit_classifiers", "best_fixed_gait"]


@dataclass
class GaitStudy:
    """Everything :func:`gait_study` measured.

    Attributes
    ----------
    budget : GaitBudget
    search : SearchResult
    gaits : dict of str -> Gait
        The candidate gaits walked long, by name.
    walks : DataFrame
        One row per long walk (:data:`~.walks.METRICS`).
    summary : DataFrame
        One row per terrain and candidate gait (:func:`~.stats.summarise`).
    best : DataFrame
        Per terrain, the cheapest candidate and the runner-up (:func:`~.stats.best_per_terrain`).
    table : dict of str -> str
        Terrain -> its cheapest gait: what the oracle and the switching controller walk.
    best_fixed : str
        The candidate of lowest mean cost over the terrains.
    distinct : tuple of (int, dict)
        :func:`~.stats.distinct_best`.
    gain : dict
        :func:`~.stats.choice_gain` of :attr:`table` against :attr:`best_fixed`.
    training : dict of str -> RealisticRuns
        Each candidate's long walks in pieces (its classifier's training runs).
    options : RunOptions
        The walks' protocol (its ``physics``: the physics profile of the study).
    """

    budget: GaitBudget
    search: SearchResult = field(repr=False)
    gaits: dict = field(repr=False)
    walks: pd.DataFrame = field(repr=False)
    summary: pd.DataFrame = field(repr=False)
    best: pd.DataFrame
    table: dict
    best_fixed: str
    distinct: tuple
    gain: dict
    training: dict = field(repr=False)
    options: RunOptions = REALISTIC_OPTIONS

    @property
    def physics(self) -> str:
        """The study's physics profile."""
        return self.options.physics

    @property
    def table_gaits(self) -> dict:
        """:attr:`table` with the :class:`~thesislib.robot.gaits.Gait` objects."""
        return {t: self.gaits[g] for t, g in self.table.items()}

    @property
    def fixed_gait(self) -> Gait:
        """The :class:`~thesislib.robot.gaits.Gait` of :attr:`best_fixed`."""
        return self.gaits[self.best_fixed]


def _concat(runs: list[RealisticRuns]) -> RealisticRuns:
    return replace(
        runs[0],
        values=np.concatenate([r.values for r in runs]),
        extras={k: np.concatenate([r.extras[k] for r in runs]) for k in runs[0].extras},
        phase=np.concatenate([r.phase for r in runs]),
        y=np.concatenate([r.y for r in runs]),
        run_seed=np.concatenate([r.run_seed for r in runs]),
        config={"walks": [r.config for r in runs]},
    )


def long_walks(
    gaits: list[Gait],
    budget: GaitBudget,
    *,
    options: RunOptions = REALISTIC_OPTIONS,
    pieces: bool = True,
    progress: bool = False,
) -> tuple[pd.DataFrame, dict]:
    """Every gait on every terrain of the budget: ``budget.seeds`` walks of ``budget.duration``
    s (seeds ``LONG_SEED + 1000 x terrain index + walk``, the same for every gait and profile)
    under ``options``, every gait's walks of a terrain in one rollout. Returns the per-walk
    metrics and, per gait name, the walks in pieces of ``budget.piece`` s (``pieces=False``:
    no pieces, an empty dict: the ablation needs the costs only)."""
    check_type(options, "options", RunOptions)
    jobs = [(g, t) for g in gaits for t in budget.terrains]
    if progress:
        from tqdm.auto import tqdm

        jobs = tqdm(jobs, desc=f"long walks ({options.physics})", unit="terrain x gait")
    frames, parts = [], {g.name: [] for g in gaits}
    for g, t in jobs:
        seeds = [LONG_SEED + 1000 * TERRAIN_NAMES.index(t) + i for i in range(budget.seeds)]
        b = walk_batch(g, t, seeds, budget.duration, options,
                       piece=budget.piece if pieces else None)  # fmt: skip
        frames.append(b.metrics)
        parts[g.name].append(b.runs)
    out = pd.concat(frames, ignore_index=True)
    return out, ({g: _concat(r) for g, r in parts.items()} if pieces else {})


def best_fixed_gait(summary: pd.DataFrame) -> str:
    """The gait of lowest mean cost over the terrains (a gait that ever failed everywhere on a
    terrain has an infinite mean): the best a robot that cannot tell terrains apart can do."""
    mean = summary.pivot_table(index="gait", columns="terrain", values="cost").mean(axis=1)
    return str(mean.idxmin())


def gait_study(
    budget: GaitBudget, *, options: RunOptions = REALISTIC_OPTIONS, progress: bool = False
) -> GaitStudy:
    """Stages 1-3 of the module docstring (cached), every walk under ``options`` (its
    ``physics``: the profile, lpzrobots' by default)."""
    found = search(budget, options=options, progress=progress)
    names = candidates(found, budget)
    gaits = {n: found.gaits[n] for n in names}
    walks, training = long_walks(list(gaits.values()), budget, options=options,
                                 progress=progress)  # fmt: skip
    summary = summarise(walks, robot_mass())
    best = best_per_terrain(summary, DEFAULT_GAIT)
    table = best.best_gait.to_dict()
    fixed = best_fixed_gait(summary)
    return GaitStudy(
        budget=budget,
        search=found,
        gaits=gaits,
        walks=walks,
        summary=summary,
        best=best,
        table=table,
        best_fixed=fixed,
        distinct=distinct_best(summary),
        gain=choice_gain(walks, table, fixed),
        training=training,
        options=options,
    )


def fit_classifiers(study: GaitStudy, online_budget, gaits=None) -> tuple[dict, pd.DataFrame]:
    """One online classifier per gait (default: the table's gaits, the default tripod and the
    best fixed gait), trained on that gait's long walks in pieces
    (:func:`~thesislib.experiments.online.classifier.fit_online`, deterministic). Returns
    ``{gait name: OnlineClassifier}`` and a table of their accuracies.

    The pieces of one walk are separate runs to the train / validation / test split, so a
    walk's pieces can fall on both sides: the test accuracy here is somewhat optimistic; the
    missions' walks are fresh.
    """
    from ..online.classifier import fit_online

    if gaits is None:
        gaits = sorted({DEFAULT_GAIT, study.best_fixed, *study.table.values()})
    out, rows = {}, []
    for g in gaits:
        clf, info = fit_online(study.training[g], online_budget)
        out[g] = clf
        rows.append({"gait": g, "pieces": len(study.training[g]), **clf.info})
    return out, pd.DataFrame(rows).set_index("gait")
