"""The crossing recording's power note: it says whether the simulated servos can exceed the
datasheet servo the power model is built on (lpzrobots' profile) or are that servo (field)."""

from types import SimpleNamespace

import numpy as np

from thesislib.robot.servo import SERVO
from thesislib.viz.recording.crossing import _power_note


def _run(limit: float):
    forcerange = np.tile([-limit, limit], (18, 1))
    return SimpleNamespace(model=SimpleNamespace(actuator_forcerange=forcerange))


def test_the_power_note_says_which_servos_were_simulated():
    strong = _power_note(_run(26.75))
    assert "26.75 N m" in strong and "extrapolates beyond" in strong
    datasheet = _power_note(_run(SERVO.stall_torque))
    assert "extrapolates" not in datasheet and "are that datasheet's" in datasheet
