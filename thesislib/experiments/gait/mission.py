"""The fair mission: cross a course of terrain patches within a time budget (beyond the thesis).

A :class:`Mission` (:func:`mission`) is a seeded course of ``n`` terrain strips
(:func:`~thesislib.sim.course.strip_course`'s draw: strips 0.6-0.9 m long across the walking
direction, :data:`WIDTH` wide, neighbours differ, the robot dropped 0.4 m into the first one), a **finish
line** at the far edge of the n-th strip (the strip beyond is a run-out) and a **time budget** of
:data:`TIME_FACTOR` times what the thesis's tripod needs at its nominal speed (0.05 m/s,
:data:`~thesislib.sim.course.NOMINAL_SPEED`): a gait must average at least half of it.

:func:`mission_outcome` judges one walk: it **finishes** when the trunk crosses the finish line
before it falls (the fall rule of :mod:`.walks`: the trunk tilted beyond 60 degrees), before
the simulation breaks down, before the trunk leaves the ground and within the budget; anything
else **fails** the mission. The energy is counted from the drop to the finish (or to the failure,
or to the end of the budget). **Mission cost** (:func:`mission_costs`): the electrical energy of
all missions over the metres of the finished ones (kJ per delivered metre): a failed mission's
energy is spent and its distance is not delivered, i.e. it has to be walked again. The falls
are reported beside the cost.

:func:`run_missions` walks the same courses (same seed: ground, noise, start) with the switching
controller on the filtered classifier, the oracle, the best single fixed gait and the default
tripod (and the switching controller with other dwell times).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from ... import store
from ...checks import check_count, check_seed
from ...config import data_dir
from ...robot.gaits import get_gait
from ...robot.servo import SERVO
from ...sim import REALISTIC_OPTIONS, RunOptions, model_hash
from ...sim.course import (
    FOOTPRINT_RADIUS,
    MAX_SPEED,
    NOMINAL_SPEED,
    CourseLayout,
    strip_course,
)
from ...sim.walk import simulate_course
from .budget import DEFAULT_GAIT
from .controllers import DWELL, FilteredSwitching, Oracle
from .stats import ratio_interval
from .walks import FALL_TILT, SPEED_BOUND, TICK

__all__ = [
    "TIME_FACTOR",
    "WIDTH",
    "OUTCOMES",
    "CONTROLLERS",
    "Mission",
    "mission",
    "mission_outcome",
    "run_missions",
    "mission_costs",
]

_VERSION = 2
#: The time budget over the time the thesis's tripod needs at its nominal speed.
TIME_FACTOR = 2.0
#: m, the strips' width: a gait that curves fails by missing the finish line in time (its path,
#: and its energy, grow), not by a side edge. (The online study's 4 m strips let 6 of 20
#: missions of the best fixed gait leave the course sideways within 3 m.)
WIDTH = 12.0
OUTCOMES = ("finished", "fell", "timeout", "off_course", "sim_error")
CONTROLLERS = ("switching", "oracle", "best_fixed", "default")


@dataclass(frozen=True)
class Mission:
    """A course with a finish line and a time budget.

    Attributes
    ----------
    layout : CourseLayout
        Its ``duration`` is the time budget.
    finish : float
        x of the finish line (m): the far edge of the last counted strip.
    distance : float
        From the start to the finish line (m).
    seed : int
    """

    layout: CourseLayout
    finish: float
    distance: float
    seed: int

    @property
    def budget(self) -> float:
        """The time budget (s)."""
        return self.layout.duration


def mission(seed: int, n_patches: int = 4, terrains=None) -> Mission:
    """The seeded :class:`Mission` of ``n_patches`` strips (module docstring)."""
    seed = check_seed(seed)
    n = check_count(n_patches, "n_patches")
    drawn = strip_course(seed, n + 1, terrains, width=WIDTH)
    start = drawn.start
    finish = drawn.patches[n - 1].x1
    distance = finish - start[0]
    ticks = np.ceil(TIME_FACTOR * distance / NOMINAL_SPEED / TICK)
    duration = round(float(ticks) * TICK, 1)
    last = drawn.patches[n]
    # the run-out: long enough for the fastest gaits to walk on after the finish for the rest
    # of the budget (what happens after the finish does not count; falling off would only
    # break the simulation)
    reach = start[0] + max(MAX_SPEED, SPEED_BOUND) * duration + FOOTPRINT_RADIUS + 0.05
    patches = (*drawn.patches[:n], replace(last, x1=max(last.x1, reach)))
    layout = CourseLayout(patches, start, drawn.heading, duration, drawn.terrain_noise)
    return Mission(layout, float(finish), float(distance), seed)


def _first(mask: np.ndarray) -> int:
    i = np.flatnonzero(mask)
    return int(i[0]) if len(i) else -1


def mission_outcome(run, m: Mission) -> dict:
    """How a walk did on its mission (module docstring).

    Returns ``outcome`` (one of :data:`OUTCOMES`), ``finished`` (bool), ``fell`` (bool),
    ``end_tick``, ``time`` (s), ``delivered`` (m: the mission's distance when finished, else 0),
    ``electrical``, ``copper``, ``motion``, ``idle``, ``mechanical`` (J, from the start to
    ``end_tick``) and ``switches`` (gait changes before it).
    """
    n = len(run.truth)
    x = run.extras["trunk_pos"][:, 0].astype(float)
    z = run.extras["trunk_zaxis"][:, 2].astype(float)
    events = {
        "finished": _first(x >= m.finish),
        "fell": _first(~(z >= np.cos(np.radians(FALL_TILT)))),
        "off_course": _first(run.truth < 0),
        "sim_error": run.sound_ticks if run.sound_ticks < n else -1,
    }
    happened = {k: t for k, t in events.items() if t >= 0}
    if happened:
        # at one tick, a failure beats the finish line
        outcome = min(happened, key=lambda k: (happened[k], k == "finished"))
        end = happened[outcome] + (1 if outcome == "finished" else 0)
    else:
        outcome, end = "timeout", n
    parts = np.nan_to_num(run.electrical_parts[:end]).sum(axis=0)
    gi = run.gait_index[:end]
    return {
        "outcome": outcome,
        "finished": outcome == "finished",
        "fell": outcome == "fell",
        "end_tick": int(end),
        "time": end * TICK,
        "delivered": m.distance if outcome == "finished" else 0.0,
        "electrical": float(parts.sum()),
        "copper": float(parts[0]),
        "motion": float(parts[1]),
        "idle": float(parts[2]),
        "mechanical": float(np.nan_to_num(run.energy[:end]).sum()),
        "switches": int((gi[1:] != gi[:-1]).sum()) if len(gi) > 1 else 0,
    }


#: The first try of a mission walk lasts this share of the time budget (:func:`_walk_to_end`).
FIRST_TRY = 1 / 3


def _walk_to_end(m: Mission, options, gait=None, make=None):
    """A walk of mission ``m`` (``gait``, or the controller ``make(layout)`` builds), long enough
    for its outcome: first :data:`FIRST_TRY` of the budget, the whole budget only when that
    walk's outcome is not decided well before its end. The walk's draws do not depend on its
    length (a shorter walk is a prefix of the longer one) and the terrain under the trunk is
    judged on its path averaged over one CPG period (centred), so an outcome decided more than a
    period before the short walk's end is the full walk's: the same outcome, tick and energy.
    Returns ``(CourseRun, outcome dict, controller or None)``."""
    from ...robot.cpg import cpg_period

    short = round(m.budget * FIRST_TRY, 1)
    for duration in (short, m.budget) if short < m.budget else (m.budget,):
        lay = replace(m.layout, duration=duration)
        ctl = None if make is None else make(lay)
        if ctl is None:
            run = simulate_course(lay, m.seed, options, gait=gait, keep_trajectory=False)
        else:
            run = simulate_course(lay, m.seed, options, controller=ctl, keep_trajectory=False)
        out = mission_outcome(run, replace(m, layout=lay))
        gaits = ctl.gaits if ctl is not None else (get_gait(gait),)
        margin = max(int(round(cpg_period(g.cpg))) for g in gaits) + 2
        if duration >= m.budget or (out["outcome"] != "timeout"
                                    and out["end_tick"] + margin <= lay.n_samples):  # fmt: skip
            return run, out, ctl
    raise AssertionError("unreachable")


def _walks(m: Mission, table, best_fixed, classifiers, options, dwells):
    """Every controller's walk of one mission: name -> (outcome dict, controller or None)."""
    out = {}
    for d in dwells:
        name = "switching" if d == DWELL else f"switching_dwell{d:g}"
        make = lambda _, d=d: FilteredSwitching(table, classifiers, dwell=d, default=best_fixed)  # noqa: E731
        out[name] = _walk_to_end(m, options, make=make)[1:]
    out["oracle"] = _walk_to_end(
        m, options, make=lambda lay: Oracle(table, lay, default=best_fixed)
    )[1:]
    for name, g in (("best_fixed", best_fixed), ("default", DEFAULT_GAIT)):
        out[name] = _walk_to_end(m, options, gait=g)[1:]
    return out


def run_missions(
    table: dict,
    best_fixed,
    classifiers: dict,
    n_courses: int,
    n_patches: int,
    seed: int,
    terrains=None,
    options: RunOptions = REALISTIC_OPTIONS,
    *,
    dwells=(DWELL,),
    progress: bool = False,
    cache: bool = True,
) -> pd.DataFrame:
    """Every controller on ``n_courses`` missions of seeds ``seed + i`` (cached per mission).

    ``table``: terrain -> gait of the switching controller and the oracle; ``best_fixed``: the
    one gait walked throughout, also the switching controller's gait before its first decision
    (and both controllers' gait off the table's terrains); ``classifiers``: gait name -> online classifier; ``dwells``:
    the switching controller's dwell times (:data:`~.controllers.DWELL` is ``"switching"``,
    others ``"switching_dwell<d>"``). Returns one row per (course, controller): ``course,
    seed, controller, terrains, distance, budget`` and :func:`mission_outcome`'s columns.
    """
    check_count(n_courses, "n_courses")
    seed = check_seed(seed)
    dwells = tuple(float(d) for d in dwells)
    if DWELL not in dwells:
        dwells = (DWELL, *dwells)
    table_gaits = {t: get_gait(g) for t, g in table.items()}
    best = get_gait(best_fixed)
    cfg = {
        "table": {t: g.__dict__ for t, g in sorted(table_gaits.items())},
        "best_fixed": best.__dict__,
        "patches": int(n_patches),
        "terrains": None if terrains is None else list(terrains),
        "options": options,
        "dwells": list(dwells),
        "time_factor": TIME_FACTOR,
        "fall_tilt": FALL_TILT,
        "servo": SERVO,
        "model": model_hash(),
    }
    it = range(int(n_courses))
    if progress:
        from tqdm.auto import tqdm

        it = tqdm(it, desc="missions", unit="course")
    frames = []
    for c in it:
        m = mission(seed + c, n_patches, terrains)

        def compute(m=m):
            rows = []
            walks = _walks(m, table_gaits, best, classifiers, options, dwells)
            for name, (outcome, _) in walks.items():
                rows.append({"controller": name, **outcome})
            return pd.DataFrame(rows)

        if not cache:
            df = compute()
        else:
            df = _cached(m, cfg, classifiers, compute)
        df.insert(0, "course", c)
        df.insert(1, "seed", m.seed)
        df["terrains"] = " -> ".join(m.layout.terrains[:n_patches])
        df["distance"] = m.distance
        df["budget"] = m.budget
        frames.append(df)
    return pd.concat(frames, ignore_index=True)


def _cached(m: Mission, cfg: dict, classifiers: dict, compute) -> pd.DataFrame:
    return store.cached(
        data_dir() / "gait" / "missions",
        f"mission-{m.seed}",
        stage="gait_mission",
        version=_VERSION,
        config={**cfg, "seed": m.seed, "layout": m.layout},
        inputs={"classifiers": classifiers},
        compute=compute,
        encode=lambda df: store.Entry({}, {"records": df.to_dict(orient="records")}),
        decode=lambda e: pd.DataFrame.from_records(e.meta["records"]),
    )


def mission_costs(results: pd.DataFrame) -> pd.DataFrame:
    """Per controller: ``cost, cost_lo, cost_hi`` (kJ per delivered metre, 95 % bootstrap over
    the courses), ``mech_cost`` (J per delivered metre), ``missions``, ``finished``, ``falls``
    (missions that fell), ``failures``, ``time`` (mean s of the finished missions), ``speed``
    (m/s over the finished missions), ``switches`` (mean), ``copper_share``."""
    rows = []
    for name, d in results.groupby("controller", sort=False):
        est, lo, hi = ratio_interval(d.electrical, d.delivered, ("mission", name))
        fin = d[d.finished]
        rows.append(
            {
                "controller": name,
                "cost": est / 1e3,
                "cost_lo": lo / 1e3,
                "cost_hi": hi / 1e3,
                "mech_cost": d.mechanical.sum() / d.delivered.sum()
                if d.delivered.sum()
                else np.inf,
                "missions": len(d),
                "finished": int(d.finished.sum()),
                "falls": int(d.fell.sum()),
                "failures": int((~d.finished).sum()),
                "time": float(fin.time.mean()) if len(fin) else np.nan,
                "speed": float(fin.delivered.sum() / fin.time.sum()) if len(fin) else 0.0,
                "switches": float(d.switches.mean()),
                "copper_share": float(d.copper.sum() / d.electrical.sum()),
            }
        )
    return pd.DataFrame(rows).set_index("controller")
