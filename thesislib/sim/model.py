"""The compiled AMOS II scene, the simulation protocol's constants and the model hash.

The model is ``thesislib/robot/amos2/scene.xml`` (AMOS II version 2 as lpzrobots built it for the
thesis; numbers and sources in the robot's README): a terrain heightfield 5 mm above a ground
plane, stepped at 0.01 s with the ``implicitfast`` integrator (the thesis's simstepsize), 1000
steps per run, sampled every 10 steps (10 Hz). :func:`_base` compiles it once per process
together with the indices the runs need (:class:`_Base`) and :data:`N_FIELDS` terraced
heightfields (:func:`terraced_field`): the thesis's ground ``rough1.ppm`` is 256 x 256 pixels over
25 m (0.098 m cells) of axis-aligned bricks at four grey levels over a zero background; the
fields repeat its statistics (levels, their area fractions, brick sizes) with fixed seeds, one
picked per run. :func:`model_hash` fingerprints everything a stored sweep depends on (the XML
files, these constants, the terrain mapping's, the CPG's, MuJoCo's version).
"""

from __future__ import annotations

import functools
import hashlib
import json
from pathlib import Path

import mujoco
import numpy as np

from ..robot import AMOS2_SCENE
from ..robot.cpg import TABLE_4_2
from ..robot.sensors import ANGLE_SIGNS, N_ANGLES, SENSOR_NAMES
from . import physics

__all__ = [
    "EXTRA_NAMES",
    "DT",
    "CONTROL_INTERVAL",
    "N_SAMPLES",
    "N_STEPS",
    "MAX_JOINT_SPEED",
    "FIELD_CELL",
    "FIELD_LEVELS",
    "FIELD_FRACTIONS",
    "BRICK_WIDTH",
    "BRICK_DEPTH",
    "N_FIELDS",
    "FIELD_SEED",
    "START_HALF_WIDTH",
    "DROP_HEIGHT",
    "VELOCITY_GAIN",
    "MAPPING_VERSION",
    "terraced_field",
    "load_model",
    "model_hash",
    "robot_mass",
]

#: Extra channels (name -> number of columns), recorded beside the 24 thesis sensors.
EXTRA_NAMES: dict[str, int] = {
    "actuator_force": 18,  # N m, actuator order (= joint-angle order of Table 4.1)
    "imu_accel": 3,  # m/s^2, trunk frame (includes gravity)
    "imu_gyro": 3,  # rad/s, trunk frame
    "trunk_pos": 3,  # m, world frame
    "trunk_zaxis": 3,  # trunk's up axis in the world frame (flip check)
    "foot_force": 6,  # N, normal force on each foot (touch sensors), Table 4.1 leg order
    "foot_depth": 6,  # m, deepest foot-ground penetration (0 without contact), leg order
    "foot_pos": 18,  # m, world position of each foot (x, y, z per leg), leg order (slip)
}

DT = 0.01  # physics step (s), the thesis's simstepsize
CONTROL_INTERVAL = 10  # physics steps per control step (thesis: controlinterval 10 -> 10 Hz)
N_SAMPLES = 100  # 10 s at 10 Hz
N_STEPS = N_SAMPLES * CONTROL_INTERVAL
MAX_JOINT_SPEED = 1.7 * 1.961 * np.pi  # rad/s, lpzrobots AMOS II v2 servos' maxVel
#: 1/s, lpzrobots' velocity servo: target velocity = VELOCITY_GAIN x position error (maxVel / 2,
#: ``PID::stepVelocity``; the joint follows its target as a first-order lag when unloaded)
VELOCITY_GAIN = MAX_JOINT_SPEED / 2
FIELD_CELL = 0.098  # m, heightfield cell (rough1.ppm: 25 m / 255; must match scene.xml)
#: rough1.ppm's grey levels / 256 (TerrainGround's ``Red`` coding), background first
FIELD_LEVELS = (0.0, 74 / 256, 131 / 256, 255 / 256)
#: their area fractions in rough1.ppm (0.380, 0.088, 0.292, 0.240)
FIELD_FRACTIONS = (0.380, 0.088, 0.292, 0.240)
BRICK_WIDTH = (3, 16)  # cells, a brick's extent along x (rough1.ppm: 10th-90th percentile 3-20)
BRICK_DEPTH = (2, 8)  # cells, along y (2-10)
N_FIELDS = 32  # terraced base fields
FIELD_SEED = 4242
START_HALF_WIDTH = 2.5  # m: start uniformly in a 5 m x 5 m square (main.cpp: fRand(0, 5) twice)
DROP_HEIGHT = 0.191  # m, the trunk's start height above the plane (place(z 0.1) + 0.091 m)
MAPPING_VERSION = 3  # bump when the terrain mapping or protocol changes (part of the hash)
_STATE_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS
_LEGS = ("rf", "rm", "rh", "lf", "lm", "lh")


def load_model(path: str | Path = AMOS2_SCENE) -> mujoco.MjModel:
    """Compile an MJCF file; a clear ``ValueError`` naming the file if it fails."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"robot model not found: {path}")
    try:
        return mujoco.MjModel.from_xml_path(str(path))
    except ValueError as err:
        raise ValueError(f"failed to compile MuJoCo model {path}: {err}") from err


def robot_mass() -> float:
    """AMOS II's total mass in the compiled scene (kg; 6.70, the robot's README)."""
    return _base().mass


@functools.cache
def _base() -> _Base:
    return _Base(load_model(AMOS2_SCENE))


class _Base:
    """The compiled scene plus the indices the simulation needs (built once per process)."""

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        m = model
        self.floor = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "floor")
        self.plane = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "plane")
        self.hfield = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_HFIELD, "terrain")
        if self.floor < 0 or self.hfield < 0 or self.plane < 0:
            raise ValueError("scene must have geoms 'floor' (heightfield 'terrain') and 'plane'")
        self.nrow = int(m.hfield_nrow[self.hfield])
        self.ncol = int(m.hfield_ncol[self.hfield])
        self.half = np.array(m.hfield_size[self.hfield, :2])
        self.elevation = float(m.hfield_size[self.hfield, 2])
        self.floor_z = float(m.geom_pos[self.floor, 2])
        self.mass = float(m.body_subtreemass[1])
        self.weight = self.mass * float(np.linalg.norm(m.opt.gravity))
        self.foot_radius = float(
            m.geom_size[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "foot_rf"), 0]
        )
        # a foot contact's efc_diagA (MuJoCo's approximate inverse mass of the contact: the
        # foot body's translational body_invweight0; the yielding ground's fit needs it)
        feet = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"foot_{leg}") for leg in _LEGS]
        self.foot_diag = float(np.mean(m.body_invweight0[feet, 0]))
        self.foot = (self.foot_radius, float(np.pi * self.foot_radius**2), self.foot_diag)
        # contact pairs: (ground, part) -> pair ids (feet in leg order, or the trunk)
        self.pairs = {}
        for ground in ("floor", "plane"):
            for part in physics.PARTS:
                names = [f"{ground}_foot_{leg}" for leg in _LEGS] if part == "foot" else [
                    f"{ground}_{part}"]  # fmt: skip
                ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_PAIR, n) for n in names]
                if min(ids) < 0:
                    raise ValueError(f"scene lacks contact pairs {names}")
                self.pairs[ground, part] = np.array(ids)
        self.nstate = mujoco.mj_stateSize(m, _STATE_SPEC)
        adr = {}
        for i in range(m.nsensor):
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_SENSOR, i)
            adr[name] = (int(m.sensor_adr[i]), int(m.sensor_dim[i]))
        missing = [s for s in SENSOR_NAMES if s not in adr]
        if missing:
            raise ValueError(f"model lacks sensors {missing}")
        # angles: one jointpos column each; foot contacts: (found, dist) of a contact sensor
        self.sensor_cols = np.array([adr[s][0] for s in SENSOR_NAMES])
        self.foot_found_cols = np.array([adr[s][0] for s in SENSOR_NAMES[N_ANGLES:]])
        self.foot_dist_cols = self.foot_found_cols + 1
        self.plane_found_cols = np.array([adr[f"plane_{s}"][0] for s in SENSOR_NAMES[N_ANGLES:]])
        self.plane_dist_cols = self.plane_found_cols + 1
        self.angle_limits = np.array(
            [m.jnt_range[m.sensor_objid[i]] for i in range(N_ANGLES)], dtype=float
        )
        self.extra_cols = {}
        groups = {
            "actuator_force": [f"force_{m.actuator(i).name}" for i in range(m.nu)],
            "imu_accel": ["imu_accel"],
            "imu_gyro": ["imu_gyro"],
            "trunk_pos": ["trunk_pos"],
            "trunk_zaxis": ["trunk_zaxis"],
            "foot_force": [f"touch_{leg}" for leg in _LEGS],
            "foot_pos": [f"footpos_{leg}" for leg in _LEGS],
        }
        for key, names in groups.items():
            cols = np.concatenate([np.arange(adr[n][0], adr[n][0] + adr[n][1]) for n in names])
            if len(cols) != EXTRA_NAMES[key]:
                raise ValueError(f"extra channel {key}: expected {EXTRA_NAMES[key]} columns")
            self.extra_cols[key] = cols
        self.foot_cols = np.stack(
            [np.arange(adr[f"footpos_{leg}"][0], adr[f"footpos_{leg}"][0] + 3) for leg in _LEGS]
        )
        jnt = [m.actuator_trnid[i, 0] for i in range(m.nu)]
        self.ctrl_low = m.actuator_ctrlrange[:, 0].copy()
        self.ctrl_high = m.actuator_ctrlrange[:, 1].copy()
        self.joint_low = m.jnt_range[jnt, 0].copy()
        self.joint_high = m.jnt_range[jnt, 1].copy()
        key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home")
        self.home_qpos = m.key_qpos[key].copy()
        self.act_qadr = np.array([m.jnt_qposadr[j] for j in jnt])
        self.home_ctrl = self.home_qpos[self.act_qadr]
        # the thesis's start (main.cpp, amosII.cpp): every joint at 0 (legs straight out), the
        # FTi joints held by their stops at the lower limit; the trunk dropped from DROP_HEIGHT
        self.command_signs = ANGLE_SIGNS if m.nu == N_ANGLES else np.ones(m.nu)
        self.drop_ctrl = np.where(np.arange(m.nu) >= 12, self.joint_low, 0.0)
        self.drop_qpos = self.home_qpos.copy()
        self.drop_qpos[self.act_qadr] = self.drop_ctrl
        self.fields = np.stack([terraced_field(FIELD_SEED + i, self.nrow, self.ncol)
                                for i in range(N_FIELDS)]).astype(np.float32)  # fmt: skip
        self.hash = model_hash()


def terraced_field(seed, nrow: int, ncol: int) -> np.ndarray:
    """A terraced field in [0, 1), shape (nrow, ncol): random axis-aligned bricks (the thesis's
    rough1.ppm, module docstring) painted over a zero background until the background's share is
    :data:`FIELD_FRACTIONS` [0]; each brick takes a level of :data:`FIELD_LEVELS` with the
    probabilities that give the others their fractions, later bricks covering earlier ones."""
    rng = np.random.default_rng(seed)
    f = np.zeros((nrow, ncol))
    p = np.array(FIELD_FRACTIONS[1:]) / (1.0 - FIELD_FRACTIONS[0])
    levels = np.array(FIELD_LEVELS[1:])
    # Generator.choice(len(levels), p=p) is one uniform draw against p's normalised cumulative
    # sum; drawn so here (the same numbers, a third of the time: most of it was choice's checks)
    cdf = p.cumsum()
    cdf /= cdf[-1]
    integers, uniform = rng.integers, rng.random
    w_lo, w_hi, d_lo, d_hi = BRICK_WIDTH[0], BRICK_WIDTH[1] + 1, BRICK_DEPTH[0], BRICK_DEPTH[1] + 1
    painted = 0.0
    target = -np.log(FIELD_FRACTIONS[0]) * nrow * ncol  # Poisson cover: exp(-area/N) = fraction
    while painted < target:
        w = int(integers(w_lo, w_hi))
        d = int(integers(d_lo, d_hi))
        c = int(integers(-w + 1, ncol))
        r = int(integers(-d + 1, nrow))
        f[max(r, 0) : r + d, max(c, 0) : c + w] = levels[int(cdf.searchsorted(uniform(), "right"))]
        painted += w * d
    return f


def model_hash() -> str:
    """sha256 over the robot/scene XML, the protocol constants and the MuJoCo version."""
    h = hashlib.sha256()
    folder = Path(AMOS2_SCENE).parent
    for name in ("amos2.xml", "scene.xml"):
        h.update((folder / name).read_bytes())
    consts = dict(
        dt=DT,
        ci=CONTROL_INTERVAL,
        n=N_SAMPLES,
        speed=MAX_JOINT_SPEED,
        cell=FIELD_CELL,
        levels=FIELD_LEVELS,
        fractions=FIELD_FRACTIONS,
        bricks=(BRICK_WIDTH, BRICK_DEPTH),
        nf=N_FIELDS,
        fs=FIELD_SEED,
        start=(START_HALF_WIDTH, DROP_HEIGHT),
        v=MAPPING_VERSION,
        physics={
            k: getattr(physics, k)
            for k in physics.__all__
            if k.isupper() and isinstance(getattr(physics, k), int | float)
        },  # fmt: skip
        substances={k: v.__dict__ for k, v in physics.PARTS.items()},
        plane=physics.GROUND_PLANE.__dict__,
        cpg=TABLE_4_2.__dict__,
        mujoco=mujoco.__version__,
    )
    h.update(json.dumps(consts, sort_keys=True).encode())
    return h.hexdigest()[:16]
