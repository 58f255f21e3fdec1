"""The 2-neuron CPG (Eq 4.1-4.2, Table 4.2) and the tripod joint settings (Fig 4.7)."""

import numpy as np
import pytest

from thesislib.robot.cpg import (
    TABLE_4_2,
    TRIPOD_SIGN,
    CPGParams,
    cpg_outputs,
    cpg_period,
    motor_to_angle,
    tripod_commands,
)


def test_table_4_2_values():
    p = TABLE_4_2
    assert (p.a1, p.a2, p.o1, p.o2, p.b1, p.b2) == (0.0, 0.0, 0.001, 0.001, 0.0, 0.0)
    np.testing.assert_array_equal(p.weights, [[1.4, 0.4], [-0.4, 1.4]])
    assert (p.p1, p.p2) == (0.35, 0.3)


def test_first_updates_follow_eq_4_1_4_2_by_hand():
    o = cpg_outputs(3)
    o1 = np.tanh(1.4 * 0.001 + 0.4 * 0.001)
    o2 = np.tanh(-0.4 * 0.001 + 1.4 * 0.001)
    np.testing.assert_allclose(o[0], [o1, o2], rtol=0, atol=1e-15)
    np.testing.assert_allclose(
        o[1], [np.tanh(1.4 * o1 + 0.4 * o2), np.tanh(-0.4 * o1 + 1.4 * o2)], atol=1e-15
    )


def test_oscillates_with_stable_amplitude_and_quadrature():
    o = cpg_outputs(400)[100:]
    assert 0.85 < np.abs(o).max() < 1.0
    # the limit cycle: max amplitude in each period stays the same
    assert np.ptp([np.abs(o[i : i + 27, 0]).max() for i in range(0, 270, 27)]) < 0.02
    period = cpg_period()
    assert 20 < period < 35
    # o2 leads/lags o1 by about a quarter period: they are nearly uncorrelated
    assert abs(np.corrcoef(o[:, 0], o[:, 1])[0, 1]) < 0.3


def test_warmup_shifts_phase():
    np.testing.assert_array_equal(cpg_outputs(10, warmup=5), cpg_outputs(15)[5:])


def test_tripod_commands_antiphase_and_fti_zero():
    o = cpg_outputs(60)
    c = tripod_commands(o)
    assert c.shape == (60, 18)
    np.testing.assert_allclose(c[:, :6], 0.35 * o[:, :1] * TRIPOD_SIGN)
    np.testing.assert_allclose(c[:, 6:12], 0.3 * o[:, 1:] * TRIPOD_SIGN)
    np.testing.assert_array_equal(c[:, 12:], 0.0)
    # tripod RF, LM, RH (0, 4, 2) against LF, RM, LH (3, 1, 5)
    np.testing.assert_allclose(c[:, [0, 4, 2]], -c[:, [3, 1, 5]])


def test_motor_to_angle_maps_onto_range():
    low, high = np.array([-1.0, 0.35]), np.array([1.0, 2.27])
    a = motor_to_angle(np.array([[-1.0, -1.0], [0.0, 0.0], [1.0, 1.0], [5.0, 5.0]]), low, high)
    np.testing.assert_allclose(a, [low, (low + high) / 2, high, high])


def test_bad_input():
    with pytest.raises(ValueError, match="n_steps"):
        cpg_outputs(-1)
    with pytest.raises(ValueError, match="shape"):
        tripod_commands(np.zeros((5, 3)))
    with pytest.raises(ValueError, match="oscillate"):
        cpg_period(CPGParams(w11=0.1, w22=0.1, w12=0.0, w21=0.0))
