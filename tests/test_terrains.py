import numpy as np
import pandas as pd
import pytest

from thesislib import terrains


def test_tables_shapes_and_order():
    assert len(terrains.TERRAIN_NAMES) == 14
    assert terrains.TERRAIN_NAMES[0] == "carpet" and terrains.TERRAIN_NAMES[-1] == "wood"
    assert terrains.NORMALISED.shape == (14, 5)
    assert np.all((terrains.NORMALISED >= 0) & (terrains.NORMALISED <= 1))
    # the original code's raw value for mud (field notes): Table 4.4 times Table 4.3's limits
    np.testing.assert_allclose(terrains.terrain_features("mud"), [0.5, 5, 0.5, 0.5, 0.02])
    df = terrains.terrain_table(raw=True)
    assert list(df.index) == list(terrains.TERRAIN_NAMES)
    assert list(df.columns) == list(terrains.FEATURE_NAMES)


def test_tables_are_read_only():
    with pytest.raises(ValueError):
        terrains.NORMALISED[0, 0] = 5.0


def test_unknown_terrain_names_the_problem():
    with pytest.raises(ValueError, match="unknown terrain 'lava'"):
        terrains.terrain_features("lava")
    with pytest.raises(ValueError, match="unknown terrain"):
        terrains.similarity_matrix(["carpet", "tiles"])


def test_noise_zero_level_is_exact():
    np.testing.assert_array_equal(terrains.terrain_noise("rock", 0.0), terrains.RAW[8])


def test_noise_statistics_match_eq_4_3():
    # rock: every feature except slipperiness/elasticity is far from zero at std_p=0.01
    n, std_p = 20000, 0.01
    draws = terrains.terrain_noise("rock", std_p, n=n, seed=3)
    base = terrains.terrain_features("rock")
    far = base > 5 * std_p * terrains.FEATURE_UPPER_LIMITS
    assert far.sum() == 3
    std = draws[:, far].std(axis=0)
    expected = std_p * terrains.FEATURE_UPPER_LIMITS[far]
    np.testing.assert_allclose(std, expected, rtol=0.03)
    assert np.all(np.abs(draws[:, far].mean(axis=0) - base[far]) < 4 * expected / np.sqrt(n))


def test_noise_clipped_at_zero_half_normal():
    # concrete's slipperiness is 0: noised values are max(N(0, s), 0) -> mean s / sqrt(2 pi)
    n, std_p = 20000, 0.1
    draws = terrains.terrain_noise("concrete", std_p, n=n, seed=5)
    assert draws.min() == 0.0
    s = std_p * 100.0
    slip = draws[:, 1]
    assert 0.45 < np.mean(slip == 0.0) < 0.55
    np.testing.assert_allclose(slip.mean(), s / np.sqrt(2 * np.pi), rtol=0.05)


def test_noise_is_seeded():
    a = terrains.terrain_noise("grass", 0.05, n=10, seed=7)
    b = terrains.terrain_noise("grass", 0.05, n=10, seed=7)
    c = terrains.terrain_noise("grass", 0.05, n=10, seed=8)
    assert a.tobytes() == b.tobytes()
    assert not np.array_equal(a, c)


@pytest.mark.parametrize("bad", [-0.1, float("nan"), float("inf")])
def test_noise_rejects_bad_level(bad):
    with pytest.raises(ValueError, match="std_p"):
        terrains.terrain_noise("grass", bad)


def test_similarity_matrix_properties():
    sm = terrains.similarity_matrix()
    assert isinstance(sm, pd.DataFrame)
    assert list(sm.index) == list(terrains.TERRAIN_NAMES) == list(sm.columns)
    v = sm.to_numpy()
    np.testing.assert_array_equal(v, v.T)
    np.testing.assert_array_equal(np.diag(v), 0.0)
    assert v.min() >= 0.0 and v.max() <= 1.0
    off = v[~np.eye(14, dtype=bool)]
    assert off.min() > 0  # no two terrains of Table 4.4 are identical


def test_similarity_values_from_eq_5_2():
    # foam vs ice by hand: |0.5-0|+|0-1|+|0-1|+|1-0|+|0.7-0| = 4.2 -> 0.84
    assert terrains.similarity("foam", "ice") == pytest.approx(0.84)
    sm = terrains.similarity_matrix()
    assert sm.loc["foam", "ice"] == pytest.approx(0.84)
    # the thesis's reading of Fig 5.8: sand is close to mud, foam far from ice
    assert sm.loc["sand", "mud"] < sm.loc["foam", "ice"]
    assert sm.loc["foam"].idxmax() == "ice"
