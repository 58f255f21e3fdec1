"""The studies of notebook 11 around the terrain sensor (each returns a DataFrame; the notebook
caches them with :func:`~.studies.cached_study`).

- :func:`course_summary`: per-tick and settled accuracy, detection and false switches of any
  decision source (the previous pipeline, the sensor and its variants) on the same courses and
  walks;
- :func:`loss_table`: where the previous pipeline's per-tick errors on outdoor courses come
  from (before the front feet reach a patch, while the feet straddle two patches, settled);
- :func:`leg_table`: the leg classifier's accuracy per stride, by leg, and fused over windows;
- :func:`kitt_steps`: kitt_nn on the window features step by step (standardisation, early
  stopping, width, depth, an ensemble, more runs) beside the random forest on the same inputs;
- :func:`ceiling_table`: kitt_nn and the random forest under the thesis's protocol (ds_01:
  fixed phase, 40 steps after 10, the same number of runs), under the realistic protocol with
  40- and 80-tick windows, and the thesis's classifier transferred to the realistic protocol.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ...terrains import TERRAIN_NAMES
from ..terrain.classifiers import make_classifier, observation_split, preprocess
from .data import OnlineBudget, RealisticRuns, run_split, window_data
from .evaluation import GAIT_PERIOD, MIN_VISIT, evaluate_beliefs, feet_truth, six_feet_since
from .filtering import switches_per_minute
from .fusion import FUSION_EVIDENCE
from .legs import LegClassifier, stride_data, window_accuracy

__all__ = [
    "course_summary",
    "loss_table",
    "leg_table",
    "kitt_steps",
    "ceiling_table",
    "CEILING_WINDOWS",
    "CEILING_PATIENCE",
]

#: Window lengths (ticks) of the ceiling table under the realistic protocol.
CEILING_WINDOWS = (40, 80)
#: Early stopping of the ceiling's kitt_nn: epochs without a better validation accuracy.
CEILING_PATIENCE = 8


def course_summary(name: str, beliefs, decisions, courses, walk_decisions) -> dict:
    """One row: ``beliefs`` / ``decisions`` (one array per course, NaN / -1 where none) on the
    courses (boundaries by the feet) and the decisions on the long single-terrain walks."""
    ev = evaluate_beliefs(beliefs, courses, "feet", decisions)
    d = ev.counted().detect_s.to_numpy()
    brief = ev.detections[ev.detections.visit_s < MIN_VISIT]
    return {
        "decision": name,
        "per-tick accuracy": ev.accuracy,
        "settled (1 stride after 6 feet on the patch)": ev.settled_on_patch(GAIT_PERIOD),
        "median detect (s)": ev.detect_quantile(0.5),
        "p90 detect (s)": ev.detect_quantile(0.9),
        "undetected": int(np.isinf(d).sum()),
        "boundaries": len(d),
        f"brief visits (< {MIN_VISIT:g} s)": len(brief),
        "brief visits detected": int(np.isfinite(brief.detect_s).sum()),
        "false switches per min": float(np.mean([switches_per_minute(p) for p in walk_decisions]))
        if len(walk_decisions)
        else float("nan"),
        "ticks without a decision": float(1 - len(ev.ticks) / sum(len(r.truth) for r in courses)),
    }


def loss_table(beliefs, decisions, courses) -> pd.DataFrame:
    """The decisions' errors on the courses by where the robot stands: on one patch with all six
    feet for at least one stride (settled), in the stride after all six reached it, while the
    feet straddle two patches (from the first foot on the next patch to all six on it), and
    the rest. Per class: its share of the ticks, its accuracy, and its share of all errors."""
    ev = evaluate_beliefs(beliefs, courses, "feet", decisions)
    t = ev.ticks
    cls = np.full(len(t), "other", dtype=object)
    for c, run in enumerate(courses):
        m = (t.course == c).to_numpy()
        ticks = t.tick.to_numpy()[m]
        truth = feet_truth(run)
        feet = np.asarray(run.extras["foot_pos"], dtype=float).reshape(len(truth), 6, 3)
        under = run.layout.terrain_at(feet[..., :2])
        six = six_feet_since(run, truth)
        straddle = (under != under[:, :1]).any(axis=1)
        k = np.full(len(ticks), "other", dtype=object)
        k[straddle[ticks]] = "feet on two patches"
        k[(six[ticks] >= 0) & (six[ticks] < GAIT_PERIOD) & ~straddle[ticks]] = (
            "first stride with all six feet on the patch"
        )
        k[(six[ticks] >= GAIT_PERIOD) & ~straddle[ticks]] = "settled (six feet, >= 1 stride)"
        cls[m] = k
    wrong = (t.truth != t.pred).to_numpy()
    rows = []
    for k in ("settled (six feet, >= 1 stride)", "first stride with all six feet on the patch",
              "feet on two patches", "other"):  # fmt: skip
        m = cls == k
        if not m.any():  # (no tick of this kind: no row, rather than a NaN accuracy)
            continue
        rows.append({"where": k, "share of ticks": float(m.mean()),
                     "accuracy": float(1 - wrong[m].mean()),
                     "share of errors": float(wrong[m].sum() / max(wrong.sum(), 1))})  # fmt: skip
    return pd.DataFrame(rows)


def leg_table(legs: LegClassifier, runs: RealisticRuns, observation: int = 0) -> pd.DataFrame:
    """The leg classifier on the test runs of ``observation``: accuracy per stride for every
    leg and for all, and fused over the strides inside 40- and 80-tick windows."""
    from ...robot.sensors import LEGS

    te_runs = run_split(runs, observation)[2]
    te = stride_data(runs).of_runs(te_runs)
    P = legs.predict_proba_strides(te.X, te.leg)
    right = P.argmax(axis=1) == te.y
    rows = [{"evidence": f"one stride of leg {LEGS[k]}", "accuracy": float(right[te.leg == k].mean())}
            for k in range(6)]  # fmt: skip
    rows.append({"evidence": "one stride of any leg", "accuracy": float(right.mean())})
    for w in CEILING_WINDOWS:
        acc = window_accuracy(P, te, runs.y, te_runs, w, runs.values.shape[1], FUSION_EVIDENCE)
        rows.append({"evidence": f"the strides inside a {w}-tick window", "accuracy": acc})
    return pd.DataFrame(rows)


def _kitt_fit(runs, budget, *, hidden, members=1, standardise=True, patience=True, epochs=None):
    """Test accuracy of a window ensemble (observation 0)."""
    from .legs import train_members

    tr, va, te = run_split(runs, 0)
    Xtr, ytr, _ = window_data(runs, 40, "phase", "thesis", tr)
    Xva, yva, _ = window_data(runs, 40, "phase", "thesis", va)
    Xte, yte, _ = window_data(runs, 40, "phase", "thesis", te)
    if standardise:
        Xtr, Xva, Xte = preprocess("standardise", Xtr, Xva, Xte)
    ep = budget.epochs if epochs is None else epochs
    nets = train_members(Xtr, ytr, Xva, yva, hidden, [1000 * k for k in range(members)], ep,
                         budget.patience if patience else None)  # fmt: skip
    out = 0.0
    for n in nets:
        o = np.maximum(n.forward(Xte), 0)
        out = out + o / np.maximum(o.sum(axis=1, keepdims=True), 1e-300)
    return float((out.argmax(axis=1) == yte).mean()), [len(n.history) for n in nets]


def kitt_steps(runs: RealisticRuns, budget: OnlineBudget, sensor_window, ceiling=None):
    """kitt_nn on the phase-folded 40-tick windows of observation 0, one change at a time, and
    the random forest (``budget.forest_trees`` trees) on the same standardised features.

    ``sensor_window`` is the sensor's window ensemble (the last row); ``ceiling`` (optional) is
    :func:`ceiling_table`'s result: its 40-tick row gives the forest's accuracy (the same
    classifier, data and split; not trained twice)."""
    rows = []
    h_small = (20,)
    h_wide = tuple(sensor_window.network.structure[1:-1])
    steps = [
        ("[240, 20, 14], Eq 4.6 values, 30 epochs", dict(hidden=h_small, standardise=False,
                                                         patience=False, epochs=30)),
        ("+ standardised inputs", dict(hidden=h_small, patience=False, epochs=30)),
        ("+ early stopping on validation windows", dict(hidden=h_small)),
        (f"+ width {list(h_wide)}", dict(hidden=h_wide)),
        (f"+ depth {[*h_wide, h_wide[0] // 2]}", dict(hidden=(*h_wide, h_wide[0] // 2))),
    ]  # fmt: skip
    for name, kw in steps:
        acc, ep = _kitt_fit(runs, budget, **kw)
        rows.append({"step": name, "kitt_nn test accuracy": acc, "epochs": str(ep)})
    n_ens = 1 + len(sensor_window.ensemble)
    rows.append({"step": f"+ ensemble of {n_ens} (the sensor's)", "kitt_nn test accuracy":
                 sensor_window.info.get("test_accuracy", float("nan")),
                 "epochs": str(sensor_window.info.get("epochs"))})  # fmt: skip
    out = pd.DataFrame(rows)
    out.insert(1, "runs per terrain", budget.runs_per_terrain)
    if ceiling is not None:
        c = ceiling.set_index("protocol") if "protocol" in ceiling else ceiling
        forest = float(c.loc[f"realistic protocol, phase-folded {CEILING_WINDOWS[0]}-tick "
                             "windows", "random forest"])  # fmt: skip
    else:
        forest = _forest(runs, budget)
    out["random forest"] = forest
    return out


def _forest(runs, budget) -> float:
    tr, _, te = run_split(runs, 0)
    Xtr, ytr, _ = window_data(runs, 40, "phase", "thesis", tr)
    Xte, yte, _ = window_data(runs, 40, "phase", "thesis", te)
    Xtr, Xte = preprocess("standardise", Xtr, Xte)
    rf = make_classifier("random_forest", 0, n_estimators=budget.forest_trees).fit(Xtr, ytr)
    return float((rf.predict(Xte) == yte).mean())


def ceiling_table(runs: RealisticRuns, budget: OnlineBudget, scale=None) -> pd.DataFrame:
    """kitt_nn ([n, 64, 14], standardised, early stopping after :data:`CEILING_PATIENCE` epochs)
    and the random forest on observation
    0 under: the thesis's protocol (ds_01 of this simulator: fixed CPG phase, no noise, the raw
    40-step vector after 10 steps; as many runs per terrain as ``runs``), the realistic
    protocol with phase-folded 40- and 80-tick windows; and the ds_01 network tested on the
    realistic runs' raw 40-step vectors (the thesis's classifier under the realistic
    protocol)."""
    from ...features.dataset_store import build_dataset

    ds = build_dataset("ds_01", scale)
    if tuple(ds.terrain_names) != tuple(TERRAIN_NAMES):
        raise ValueError("ds_01's terrains differ from the realistic runs' (all 14 in order)")
    X = np.concatenate([ds.X_train, ds.X_val, ds.X_test])
    y = np.concatenate([ds.y_train, ds.y_val, ds.y_test])
    per = int(np.bincount(runs.y).min())
    rng = np.random.default_rng(0)
    pick = np.concatenate([rng.permutation(np.flatnonzero(y == c))[:per] for c in range(14)])
    X, y = X[pick], y[pick]
    tr, va, te = observation_split(y, 0)
    Xr, yr, _ = window_data(runs, 40, "raw")
    sets = {"thesis protocol (ds_01, raw 40 steps after 10)": (X[tr], y[tr], X[va], y[va],
                                                                X[te], y[te])}  # fmt: skip
    for w in CEILING_WINDOWS:
        parts = [window_data(runs, w, "phase", "thesis", i)[:2] for i in run_split(runs, 0)]
        sets[f"realistic protocol, phase-folded {w}-tick windows"] = tuple(
            a for p in parts for a in p
        )
    rows = []
    for name, (Xa, ya, Xb, yb, Xc, yc) in sets.items():
        A, B, C, *rest = preprocess("standardise", Xa, Xb, Xc,
                                    *([Xr] if name.startswith("thesis") else []))  # fmt: skip
        kitt = make_classifier("kitt", 0, epochs=budget.epochs, patience=CEILING_PATIENCE,
                               hidden_layer_sizes=(64,))  # fmt: skip
        kitt.fit(A, ya, B, yb)
        rf = make_classifier("random_forest", 0, n_estimators=budget.forest_trees).fit(A, ya)
        row = {"protocol": name, "kitt_nn": float((kitt.predict(C) == yc).mean()),
               "random forest": float((rf.predict(C) == yc).mean()), "test windows": len(yc)}  # fmt: skip
        rows.append(row)
        if rest:
            rows.append({"protocol": "thesis protocol's networks on realistic raw windows",
                         "kitt_nn": float((kitt.predict(rest[0]) == yr).mean()),
                         "random forest": float((rf.predict(rest[0]) == yr).mean()),
                         "test windows": len(yr)})  # fmt: skip
    return pd.DataFrame(rows)
