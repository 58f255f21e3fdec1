"""The servo energy model: its constants follow from the datasheet, its limits are physical."""

import numpy as np
import pytest

from thesislib.robot.servo import (
    EX_106_PLUS,
    SERVO,
    ServoDatasheet,
    beyond_envelope,
    servo_power,
)


def test_constants_follow_from_the_datasheet():
    s = EX_106_PLUS
    assert s.resistance == pytest.approx(18.5 / 7.0)
    assert s.torque_constant == pytest.approx(10.9 / 7.0)
    assert s.back_emf_constant == pytest.approx(18.5 / (91 * 2 * np.pi / 60))
    assert 0.5 < s.gear_efficiency < 1.0  # a gear train, not a perpetuum mobile
    assert s.idle_power == pytest.approx(18.5 * 0.055)
    assert "emanual.robotis.com" in s.source


def test_stall_draws_the_stall_power_and_idle_is_always_paid():
    s = SERVO
    p = servo_power([[s.stall_torque]], [[0.0]])
    # at stall the whole supply power is copper loss: tau^2 R / k_t^2 = V I_stall
    assert p["copper"][0] == pytest.approx(s.voltage * s.stall_current)
    assert p["motion"][0] == 0.0
    assert p["idle"][0] == pytest.approx(s.idle_power)
    free = servo_power(np.zeros((3, 18)), np.full((3, 18), 2.0))
    np.testing.assert_allclose(free["total"], 18 * s.idle_power)


def test_negative_work_is_not_credited_and_copper_is_even_in_torque():
    tau = np.array([[2.0, -2.0]])
    w = np.array([[1.5, 1.5]])
    p = servo_power(tau, w)
    assert p["motion"][0] == pytest.approx(2.0 * 1.5 / SERVO.gear_efficiency)  # one joint works
    q = servo_power(-tau, w)
    assert q["copper"][0] == p["copper"][0] and q["motion"][0] == p["motion"][0]
    np.testing.assert_allclose(p["total"], p["copper"] + p["motion"] + p["idle"])


def test_envelope_is_the_torque_speed_line():
    s = SERVO
    assert not beyond_envelope(np.array([s.stall_torque * 0.99]), np.array([0.0]))[0]
    assert beyond_envelope(np.array([s.stall_torque * 1.01]), np.array([0.0]))[0]
    # half the no-load speed leaves half the stall torque when motoring, more when braking
    w = s.no_load_speed / 2
    assert not beyond_envelope(np.array([0.49 * s.stall_torque]), np.array([w]))[0]
    assert beyond_envelope(np.array([0.51 * s.stall_torque]), np.array([w]))[0]
    assert not beyond_envelope(np.array([0.9 * s.stall_torque]), np.array([-w]))[0]


def test_bad_input():
    with pytest.raises(ValueError, match="same shape"):
        servo_power(np.zeros((2, 18)), np.zeros((2, 17)))
    with pytest.raises(ValueError, match="finite"):
        servo_power(np.full((1, 2), np.nan), np.zeros((1, 2)))
    with pytest.raises(ValueError, match="stall_current must be a finite number > 0"):
        ServoDatasheet("x", "", 12.0, 1.0, 0.0, 5.0, 0.01)
    with pytest.raises(ValueError, match="standby_current"):
        ServoDatasheet("x", "", 12.0, 1.0, 1.0, 5.0, -0.01)
