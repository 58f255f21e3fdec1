"""What a robot walking across terrains gets from the online classifier (notebook 11).

Every table here is computed from a trained :class:`~.classifier.OnlineClassifier` and walks:

- :func:`decision_table`: raw per-tick winners, debouncing, majority and the HMM filter side by
  side on the evaluation courses (boundaries by the feet), with their false switches on long
  single-terrain walks;
- :func:`hazard_sensitivity`: the filter against its one parameter, the expected terrain
  changes per minute;
- :func:`switch_table`: false switches and accuracy per terrain on the long walks;
- :func:`course_gap`: why the accuracy on courses sits below the accuracy on single-terrain
  runs (windows of the training protocol, long walks on fresh heightfields, courses once
  settled, with the trunk's and the feet's boundaries);
- :func:`window_study`: window length (ticks and gait periods) against window accuracy, per-tick
  accuracy and detection, raw and filtered;
- :func:`unseen_conditions`: conditions the classifier never saw in training;
- :func:`strip_length_study`: the course gap against the strips' length (the default strips of
  0.6-0.9 m are barely longer than the footprint plus a window).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ...checks import check_type
from ...sim import REALISTIC_OPTIONS
from ...terrains import TERRAIN_NAMES
from .classifier import OnlineClassifier, fit_online
from .data import OnlineBudget, RealisticRuns, realistic_runs, window_data
from .evaluation import GAIT_PERIOD, evaluate_courses, feet_truth
from .filtering import HAZARD_PER_MIN, decide, switches_per_minute

__all__ = [
    "RULES",
    "decision_table",
    "hazard_sensitivity",
    "switch_table",
    "course_gap",
    "window_study",
    "unseen_conditions",
    "strip_length_study",
    "STRIP_LENGTHS",
    "STRIP_SEED",
    "UNSEEN_SEED",
]

#: The decision rules compared (name, rule, parameters).
RULES: tuple[tuple[str, str, dict], ...] = (
    ("raw per-tick winner", "raw", {}),
    ("debounce, 3 equal in a row", "debounce", {"k": 3}),
    ("majority of the last 10 ticks", "majority", {"window": 10}),
    (f"HMM filter, {HAZARD_PER_MIN:g} changes/min", "filter", {"per_minute": HAZARD_PER_MIN}),
)
#: Strip lengths (m) of :func:`strip_length_study`: ``strip_course``'s default, then longer.
STRIP_LENGTHS: tuple[tuple[float, float], ...] = ((0.6, 0.9), (1.5, 2.0), (3.0, 3.5))
#: Base seed of the courses of :func:`strip_length_study` (no other study walks them).
STRIP_SEED = 5_000_000
#: Base seed of the runs under unseen conditions (never used for training).
UNSEEN_SEED = 2_000_003


def _summary(ev, walks_rate: float | None) -> dict:
    d = ev.detections.detect_s.to_numpy()
    fin = np.isfinite(d)
    return {
        "per-tick accuracy": ev.accuracy,
        "settled accuracy (>= 4 s)": ev.settled_accuracy(4.0),
        "median detect (s)": ev.median_detect,
        "p90 detect (s)": ev.p90_detect,
        "median detect (gait periods)": ev.median_detect / GAIT_PERIOD,
        "p90 detect (gait periods)": ev.p90_detect / GAIT_PERIOD,
        "undetected": int((~fin).sum()),
        "boundaries": int(len(d)),
        "false switches per min": walks_rate,
    }


def _walk_rate(clf, walks, rule, params) -> float:
    rates = [switches_per_minute(decide(clf.predict_run(w), rule, window_ticks=clf.window,
                                        **params)[0]) for w in walks]  # fmt: skip
    return float(np.mean(rates)) if rates else float("nan")


def decision_table(clf: OnlineClassifier, courses: list, walks: list) -> pd.DataFrame:
    """One row per decision rule of :data:`RULES`: per-tick and settled accuracy on the courses
    (the feet's boundaries), median and p90 time to detect (s and gait periods), boundaries never
    detected, and false switches per minute on the long single-terrain ``walks``."""
    check_type(clf, "clf", OnlineClassifier)
    rows = {}
    for name, rule, params in RULES:
        ev = evaluate_courses({"c": clf}, courses, rule, truth="feet", **params)["c"]
        rows[name] = _summary(ev, _walk_rate(clf, walks, rule, params))
    return pd.DataFrame(rows).T


def hazard_sensitivity(clf, courses, walks, rates=(0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0)):
    """The filter's rows of :func:`decision_table` against its expected changes per minute."""
    rows = {}
    for r in rates:
        ev = evaluate_courses({"c": clf}, courses, "filter", truth="feet", per_minute=r)["c"]
        rows[float(r)] = _summary(ev, _walk_rate(clf, walks, "filter", {"per_minute": r}))
    out = pd.DataFrame(rows).T
    out.index.name = "changes per minute"
    return out


def switch_table(clf, walks, rule: str = "filter", **params) -> pd.DataFrame:
    """Per long walk: its terrain, duration, accuracy and decision changes per minute."""
    rows = []
    for w in walks:
        pred, _ = decide(clf.predict_run(w), rule, window_ticks=clf.window, **params)
        ok = pred >= 0
        t = int(w.truth[0])
        rows.append(
            {
                "terrain": TERRAIN_NAMES[t],
                "seconds": float(w.time[-1]),
                "accuracy": float((pred[ok] == t).mean()) if ok.any() else float("nan"),
                "switches per min": switches_per_minute(pred),
                "raw switches per min": switches_per_minute(decide(clf.predict_run(w), "raw")[0]),
            }
        )
    return pd.DataFrame(rows)


def course_gap(clf, runs: RealisticRuns, test_idx, courses, walks) -> pd.DataFrame:
    """Accuracy of the raw winners where a window lies wholly on one terrain, by setting:
    the training protocol's test runs (10 s on the 32 training heightfields), the long walks on
    fresh heightfields (after the first window), and the courses' ticks at least 4 s after a
    boundary, by the trunk's and by the feet's boundaries."""
    X, y, _ = window_data(runs, clf.window, "phase", clf.channel_set, test_idx)
    rows = {"training protocol: test runs' windows": float((clf.predict_features(X) == y).mean())}
    acc, n = 0.0, 0
    for w in walks:
        pred, _ = decide(clf.predict_run(w), "raw")
        ok = pred >= 0
        acc += float((pred[ok] == w.truth[0]).sum())
        n += int(ok.sum())
    rows["long walks, fresh heightfields"] = acc / max(n, 1)
    for truth in ("trunk", "feet"):
        ev = evaluate_courses({"c": clf}, courses, "raw", truth=truth)["c"]
        rows[f"courses, >= 4 s after a boundary ({truth})"] = ev.settled_accuracy(4.0)
        rows[f"courses, every tick ({truth})"] = ev.accuracy
    return pd.Series(rows, name="accuracy").to_frame()


def window_study(runs: RealisticRuns, budget: OnlineBudget, courses, windows) -> pd.DataFrame:
    """Per window length (ticks): its length in gait periods, the window accuracy (test split),
    and the courses' per-tick accuracy and median time to detect, raw and filtered."""
    rows = []
    for w in windows:
        clf, info = fit_online(runs, budget, window=int(w))
        row = {"window (ticks)": int(w), "window (gait periods)": w * 0.1 / GAIT_PERIOD,
               "window accuracy": info["test_accuracy"]}  # fmt: skip
        for name, rule in (("raw", "raw"), ("filtered", "filter")):
            ev = evaluate_courses({"c": clf}, courses, rule, truth="feet")["c"]
            row[f"per-tick accuracy ({name})"] = ev.accuracy
            row[f"median detect s ({name})"] = ev.median_detect
            row[f"p90 detect s ({name})"] = ev.p90_detect
        rows.append(row)
    return pd.DataFrame(rows).set_index("window (ticks)")


def unseen_conditions(clf, budget: OnlineBudget, walks, runs_per_terrain: int = 20):
    """Window accuracy under conditions absent from training (fresh seeds): the realistic
    protocol itself (the reference), twice its sensor noise (0.02), terrain noise 0.05 (training
    had none), and heightfields never seen (the long walks' fresh fields, per-tick)."""
    from dataclasses import replace

    rows = {}
    settings = {
        "reference (the training conditions, fresh runs)": (REALISTIC_OPTIONS, 0.0),
        "sensor noise 0.02 (trained at 0.01)": (replace(REALISTIC_OPTIONS, sensor_noise=0.02), 0.0),
        "terrain noise 0.05 (trained at 0)": (REALISTIC_OPTIONS, 0.05),
    }
    for name, (options, noise) in settings.items():
        fresh = realistic_runs(runs_per_terrain, seed=UNSEEN_SEED, options=options,
                               terrain_noise=noise)  # fmt: skip
        X, y, _ = window_data(fresh, clf.window, "phase", clf.channel_set)
        rows[name] = float((clf.predict_features(X) == y).mean())
    acc, n = 0.0, 0
    for w in walks:
        pred, _ = decide(clf.predict_run(w), "raw")
        ok = pred >= 0
        acc += float((pred[ok] == feet_truth(w)[ok]).sum())
        n += int(ok.sum())
    rows["heightfields never seen (long walks)"] = acc / max(n, 1)
    out = pd.Series(rows, name="window accuracy").to_frame()
    out["drop"] = out.iloc[0, 0] - out["window accuracy"]
    return out


def strip_length_study(
    clf, n_courses: int, n_patches: int = 3, lengths=STRIP_LENGTHS, seed: int = STRIP_SEED
) -> pd.DataFrame:
    """Raw per-tick accuracy (boundaries by the feet) on courses of ``n_patches`` strips of each
    length range of ``lengths`` (m): every tick, and the ticks at least 4 and 8 s after a
    boundary. The same seeds for every length; strips 10 m wide, so that no course leaves its
    ground sideways whatever its length. Courses that flip or leave the ground are left out and
    counted."""
    from ...checks import check_count
    from ...sim import simulate_course, strip_course

    check_type(clf, "clf", OnlineClassifier)
    n_courses = check_count(n_courses, "n_courses")
    rows = []
    for lo, hi in lengths:
        runs = []
        for i in range(n_courses):
            layout = strip_course(seed + i, n_patches=n_patches, length=(lo, hi), width=10.0)
            run = simulate_course(layout, seed + i, REALISTIC_OPTIONS, keep_trajectory=False)
            if run.reason == 0:
                runs.append(run)
        ev = evaluate_courses({"c": clf}, runs, "raw", truth="feet")["c"]
        rows.append(
            {
                "strip length (m)": f"{lo:g}-{hi:g}",
                "courses": len(runs),
                "left out": n_courses - len(runs),
                "per-tick accuracy": ev.accuracy,
                "accuracy >= 4 s after a boundary": ev.settled_accuracy(4.0),
                "accuracy >= 8 s after a boundary": ev.settled_accuracy(8.0),
                "ticks": len(ev.ticks),
            }
        )
    return pd.DataFrame(rows)
