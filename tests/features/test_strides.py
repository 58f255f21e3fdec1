"""Per-leg, per-stride features: what each one measures, the tracker against the batch, bad input."""

import numpy as np
import pytest

from thesislib.features.strides import (
    LEG_CHANNELS,
    MIN_STRIDE_TICKS,
    N_STRIDE_FEATURES,
    STRIDE_TICKS,
    StrideTracker,
    check_leg,
    leg_phase,
    stride_bounds,
    stride_feature_labels,
    stride_features,
    stride_progress,
    walk_strides,
)


def legged_walk(n=200, seed=0, deflection=0.1, depth=0.8, period=26.6):
    """A walk whose legs stand (contact ``depth``) in the stance half of their own phase and
    flex the FTi joint by ``deflection`` under load; the CPG phase decreases, as the model's."""
    rng = np.random.default_rng(seed)
    phase = np.angle(np.exp(-1j * (2 * np.pi * np.arange(n) / period + rng.uniform(0, 7))))
    v = 0.01 * rng.normal(size=(n, 24))
    for leg in range(6):
        lp = leg_phase(phase, leg)
        stance = (lp < -0.5) | (lp > 2.1)  # as measured on the simulator (STRIDE_PHASE's note)
        tc, ctr, fti, foot = LEG_CHANNELS[leg]
        v[:, tc] += 0.25 * np.cos(lp)
        v[:, ctr] += 0.2 * np.sin(lp) * ~stance
        v[:, fti] += deflection * stance
        v[:, foot] = np.where(stance, depth, 0.0) + 0.01 * rng.normal(size=n)
    return v, phase


def test_strides_follow_each_tripod_and_cover_the_walk():
    v, ph = legged_walk(200)
    F, leg, bounds = walk_strides(v, ph)
    assert F.shape == (len(leg), N_STRIDE_FEATURES) and len(stride_feature_labels()) == F.shape[1]
    lengths = bounds[:, 1] - bounds[:, 0]
    assert (lengths >= MIN_STRIDE_TICKS).all() and (np.abs(lengths - STRIDE_TICKS) <= 1.5).all()
    for a in (0, 2, 4):  # one tripod shares its strides, the other is half a stride later
        assert np.array_equal(bounds[leg == a], bounds[leg == 0])
    off = np.abs(bounds[leg == 1][0, 0] - bounds[leg == 0][:, 0]).min()
    assert abs(off - STRIDE_TICKS / 2) <= 1.5
    # strides of one leg follow each other without a gap
    b0 = bounds[leg == 0]
    assert np.array_equal(b0[1:, 0], b0[:-1, 1])
    assert np.array_equal(np.sort(bounds[:, 1]), bounds[:, 1])  # ordered by the tick they end


def test_the_features_measure_stance_deflection_and_depth():
    labels = stride_feature_labels()
    col = {name: i for i, name in enumerate(labels)}
    a = walk_strides(*legged_walk(300, deflection=0.05, depth=0.5))[0]
    b = walk_strides(*legged_walk(300, deflection=0.2, depth=1.0))[0]
    # stance: leg phase from 2.1 rad round to -0.5 rad
    duty = ((np.pi - 2.1) + (np.pi - 0.5)) / (2 * np.pi)
    assert np.allclose(a[:, col["duty"]], duty, atol=0.05)
    assert np.allclose(a[:, col["stance s"]], a[:, col["duty"]] * STRIDE_TICKS * 0.1, atol=0.15)
    dev = col["FTi deflection under load"]
    assert np.allclose(a[:, dev], 0.05, atol=0.02) and np.allclose(b[:, dev], 0.2, atol=0.02)
    mid = col["contact depth mid-stance"]
    assert np.allclose(a[:, mid], 0.5, atol=0.05) and np.allclose(b[:, mid], 1.0, atol=0.05)
    # touchdown comes before liftoff within a stride (a stride starts at mid-swing)
    assert (a[:, col["touchdown progress"]] < a[:, col["liftoff progress"]]).all()
    # the swing's clearance: CTr lowers from mid-swing to touchdown
    assert (a[:, col["swing clearance (CTr)"]] > 0.05).all()


def test_the_tracker_gives_the_batch_features_byte_for_byte():
    v, ph = legged_walk(250, seed=3)
    F, leg, bounds = walk_strides(v, ph)
    tr = StrideTracker()
    got = []
    for t, (row, p) in enumerate(zip(v, ph, strict=True)):
        for legs, f, start in tr.update(row, float(p)):
            for lg, r in zip(legs, f, strict=True):
                got.append((t, int(lg), start, r))
    got.sort(key=lambda g: (g[0], g[1]))
    assert [g[0] for g in got] == list(bounds[:, 1]) and [g[1] for g in got] == list(leg)
    assert [g[2] for g in got] == list(bounds[:, 0])
    assert np.array_equal(np.array([g[3] for g in got]), F)
    recent, phases = tr.recent(40)
    assert np.array_equal(recent, v[-40:]) and np.array_equal(phases, ph[-40:])


def test_a_stride_without_contact_is_still_finite():
    v, ph = legged_walk(120, depth=0.0)
    v[:, 18:] = 0.0
    F = walk_strides(v, ph)[0]
    assert np.isfinite(F).all()


def test_bad_input_is_refused_naming_it():
    v, ph = legged_walk(100)
    with pytest.raises(ValueError, match="leg indices 0-5.*7"):
        check_leg([0, 7])
    with pytest.raises(ValueError, match="-1"):
        leg_phase(ph, -1)
    with pytest.raises(ValueError, match="shorter than one stride"):
        walk_strides(v[:20], ph[:20])
    with pytest.raises(ValueError, match="at least .* ticks"):
        stride_features(v[:10, LEG_CHANNELS[0]], stride_progress(ph[:10], 0))
    bad = v.copy()
    bad[5, 3] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        walk_strides(bad, ph)
    with pytest.raises(ValueError, match="radians"):
        walk_strides(v, np.degrees(ph))
    tr = StrideTracker()
    with pytest.raises(ValueError, match="24 finite values"):
        tr.update(np.ones(23), 0.0)
    with pytest.raises(ValueError, match="pi"):
        tr.update(np.ones(24), 7.0)
    assert tr.tick == 0  # a bad tick changes nothing
    assert len(stride_bounds(np.linspace(0, 0.99, 10))) == 0
