"""thesislib.experiments.online.filtering: the HMM filter, debouncing, majority, switch counts."""

import numpy as np
import pytest

from thesislib.experiments.online import filtering as F


def test_filter_is_the_hmm_forward_recursion():
    """Against the textbook forward algorithm with an explicit transition matrix."""
    rng = np.random.default_rng(0)
    K, h, kappa = 5, 0.03, 0.4
    P = rng.dirichlet(np.ones(K), size=30)
    T = np.full((K, K), h / (K - 1))
    np.fill_diagonal(T, 1 - h)
    alpha = np.full(K, 1 / K)
    want = []
    for p in P:
        alpha = (alpha @ T) * np.maximum(p / p.sum(), 1e-3) ** kappa
        alpha /= alpha.sum()
        want.append(alpha)
    got = F.TerrainFilter(K, h, kappa).filter(P)
    np.testing.assert_allclose(got, np.array(want), rtol=1e-12)


def test_filter_holds_through_a_flicker_and_follows_a_real_change():
    K = 4
    clean = np.full(K, 0.02)
    clean[0] = 0.94
    other = np.roll(clean, 1)  # class 1 wins
    P = np.array([clean] * 30 + [other] + [clean] * 30 + [other] * 40)
    f = F.TerrainFilter(K, F.hazard_per_tick(2.0), F.evidence_weight(10))
    dec = F.winners(f.filter(P))
    raw = F.winners(P)
    assert (raw[30] == 1) and (dec[30] == 0)  # one flickering tick does not switch
    assert dec[-1] == 1  # a sustained change does
    first = np.flatnonzero(dec == 1)[0]
    assert 61 < first < 61 + 30
    assert F.switches_per_minute(dec) < F.switches_per_minute(raw)
    # NaN rows (no window yet) give NaN and do not move the belief
    Q = np.vstack([np.full((3, K), np.nan), P])
    np.testing.assert_array_equal(np.isnan(f.filter(Q)[:3]), True)
    np.testing.assert_allclose(f.filter(Q)[3:], f.filter(P))


def test_debounce_and_majority():
    pred = np.array([-1, 0, 0, 0, 1, 0, 0, 1, 1, 1, 1, 2])
    np.testing.assert_array_equal(F.debounce(pred, 3), [-1, -1, -1, 0, 0, 0, 0, 0, 0, 1, 1, 1])
    np.testing.assert_array_equal(F.debounce(pred, 1), [-1, 0, 0, 0, 1, 0, 0, 1, 1, 1, 1, 2])
    m = F.majority(pred, 3)
    np.testing.assert_array_equal(m, [-1, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1])
    assert F.switches_per_minute(np.array([0] * 600)) == 0.0
    assert F.switches_per_minute(np.array([0, 1] * 300)) == pytest.approx(599.0)


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: F.hazard_per_tick(0.0), "strictly between 0 and 1"),
        (lambda: F.hazard_per_tick(-2.0), "strictly between 0 and 1"),
        (lambda: F.hazard_per_tick(600.0), "strictly between 0 and 1"),
        (lambda: F.hazard_per_tick(2.0, tick=0.0), "tick"),
        (lambda: F.TerrainFilter(14, 0.0), "hazard"),
        (lambda: F.TerrainFilter(14, 1.0), "hazard"),
        (lambda: F.TerrainFilter(14, 0.01, evidence=0.0), "evidence"),
        (lambda: F.TerrainFilter(1, 0.01), "n_classes"),
        (lambda: F.TerrainFilter(14, 0.01).update(np.ones(13)), r"shape \(14,\)"),
        (lambda: F.TerrainFilter(3, 0.01).update([0.5, np.nan, 0.5]), "finite"),
        (lambda: F.TerrainFilter(3, 0.01).update([0.5, -0.1, 0.6]), ">= 0"),
        (lambda: F.TerrainFilter(3, 0.01).filter(np.ones((4, 2))), r"shape \(n, 3\)"),
        (lambda: F.debounce(np.array([0, 1]), 0), "k must be"),
        (lambda: F.debounce(np.array([0.5, 1.0]), 2), "integer"),
        (lambda: F.majority(np.array([0, 1]), 2.5), "window"),
        (lambda: F.evidence_weight(0), "window_ticks"),
    ],
)
def test_bad_input_is_named(call, match):
    with pytest.raises((ValueError, TypeError), match=match):
        call()


def test_strip_length_study_walks_the_same_seeds_per_length():
    from thesislib.experiments.online import course_studies
    from thesislib.experiments.online.classifier import OnlineClassifier
    from thesislib.nn import FeedForwardNetwork
    from thesislib.terrains import TERRAIN_NAMES

    net = FeedForwardNetwork([240, 2, 14], seed=0)
    net.weights[0][:] = 0
    net.weights[1][:] = 0
    net.biases[1][:] = -5.0
    net.biases[1][TERRAIN_NAMES.index("ice")] = 5.0  # always ice
    clf = OnlineClassifier(net, np.zeros(240), np.ones(240), window=20)
    lengths = ((0.6, 0.7), (1.0, 1.1))
    t = course_studies.strip_length_study(clf, 1, n_patches=2, lengths=lengths)
    assert list(t["strip length (m)"]) == ["0.6-0.7", "1-1.1"]
    assert (t.courses + t["left out"] == 1).all()
    ok = t[t.courses > 0]
    assert ((ok["per-tick accuracy"] >= 0) & (ok["per-tick accuracy"] <= 1)).all()
    assert (ok.ticks.diff().dropna() > 0).all()  # longer strips, longer walks
    with pytest.raises(ValueError, match="n_courses"):
        course_studies.strip_length_study(clf, 0)
