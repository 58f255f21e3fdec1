"""thesislib.robot.sensors: Table 4.1 as data, checked against the model (amos2.xml)."""

import mujoco
import numpy as np
import pytest

from thesislib import robot
from thesislib.robot import sensors as S

SENSOR_TYPE = mujoco.mjtSensor


@pytest.fixture(scope="module")
def model():
    return mujoco.MjModel.from_xml_path(str(robot.AMOS2_SCENE))


def test_sensor_names_table_4_1_order():
    assert len(S.SENSOR_NAMES) == 24
    assert S.SENSOR_NAMES[:3] == ("ATRf", "ATRm", "ATRh")
    assert S.SENSOR_NAMES[6] == "ACRf" and S.SENSOR_NAMES[17] == "AFLh"
    assert S.SENSOR_NAMES[18:] == ("FRf", "FRm", "FRh", "FLf", "FLm", "FLh")


def test_selection_groups():
    assert S.select_sensors("all") == list(range(24))
    assert S.select_sensors("angle") == list(range(18))
    assert S.select_sensors("foot") == list(range(18, 24))
    assert S.select_sensors("TC") == list(range(6)) == S.select_sensors("thoraco")
    assert S.select_sensors("Rf") == [0, 6, 12, 18]
    assert S.select_sensors(["FRf", "ATRf", "ATRf"]) == [0, 18]


@pytest.mark.parametrize("bad", ["ATXf", "knee", ["all", "nope"]])
def test_unknown_sensor_names_the_problem(bad):
    with pytest.raises(ValueError, match="unknown sensor"):
        S.select_sensors(bad)
    with pytest.raises(ValueError, match="empty"):
        S.select_sensors([])


def test_table_rows_groups_and_indices():
    assert [s.name for s in S.SENSOR_TABLE] == list(S.SENSOR_NAMES)
    assert S.N_ANGLES == 18 == sum(s.kind == "angle" for s in S.SENSOR_TABLE)
    assert all(s.kind == "angle" for s in S.SENSOR_TABLE[: S.N_ANGLES])
    assert S.SENSOR_TABLE[0] == S.Sensor("ATRf", "angle", "Rf", "TC", "TC_rf")
    assert S.SENSOR_TABLE[13] == S.Sensor("AFRm", "angle", "Rm", "FTi", "FTi_rm")
    assert S.SENSOR_TABLE[23] == S.Sensor("FLh", "foot", "Lh", site="foot_lh")
    for jt in S.JOINT_TYPES:
        assert [s.name for s in S.SENSOR_TABLE if s.joint_type == jt] == list(S.SENSOR_GROUPS[jt])
    for leg in S.LEGS:
        assert [s.name for s in S.SENSOR_TABLE if s.leg == leg] == list(S.SENSOR_GROUPS[leg])
    assert [S.sensor_index(n) for n in S.SENSOR_NAMES] == list(range(24))
    with pytest.raises(ValueError, match="unknown sensor 'XYZ'"):
        S.sensor_index("XYZ")
    assert robot.SENSOR_NAMES is S.SENSOR_NAMES
    assert S._SCENE == robot.AMOS2_SCENE


def test_table_matches_the_model(model):
    """Every name is a sensor of the model, in Table 4.1 order; an angle sensor is the
    ``jointpos`` of its joint, a foot contact the ``touch`` of its foot site."""
    for i, s in enumerate(S.SENSOR_TABLE):
        sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, s.name)
        assert sid == i, s.name
        obj = mujoco.mj_id2name(model, _obj_type(model, sid), model.sensor_objid[sid])
        if s.kind == "angle":
            assert model.sensor_type[sid] == SENSOR_TYPE.mjSENS_JOINTPOS
            assert obj == s.joint
        else:
            assert model.sensor_type[sid] == SENSOR_TYPE.mjSENS_TOUCH
            assert obj == s.site


def test_ranges_are_the_joint_limits_of_the_angle_sensors(model):
    r = S.sensor_ranges()
    assert r.shape == (24, 2) and r.dtype == np.float64 and not r.flags.writeable
    assert S.SENSOR_RANGES is r and robot.SENSOR_RANGES is r
    for i, s in enumerate(S.SENSOR_TABLE[: S.N_ANGLES]):
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, s.joint)
        np.testing.assert_array_equal(r[i], model.jnt_range[jid])
    np.testing.assert_array_equal(r[S.N_ANGLES :], np.tile([0.0, 1.0], (6, 1)))


def test_importing_the_table_does_not_import_mujoco():
    import subprocess
    import sys

    code = "import sys, thesislib.robot, thesislib.features; print('mujoco' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def _obj_type(model, sid):
    return mujoco.mjtObj(int(model.sensor_objtype[sid]))
