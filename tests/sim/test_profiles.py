"""The physics profiles: datasheet servos, ground that yields, options and store keys."""

from __future__ import annotations

import pickle
import sys
from dataclasses import asdict, replace
from pathlib import Path

import mujoco
import numpy as np
import pytest

from thesislib import store
from thesislib.robot.servo import SERVO
from thesislib.sim import REALISTIC_OPTIONS, RunOptions
from thesislib.sim import profiles as P
from thesislib.sim.batch import ProfileOptions
from thesislib.sim.model import _base

# ---------------------------------------------------------------------------------------------
# options and keys
# ---------------------------------------------------------------------------------------------


def test_lpzrobots_options_are_unchanged():
    o = RunOptions()
    assert type(o) is RunOptions and o.physics == "lpzrobots"
    assert list(asdict(o)) == ["random_phase", "control_noise", "sensor_noise", "cpg"]
    assert RunOptions(physics="lpzrobots") == o
    assert replace(REALISTIC_OPTIONS, physics="lpzrobots") == REALISTIC_OPTIONS
    # the store's key of lpzrobots options: the canonical form names no profile
    assert "physics" not in store._canonical(REALISTIC_OPTIONS)


def test_field_options_carry_the_profile():
    f = replace(REALISTIC_OPTIONS, physics="field")
    assert isinstance(f, ProfileOptions) and f.physics == "field"
    assert f.random_phase and f.control_noise == 0.02
    assert asdict(f)["physics"] == "field" and len(asdict(f)["physics_key"]) == 16
    assert f != REALISTIC_OPTIONS and hash(f) != hash(REALISTIC_OPTIONS)
    assert pickle.loads(pickle.dumps(f)) == f
    assert type(pickle.loads(pickle.dumps(REALISTIC_OPTIONS))) is RunOptions
    back = replace(f, physics="lpzrobots")
    assert type(back) is RunOptions and back == REALISTIC_OPTIONS
    key = lambda o: store.entry_key("s", 1, {"options": asdict(o)}, None)  # noqa: E731
    keys = {key(RunOptions(physics=p)) for p in P.PROFILES}
    assert len(keys) == len(P.PROFILES)
    assert store.config_physics({"options": asdict(f)}) == "field"
    assert store.config_physics({"options": REALISTIC_OPTIONS}) == "lpzrobots"


def test_unknown_profile_is_refused():
    with pytest.raises(ValueError, match="unknown physics profile 'ode'"):
        RunOptions(physics="ode")
    with pytest.raises(ValueError, match="unknown physics profile"):
        replace(REALISTIC_OPTIONS, physics="Field")


def test_store_refuses_the_other_profile_by_name(tmp_path):
    entry = store.Entry({"a": np.arange(3)}, {})
    for asked, stored in (("lpzrobots", "field"), ("field", "lpzrobots")):
        path = tmp_path / f"{stored}.npz"
        store.save_entry(path, entry, stage="s", key="k", version=1, physics=stored)
        store.load_entry(path, stage="s", key="k", version=1, physics=stored)
        with pytest.raises(store.StoreError, match=f"'{stored}' physics profile, not of '{asked}'"):
            store.load_entry(path, stage="s", key="k", version=1, physics=asked)
    # an lpzrobots entry's json does not name a profile (its bytes are those of before)
    assert "physics" not in (tmp_path / "lpzrobots.json").read_text()


def test_cached_keys_and_records_the_profile(tmp_path):
    calls = []

    def run(options):
        return store.cached(
            tmp_path, "x", stage="s", version=1, config={"options": asdict(options)},
            compute=lambda: calls.append(options.physics) or np.ones(2),
            encode=lambda a: store.Entry({"a": a}, {}), decode=lambda e: e.arrays["a"],
        )  # fmt: skip

    run(REALISTIC_OPTIONS)
    run(replace(REALISTIC_OPTIONS, physics="field"))
    run(REALISTIC_OPTIONS)
    assert calls == ["lpzrobots", "field"]
    docs = [p.read_text() for p in sorted(tmp_path.glob("x-*.json"))]
    assert sum('"physics": "field"' in d for d in docs) == 1


# ---------------------------------------------------------------------------------------------
# soils
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("k", ["n", "k_c", "k_phi"])
@pytest.mark.parametrize("bad", [-1.0, float("nan"), float("inf")])
def test_bad_soil_parameters_are_refused(k, bad):
    kw = dict(n=1.0, k_c=1e3, k_phi=1e5) | {k: bad}
    with pytest.raises(ValueError, match=f"{k} must be a finite number >= 0, got {bad!r}"):
        P.Soil("x", "test", **kw)


def test_bad_soil_mapping_is_refused():
    with pytest.raises(ValueError, match="unknown terrain 'moon'"):
        P.check_soil_mapping({"moon": "dry_sand"})
    with pytest.raises(ValueError, match="unknown soil 'lava'"):
        P.check_soil_mapping({"sand": "lava"})


def _foot_rig(solref, solimp, mass, radius):
    xml = f"""<mujoco><option timestep="0.01" integrator="implicitfast" cone="elliptic"
      impratio="30"/><worldbody><geom name="plane" type="plane" size="1 1 .1" contype="0"
      conaffinity="0"/><body name="foot" pos="0 0 0.1"><freejoint/><geom name="s" type="sphere"
      size="{radius}" mass="{mass}" contype="0" conaffinity="0"/></body></worldbody><contact>
      <pair geom1="s" geom2="plane" condim="3" friction="0.35 0.35 0.005 0.0001 0.0001"
      solref="{solref[0]} {solref[1]}" solimp="{" ".join(map(str, solimp))}"/></contact></mujoco>"""
    return mujoco.MjModel.from_xml_string(xml)


@pytest.mark.parametrize("terrain", sorted(P.TERRAIN_SOILS))
def test_foot_sinks_as_the_law_says(terrain):
    """A foot (the robot's foot sphere with the foot body's inverse weight) under a static load
    of 5, 10 and 20 N sinks within 15 % of the soil's pressure-sinkage law."""
    base = _base()
    radius, area, diag = base.foot
    c = P.soil_contact(terrain, radius, area, diag)
    soil = P.SOILS[P.TERRAIN_SOILS[terrain]]
    mass = 1.0 / diag  # the rig's contact has the robot foot's efc_diagA
    m = _foot_rig(c["solref"], c["solimp"], mass, radius)
    d = mujoco.MjData(m)
    for load in (5.0, 10.0, 20.0):
        mujoco.mj_resetData(m, d)
        d.qpos[2] = radius
        d.xfrc_applied[1, 2] = -(load - mass * 9.81)
        for _ in range(1500):
            mujoco.mj_step(m, d)
        assert d.ncon == 1 and abs(d.qvel[2]) < 1e-6
        assert d.efc_diagA[d.contact[0].efc_address] == pytest.approx(diag, rel=1e-6)
        sink = -d.contact[0].dist
        law = float(P.bekker_sinkage(soil, load, radius, area))
        assert sink == pytest.approx(law, rel=0.15), (terrain, load, sink, law)
        # and MuJoCo's static force is what the fit assumed
        assert float(P.static_load(c["solref"], c["solimp"], diag, sink)) == pytest.approx(
            load, rel=1e-3
        )


def test_hard_terrains_keep_their_contacts():
    from thesislib.sim import draw_runs, run_seeds

    for t in ("concrete", "wood", "ice", "plastic", "grass"):
        seeds = run_seeds(t, 0.0, 3, 5)
        _, _, lpz = draw_runs(t, seeds, 0.0)
        _, _, fld = draw_runs(t, seeds, 0.0, options=RunOptions(physics="field"))
        for k, v in lpz.items():
            np.testing.assert_array_equal(fld[k], v, err_msg=f"{t}: {k}")
        assert not fld["yielding"].any()
    _, _, sand = draw_runs("sand", run_seeds("sand", 0.0, 2, 5), 0.0,
                           options=RunOptions(physics="field_ground"))  # fmt: skip
    assert sand["yielding"].all() and not sand["supported"].any()


# ---------------------------------------------------------------------------------------------
# servos
# ---------------------------------------------------------------------------------------------


def test_servo_parameters_are_the_datasheets():
    p = P.servo_parameters()
    assert p["force_limit"] == pytest.approx(SERVO.stall_torque, rel=1e-12)
    assert p["damping"] == pytest.approx(SERVO.stall_torque / SERVO.no_load_speed, rel=1e-12)


def _fixed_robot():
    """AMOS II with the trunk welded to the world, gravity off, datasheet servos."""
    from thesislib.robot import AMOS2_SCENE

    spec = mujoco.MjSpec.from_file(str(AMOS2_SCENE))
    spec.delete(spec.body("trunk").first_joint())
    for el in [*spec.keys, *spec.pairs]:  # no keyframe of the free joint, no ground contacts
        spec.delete(el)
    spec.option.gravity = [0, 0, 0]
    m = spec.compile()
    base = _base()
    P.apply_servos(m, base, "field")
    return m


@pytest.mark.parametrize("joint", ["TC_rf", "CTr_lm", "FTi_rh"])
def test_a_joint_against_a_load_follows_the_torque_speed_line(joint):
    """Driven far from its target against a constant load torque, a joint runs at the speed
    where the datasheet's line gives that torque (within 5 %), at every load."""
    m = _fixed_robot()
    d = mujoco.MjData(m)
    a = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, joint)
    dof = m.jnt_dofadr[m.actuator_trnid[a, 0]]
    lo, hi = m.jnt_range[m.actuator_trnid[a, 0]]
    stall, w0 = SERVO.stall_torque, SERVO.no_load_speed
    for share in (0.2, 0.5, 0.8):
        mujoco.mj_resetData(m, d)
        d.qpos[m.jnt_qposadr[m.actuator_trnid[a, 0]]] = lo + 0.05
        d.ctrl[:] = 0.0
        d.ctrl[a] = hi  # saturates the loop (kp x range >> stall torque)
        d.qfrc_applied[dof] = -share * stall
        speeds = []
        for _ in range(400):
            mujoco.mj_step(m, d)
            q = d.qpos[m.jnt_qposadr[m.actuator_trnid[a, 0]]]
            if q > lo + 0.3 * (hi - lo):
                speeds.append(d.qvel[dof])
            if q > lo + 0.6 * (hi - lo):
                break
        want = w0 * (1 - share)
        assert len(speeds) >= 3
        assert np.median(speeds) == pytest.approx(want, rel=0.05), (joint, share)
        tau = d.actuator_force[a] - m.dof_damping[dof] * d.qvel[dof]
        assert tau == pytest.approx(share * stall, rel=0.05)


def test_feedforward_keeps_the_unloaded_path():
    m = _fixed_robot()
    t = np.linspace(0, 1, 101)
    mid = m.actuator_ctrlrange.mean(axis=1)
    path = mid + 0.3 * np.sin(2 * np.pi * t)[:, None]
    ctrl = P.feedforward(path, m, 0.01, path[0])
    d = mujoco.MjData(m)
    d.qpos[m.jnt_qposadr[m.actuator_trnid[:, 0]]] = path[0]
    q = np.empty_like(path)
    for k in range(len(t)):
        d.ctrl[:] = ctrl[k]
        mujoco.mj_step(m, d)
        q[k] = d.qpos[m.jnt_qposadr[m.actuator_trnid[:, 0]]]
    plain = np.empty_like(path)
    mujoco.mj_resetData(m, d)
    d.qpos[m.jnt_qposadr[m.actuator_trnid[:, 0]]] = path[0]
    for k in range(len(t)):
        d.ctrl[:] = path[k]
        mujoco.mj_step(m, d)
        plain[k] = d.qpos[m.jnt_qposadr[m.actuator_trnid[:, 0]]]
    lag_ff = np.abs(q[20:] - path[20:]).max()
    lag = np.abs(plain[20:] - path[20:]).max()
    assert lag_ff < 0.5 * lag, (lag_ff, lag)  # the back-EMF's lag is compensated


def test_a_servo_datasheet_without_stall_current_or_speed_is_refused():
    from thesislib.robot.servo import ServoDatasheet

    kw = dict(name="x", source="t", voltage=12.0, stall_torque=1.0, stall_current=1.0,
              no_load_speed=5.0, standby_current=0.0)  # fmt: skip
    for k in ("stall_current", "no_load_speed"):
        with pytest.raises(ValueError, match=f"{k} must be a finite number > 0, got 0"):
            ServoDatasheet(**(kw | {k: 0.0}))


def test_field_walks_closed_loop_equal_open_loop_and_sink_on_sand():
    """On the field profile a closed-loop walk that never switches equals the open-loop walk
    (the feed-forward is the same in both), and a walk on sand sinks the trunk."""
    from thesislib.sim import simulate_course
    from thesislib.sim.course import CourseLayout, Patch

    sys.path.insert(0, str(Path(__file__).parent))
    from test_course import _Fixed

    layout = CourseLayout((Patch("concrete", -1, 1.2, -1, 1), Patch("sand", 1.2, 3, -1, 1)),
                          (0.0, 0.0), 0.0, 3.0)  # fmt: skip
    field = replace(REALISTIC_OPTIONS, physics="field")
    a = simulate_course(layout, 4, field, gait="tripod")
    b = simulate_course(layout, 4, field, controller=_Fixed(("tripod",)))
    assert a.qpos.tobytes() == b.qpos.tobytes() and a.energy.tobytes() == b.energy.tobytes()
    lpz = simulate_course(layout, 4, REALISTIC_OPTIONS, gait="tripod")
    assert a.qpos.tobytes() != lpz.qpos.tobytes()
    # on the line by construction; beyond it only when the ground drives a joint (the drop)
    assert np.nanmean(a.beyond_envelope[10:]) < 1e-3
    sand = Patch("sand", -1.5, 1.5, -1.5, 1.5)
    one = CourseLayout((sand,), (0.0, 0.0), 0.0, 3.0)
    z_field = simulate_course(one, 2, field).extras["trunk_pos"][10:, 2].mean()
    z_lpz = simulate_course(one, 2, REALISTIC_OPTIONS).extras["trunk_pos"][10:, 2].mean()
    assert z_field < z_lpz - 0.01  # the feet sink centimetres into dry sand
