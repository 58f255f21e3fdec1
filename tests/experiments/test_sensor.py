"""The terrain sensor: the geometry-aware fusion, the leg classifier, the decision, bad input."""

import numpy as np
import pytest

from thesislib.experiments.online.data import ONLINE_BUDGETS, RealisticRuns, run_split
from thesislib.experiments.online.fusion import ROW_OFFSET, LegFusionFilter, leg_lead_ticks
from thesislib.experiments.online.legs import fit_legs, stride_data, window_accuracy
from thesislib.experiments.online.sensor import Decision, TerrainSensor
from thesislib.experiments.online.training import SensorConfig
from thesislib.sim import REALISTIC_OPTIONS

from ..features.test_strides import legged_walk

N = 14
PERIOD = 26


def _crossing(boundary=300, n_ticks=600, speed=0.05, evidence=0.9):
    """Strides of every leg on a straight crossing from terrain 0 to terrain 1: a leg's stride
    says the terrain under it with likelihood ``evidence``; the middle legs reach terrain 1 at
    ``boundary``, the front ones earlier and the hind ones later, by the body's geometry."""
    lead = leg_lead_ticks(speed)
    rows = []
    for leg in range(6):
        start = 0 if leg % 2 == 0 else PERIOD // 2
        for s in range(start, n_ticks - PERIOD, PERIOD):
            centre = s + PERIOD / 2
            on_new = centre + lead[leg] >= boundary
            p = np.full(N, (1 - evidence) / (N - 1))
            p[int(on_new)] = evidence
            rows.append((s + PERIOD, leg, s, p))
    rows.sort(key=lambda r: (r[0], r[1]))
    ends = np.array([r[0] for r in rows])
    return (np.array([r[3] for r in rows]), np.array([r[1] for r in rows]),
            np.stack([[r[2] for r in rows], ends], axis=1))  # fmt: skip


def _switch_tick(beliefs):
    pred = np.nan_to_num(beliefs, nan=0.0).argmax(axis=1)
    return int(np.flatnonzero(pred == 1)[0])


def test_the_front_legs_lead_and_the_fusion_knows_it():
    P, leg, bounds = _crossing()
    geo = LegFusionFilter(N, evidence=0.5).run(600, P, leg, bounds)
    flat = LegFusionFilter(N, evidence=0.5, geometry=False).run(600, P, leg, bounds)
    t_geo, t_flat = _switch_tick(geo), _switch_tick(flat)
    # with the legs' places the decision changes within a stride of the middle legs' boundary,
    # and never before the front legs could have seen the new patch
    assert 300 - PERIOD <= t_geo <= 300 + PERIOD, t_geo
    assert t_geo > 300 - leg_lead_ticks()[0]
    assert t_flat > t_geo + 5  # without them it waits for the middle and hind legs' strides
    assert np.allclose(np.nansum(geo, axis=1)[PERIOD + 5 :], 1.0)
    assert np.isnan(geo[:PERIOD]).all()  # no belief before the first stride ends
    assert ROW_OFFSET[0] > 0 > ROW_OFFSET[2]


def test_the_filter_tick_by_tick_equals_its_run():
    P, leg, bounds = _crossing(n_ticks=300, boundary=150)
    batch = LegFusionFilter(N).run(300, P, leg, bounds)
    f = LegFusionFilter(N)
    for t in range(300):
        m = bounds[:, 1] == t
        if m.any():
            f.add_strides(t, P[m], leg[m], bounds[m, 0])
        b = f.belief(t)
        assert (b is None and np.isnan(batch[t]).all()) or np.array_equal(b, batch[t])


def test_bad_likelihoods_and_legs_are_refused():
    f = LegFusionFilter(N)
    p = np.full((3, N), 1.0 / N)
    with pytest.raises(ValueError, match=r"shape \(k, 14\)"):
        f.add_strides(30, p[:, :5], [0, 2, 4], 0)
    bad = p.copy()
    bad[1, 3] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        f.add_strides(30, bad, [0, 2, 4], 0)
    with pytest.raises(ValueError, match="leg indices 0-5.*6"):
        f.add_strides(30, p, [0, 2, 6], 0)
    with pytest.raises(ValueError, match=r"legs must be \(3,\)"):
        f.add_strides(30, p, [0, 2], 0)
    with pytest.raises(ValueError, match=">= 0"):
        f.add_strides(30, -p, [0, 2, 4], 0)
    with pytest.raises(ValueError, match="start before it ends"):
        f.add_strides(30, p, [0, 2, 4], 31)
    with pytest.raises(ValueError, match="window outputs"):
        f.add_window(30, np.ones(3), 40, 1.0)
    with pytest.raises(ValueError, match="evidence"):
        LegFusionFilter(N, evidence=0.0)
    with pytest.raises(ValueError, match="speed"):
        leg_lead_ticks(-0.05)
    assert f.belief(10) is None  # nothing was added


def test_the_decision_holds_until_another_terrain_is_believed_enough():
    d = Decision(0.8)
    B = np.full((5, 3), np.nan)
    B[1] = [0.5, 0.3, 0.2]  # not confident yet: no decision
    B[2] = [0.9, 0.05, 0.05]
    B[3] = [0.3, 0.6, 0.1]  # the most probable, but below 0.8: held
    B[4] = [0.1, 0.85, 0.05]
    assert list(d.run(B)) == [-1, -1, 0, 0, 1]
    with pytest.raises(ValueError, match="switch_at"):
        Decision(1.5)


def _legged_runs(per_class=10, n_classes=14, seed=0):
    """Runs whose legs' FTi deflection and contact depth depend on the terrain."""
    rng = np.random.default_rng(seed)
    vals, phases, ys = [], [], []
    for c in range(n_classes):
        for _ in range(per_class):
            v, ph = legged_walk(100, seed=int(rng.integers(1 << 30)),
                                deflection=0.03 + 0.02 * c, depth=0.3 + 0.05 * c)  # fmt: skip
            vals.append(v)
            phases.append(ph)
            ys.append(c)
    n = len(ys)
    extras = {k: np.zeros((n, 100, w), np.float32)
              for k, w in (("actuator_force", 18), ("imu_accel", 3), ("imu_gyro", 3))}  # fmt: skip
    return RealisticRuns(np.array(vals, np.float32), extras, np.array(phases), np.array(ys),
                         np.arange(n, dtype=np.uint64), REALISTIC_OPTIONS, {"legged": seed})  # fmt: skip


def test_the_leg_classifier_and_the_sensor_on_synthetic_legs():
    runs = _legged_runs()
    split = run_split(runs, 0)
    sd = stride_data(runs)
    clf, info = fit_legs(runs, split, members=2, epochs=15, patience=5, strides=sd)
    assert info["test_accuracy"] > 0.4  # 14 classes: chance 0.07
    te = sd.of_runs(split[2])
    P = clf.predict_proba_strides(te.X, te.leg)
    assert np.allclose(P.sum(axis=1), 1.0)
    assert window_accuracy(P, te, runs.y, split[2], 40) >= info["test_accuracy"] - 0.05
    sensor = TerrainSensor(clf, None, {"evidence": 0.5}, first_tick=0)
    v, ph = runs.values[0].astype(float), runs.phase[0]
    B = sensor.predict_walk(v, ph)
    st = sensor.stepper()
    got = [st.step(row, float(p)) for row, p in zip(v, ph, strict=True)]
    assert all((g is None and np.isnan(b).all()) or np.array_equal(g, b)
               for g, b in zip(got, B, strict=True))  # fmt: skip
    assert st.decision.current == sensor.decisions(B)[-1]
    with pytest.raises(ValueError, match="stride features must be"):
        clf.predict_proba_strides(np.ones((2, 5)), [0, 1])
    with pytest.raises(ValueError, match="leg indices"):
        clf.predict_proba_strides(te.X[:2], [0, 9])
    with pytest.raises(ValueError, match="window_members"):
        SensorConfig(window_members=0)
    assert ONLINE_BUDGETS["quick"].epochs > 0
