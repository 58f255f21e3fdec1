"""Phase-folded window features: shapes, phase invariance, the running version, bad input."""

import numpy as np
import pytest

from thesislib.features.online import (
    OnlineFeatures,
    feature_labels,
    phase_bins,
    sliding_features,
    window_features,
)


def _walk(n=300, c=5, seed=0, period=26.6):
    rng = np.random.default_rng(seed)
    phase = np.angle(np.exp(1j * (2 * np.pi * np.arange(n) / period + rng.uniform(0, 6))))
    v = rng.normal(size=(n, c))
    return v, phase


def test_shapes_and_labels():
    v, ph = _walk(40)
    f = window_features(v, ph)
    assert f.shape == (5 * 10,)
    F = window_features(np.stack([v, v]), np.stack([ph, ph]))
    assert F.shape == (2, 50) and np.allclose(F[0], f)
    assert len(feature_labels(["a"] * 5)) == 50
    assert feature_labels(["ATRf"])[:2] == ["ATRf@phase0", "ATRf@phase1"]
    # means and std of the window sit at the end of each channel's block
    assert np.isclose(f[8], v[:, 0].mean()) and np.isclose(f[9], v[:, 0].std())


def test_features_of_a_phase_locked_signal_do_not_depend_on_where_the_window_starts():
    n = 400
    period = 26.6
    phase = np.angle(np.exp(1j * 2 * np.pi * np.arange(n) / period))
    signal = np.stack([np.sin(phase), np.cos(2 * phase) ** 2], axis=1)  # a stride profile
    bins = phase_bins(phase)
    a = window_features(signal[10:90], phase[10:90])
    b = window_features(signal[137:217], phase[137:217])
    # bin means agree to within the spread of the signal inside one bin
    spread = max(np.ptp(signal[bins == k, 0]) for k in range(8))
    assert np.abs(a - b)[:8].max() < spread / 2
    # but the raw windows differ completely
    assert np.abs(signal[10:90] - signal[137:217]).max() > 1.0


@pytest.mark.parametrize("window", [1, 3, 10, 40])
def test_running_features_equal_the_batch_ones(window):
    v, ph = _walk(200)
    F = sliding_features(v, ph, window)
    assert np.isnan(F[: window - 1]).all()
    of = OnlineFeatures(v.shape[1], window)
    got = [of.update(row, p) for row, p in zip(v, ph, strict=False)]
    assert all(g is None for g in got[: window - 1])
    assert np.allclose(np.array(got[window - 1 :]), F[window - 1 :], atol=1e-9)
    of.reset()
    assert of.update(v[0], ph[0]) is None or window == 1


def test_empty_bins_take_the_window_mean():
    v = np.arange(6, dtype=float)[:, None]
    ph = np.full(6, -np.pi + 0.01)  # every tick in bin 0
    f = window_features(v, ph)
    assert np.isclose(f[0], 2.5) and np.allclose(f[1:8], 2.5)


def test_bad_input():
    v, ph = _walk(40)
    with pytest.raises(ValueError, match="phase"):
        window_features(v, ph[:-1])
    bad = v.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        window_features(bad, ph)
    of = OnlineFeatures(5, 10)
    with pytest.raises(ValueError, match="5 finite values"):
        of.update(np.ones(4), 0.0)
    with pytest.raises(ValueError, match="NaN"):
        of.update(np.array([1, 2, np.nan, 4, 5.0]), 0.0)
    with pytest.raises(ValueError, match="n_bins"):
        phase_bins(ph, 0)
    with pytest.raises(ValueError, match="last axis of 2"):
        from thesislib.features.online import cpg_phase

        cpg_phase(np.ones((4, 3)))
