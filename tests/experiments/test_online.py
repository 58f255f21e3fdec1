"""Online classification: windows, splits, the classifier's two prediction paths, detection."""

import numpy as np
import pandas as pd
import pytest

from thesislib.experiments.online import classifier as online
from thesislib.experiments.online import evaluation as online_eval
from thesislib.experiments.online.data import (
    ONLINE_BUDGETS,
    RealisticRuns,
    channel_names,
    channels,
    run_split,
    window_data,
    window_starts,
)
from thesislib.features.vectors import feature_vectors
from thesislib.sim import REALISTIC_OPTIONS


def _synthetic_runs(per_class=12, n_classes=14, seed=0):
    """Runs whose sensors are a phase-locked stride profile whose shape depends on the class,
    plus noise; every run starts at a random phase."""
    rng = np.random.default_rng(seed)
    n = per_class * n_classes
    y = np.repeat(np.arange(n_classes), per_class)
    t = np.arange(100)
    phase = np.angle(np.exp(1j * (2 * np.pi * t[None] / 26.6 + rng.uniform(0, 7, (n, 1)))))
    k = np.arange(24)
    values = 0.3 * np.sin(phase[:, :, None] + 0.4 * y[:, None, None] * (k % 3 == 0))
    values = values + 0.05 * rng.normal(size=(n, 100, 24))
    values[:, :, 18:] = np.clip(values[:, :, 18:] + 0.5, 0, 1)
    extras = {
        "actuator_force": rng.normal(size=(n, 100, 18)).astype(np.float32),
        "imu_accel": rng.normal(size=(n, 100, 3)).astype(np.float32),
        "imu_gyro": rng.normal(size=(n, 100, 3)).astype(np.float32),
    }
    return RealisticRuns(
        values=values.astype(np.float32),
        extras=extras,
        phase=phase,
        y=y,
        run_seed=np.arange(n, dtype=np.uint64),
        options=REALISTIC_OPTIONS,
        config={"synthetic": seed},
    )


def test_window_data_shapes_and_raw_format_match_the_thesis_vectors():
    runs = _synthetic_runs()
    X, y, r = window_data(runs, 40)
    starts = window_starts(40)
    assert list(starts) == [20, 30, 40, 50, 60]
    assert X.shape == (len(runs) * 5, 24 * 10) and len(y) == len(r) == len(X)
    Xr, yr, _ = window_data(runs, 40, "raw")
    fv = feature_vectors(runs.values, 40, skip=20).X
    assert np.allclose(Xr[: len(runs)], fv)
    Xe, _, _ = window_data(runs, 20, "phase", "thesis+force+imu")
    assert Xe.shape[1] == (24 + 18 + 6) * 10
    assert len(channel_names("thesis+imu")) == 30
    assert channels(runs.values, runs.extras, "foot").shape[-1] == 6
    with pytest.raises(ValueError, match="unknown channel set"):
        window_data(runs, 40, "phase", "sonar")
    with pytest.raises(ValueError, match="unknown kind"):
        window_data(runs, 40, "fft")
    with pytest.raises(ValueError, match="window must be"):
        window_starts(90)


def test_run_split_keeps_runs_whole_and_is_the_same_for_every_caller():
    runs = _synthetic_runs()
    tr, va, te = run_split(runs, 3)
    assert not (set(tr) & set(va) or set(tr) & set(te) or set(va) & set(te))
    assert len(tr) + len(va) + len(te) == len(runs)
    again = run_split(runs, 3)
    assert all(np.array_equal(a, b) for a, b in zip((tr, va, te), again, strict=False))
    assert not np.array_equal(run_split(runs, 4)[0], tr)


def test_fit_prune_and_the_two_prediction_paths_agree():
    runs = _synthetic_runs()
    budget = ONLINE_BUDGETS["quick"]
    clf, info = online.fit_online(runs, budget)
    assert clf.info["test_accuracy"] > 0.5  # 14 classes: chance is 0.07
    walk_v = runs.values[0].astype(float)
    walk_e = {k: a[0] for k, a in runs.extras.items()}
    P = clf.predict_walk(walk_v, walk_e, runs.phase[0])
    assert np.isnan(P[:39]).all() and np.allclose(P[39:].sum(axis=1), 1.0)
    st = clf.stepper()
    outs = [st.step(row, p) for row, p in zip(walk_v, runs.phase[0], strict=False)]
    got = np.array([o / o.sum() for o in outs[39:]])
    assert np.allclose(got, P[39:], atol=1e-12)
    with pytest.raises(ValueError, match="features must be"):
        clf.predict_proba_features(np.ones((2, 5)))


def test_detection_times():
    truth = np.array([0] * 10 + [1] * 30 + [2] * 5 + [3] * 20)
    pred = np.array([0] * 10 + [0] * 5 + [1] * 25 + [1] * 5 + [3] * 3 + [0] + [3] * 16)
    d = online_eval.detection_times(pred, truth, hold=10)
    assert list(d["tick"]) == [10, 40, 45]
    assert list(d["to"]) == [1, 2, 3]
    assert d.detect_s.iloc[0] == pytest.approx(0.5)
    assert np.isinf(d.detect_s.iloc[1])  # never predicted 2
    assert d.detect_s.iloc[2] == pytest.approx(0.4)  # the first run of 3 was broken by a 0
    short = online_eval.detection_times(np.array([0, 0, 1, 1]), np.array([0, 0, 1, 1]), hold=10)
    assert short.detect_s.iloc[0] == 0.0  # the walk ends before 10 ticks: what is left counts
    # a walk that never changes terrain (or only through ticks off the ground) has no boundary
    for truth in (np.zeros(8, int), np.array([0, 0, -1, -1, 0, 0])):
        none = online_eval.detection_times(np.zeros(len(truth), int), truth)
        assert none.empty and none.detect_s.dtype == float  # typed: concatenations stay numeric
    both = pd.concat([none, d])
    assert both.detect_s.dtype == float and np.isfinite(both.detect_s).sum() == 2
    with pytest.raises(ValueError, match="equal 1-D"):
        online_eval.detection_times(np.zeros(3), np.zeros(4))
