"""Evaluating an online classifier on walks across terrain patches (notebook 11).

- :func:`detection_times`: time to detect a new terrain after each boundary of a walk;
- :func:`course_layouts` / :func:`simulate_courses`: the seeded evaluation courses
  (:func:`thesislib.sim.course.strip_course`, never used in training);
- :func:`evaluate_courses`: per-tick predictions, accuracy and detection times of classifiers
  (:class:`CourseEvaluation`);
- :func:`tick_time`: per-tick inference time (network alone, and with the feature update);
- :func:`feet_truth`: the terrain under the feet (a boundary is the tick at which at least 4
  of the 6 feet stand on the new patch), beside the trunk's (``CourseRun.truth``);
- :func:`single_terrain_walks`: long walks on one fresh patch each (false switches, unseen
  heightfields).

Decisions (raw winners, debouncing, majority, the HMM filter) are
:func:`~thesislib.experiments.online.filtering.decide`'s rules; :func:`evaluate_courses` takes
one and a truth (``"feet"`` or ``"trunk"``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ...checks import check_count, check_number, check_type
from ...features.online import sliding_features
from ...robot.cpg import TABLE_4_2, cpg_period
from ...sim import REALISTIC_OPTIONS, RunOptions
from ...sim.course import (
    OUTDOOR_BEHIND,
    OUTDOOR_LENGTH,
    OUTDOOR_WIDTH,
    CourseLayout,
    Patch,
    strip_course,
)
from ...sim.walk import CourseRun, simulate_course
from ...terrains import TERRAIN_NAMES, check_terrain
from .classifier import OnlineClassifier
from .data import channels
from .filtering import decide

__all__ = [
    "DETECTION_HOLD",
    "COURSE_SEED",
    "MIN_VISIT",
    "detection_times",
    "CourseEvaluation",
    "course_layouts",
    "simulate_courses",
    "evaluate_courses",
    "tick_time",
    "GAIT_PERIOD",
    "FEET_ON_PATCH",
    "feet_truth",
    "six_feet_since",
    "evaluate_beliefs",
    "single_terrain_walks",
    "sensor_tick_time",
    "OUTDOOR",
]

#: The CPG's period (s) at the default tripod (about 2.65 s): latencies in gait periods.
GAIT_PERIOD = cpg_period(TABLE_4_2) * 0.1
#: A boundary is crossed when this many of the 6 feet stand on the new patch.
FEET_ON_PATCH = 4

#: A terrain counts as detected once the prediction has named it for this many ticks in a row
#: (1 s at 10 Hz), or until the walk or the patch ends.
DETECTION_HOLD = 10
#: Base seed of the evaluation courses (never used for training runs).
COURSE_SEED = 50_000
#: A boundary counts for the time to detect when the robot then stays on the new patch at least
#: this long (s): the p90 target (4 s) plus the 1 s hold. The open-loop robot wanders on outdoor
#: courses; a shorter visit (4 of 6 feet on a patch, then back) is a *brief visit*, counted apart
#: (no decision could both meet the target and hold for a second on it).
MIN_VISIT = 5.0


def detection_times(
    pred: np.ndarray, truth: np.ndarray, tick: float = 0.1, hold: int = DETECTION_HOLD
) -> pd.DataFrame:
    """Time to detect each terrain change of a walk.

    Parameters
    ----------
    pred : ndarray, shape (n_ticks,), int
        Predicted terrain per tick (-1 where there is no prediction yet).
    truth : ndarray, shape (n_ticks,), int
        True terrain per tick (under the trunk; -1 off the ground).
    tick : float
        Seconds per tick.
    hold : int
        Ticks the prediction must name the new terrain in a row (fewer when the patch or walk
        ends first).

    Returns
    -------
    DataFrame
        One row per boundary: ``tick`` (first tick on the new terrain), ``from``, ``to``,
        ``detect_s`` (seconds from the boundary to the first tick of the run of correct
        predictions; inf if never detected before the next boundary or the end), ``visit_s``
        (seconds on the new terrain until the next boundary or the walk's end).
    """
    tick = check_number(tick, "tick", above=0.0, hint="seconds per tick")
    hold = check_count(hold, "hold", hint="ticks the prediction must name the new terrain")
    pred = np.asarray(pred)
    truth = np.asarray(truth)
    if pred.shape != truth.shape or pred.ndim != 1:
        raise ValueError(
            f"pred and truth must be equal 1-D shapes, got {pred.shape}, {truth.shape}"
        )
    for name, a in (("pred", pred), ("truth", truth)):
        if a.dtype.kind not in "iu" and not (
            a.dtype.kind == "f" and np.isfinite(a).all() and (a == np.round(a)).all()
        ):
            raise ValueError(f"{name} must hold terrain indices (integers), got dtype {a.dtype}")
    change = np.flatnonzero((truth[1:] != truth[:-1]) & (truth[1:] >= 0) & (truth[:-1] >= 0)) + 1
    ends = np.append(change[1:], len(truth))[: len(change)]  # none when the walk never changes
    rows = []
    for b, end in zip(change, ends, strict=True):
        new = truth[b]
        ok = pred[b:end] == new
        found = np.inf
        for i in np.flatnonzero(ok):
            need = min(hold, end - (b + i))
            if ok[i : i + need].all():
                found = i * tick
                break
        rows.append({"tick": int(b), "from": int(truth[b - 1]), "to": int(new), "detect_s": found,
                     "visit_s": (end - b) * tick})  # fmt: skip
    out = pd.DataFrame(rows, columns=["tick", "from", "to", "detect_s", "visit_s"])
    # typed also when empty (a walk without a boundary), so concatenations stay numeric
    return out.astype({"tick": np.int64, "from": np.int64, "to": np.int64, "detect_s": float,
                       "visit_s": float})  # fmt: skip


@dataclass(frozen=True)
class CourseEvaluation:
    """Per-tick predictions over courses (:func:`evaluate_courses`).

    Attributes
    ----------
    ticks : DataFrame
        One row per tick with a prediction: ``course``, ``tick``, ``time``, ``truth``, ``pred``,
        ``confidence`` (the winning output's share), ``since`` (seconds since the last boundary,
        or since the start on the first patch).
    detections : DataFrame
        :func:`detection_times` of every course, with a ``course`` column.
    runs : list of CourseRun
    """

    ticks: pd.DataFrame
    detections: pd.DataFrame
    runs: list = field(repr=False)

    @property
    def accuracy(self) -> float:
        t = self.ticks
        return float((t.truth == t.pred).mean())

    def settled_on_patch(self, after: float = GAIT_PERIOD) -> float:
        """Per-tick accuracy over the ticks at least ``after`` seconds (default one stride)
        after all six feet first stood on the current patch (the feet's truth), up to the next
        boundary: the robot wholly on one patch (the ticks need the ``six_since`` column,
        :func:`evaluate_beliefs`)."""
        t = self.ticks[self.ticks.six_since >= after]
        return float((t.truth == t.pred).mean())

    def settled_accuracy(self, after: float = 4.0) -> float:
        """Per-tick accuracy over ticks at least ``after`` seconds past the last boundary (a
        40-step window lies wholly on the trunk's terrain after 4 s)."""
        t = self.ticks[self.ticks.since >= after]
        return float((t.truth == t.pred).mean())

    def counted(self, min_visit: float = MIN_VISIT) -> pd.DataFrame:
        """The detections of boundaries whose visit lasts at least ``min_visit`` seconds."""
        return self.detections[self.detections.visit_s >= min_visit]

    def detect_quantile(self, q: float, min_visit: float = MIN_VISIT) -> float:
        """Quantile ``q`` of the time to detect over :meth:`counted` boundaries (inf counts as
        never; NaN when there is none)."""
        d = self.counted(min_visit).detect_s
        return float(np.quantile(d, q, method="inverted_cdf")) if len(d) else float("nan")

    @property
    def median_detect(self) -> float:
        return float(np.quantile(self.detections.detect_s, 0.5, method="inverted_cdf"))

    @property
    def p90_detect(self) -> float:
        return float(np.quantile(self.detections.detect_s, 0.9, method="inverted_cdf"))


#: :func:`course_layouts`' keywords for courses of outdoor patch sizes (2-6 m strips, 30 m wide,
#: 5 m of ground behind the start; :data:`~thesislib.sim.course.OUTDOOR_LENGTH`).
OUTDOOR = {"length": OUTDOOR_LENGTH, "width": OUTDOOR_WIDTH, "behind": OUTDOOR_BEHIND}


def course_layouts(n: int, n_patches: int, seed: int = COURSE_SEED, **strips) -> list:
    """The seeded evaluation layouts (:func:`~thesislib.sim.course.strip_course` with
    ``strips``, e.g. :data:`OUTDOOR`; default its 0.6-0.9 m strips)."""
    n = check_count(n, "n", hint="courses")
    return [strip_course(seed + i, n_patches, **strips) for i in range(n)]


def simulate_courses(
    n: int,
    n_patches: int,
    seed: int = COURSE_SEED,
    options: RunOptions = REALISTIC_OPTIONS,
    **strips,
) -> list[CourseRun]:
    """Walks across :func:`course_layouts`, course ``i`` simulated with seed ``seed + i``;
    walks that flipped or left the ground are left out."""
    out = []
    for i, layout in enumerate(course_layouts(n, n_patches, seed, **strips)):
        run = simulate_course(layout, seed + i, options, keep_trajectory=False)
        if run.reason == 0:
            out.append(run)
    return out


def feet_truth(run: CourseRun, min_feet: int = FEET_ON_PATCH) -> np.ndarray:
    """The terrain the robot stands on at each tick (n_ticks,): that of the patch under at least
    ``min_feet`` of its 6 feet (the extra channel ``foot_pos``); while no patch has that many,
    the last one that had (at the start: the trunk's terrain); -1 off the ground."""
    check_type(run, "run", CourseRun)
    min_feet = check_count(min_feet, "min_feet", maximum=6)
    feet = np.asarray(run.extras["foot_pos"], dtype=float).reshape(len(run.truth), 6, 3)
    under = run.layout.terrain_at(feet[..., :2])  # (n_ticks, 6)
    out = np.empty(len(run.truth), dtype=int)
    cur = int(run.truth[0])
    for i, row in enumerate(under):
        vals, counts = np.unique(row, return_counts=True)
        best = vals[counts.argmax()]
        if counts.max() >= min_feet:
            cur = int(best)
        out[i] = cur
    return out


def _since(truth: np.ndarray) -> np.ndarray:
    change = np.flatnonzero((truth[1:] != truth[:-1]) & (truth[1:] >= 0) & (truth[:-1] >= 0)) + 1
    bnd = np.r_[0, change]
    idx = np.arange(len(truth))
    return (idx - bnd[np.searchsorted(bnd, idx, side="right") - 1]) * 0.1


def six_feet_since(run: CourseRun, truth: np.ndarray) -> np.ndarray:
    """Seconds (n_ticks,) since all six feet first stood on the patch of ``truth`` (the terrain
    decided per tick) during its current stretch; -1 while they have not (yet)."""
    check_type(run, "run", CourseRun)
    feet = np.asarray(run.extras["foot_pos"], dtype=float).reshape(len(run.truth), 6, 3)
    under = run.layout.terrain_at(feet[..., :2])  # (n_ticks, 6)
    truth = np.asarray(truth)
    all6 = (under == truth[:, None]).all(axis=1) & (truth >= 0)
    out = np.full(len(truth), -1.0)
    start = -1
    for i in range(len(truth)):
        if i and truth[i] != truth[i - 1]:
            start = -1
        if start < 0 and all6[i]:
            start = i
        if start >= 0:
            out[i] = (i - start) * 0.1
    return out


def evaluate_beliefs(
    beliefs: list, runs: list[CourseRun], truth: str = "feet", decisions: list | None = None
) -> CourseEvaluation:
    """:class:`CourseEvaluation` of per-tick beliefs (one (n_ticks, n_classes) array per run,
    NaN rows where there is none), decided by their argmax (or given ``decisions``, one
    (n_ticks,) int array per run, -1 where none)."""
    from .filtering import winners

    if isinstance(runs, CourseRun) or not hasattr(runs, "__len__") or not len(runs):
        raise ValueError("runs must be a non-empty list of CourseRun (simulate_courses)")
    if len(beliefs) != len(runs):
        raise ValueError(f"beliefs must hold one array per run, got {len(beliefs)} for {len(runs)}")
    if truth not in ("trunk", "feet"):
        raise ValueError(f"truth must be 'trunk' or 'feet', got {truth!r}")
    ticks, dets = [], []
    for c, (run, src) in enumerate(zip(runs, beliefs, strict=True)):
        check_type(run, f"runs[{c}]", CourseRun, "a CourseRun (thesislib.sim.simulate_course)")
        src = np.asarray(src, dtype=float)
        if src.shape != (len(run.truth), len(TERRAIN_NAMES)):
            raise ValueError(
                f"beliefs[{c}] must be ({len(run.truth)}, {len(TERRAIN_NAMES)}), got {src.shape}"
            )
        pred = winners(src) if decisions is None else np.asarray(decisions[c], dtype=int)
        ok = pred >= 0
        conf = np.where(ok, np.nan_to_num(src).max(axis=1), np.nan)
        t = run.truth if truth == "trunk" else feet_truth(run)
        sel = ok & (t >= 0)
        six = six_feet_since(run, t) if "foot_pos" in run.extras else np.full(len(t), -1.0)
        ticks.append(
            pd.DataFrame(
                {
                    "course": c,
                    "tick": np.flatnonzero(sel),
                    "time": run.time[sel],
                    "truth": t[sel],
                    "pred": pred[sel],
                    "confidence": conf[sel],
                    "since": _since(t)[sel],
                    "six_since": six[sel],
                }
            )
        )
        d = detection_times(pred, t)
        d.insert(0, "course", c)
        dets.append(d)
    return CourseEvaluation(pd.concat(ticks, ignore_index=True), pd.concat(dets), list(runs))


def evaluate_courses(
    clfs: dict, runs: list[CourseRun], rule: str = "raw", truth: str = "trunk", **params
) -> dict[str, CourseEvaluation]:
    """Per-tick decisions and detection times of every classifier in ``clfs`` (name ->
    :class:`OnlineClassifier`) over the course runs.

    ``rule`` is a decision rule of :func:`~thesislib.experiments.online.filtering.decide`
    (``params`` its parameters; the filter's evidence weight follows each classifier's window);
    ``truth`` is ``"trunk"`` (the terrain under the trunk, ``CourseRun.truth``) or ``"feet"``
    (:func:`feet_truth`).
    """
    if not isinstance(clfs, dict) or not clfs:
        raise ValueError(
            f"clfs must be a non-empty dict name -> OnlineClassifier, got {clfs!r:.80}"
        )
    for name, clf in clfs.items():
        check_type(clf, f"clfs[{name!r}]", OnlineClassifier)
    if isinstance(runs, CourseRun) or not hasattr(runs, "__len__") or not len(runs):
        raise ValueError("runs must be a non-empty list of CourseRun (simulate_courses)")
    for i, run in enumerate(runs):
        check_type(run, f"runs[{i}]", CourseRun, "a CourseRun (thesislib.sim.simulate_course)")
    if truth not in ("trunk", "feet"):
        raise ValueError(f"truth must be 'trunk' or 'feet', got {truth!r}")
    out = {}
    for name, clf in clfs.items():
        beliefs, decisions = [], []
        for run in runs:
            p = clf.predict_run(run)
            pred, belief = decide(p, rule, window_ticks=clf.window, **params)
            beliefs.append(belief if belief is not None else p)
            decisions.append(pred)
        out[name] = evaluate_beliefs(beliefs, runs, truth, decisions)
    return out


def single_terrain_walks(
    terrains=None,
    duration: float = 60.0,
    seed: int = COURSE_SEED + 7_000,
    options: RunOptions = REALISTIC_OPTIONS,
    per_terrain: int = 1,
) -> list[CourseRun]:
    """Walks of ``duration`` seconds on one patch of each terrain (default all 14), each on a
    fresh terraced heightfield (never a training field), seeded ``seed + k`` for the ``k``-th
    walk; walks that flipped or left the ground are left out."""
    from ...sim.course import MAX_SPEED

    pool = list(TERRAIN_NAMES if terrains is None else terrains)
    for t in pool:
        check_terrain(t)
    duration = check_number(duration, "duration", above=0.0, hint="seconds")
    per_terrain = check_count(per_terrain, "per_terrain")
    length = MAX_SPEED * duration + 1.5
    out, k = [], 0
    for t in pool:
        for _ in range(per_terrain):
            layout = CourseLayout(
                (Patch(t, -0.75, length - 0.75, -2.0, 2.0),), start=(0.0, 0.0), heading=0.0,
                duration=duration,
            )  # fmt: skip
            run = simulate_course(layout, seed + k, options, keep_trajectory=False)
            k += 1
            if run.reason == 0:
                out.append(run)
    return out


def tick_time(clf: OnlineClassifier, run: CourseRun, repeat: int = 3) -> dict[str, float]:
    """Per-tick inference time (microseconds, best of ``repeat`` passes over the walk): the
    network alone on a ready feature vector (``network_us``), the tick with its feature update
    (``tick_us``) and the whole tick a robot runs: feature update, network and the HMM filter's
    update (``whole_us``; :class:`~thesislib.experiments.online.filtering.TerrainFilter` at
    :data:`~thesislib.experiments.online.filtering.HAZARD_PER_MIN`)."""
    from .filtering import HAZARD_PER_MIN, TerrainFilter, evidence_weight, hazard_per_tick

    check_type(clf, "clf", OnlineClassifier)
    check_type(run, "run", CourseRun)
    repeat = check_count(repeat, "repeat", hint="passes over the walk")
    ch = channels(run.values, run.extras, clf.channel_set)
    phase = run.phase
    F = sliding_features(ch, phase, clf.window, clf.n_bins)
    F = F[np.isfinite(F).all(axis=1)]
    best_net, best_tick, best_whole = np.inf, np.inf, np.inf
    hazard, evidence = hazard_per_tick(HAZARD_PER_MIN), evidence_weight(clf.window)
    for _ in range(repeat):
        st = clf.stepper()
        t0 = time.perf_counter()
        for f in F:
            st.forward(f)
        best_net = min(best_net, (time.perf_counter() - t0) / len(F))
        st = clf.stepper()
        t0 = time.perf_counter()
        for row, ph in zip(ch, phase, strict=True):
            st.step(row, ph)
        best_tick = min(best_tick, (time.perf_counter() - t0) / len(ch))
        st = clf.stepper()
        filt = TerrainFilter(len(TERRAIN_NAMES), hazard, evidence)
        t0 = time.perf_counter()
        for row, ph in zip(ch, phase, strict=True):
            out = st.step(row, ph)
            if out is not None:
                filt.update(np.clip(out, 1e-12, None))
        best_whole = min(best_whole, (time.perf_counter() - t0) / len(ch))
    return {"network_us": best_net * 1e6, "tick_us": best_tick * 1e6, "whole_us": best_whole * 1e6}


def sensor_tick_time(sensor, run: CourseRun, repeat: int = 3) -> dict[str, float]:
    """The whole tick of a :class:`~.sensor.TerrainSensor` (microseconds, best of ``repeat``
    passes over the walk: stride tracking, window features, the ensembles, the fusion and the
    decision; ``whole_us``) and, in the same run, the previous pipeline's
    (:func:`tick_time`'s ``whole_us`` of the sensor's first window network alone:
    ``previous_us``)."""
    from .sensor import TerrainSensor

    check_type(sensor, "sensor", TerrainSensor)
    check_type(run, "run", CourseRun)
    repeat = check_count(repeat, "repeat", hint="passes over the walk")
    rows, phases = list(run.values), [float(p) for p in run.phase]
    best = np.inf
    for _ in range(repeat):
        st = sensor.stepper()
        t0 = time.perf_counter()
        for row, ph in zip(rows, phases, strict=True):
            st.step(row, ph)
        best = min(best, (time.perf_counter() - t0) / len(rows))
    out = {"whole_us": best * 1e6}
    if sensor.window is not None:
        w = sensor.window
        single = OnlineClassifier(w.network, w.mean, w.scale, w.window, w.channel_set, w.n_bins)
        out["previous_us"] = tick_time(single, run, repeat)["whole_us"]
    return out
