"""Terrain-patch courses: layout checks, determinism, sensors on patches, the truth signal."""

import mujoco
import numpy as np
import pytest

from thesislib.sim import REALISTIC_OPTIONS, RunOptions
from thesislib.sim.course import CourseLayout, Patch, strip_course
from thesislib.sim.course_build import course_model
from thesislib.sim.walk import simulate_course
from thesislib.terrains import TERRAIN_NAMES


def _two_strips(duration=8.0):
    return CourseLayout(
        (Patch("concrete", 0.0, 0.6, -1.0, 1.0), Patch("foam", 0.6, 4.0, -1.0, 1.0)),
        start=(0.45, 0.0),
        heading=0.0,
        duration=duration,
    )


def test_bad_layouts_are_refused_before_any_run():
    with pytest.raises(ValueError, match="unknown terrain"):
        Patch("lava", 0, 1, 0, 1)
    with pytest.raises(ValueError, match="overlap"):
        CourseLayout(
            (Patch("concrete", 0, 1, -1, 1), Patch("ice", 0.5, 2, -1, 1)), (0.5, 0), 0.0, 1.0
        )
    with pytest.raises(ValueError, match="start footprint"):
        CourseLayout((Patch("concrete", 0, 2, -1, 1),), (0.1, 0.0), 0.0, 1.0)
    with pytest.raises(ValueError, match="off the ground"):
        CourseLayout((Patch("concrete", 0, 1, -1, 1),), (0.5, 0.0), 0.0, 30.0)
    with pytest.raises(ValueError, match="multiple of 0.1"):
        CourseLayout((Patch("concrete", 0, 2, -1, 1),), (0.5, 0.0), 0.0, 1.05)
    with pytest.raises(ValueError, match="x0 < x1"):
        Patch("ice", 1.0, 0.5, 0, 1)
    with pytest.raises(ValueError, match="at least one Patch"):
        CourseLayout((), (0, 0), 0.0, 1.0)


def test_strip_course_is_seeded_and_valid():
    a, b, c = strip_course(3), strip_course(3), strip_course(4)
    assert a == b and a != c
    assert len(a.patches) == 4
    assert all(p.terrain in TERRAIN_NAMES for p in a.patches)
    assert all(x.terrain != y.terrain for x, y in zip(a.patches, a.patches[1:], strict=False))
    assert a.terrain_at([a.start])[0] == TERRAIN_NAMES.index(a.patches[0].terrain)
    assert a.terrain_at([[-5.0, 0.0]])[0] == -1


def test_course_model_has_one_geom_per_patch_and_steps_without_warnings():
    layout = strip_course(1, n_patches=3)
    model = course_model(layout)
    names = [model.geom(i).name for i in range(model.ngeom)]
    hfields = [n for i, n in enumerate(names) if model.geom_type[i] == mujoco.mjtGeom.mjGEOM_HFIELD]
    assert len(hfields) == 3 and all(n.startswith("patch") for n in hfields)
    assert sum(n.endswith("_plane") for n in names) == 3  # each patch's ground plane
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    data.qpos[0:3] = (*layout.start, 0.2)
    rng = np.random.default_rng(0)
    for _ in range(200):
        data.ctrl[:] = data.ctrl + rng.normal(0, 0.02, model.nu)
        mujoco.mj_step(model, data)
    assert all(w.number == 0 for w in data.warning), [w.number for w in data.warning]


def test_simulate_course_is_deterministic_and_sensors_see_every_patch():
    layout = _two_strips()
    a = simulate_course(layout, 5, REALISTIC_OPTIONS)
    b = simulate_course(layout, 5, REALISTIC_OPTIONS)
    c = simulate_course(layout, 6, REALISTIC_OPTIONS)
    assert a.values.tobytes() == b.values.tobytes() and a.truth.tobytes() == b.truth.tobytes()
    assert a.values.tobytes() != c.values.tobytes()
    assert a.values.shape == (80, 24) and a.reason == 0
    # foot contacts read the penetration into whichever patch a foot stands on
    assert (a.values[20:, 18:] > 0).mean() > 0.3
    assert np.isfinite(a.values).all()
    assert a.phase.shape == (80,)


def test_truth_changes_once_at_the_boundary():
    layout = _two_strips(duration=20.0)
    run = simulate_course(layout, 0, RunOptions())
    assert run.reason == 0
    assert len(run.boundaries) == 1
    b = run.boundaries[0]
    assert run.truth[b - 1] == TERRAIN_NAMES.index("concrete")
    assert run.truth[b] == TERRAIN_NAMES.index("foam")
    # the trunk is near x = 0.6 m when the truth changes
    assert abs(run.extras["trunk_pos"][b, 0] - 0.6) < 0.1


class _Fixed:
    def __init__(self, gaits, pick=0):
        self.gaits, self.initial, self.pick = gaits, 0, pick

    def reset(self):
        pass

    def choose(self, tick, values, extras, phase):
        return self.pick


def test_closed_loop_with_a_constant_gait_equals_the_open_loop_walk():
    layout = _two_strips(duration=4.0)
    for gait in ("tripod", "tetrapod"):
        a = simulate_course(layout, 9, REALISTIC_OPTIONS, gait=gait)
        b = simulate_course(layout, 9, REALISTIC_OPTIONS, controller=_Fixed((gait,)))
        assert a.values.tobytes() == b.values.tobytes()
        assert a.energy.tobytes() == b.energy.tobytes()
        assert a.qpos.tobytes() == b.qpos.tobytes()
    default = simulate_course(layout, 9, REALISTIC_OPTIONS)
    assert (
        default.values.tobytes()
        == simulate_course(layout, 9, REALISTIC_OPTIONS, gait="tripod").values.tobytes()
    )
    assert (a.energy >= 0).all() and np.isfinite(a.cost_of_transport())


def test_controller_switches_are_recorded_and_bad_choices_refused():
    layout = _two_strips(duration=3.0)
    run = simulate_course(layout, 1, REALISTIC_OPTIONS, controller=_Fixed(("tripod", "wave"), 1))
    assert run.gait_index[0] == 0 and (run.gait_index[1:] == 1).all()
    assert run.gaits == ("tripod", "wave")
    with pytest.raises(ValueError, match="chose gait 5"):
        simulate_course(layout, 1, REALISTIC_OPTIONS, controller=_Fixed(("tripod",), 5))
    with pytest.raises(ValueError, match="not both"):
        simulate_course(layout, 1, gait="wave", controller=_Fixed(("tripod",)))


def test_electrical_energy_and_batched_walks():
    from thesislib.robot.servo import SERVO
    from thesislib.sim.walk import simulate_courses

    layouts = [_two_strips(duration=3.0) for _ in range(3)]
    one = [simulate_course(lay, s, REALISTIC_OPTIONS, gait="wave") for s, lay in
           zip((4, 5, 6), layouts, strict=True)]  # fmt: skip
    for threads in (1, 2):
        many = simulate_courses(layouts, [4, 5, 6], REALISTIC_OPTIONS, gait="wave",
                                n_threads=threads)  # fmt: skip
        for a, b in zip(one, many, strict=True):
            assert a.values.tobytes() == b.values.tobytes()
            assert a.electrical_parts.tobytes() == b.electrical_parts.tobytes()
            assert b.qpos is None
    run = one[0]
    assert run.electrical_parts.shape == (len(run.truth), 3)
    # idle power is paid every tick; copper loss exceeds nothing negative
    np.testing.assert_allclose(run.electrical_parts[:, 2], 18 * SERVO.idle_power * 0.1)
    assert (run.electrical_parts >= 0).all()
    np.testing.assert_allclose(run.electrical, run.electrical_parts.sum(axis=1))
    assert ((run.beyond_envelope >= 0) & (run.beyond_envelope <= 1)).all()
    with pytest.raises(ValueError, match="equal length"):
        simulate_courses(layouts, [1], REALISTIC_OPTIONS, gait="wave")
    with pytest.raises(ValueError, match="one duration"):
        simulate_courses([layouts[0], _two_strips(duration=2.0)], [1, 2], gait="wave")


class _Float(_Fixed):
    def choose(self, tick, values, extras, phase):
        return 1.0


def test_a_controller_must_return_an_integer_index():
    layout = _two_strips(duration=2.0)
    with pytest.raises(TypeError, match=r"chose gait 1.0 at tick 0: .*integer index"):
        simulate_course(layout, 1, REALISTIC_OPTIONS, controller=_Float(("tripod", "wave")))


def test_outdoor_strips_and_bad_patch_lengths():
    from thesislib.sim.course import OUTDOOR_BEHIND, OUTDOOR_LENGTH, OUTDOOR_WIDTH, STRIP_LENGTH

    a = strip_course(5, 4, length=OUTDOOR_LENGTH, width=OUTDOOR_WIDTH, behind=OUTDOOR_BEHIND)
    lengths = [p.x1 - p.x0 for p in a.patches]
    assert a.patches[0].x0 == -OUTDOOR_BEHIND
    assert all(OUTDOOR_LENGTH[0] <= x <= OUTDOOR_LENGTH[1] for x in lengths[1:-1])
    assert OUTDOOR_LENGTH[0] <= lengths[0] - OUTDOOR_BEHIND <= OUTDOOR_LENGTH[1]
    assert a.duration > 100.0  # metres at 0.05 m/s: minutes of walking
    # the default strips are unchanged (the gait missions walk them)
    d = strip_course(5)
    assert d.patches[0].x0 == 0.0 and not np.signbit(d.patches[0].x0)
    assert all(STRIP_LENGTH[0] <= p.x1 - p.x0 <= STRIP_LENGTH[1] for p in d.patches[:-1])
    for bad, what in (((np.nan, 3.0), "length"), ((0.0, 3.0), "min <= 0"),
                      ((-1.0, 2.0), "min <= 0"), ((4.0, 2.0), "max < min"),
                      ((2.0, np.inf), "length")):  # fmt: skip
        with pytest.raises(ValueError, match=what):
            strip_course(1, length=bad)
    with pytest.raises(ValueError, match="behind"):
        strip_course(1, behind=-1.0)
    with pytest.raises(ValueError, match="leaves the robot off the ground"):
        CourseLayout((Patch("ice", 0.0, 2.0, -1.0, 1.0),), (0.5, 0.0), 0.0, 60.0)
