"""Gaits of the CPG controller: the tripod is Table 4.2's, the others shift, speed up or scale."""

import numpy as np
import pytest

from thesislib.robot.cpg import TABLE_4_2, cpg_outputs, cpg_period, tripod_commands
from thesislib.robot.gaits import GAITS, Gait, get_gait


def test_the_tripod_gait_is_the_thesis_controller_exactly():
    o = cpg_outputs(120, TABLE_4_2, warmup=41)
    assert np.array_equal(GAITS["tripod"].commands(o), tripod_commands(o))
    assert GAITS["tripod"].cpg == TABLE_4_2


def test_offsets_shift_each_leg_by_its_share_of_a_period():
    g = GAITS["wave"]
    o = cpg_outputs(400, g.cpg, warmup=100)
    period = cpg_period(g.cpg)
    cmd = g.commands(o)
    tc = cmd[:, :6]  # TC of rf, rm, rh, lf, lm, lh
    lag = round(period / 6)
    # rh leads rm by a sixth of a period: rm(t) ~ rh(t - lag)
    err = np.abs(tc[lag:, 1] - tc[:-lag, 2]).max()
    assert err < 0.25 * np.ptp(tc[:, 2])
    assert np.abs(tc[:, 1] - tc[:, 2]).max() > 0.5 * np.ptp(tc[:, 2])


def test_frequency_and_amplitudes():
    assert cpg_period(GAITS["tripod_fast"].cpg) < 0.6 * cpg_period(TABLE_4_2)
    assert cpg_period(GAITS["tripod_slow"].cpg) > 1.6 * cpg_period(TABLE_4_2)
    o = cpg_outputs(100, TABLE_4_2, warmup=50)
    long = GAITS["tripod_long"].commands(o)
    base = GAITS["tripod"].commands(o)
    np.testing.assert_allclose(long[:, :6], base[:, :6] * 0.5 / 0.35)
    np.testing.assert_allclose(long[:, 6:], base[:, 6:])


def test_bad_gaits():
    with pytest.raises(ValueError, match="frequency"):
        Gait("x", frequency=0.3)
    with pytest.raises(ValueError, match="p2"):
        Gait("x", p2=0.0)
    with pytest.raises(ValueError, match="6 finite"):
        Gait("x", offsets=(0, 0.5))
    with pytest.raises(ValueError, match="unknown gait"):
        get_gait("gallop")
    with pytest.raises(ValueError, match=r"shape \(n, 2\)"):
        GAITS["wave"].commands(np.ones((3, 3)))
