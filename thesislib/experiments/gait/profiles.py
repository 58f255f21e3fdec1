"""The gait study on both physics profiles, the ablation and the recorded mission.

- :func:`profile_options`: the realistic protocol (:data:`~thesislib.sim.REALISTIC_OPTIONS`) on
  a physics profile (:data:`~thesislib.sim.profiles.PROFILES`).
- :func:`population`: the search's initial population on a profile (the cost landscape
  without a search: what notebook 12 walks on lpzrobots' profile, shared with the search's
  first stage).
- :func:`on_profile`: a study's candidate gaits walked long on another profile, as a study
  of that profile (notebook 12: the field study's candidates on lpzrobots' physics, with
  pieces for its classifiers and missions; on the ablation's profiles, fewer walks, no pieces).
- :func:`ablation`: the candidates' long walks on every profile (lpzrobots', datasheet servos
  alone, yielding ground alone, both), the first ``seeds`` walks of each: what each part of the
  field profile changes in the best gait per terrain, the number of clearly best gaits and the
  saving of the per-terrain choice. Only the candidates walk (no search per profile).
- :func:`landscape`: the search walks' cost against the CPG frequency and the lift (the CTr
  amplitude p2), per terrain: where servo limits and sinkage move the cheapest gait.
- :func:`switching_mission`: the mission to record: the first of the computed missions in which
  the switching controller switched and the robot stayed on the course; when none did, the
  next seeds are walked (the switching controller only) until one does.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pandas as pd

from ...checks import check_count
from ...sim import REALISTIC_OPTIONS, RunOptions
from ...sim.model import robot_mass
from ...sim.profiles import PROFILES, check_profile
from ...sim.walk import simulate_course
from .budget import DEFAULT_GAIT, LONG_SEED, GaitBudget
from .choice import GaitStudy, best_fixed_gait, long_walks
from .controllers import FilteredSwitching
from .mission import mission, mission_outcome
from .search import SearchResult, _walk, initial_population
from .stats import best_per_terrain, choice_gain, distinct_best, summarise

__all__ = [
    "ABLATION",
    "profile_options",
    "population",
    "on_profile",
    "ablation",
    "landscape",
    "switching_mission",
]

#: The ablation's profiles, from lpzrobots' world to the field profile (one part at a time).
ABLATION: tuple[str, ...] = ("lpzrobots", "field_servos", "field_ground", "field")


def profile_options(physics: str, options: RunOptions = REALISTIC_OPTIONS) -> RunOptions:
    """``options`` on the physics profile ``physics`` (``ValueError`` naming an unknown one)."""
    return replace(options, physics=check_profile(physics))


def population(budget: GaitBudget, options: RunOptions, *, progress: bool = False) -> SearchResult:
    """The search's initial population (:func:`~.search.initial_population`) walked on every
    terrain under ``options``, one search walk each (the walks :func:`~.search.search` starts
    with, cached and shared with it): the cost landscape of a profile without its search."""
    pop = initial_population(budget)
    terrains = tuple(budget.terrains)
    it = terrains
    if progress:
        from tqdm.auto import tqdm

        it = tqdm(terrains, desc=f"gait population ({options.physics})", unit="terrain")
    walks = pd.concat([_walk(pop, t, budget, "initial", t, 0, options=options) for t in it],
                      ignore_index=True)  # fmt: skip
    winners = {t: str(walks[walks.terrain == t].groupby("gait").cost.mean().idxmin())
               for t in terrains}  # fmt: skip
    return SearchResult(walks, {g.name: g for g in pop}, winners, terrains, ())


def on_profile(study: GaitStudy, budget: GaitBudget, physics: str, *, seeds: int | None = None,
               pieces: bool = True, progress: bool = False) -> GaitStudy:  # fmt: skip
    """``study``'s candidate gaits walked long on the physics profile ``physics`` (the same
    seeds: ``seeds`` walks per terrain and gait, default the budget's), summarised as a
    :class:`~.choice.GaitStudy` of that profile (its search is ``study``'s: the candidates come
    from it). ``pieces=False``: no training pieces (no classifiers)."""
    options = profile_options(physics, study.options)
    b = budget if seeds is None else replace(budget, seeds=check_count(seeds, "seeds"))
    walks, training = long_walks(list(study.gaits.values()), b, options=options, pieces=pieces,
                                 progress=progress)  # fmt: skip
    summary = summarise(walks, robot_mass())
    best = best_per_terrain(summary, DEFAULT_GAIT)
    table = best.best_gait.to_dict()
    fixed = best_fixed_gait(summary)
    return GaitStudy(budget=b, search=study.search, gaits=dict(study.gaits), walks=walks,
                     summary=summary, best=best, table=table, best_fixed=fixed,
                     distinct=distinct_best(summary), gain=choice_gain(walks, table, fixed),
                     training=training, options=options)  # fmt: skip


def ablation(studies: dict, seeds: int) -> dict:
    """The ablation's table from the long walks of the same candidates on every profile of
    :data:`ABLATION` (``studies``: profile -> :class:`~.choice.GaitStudy`, e.g. of
    :func:`on_profile`), each cut to its first ``seeds`` walks per terrain and gait (equal
    samples: the intervals, and so what counts as clearly best, compare).

    Returns ``{"summary": DataFrame (profile, terrain, gait, stats.summarise columns),
    "table": DataFrame, one row per profile: distinct (gaits clearly best on >= 2 terrains),
    wins, best_gaits (different best gaits), separated (terrains whose best is clear of the
    runner-up), best fixed gait, the per-terrain choice's saving against it with its interval,
    walks, falls, beyond (share of joint-steps beyond the datasheet's torque-speed line)}``.
    """
    seeds = check_count(seeds, "seeds")
    missing = [p for p in ABLATION if p not in studies]
    if missing:
        raise ValueError(
            f"the ablation needs a study of every profile {ABLATION}; missing {missing}"
        )
    frames, rows = [], []
    for p in ABLATION:
        w = studies[p].walks
        walks = w[((w.seed - LONG_SEED) % 1000 < seeds).to_numpy()]
        summary = summarise(walks, robot_mass())
        best = best_per_terrain(summary, DEFAULT_GAIT)
        fixed = best_fixed_gait(summary)
        gain = choice_gain(walks, best.best_gait.to_dict(), fixed)
        k, wins = distinct_best(summary)
        frames.append(summary.assign(profile=p))
        rows.append(
            {
                "profile": p,
                "distinct": k,
                "wins": "; ".join(f"{g}: {', '.join(t)}" for g, t in wins.items()) or "-",
                "best_gaits": int(best.best_gait.nunique()),
                "separated": int(best.separated.sum()),
                "best_fixed": fixed,
                "gain": gain["gain"],
                "gain_lo": gain["gain_lo"],
                "gain_hi": gain["gain_hi"],
                "walks": len(walks),
                "falls": int(walks.fell.sum()),
                "beyond": float(walks.beyond.mean()),
            }
        )
    summary = pd.concat(frames, ignore_index=True)
    cols = ["profile"] + [c for c in summary.columns if c != "profile"]
    return {"summary": summary[cols], "table": pd.DataFrame(rows).set_index("profile")}


def landscape(found: SearchResult) -> pd.DataFrame:
    """The search walks that delivered distance, with their gait's ``frequency``, ``lift`` (p2,
    the CTr amplitude), ``stride`` (p1) and ``pattern``: one row per walk (``terrain, gait,
    cost`` (J/m), ``speed``)."""
    from .search import pattern_of

    w = found.walks[np.isfinite(found.walks.cost)].copy()
    g = found.gaits
    w["frequency"] = [g[n].frequency for n in w.gait]
    w["lift"] = [g[n].p2 for n in w.gait]
    w["stride"] = [g[n].p1 for n in w.gait]
    w["pattern"] = [pattern_of(g[n]) for n in w.gait]
    return w[["terrain", "gait", "pattern", "frequency", "lift", "stride", "cost", "speed"]]


def switching_mission(study: GaitStudy, classifiers: dict, results: pd.DataFrame,
                      budget: GaitBudget, seed: int, *, max_extra: int = 40) -> dict:  # fmt: skip
    """The mission to record (module docstring): ``{"seed", "course", "computed" (bool: one of
    ``results``' missions), "row" (its outcome)}``; ``results``: :func:`~.mission.run_missions`
    of the study's missions of seeds ``seed + course``. Raises ``RuntimeError`` when none of
    ``max_extra`` further missions switches on the course."""
    check_count(max_extra, "max_extra", 0)
    sw = results[results.controller == "switching"]
    ok = sw[(sw.switches > 0) & (sw.outcome != "off_course")]
    if len(ok):
        row = ok.iloc[0]
        return {"seed": int(row.seed), "course": int(row.course), "computed": True,
                "row": row.to_dict()}  # fmt: skip
    n = int(results.course.max()) + 1 if len(results) else 0
    for c in range(n, n + max_extra):
        m = mission(seed + c, budget.course_patches, budget.terrains)
        ctl = FilteredSwitching(study.table_gaits, classifiers, default=study.fixed_gait)
        run = simulate_course(m.layout, m.seed, study.options, controller=ctl,
                              keep_trajectory=False)  # fmt: skip
        out = mission_outcome(run, m)
        if out["switches"] > 0 and out["outcome"] != "off_course":
            return {"seed": m.seed, "course": c, "computed": False, "row": out}
    raise RuntimeError(
        f"no mission of seeds {seed}..{seed + n + max_extra - 1} on {study.physics!r} physics "
        "in which the switching controller switched and stayed on the course"
    )


assert set(ABLATION) <= set(PROFILES)
