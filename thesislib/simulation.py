"""AMOS II walking a CPG tripod gait on the 14 terrains in MuJoCo: sensor data (chapter 4.2-4.4).

This replaces the thesis's lpzrobots/ODE simulation. One *run* is 10 s of walking from a random
start position and heading (seeded), sampled at 10 Hz: 100 x 24 values, the sensors of Table 4.1
(:data:`SENSOR_NAMES`), plus extra channels (actuator forces, body IMU, trunk pose).

Public API
----------
``simulate(terrain, n_runs, terrain_noise=0.0, seed=0, *, options=RunOptions(), n_threads=None)``
    Runs for one terrain; returns a :class:`SimResult` (``values`` (n_kept, 100, 24),
    ``sensor_names``, ``dropped``, ``extras``, ``features``, ``run_index``, ``run_seed``,
    ``reasons``). Same arguments -> identical bytes, whatever ``n_threads``.
``generate_sweep(scale=None, *, seed=SWEEP_SEED, n_threads=None, overwrite=False, progress=True)``
    Builds (or resumes) the whole sweep, 14 terrains x 6 noise levels (Table 4.5) x
    ``scale.runs_per_terrain`` runs, under ``data/sim/<scale>/``: one chunk per (terrain, noise level),
    ``<chunk>.npz`` (arrays) + ``<chunk>.json`` (metadata: per-run terrain parameters, seeds,
    drop reasons, model hash, package versions, the npz's sha256), each written atomically, plus
    ``manifest.json``. Finished chunks are never redone or overwritten (unless ``overwrite``).
    Returns the sweep folder.
``load_sweep(scale=None, *, generate=True, extras=False) -> Sweep``
    The stored sweep (generated first if missing and ``generate``), fields:
    ``values`` float32 (n, 100, 24) in Table 4.1 order; ``terrain`` int (n,) index into
    ``TERRAIN_NAMES``; ``terrain_noise`` float (n,) terrain-noise level std_p; ``run`` int (n,) run index
    within its (terrain, noise) chunk; ``run_seed`` uint64 (n,) the seed that reproduces the run;
    ``features`` float (n, 5) the noised raw terrain features of each run (Eq 4.3-4.5, columns
    ``FEATURE_NAMES``); ``extras`` dict name -> float32 (n, 100, k) (only with ``extras=True``);
    ``dropped`` int (total failed runs) and ``drop_table`` (per chunk and reason). Methods
    ``Sweep.select(terrain=None, noise=None)`` (a sub-sweep) and ``Sweep.sensor(name)``
    ((n, 100) values of one sensor).
``SENSOR_NAMES`` (24 names, Table 4.1 order), ``SENSOR_RANGES`` (24 (min, max) pairs for the
normalisation of Eq 4.6: joint angles in radians, their joint limits; foot contacts (0, 1)),
``EXTRA_NAMES``, ``SWEEP_SEED``, ``terrain_physics`` (the mapping below), ``load_model``.

Command line: ``python -m thesislib.simulation [--scale quick|full] [--threads N] [--overwrite]``
(defaults to ``$SCALE``), also ``make data``.

Physics and protocol
--------------------
- Model: ``thesislib/robots/amos2/scene.xml`` (AMOS II, lpzrobots default configuration; numbers
  and sources in the robot's README). Time step 0.01 s with the ``implicitfast`` integrator
  (the thesis's simstepsize; measured stable, see README), 1000 steps per run.
- Gait: the 2-neuron CPG of Table 4.2 (:mod:`thesislib.cpg`) updated at the 10 Hz control rate
  (controlinterval 10), held between updates; targets move towards the command at most at the
  servo's speed limit 1.961*pi rad/s (lpzrobots), so controls are computed ahead (open loop).
- Sensors are sampled at the end of each control interval (steps 10, 20, ..., 1000). Foot contact
  = normal force on the foot / (m g) clipped to [0, 1] (1: the robot's full weight on that foot).
- :class:`RunOptions` adds (all off by default, the thesis protocol): a random CPG start phase,
  Gaussian control noise and sensor noise.

Terrain mapping (five features of Table 4.3, raw units, onto the floor geom, which has
``priority=1`` so its values are used exactly in every contact):

=============  ==================================  =====================================================
feature        MuJoCo parameter                    reasoning
=============  ==================================  =====================================================
roughness r    friction mu = (0.1 + 0.11 r) /      lpzrobots multiplies roughnesses into Coulomb mu;
(0..10)        (1 + s / 10)                        mu 0.1 (smooth) .. 1.2 (rough, concrete).
slipperiness   divides mu (above)                  MuJoCo has no ODE force-dependent slip: a slippy
s (0..100)                                         terrain is one with low friction (ice: mu 0.009).
hardness h     solref time constant                stiffness ~ 1/tau^2: hard 0.02 s (= 2 dt, MuJoCo's
(0..100)       tau = 0.02 + 0.015 (1 - h/100)      floor) .. soft 0.035 s (softer: foam runs sank/flipped).
elasticity e   solref damping ratio                elastic = under-damped contact; tau is divided by
(0..2)         zeta = 1 - 0.1 e; tau -> tau/zeta   zeta so that damping changes, not stiffness
                                                   (zeta < 0.8 made soft bumpy foam flip or sink).
height H       heightfield peak-to-peak            bumps at footstep scale (5 cm cells, ~5 cm
(0..0.1)       amplitude 1.0 H (rock: 10 cm)       correlation); 2.7-5x more run-to-run spread on rock.
=============  ==================================  =====================================================

Values outside the table's ranges (terrain noise has no upper clip, Eq 4.5) are clipped to the
physically valid range of each parameter (h to [0, 100], e to [0, 2], amplitude to
:data:`MAX_AMPLITUDE` = 0.16 m, the heightfield's compiled elevation).

Heightfield: 4 m x 4 m, 81 x 81 points (5 cm cells); one of :data:`N_FIELDS` smooth random
fields (Gaussian filtered white noise, sigma one cell: correlation ~5 cm, fixed seeds), picked per run by the run's seed, with a
random start position (within 0.6 m of the centre) and heading, scaled by the run's amplitude.

Failed runs (dropped, counted per reason in :data:`DROP_REASONS`, never kept silently):
``nonfinite`` (NaN/Inf), ``unstable`` (MuJoCo's instability warning, which resets the state:
detected by the time column of the state), ``flipped`` (trunk tilted more than 60 degrees),
``few_valid`` (fewer than 95 valid samples: a sample is invalid when a foot has sunk more than its
radius below the heightfield surface or the trunk touches the ground).
"""

from __future__ import annotations

import argparse
import functools
import hashlib
import json
import os
import platform
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from ._io import atomic_write, atomic_write_text, sha256_file
from .config import DATA_DIR, Scale, get_scale
from .cpg import TABLE_4_2, CPGParams, cpg_outputs, cpg_period, motor_to_angle, tripod_commands
from .features import SENSOR_NAMES as _FEATURE_SENSOR_NAMES
from .robots import AMOS2_SCENE
from .terrains import (
    FEATURE_NAMES,
    TERRAIN_NAMES,
    TERRAIN_NOISE_LEVELS,
    check_terrain,
    terrain_index,
    terrain_noise,
)

__all__ = [
    "SENSOR_NAMES",
    "SENSOR_RANGES",
    "EXTRA_NAMES",
    "DROP_REASONS",
    "SWEEP_SEED",
    "RunOptions",
    "SimResult",
    "Sweep",
    "SimulationDataError",
    "load_model",
    "terrain_physics",
    "run_seeds",
    "simulate",
    "simulate_seeds",
    "simulate_run",
    "RunTrajectory",
    "generate_sweep",
    "load_sweep",
    "sweep_dir",
    "model_hash",
    "main",
]

# ---------------------------------------------------------------------------------------------
# Constants
# ---------------------------------------------------------------------------------------------

#: Table 4.1: the 24 sensors in the thesis's order (18 joint angles, 6 foot contacts); defined
#: once, in :mod:`thesislib.features`.
SENSOR_NAMES: tuple[str, ...] = _FEATURE_SENSOR_NAMES
_N_ANGLES = 18

#: Extra channels (name -> number of columns), recorded beside the 24 thesis sensors.
EXTRA_NAMES: dict[str, int] = {
    "actuator_force": 18,  # N m, actuator order (= joint-angle order of Table 4.1)
    "imu_accel": 3,  # m/s^2, trunk frame (includes gravity)
    "imu_gyro": 3,  # rad/s, trunk frame
    "trunk_pos": 3,  # m, world frame
    "trunk_zaxis": 3,  # trunk's up axis in the world frame (flip check)
}

#: Why runs fail (code = position + 1; 0 means kept).
DROP_REASONS: tuple[str, ...] = ("nonfinite", "unstable", "flipped", "few_valid")

SWEEP_SEED = 2016
"""Base seed of the stored sweep."""

DT = 0.01  # physics step (s), the thesis's simstepsize
CONTROL_INTERVAL = 10  # physics steps per control step (thesis: controlinterval 10 -> 10 Hz)
N_SAMPLES = 100  # 10 s at 10 Hz
N_STEPS = N_SAMPLES * CONTROL_INTERVAL
MIN_VALID = 95  # fewer valid samples -> run dropped (the thesis's clean_txt_data)
MAX_JOINT_SPEED = 1.961 * np.pi  # rad/s, lpzrobots AMOS II servo limit
FIELD_CELL = 0.05  # m, heightfield cell (must match scene.xml)
FIELD_SIGMA = 1.0  # cells, Gaussian smoothing of the random field (~5 cm correlation)
N_FIELDS = 32  # random base fields
FIELD_SEED = 4242
HEIGHT_GAIN = 1.0  # heightfield peak-to-peak amplitude (m) per unit of the height feature
MAX_AMPLITUDE = 0.16  # m, the heightfield's compiled elevation (upper clip; must match scene.xml)
START_RADIUS = 0.6  # m, random start position within this distance of the centre
STAND_HEIGHT = 0.13  # m, initial trunk height above the highest terrain point near the start
BATCH = 100  # runs per mujoco.rollout call
TAU_HARD = 0.02  # s, solref time constant of the hardest terrain (= 2 dt, MuJoCo's floor)
TAU_SOFT = 0.035  # s, of the softest terrain (0.05: foam runs flipped or sank)
ZETA_ELASTIC = 0.8  # solref damping ratio of the most elastic terrain (1: rigid)
MAPPING_VERSION = 1  # bump when the terrain mapping or protocol changes (part of the hash)
_STATE_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS


class SimulationDataError(RuntimeError):
    """A stored sweep chunk is corrupt, foreign or was made with another model/configuration."""


# ---------------------------------------------------------------------------------------------
# Model
# ---------------------------------------------------------------------------------------------


def load_model(path: str | Path = AMOS2_SCENE) -> mujoco.MjModel:
    """Compile an MJCF file; a clear ``ValueError`` naming the file if it fails."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"robot model not found: {path}")
    try:
        return mujoco.MjModel.from_xml_path(str(path))
    except ValueError as err:
        raise ValueError(f"failed to compile MuJoCo model {path}: {err}") from err


@functools.cache
def _base() -> _Base:
    return _Base(load_model(AMOS2_SCENE))


class _Base:
    """The compiled scene plus the indices the simulation needs (built once per process)."""

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        m = model
        self.floor = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "floor")
        self.hfield = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_HFIELD, "terrain")
        if self.floor < 0 or self.hfield < 0:
            raise ValueError("scene must have a geom 'floor' and a heightfield 'terrain'")
        self.nrow = int(m.hfield_nrow[self.hfield])
        self.ncol = int(m.hfield_ncol[self.hfield])
        self.half = np.array(m.hfield_size[self.hfield, :2])
        self.elevation = float(m.hfield_size[self.hfield, 2])
        self.mass = float(m.body_subtreemass[1])
        self.weight = self.mass * float(np.linalg.norm(m.opt.gravity))
        self.foot_radius = float(
            m.geom_size[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "foot_rf"), 0]
        )
        self.nstate = mujoco.mj_stateSize(m, _STATE_SPEC)
        adr = {}
        for i in range(m.nsensor):
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_SENSOR, i)
            adr[name] = (int(m.sensor_adr[i]), int(m.sensor_dim[i]))
        missing = [s for s in SENSOR_NAMES if s not in adr]
        if missing:
            raise ValueError(f"model lacks sensors {missing}")
        self.sensor_cols = np.array([adr[s][0] for s in SENSOR_NAMES])
        self.extra_cols = {}
        groups = {
            "actuator_force": [f"force_{m.actuator(i).name}" for i in range(m.nu)],
            "imu_accel": ["imu_accel"],
            "imu_gyro": ["imu_gyro"],
            "trunk_pos": ["trunk_pos"],
            "trunk_zaxis": ["trunk_zaxis"],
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
        self.fields = _random_fields(self.nrow, self.ncol)
        self.hash = model_hash()


_LEGS = ("rf", "rm", "rh", "lf", "lm", "lh")


def _random_fields(nrow: int, ncol: int) -> np.ndarray:
    """:data:`N_FIELDS` smooth random fields in [0, 1], shape (N_FIELDS, nrow, ncol), seeded."""
    rng = np.random.default_rng(FIELD_SEED)
    white = rng.standard_normal((N_FIELDS, nrow, ncol))
    ky = np.fft.fftfreq(nrow)[:, None]
    kx = np.fft.rfftfreq(ncol)[None, :]
    kernel = np.exp(-2.0 * (np.pi * FIELD_SIGMA) ** 2 * (kx**2 + ky**2))
    smooth = np.fft.irfft2(np.fft.rfft2(white) * kernel, s=(nrow, ncol))
    lo = smooth.min(axis=(1, 2), keepdims=True)
    hi = smooth.max(axis=(1, 2), keepdims=True)
    return ((smooth - lo) / (hi - lo)).astype(np.float32)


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
        sigma=FIELD_SIGMA,
        nf=N_FIELDS,
        fs=FIELD_SEED,
        gain=HEIGHT_GAIN,
        amax=MAX_AMPLITUDE,
        r=START_RADIUS,
        z=STAND_HEIGHT,
        v=MAPPING_VERSION,
        tau=(TAU_HARD, TAU_SOFT, ZETA_ELASTIC),
        cpg=TABLE_4_2.__dict__,
        mujoco=mujoco.__version__,
    )
    h.update(json.dumps(consts, sort_keys=True).encode())
    return h.hexdigest()[:16]


# ---------------------------------------------------------------------------------------------
# Terrain mapping
# ---------------------------------------------------------------------------------------------


def terrain_physics(features: np.ndarray) -> dict[str, np.ndarray]:
    """Map raw terrain features onto MuJoCo floor parameters (table in the module docstring).

    Parameters
    ----------
    features : ndarray, shape (5,) or (n, 5)
        Raw features in :data:`~thesislib.terrains.FEATURE_NAMES` order (Table 4.3 units).

    Returns
    -------
    dict
        ``friction`` (n,) sliding friction; ``timeconst`` (n,) and ``dampratio`` (n,) of the
        floor's ``solref``; ``amplitude`` (n,) heightfield peak-to-peak height in metres.
        (Scalars become shape (1,).)
    """
    f = np.atleast_2d(np.asarray(features, dtype=float))
    if f.shape[1] != 5 or not np.isfinite(f).all():
        raise ValueError(f"features must be finite with shape (n, 5), got shape {f.shape}")
    r, s, h, e, height = (np.clip(f[:, i], 0.0, None) for i in range(5))
    friction = (0.1 + 0.11 * r) / (1.0 + s / 10.0)
    tau = TAU_HARD + (TAU_SOFT - TAU_HARD) * (1.0 - np.clip(h, 0.0, 100.0) / 100.0)
    zeta = 1.0 - (1.0 - ZETA_ELASTIC) * np.clip(e, 0.0, 2.0) / 2.0
    amplitude = np.clip(HEIGHT_GAIN * height, 0.0, MAX_AMPLITUDE)
    return {
        "friction": friction,
        "timeconst": tau / zeta,
        "dampratio": zeta,
        "amplitude": amplitude,
    }


# ---------------------------------------------------------------------------------------------
# Runs
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RunOptions:
    """Options beyond the thesis protocol (all off by default).

    Attributes
    ----------
    random_phase : bool
        Start the CPG at a random phase (random number of warm-up updates within one period after
        the start-up transient) instead of Table 4.2's fixed initial state.
    control_noise : float
        Std of Gaussian noise added to every motor command (normalised units, Fig 4.7), >= 0.
    sensor_noise : float
        Std of Gaussian noise added to the 24 returned values, as a fraction of each sensor's
        range (:data:`SENSOR_RANGES`), >= 0.
    cpg : CPGParams
        CPG initial state and parameters (Table 4.2).
    """

    random_phase: bool = False
    control_noise: float = 0.0
    sensor_noise: float = 0.0
    cpg: CPGParams = TABLE_4_2

    def __post_init__(self):
        for name in ("control_noise", "sensor_noise"):
            v = getattr(self, name)
            if not np.isfinite(v) or v < 0:
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")


@dataclass(frozen=True)
class SimResult:
    """Runs of one terrain (kept runs only; failed ones are counted in ``dropped``).

    Attributes
    ----------
    terrain : str
    terrain_noise : float
    values : ndarray, shape (n_kept, 100, 24), float32
        Sensors in Table 4.1 order (:data:`SENSOR_NAMES`): joint angles (rad), foot contacts.
    sensor_names : tuple of str, length 24
    dropped : int
        Failed runs (not in ``values``).
    extras : dict of str -> ndarray, shape (n_kept, 100, k), float32
        Extra channels (:data:`EXTRA_NAMES`).
    features : ndarray, shape (n_kept, 5)
        Noised raw terrain features of each kept run.
    run_index : ndarray, shape (n_kept,), int
        Index of each kept run among the ``n_runs`` requested.
    run_seed : ndarray, shape (n_kept,), uint64
        Seed of each kept run.
    reasons : ndarray, shape (n_runs,), int8
        0 for kept runs, else 1 + index into :data:`DROP_REASONS`.
    """

    terrain: str
    terrain_noise: float
    values: np.ndarray
    sensor_names: tuple[str, ...]
    dropped: int
    extras: dict = field(repr=False)
    features: np.ndarray = field(repr=False)
    run_index: np.ndarray = field(repr=False)
    run_seed: np.ndarray = field(repr=False)
    reasons: np.ndarray = field(repr=False)

    def sensor(self, name: str) -> np.ndarray:
        """Values of one sensor, shape (n_kept, 100)."""
        return self.values[:, :, _sensor_index(name)]


def _sensor_index(name: str) -> int:
    if name not in SENSOR_NAMES:
        raise ValueError(f"unknown sensor {name!r}; known sensors: {', '.join(SENSOR_NAMES)}")
    return SENSOR_NAMES.index(name)


def _noise_code(std_p: float) -> int:
    return int(round(float(std_p) * 1_000_000))


def run_seeds(terrain: str, terrain_noise: float, n_runs: int, seed: int = 0) -> np.ndarray:
    """The per-run seeds of :func:`simulate`: one uint64 per run from
    ``SeedSequence([seed, terrain index, round(terrain_noise * 1e6), run])``, shape (n_runs,)."""
    ti = terrain_index(terrain)
    code = _noise_code(terrain_noise)
    return np.array(
        [
            np.random.SeedSequence([int(seed), ti, code, r]).generate_state(1, np.uint64)[0]
            for r in range(int(n_runs))
        ],
        dtype=np.uint64,
    )


def _check_noise(terrain_noise: float) -> float:
    v = float(terrain_noise)
    if not np.isfinite(v) or v < 0:
        raise ValueError(f"terrain_noise must be a finite number >= 0, got {terrain_noise!r}")
    return v


def simulate(
    terrain: str,
    n_runs: int,
    terrain_noise: float = 0.0,
    seed: int = 0,
    *,
    options: RunOptions | None = None,
    n_threads: int | None = None,
    progress: bool = False,
) -> SimResult:
    """Simulate ``n_runs`` runs of AMOS II walking on ``terrain``.

    Parameters
    ----------
    terrain : str
        A name from :data:`~thesislib.terrains.TERRAIN_NAMES`.
    n_runs : int
        Number of runs (>= 1).
    terrain_noise : float
        ``std_p`` of the terrain noise (Eq 4.3-4.5), e.g. one of ``TERRAIN_NOISE_LEVELS``.
    seed : int
        Base seed; run ``r`` is seeded by :func:`run_seeds`.
    options : RunOptions, optional
        Random CPG phase, control and sensor noise (default: the thesis protocol).
    n_threads : int, optional
        Threads of ``mujoco.rollout`` (default ``$THESIS_SIM_THREADS`` or the CPU count). The
        result does not depend on it.
    progress : bool
        Show a tqdm progress bar.

    Returns
    -------
    SimResult
    """
    check_terrain(terrain)
    std = _check_noise(terrain_noise)
    if int(n_runs) != n_runs or n_runs < 1:
        raise ValueError(f"n_runs must be a positive integer, got {n_runs!r}")
    seeds = run_seeds(terrain, std, int(n_runs), seed)
    return simulate_seeds(
        terrain, seeds, std, options=options, n_threads=n_threads, progress=progress
    )


def simulate_seeds(
    terrain: str,
    seeds: np.ndarray,
    terrain_noise: float = 0.0,
    *,
    options: RunOptions | None = None,
    n_threads: int | None = None,
    progress: bool = False,
    features: np.ndarray | None = None,
    _runner: _Runner | None = None,
    _bar=None,
) -> SimResult:
    """Like :func:`simulate`, for explicit per-run seeds (shape (n,), uint64).

    ``features`` (shape (n, 5), raw) overrides the terrain's noised features (used to study one
    feature at a time); the seeds still fix start pose, field and options' noise.
    """
    check_terrain(terrain)
    std = _check_noise(terrain_noise)
    options = options or RunOptions()
    seeds = np.asarray(seeds, dtype=np.uint64).reshape(-1)
    n = len(seeds)
    base = _base()
    draws = [_draw(terrain, std, int(s), options, base) for s in seeds]
    feats = np.stack([d["features"] for d in draws])
    if features is not None:
        features = np.asarray(features, dtype=float)
        if features.shape != (n, 5):
            raise ValueError(f"features must have shape ({n}, 5), got {features.shape}")
        feats = features.copy()
    phys = terrain_physics(feats)
    values = np.empty((n, N_SAMPLES, len(SENSOR_NAMES)), np.float32)
    extras = {k: np.empty((n, N_SAMPLES, c), np.float32) for k, c in EXTRA_NAMES.items()}
    reasons = np.zeros(n, np.int8)
    own = _runner is None
    runner = _Runner(base, min(BATCH, n), _n_threads(n_threads)) if own else _runner
    bar = None
    if progress and _bar is None:
        from tqdm.auto import tqdm

        bar = tqdm(total=n, desc=f"simulate {terrain} noise {std}", unit="run")
    elif _bar is not None:
        bar = _bar
    try:
        for start in range(0, n, BATCH):
            sl = slice(start, min(start + BATCH, n))
            v, ex, rs = runner.run(draws[sl], {k: a[sl] for k, a in phys.items()}, options)
            values[sl], reasons[sl] = v, rs
            for k in extras:
                extras[k][sl] = ex[k]
            if bar is not None:
                bar.update(sl.stop - sl.start)
    finally:
        if own:
            runner.close()
        if bar is not None and _bar is None:
            bar.close()
    if options.sensor_noise > 0:
        for i, s in enumerate(seeds):
            rng = np.random.default_rng([int(s), 1])
            values[i] = _add_sensor_noise(values[i], options.sensor_noise, rng)
    keep = reasons == 0
    return SimResult(
        terrain=terrain,
        terrain_noise=std,
        values=values[keep],
        sensor_names=SENSOR_NAMES,
        dropped=int((~keep).sum()),
        extras={k: a[keep] for k, a in extras.items()},
        features=feats[keep],
        run_index=np.flatnonzero(keep),
        run_seed=seeds[keep],
        reasons=reasons,
    )


@dataclass(frozen=True)
class RunTrajectory:
    """One run with everything needed to replay it (:func:`simulate_run`).

    Attributes
    ----------
    result : SimResult
        The run as :func:`simulate` returns it (``values`` empty if the run failed).
    model : mujoco.MjModel
        The run's own model (its floor parameters and heightfield).
    qpos : ndarray, shape (N_STEPS, nq)
        Generalised positions after every physics step.
    time : ndarray, shape (N_STEPS,)
        Simulation time after every physics step (s).
    sample_steps : ndarray, shape (N_SAMPLES,)
        The physics steps sampled at 10 Hz (rows of ``qpos`` behind ``result.values``).
    cpg : ndarray, shape (N_SAMPLES, 2)
        CPG outputs ``(o1, o2)`` per control step (Eq 4.1-4.2).
    """

    result: SimResult
    model: mujoco.MjModel
    qpos: np.ndarray
    time: np.ndarray
    sample_steps: np.ndarray
    cpg: np.ndarray


def simulate_run(
    terrain: str, terrain_noise: float = 0.0, seed: int = 0, run: int = 0
) -> RunTrajectory:
    """Run ``run`` of ``simulate(terrain, run + 1, terrain_noise, seed)``, with its trajectory.

    The same seeds, models and controls as :func:`simulate` (one thread, which gives the same
    bytes), plus the state after every physics step, for recordings and animations.
    """
    check_terrain(terrain)
    std = _check_noise(terrain_noise)
    options = RunOptions()
    seed_r = run_seeds(terrain, std, run + 1, seed)[run]
    base = _base()
    draw = _draw(terrain, std, int(seed_r), options, base)
    phys = {k: v for k, v in terrain_physics(draw["features"][None]).items()}
    runner = _Runner(base, 1, 1)
    try:
        values, extras, reasons = runner.run([draw], phys, options)
        state = runner.state[0].copy()
    finally:
        runner.close()
    model = runner.models[0]
    nq = model.nq
    # mjSTATE_FULLPHYSICS = time, qpos, qvel, act, ... (MuJoCo's state layout)
    keep = reasons == 0
    result = SimResult(
        terrain=terrain,
        terrain_noise=std,
        values=values[keep],
        sensor_names=SENSOR_NAMES,
        dropped=int((~keep).sum()),
        extras={k: a[keep] for k, a in extras.items()},
        features=draw["features"][None][keep],
        run_index=np.flatnonzero(keep) + run,
        run_seed=np.array([seed_r], dtype=np.uint64)[keep],
        reasons=reasons,
    )
    return RunTrajectory(
        result=result,
        model=model,
        qpos=state[:, 1 : 1 + nq],
        time=state[:, 0],
        sample_steps=np.arange(CONTROL_INTERVAL - 1, N_STEPS, CONTROL_INTERVAL),
        cpg=cpg_outputs(N_SAMPLES, options.cpg, warmup=draw["warmup"]),
    )


def _add_sensor_noise(v: np.ndarray, std: float, rng: np.random.Generator) -> np.ndarray:
    lo, hi = SENSOR_RANGES[:, 0], SENSOR_RANGES[:, 1]
    noisy = v + rng.standard_normal(v.shape) * std * (hi - lo)
    noisy[:, _N_ANGLES:] = np.clip(noisy[:, _N_ANGLES:], 0.0, 1.0)
    return noisy.astype(np.float32)


def _n_threads(n_threads: int | None) -> int:
    if n_threads is None:
        n_threads = int(os.environ.get("THESIS_SIM_THREADS", 0)) or (os.cpu_count() or 1)
    if int(n_threads) != n_threads or n_threads < 1:
        raise ValueError(f"n_threads must be a positive integer, got {n_threads!r}")
    return int(n_threads)


def _draw(terrain: str, std: float, seed: int, options: RunOptions, base: _Base) -> dict:
    """Every random quantity of one run, drawn in a fixed order from its seed."""
    rng = np.random.default_rng(seed)
    out = {"features": terrain_noise(terrain, std, seed=rng)}
    out["field"] = int(rng.integers(N_FIELDS))
    rad = START_RADIUS * np.sqrt(rng.random())
    ang = 2 * np.pi * rng.random()
    out["xy"] = np.array([rad * np.cos(ang), rad * np.sin(ang)])
    out["heading"] = 2 * np.pi * rng.random()
    phase_rng, ctrl_rng = rng.spawn(2)
    out["warmup"] = 0
    if options.random_phase:
        period = _period(options.cpg)
        out["warmup"] = 30 + int(phase_rng.integers(int(np.ceil(period))))
    out["ctrl_noise"] = (
        ctrl_rng.standard_normal((N_SAMPLES, 18)) * options.control_noise
        if options.control_noise > 0
        else None
    )
    return out


@functools.cache
def _period(cpg: CPGParams) -> float:
    return cpg_period(cpg)


@functools.cache
def _commands(cpg: CPGParams, warmup: int) -> np.ndarray:
    return tripod_commands(cpg_outputs(N_SAMPLES, cpg, warmup=warmup), cpg)


def _targets(commands: np.ndarray, base: _Base) -> np.ndarray:
    """Per-physics-step joint targets from 10 Hz commands: held, rate limited to the servo speed.

    Parameters
    ----------
    commands : ndarray, shape (b, N_SAMPLES, 18)

    Returns
    -------
    ndarray, shape (b, N_STEPS, 18), radians
    """
    goal = motor_to_angle(commands, base.ctrl_low, base.ctrl_high)
    b = goal.shape[0]
    out = np.empty((b, N_STEPS, goal.shape[2]))
    cur = np.broadcast_to(base.home_ctrl, goal[:, 0].shape).copy()
    dmax = MAX_JOINT_SPEED * DT
    for k in range(N_SAMPLES):
        g = goal[:, k]
        for j in range(CONTROL_INTERVAL):
            cur += np.clip(g - cur, -dmax, dmax)
            out[:, k * CONTROL_INTERVAL + j] = cur
    return out


class _Runner:
    """A pool of models, datas and output buffers reused across rollout batches."""

    def __init__(self, base: _Base, batch: int, nthread: int):
        self.base = base
        self.models = [_copy_model(base.model) for _ in range(batch)]
        self.datas = [mujoco.MjData(base.model) for _ in range(nthread)]
        self.state = np.empty((batch, N_STEPS, base.nstate))
        self.sens = np.empty((batch, N_STEPS, base.model.nsensordata))
        self.tmp = mujoco.MjData(base.model)
        self.pool = mj_rollout.Rollout(nthread=nthread) if nthread > 1 else None

    def close(self):
        if self.pool is not None:
            self.pool.close()
            self.pool = None

    def run(self, draws: list[dict], phys: dict, options: RunOptions):
        base = self.base
        b = len(draws)
        if b > len(self.models):
            raise ValueError(f"batch of {b} runs exceeds the runner's {len(self.models)} models")
        models = self.models[:b]
        init = np.empty((b, base.nstate))
        for i, (m, d) in enumerate(zip(models, draws, strict=True)):
            m.geom_friction[base.floor, 0] = phys["friction"][i]
            m.geom_solref[base.floor] = (phys["timeconst"][i], phys["dampratio"][i])
            amp = float(phys["amplitude"][i])
            scale = amp / base.elevation
            m.hfield_data[:] = base.fields[d["field"]].reshape(-1) * scale
            init[i] = self._initial_state(d, base.fields[d["field"]], amp)
        # controls: shared when every run has the thesis's fixed start and no noise
        same = all(d["warmup"] == draws[0]["warmup"] and d["ctrl_noise"] is None for d in draws)
        if same:
            cmd = _commands(options.cpg, draws[0]["warmup"])[None]
        else:
            cmd = np.stack(
                [
                    _commands(options.cpg, d["warmup"])
                    + (0.0 if d["ctrl_noise"] is None else d["ctrl_noise"])
                    for d in draws
                ]
            )
        ctrl = _targets(cmd, base)
        state, sens = self.state[:b], self.sens[:b]
        if self.pool is not None:
            self.pool.rollout(
                models, self.datas, init, ctrl, state=state, sensordata=sens, nstep=N_STEPS
            )
        else:
            mj_rollout.rollout(
                models, self.datas, init, ctrl, state=state, sensordata=sens, nstep=N_STEPS
            )
        return self._postprocess(draws, phys, state, sens)

    def _initial_state(self, draw: dict, field01: np.ndarray, amp: float) -> np.ndarray:
        base, d = self.base, self.tmp
        mujoco.mj_resetData(base.model, d)
        q = base.home_qpos.copy()
        x, y = draw["xy"]
        r0, r1, c0, c1 = _cells_near(base, x, y, 0.3)
        ground = float(field01[r0:r1, c0:c1].max()) * amp
        q[0:3] = (x, y, ground + STAND_HEIGHT)
        h = draw["heading"]
        q[3:7] = (np.cos(h / 2), 0.0, 0.0, np.sin(h / 2))
        d.qpos[:] = q
        out = np.empty(base.nstate)
        mujoco.mj_getState(base.model, d, out, _STATE_SPEC)
        return out

    def _postprocess(self, draws, phys, state, sens):
        base = self.base
        b = len(draws)
        samples = np.arange(CONTROL_INTERVAL - 1, N_STEPS, CONTROL_INTERVAL)
        reasons = np.zeros(b, np.int8)
        finite = np.isfinite(state).all(axis=(1, 2)) & np.isfinite(sens).all(axis=(1, 2))
        reasons[~finite] = 1
        # MuJoCo's instability warning resets mjData: time no longer advances by dt per step
        expected = DT * np.arange(1, N_STEPS + 1)
        unstable = np.abs(state[:, :, 0] - expected).max(axis=1) > 1e-6
        reasons[(reasons == 0) & unstable] = 2
        zaxis = sens[:, :, base.extra_cols["trunk_zaxis"]]
        flipped = np.nanmin(zaxis[:, :, 2], axis=1) < 0.5
        reasons[(reasons == 0) & flipped] = 3
        # per-step validity: feet sunk below the surface by more than their radius, trunk down
        feet = sens[:, :, base.foot_cols]  # (b, steps, 6, 3)
        trunk = sens[:, :, base.extra_cols["trunk_pos"]]
        amp = phys["amplitude"]
        bad = np.zeros((b, N_STEPS), bool)
        for i, d in enumerate(draws):
            f01 = base.fields[d["field"]]
            ground_feet = _ground_min(base, f01, feet[i, :, :, 0], feet[i, :, :, 1]) * amp[i]
            sunk = (feet[i, :, :, 2] < ground_feet - base.foot_radius).any(axis=1)
            ground_trunk = _ground_min(base, f01, trunk[i, :, 0], trunk[i, :, 1]) * amp[i]
            low = trunk[i, :, 2] - ground_trunk < 0.045
            bad[i] = sunk | low
        bad_samples = bad.reshape(b, N_SAMPLES, CONTROL_INTERVAL).any(axis=2)
        few = (N_SAMPLES - bad_samples.sum(axis=1)) < MIN_VALID
        reasons[(reasons == 0) & few] = 4
        s = sens[:, samples]
        values = s[:, :, base.sensor_cols].astype(np.float32)
        values[:, :, _N_ANGLES:] = np.clip(values[:, :, _N_ANGLES:] / base.weight, 0.0, 1.0)
        extras = {k: s[:, :, c].astype(np.float32) for k, c in base.extra_cols.items()}
        return values, extras, reasons


def _copy_model(model: mujoco.MjModel) -> mujoco.MjModel:
    import copy

    return copy.copy(model)


def _cells_near(base: _Base, x: float, y: float, r: float):
    c0 = int(
        np.clip((x - r + base.half[0]) / (2 * base.half[0]) * (base.ncol - 1), 0, base.ncol - 1)
    )
    c1 = int(
        np.clip((x + r + base.half[0]) / (2 * base.half[0]) * (base.ncol - 1), 0, base.ncol - 1)
    )
    r0 = int(
        np.clip((y - r + base.half[1]) / (2 * base.half[1]) * (base.nrow - 1), 0, base.nrow - 1)
    )
    r1 = int(
        np.clip((y + r + base.half[1]) / (2 * base.half[1]) * (base.nrow - 1), 0, base.nrow - 1)
    )
    return r0, r1 + 1, c0, c1 + 1


def _ground_min(base: _Base, f01: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Lowest of the 4 heightfield vertices around (x, y), normalised [0, 1] (conservative)."""
    cx = (x + base.half[0]) / (2 * base.half[0]) * (base.ncol - 1)
    cy = (y + base.half[1]) / (2 * base.half[1]) * (base.nrow - 1)
    c0 = np.clip(np.floor(cx).astype(int), 0, base.ncol - 2)
    r0 = np.clip(np.floor(cy).astype(int), 0, base.nrow - 2)
    v = np.minimum(
        np.minimum(f01[r0, c0], f01[r0, c0 + 1]), np.minimum(f01[r0 + 1, c0], f01[r0 + 1, c0 + 1])
    )
    outside = (cx < 0) | (cx > base.ncol - 1) | (cy < 0) | (cy > base.nrow - 1)
    return np.where(outside, -np.inf, v)


def _sensor_ranges() -> np.ndarray:
    m = load_model(AMOS2_SCENE)
    rng = []
    for name in SENSOR_NAMES[:_N_ANGLES]:
        sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, name)
        jid = m.sensor_objid[sid]
        rng.append(tuple(float(v) for v in m.jnt_range[jid]))
    rng += [(0.0, 1.0)] * (len(SENSOR_NAMES) - _N_ANGLES)
    out = np.array(rng)
    out.setflags(write=False)
    return out


#: Per-sensor (min, max) for Eq 4.6, shape (24, 2): joint limits in radians for the 18 angles
#: (TC +-70 deg front/hind, +-60 deg middle; CTr +-75 deg; FTi 20..130 deg), (0, 1) for contacts.
SENSOR_RANGES: np.ndarray = _sensor_ranges()


# ---------------------------------------------------------------------------------------------
# Sweep: generation, storage, loading
# ---------------------------------------------------------------------------------------------

_CHUNK_FORMAT = "thesislib.simulation.chunk/1"
_MANIFEST_FORMAT = "thesislib.simulation.sweep/1"
_CHUNK_KEYS = ("values", "reasons", "features", "run_seed") + tuple(
    f"extra_{k}" for k in EXTRA_NAMES
)


def _resolve_scale(scale: Scale | str | None) -> Scale:
    if isinstance(scale, Scale):
        return scale
    return get_scale(scale)


def sweep_dir(scale: Scale | str | None = None) -> Path:
    """Folder of the stored sweep of ``scale``: ``DATA_DIR / "sim" / scale.name``."""
    return DATA_DIR / "sim" / _resolve_scale(scale).name


def _chunk_name(terrain: str, std: float) -> str:
    return f"{terrain_index(terrain):02d}_{terrain}_noise{std:.2f}"


def _versions() -> dict[str, str]:
    return {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "mujoco": mujoco.__version__,
    }


def _write_json(path: Path, obj: dict) -> None:
    atomic_write_text(path, json.dumps(obj, indent=1))


def _read_chunk_meta(path: Path) -> dict:
    try:
        meta = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise SimulationDataError(f"corrupt sweep chunk metadata {path}: {err}") from err
    if not isinstance(meta, dict) or meta.get("format") != _CHUNK_FORMAT:
        raise SimulationDataError(
            f"{path} is not a thesislib simulation chunk (format {_CHUNK_FORMAT!r} expected)"
        )
    return meta


def _check_chunk_meta(path: Path, meta: dict, terrain: str, std: float, n_runs: int, seed: int):
    want = {
        "terrain": terrain,
        "noise": std,
        "n_runs": n_runs,
        "seed": seed,
        "model_hash": _base().hash,
    }
    bad = {k: (meta.get(k), v) for k, v in want.items() if meta.get(k) != v}
    if bad:
        detail = ", ".join(f"{k}: stored {a!r} != expected {b!r}" for k, (a, b) in bad.items())
        raise SimulationDataError(
            f"sweep chunk {path} was made with another configuration ({detail}); remove "
            f"{path.parent} or pass overwrite=True (--overwrite) to regenerate it"
        )


def _simulate_chunk(terrain, std, n_runs, seed, runner, bar) -> tuple[dict, dict]:
    seeds = run_seeds(terrain, std, n_runs, seed)
    t0 = time.perf_counter()
    res = simulate_seeds(terrain, seeds, std, _runner=runner, _bar=bar)
    seconds = time.perf_counter() - t0
    # all runs' features (kept or not) for the metadata
    base = _base()
    feats = np.stack([_draw(terrain, std, int(s), RunOptions(), base)["features"] for s in seeds])
    arrays = {
        "values": res.values,
        "reasons": res.reasons,
        "features": feats,
        "run_seed": seeds,
    }
    for k, a in res.extras.items():
        arrays[f"extra_{k}"] = a
    counts = {r: int((res.reasons == i + 1).sum()) for i, r in enumerate(DROP_REASONS)}
    meta = {
        "format": _CHUNK_FORMAT,
        "terrain": terrain,
        "terrain_index": terrain_index(terrain),
        "noise": std,
        "n_runs": n_runs,
        "n_kept": int(len(res.values)),
        "dropped": int(res.dropped),
        "drop_reasons": counts,
        "seed": seed,
        "model_hash": base.hash,
        "versions": _versions(),
        "seconds": round(seconds, 3),
        "sensor_names": list(SENSOR_NAMES),
        "feature_names": list(FEATURE_NAMES),
        "runs": [
            {
                "run": r,
                "seed": int(seeds[r]),
                "features": [float(v) for v in feats[r]],
                "status": "kept" if res.reasons[r] == 0 else DROP_REASONS[res.reasons[r] - 1],
            }
            for r in range(n_runs)
        ],
    }
    return arrays, meta


def generate_sweep(
    scale: Scale | str | None = None,
    *,
    seed: int = SWEEP_SEED,
    n_threads: int | None = None,
    overwrite: bool = False,
    progress: bool = True,
    terrains: tuple[str, ...] | None = None,
    noise_levels: tuple[float, ...] | None = None,
) -> Path:
    """Generate (or resume) the sweep of ``scale`` under ``data/sim/<scale>/``.

    One chunk per (terrain, noise level), ``scale.runs_per_terrain`` runs each, seeded as
    ``simulate(terrain, scale.runs_per_terrain, level, seed=seed)``. Finished chunks (valid metadata with
    the same model hash, seed and run count) are skipped; each new chunk is written atomically
    (npz, then json). A chunk made with another configuration or a corrupt one raises
    :class:`SimulationDataError` naming the file and is left untouched (unless ``overwrite``).

    Parameters
    ----------
    scale : Scale or str, optional
        Defaults to :func:`~thesislib.config.get_scale` (``$SCALE``).
    seed : int
        Base seed (default :data:`SWEEP_SEED`).
    n_threads : int, optional
        Rollout threads (results do not depend on it).
    overwrite : bool
        Regenerate chunks whose metadata does not match instead of raising.
    progress : bool
        tqdm progress bar over runs.
    terrains, noise_levels : tuple, optional
        Subsets (default: all 14 terrains, the 6 levels of Table 4.5).

    Returns
    -------
    Path
        The sweep folder (with ``manifest.json``).
    """
    sc = _resolve_scale(scale)
    n_runs = int(sc.runs_per_terrain)
    terrains = tuple(check_terrain(t) for t in (terrains or TERRAIN_NAMES))
    levels = tuple(_check_level(v) for v in (noise_levels or TERRAIN_NOISE_LEVELS))
    folder = sweep_dir(sc)
    folder.mkdir(parents=True, exist_ok=True)
    todo = []
    for t in terrains:
        for std in levels:
            name = _chunk_name(t, std)
            js = folder / f"{name}.json"
            if js.exists():
                try:
                    meta = _read_chunk_meta(js)
                    _check_chunk_meta(js, meta, t, std, n_runs, seed)
                    npz = folder / f"{name}.npz"
                    if not npz.exists() or sha256_file(npz) != meta.get("npz_sha256"):
                        raise SimulationDataError(
                            f"sweep chunk {npz} is missing or does not match its metadata {js}"
                        )
                    continue
                except SimulationDataError:
                    if not overwrite:
                        raise
            todo.append((t, std, name))
    t_start = time.perf_counter()
    bar = None
    if progress and todo:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(todo) * n_runs, desc=f"sweep {sc.name}", unit="run")
    runner = _Runner(_base(), min(BATCH, n_runs), _n_threads(n_threads)) if todo else None
    try:
        for t, std, name in todo:
            arrays, meta = _simulate_chunk(t, std, n_runs, seed, runner, bar)
            npz = folder / f"{name}.npz"
            atomic_write(npz, lambda fh, a=arrays: np.savez(fh, **a))
            meta["npz_sha256"] = sha256_file(npz)
            _write_json(folder / f"{name}.json", meta)
    finally:
        if runner is not None:
            runner.close()
        if bar is not None:
            bar.close()
    seconds = time.perf_counter() - t_start
    manifest = {
        "format": _MANIFEST_FORMAT,
        "scale": sc.name,
        "runs_per_chunk": n_runs,
        "seed": seed,
        "model_hash": _base().hash,
        "versions": _versions(),
        "terrains": list(terrains),
        "noise_levels": list(levels),
        "chunks": [_chunk_name(t, v) for t in terrains for v in levels],
        "last_generation": {"chunks": len(todo), "runs": len(todo) * n_runs, "seconds": seconds},
    }
    if not todo and (folder / "manifest.json").exists():
        return folder
    _write_json(folder / "manifest.json", manifest)
    return folder


def _check_level(v: float) -> float:
    v = float(v)
    if not any(np.isclose(v, lv) for lv in TERRAIN_NOISE_LEVELS):
        raise ValueError(
            f"unknown terrain-noise level {v!r}; the sweep's levels are {TERRAIN_NOISE_LEVELS}"
        )
    return float(min(TERRAIN_NOISE_LEVELS, key=lambda lv: abs(lv - v)))


@dataclass(frozen=True)
class Sweep:
    """A loaded sweep (kept runs of every chunk, concatenated in chunk order).

    Attributes
    ----------
    values : ndarray, shape (n, 100, 24), float32
        Sensors in Table 4.1 order.
    terrain : ndarray, shape (n,), int
        Index into ``TERRAIN_NAMES``.
    terrain_noise : ndarray, shape (n,), float
        Terrain-noise level ``std_p``.
    run : ndarray, shape (n,), int
        Run index within its chunk.
    run_seed : ndarray, shape (n,), uint64
    features : ndarray, shape (n, 5)
        Noised raw terrain features per run.
    extras : dict of str -> ndarray (n, 100, k), float32
        Empty unless loaded with ``extras=True``.
    drop_table : tuple of dict
        Per chunk: terrain, noise, n_runs, dropped and drop reasons.
    scale : str
    sensor_names : tuple of str
    """

    values: np.ndarray
    terrain: np.ndarray
    terrain_noise: np.ndarray
    run: np.ndarray
    run_seed: np.ndarray
    features: np.ndarray
    extras: dict = field(repr=False)
    drop_table: tuple = field(repr=False)
    scale: str = "quick"
    sensor_names: tuple[str, ...] = SENSOR_NAMES

    @property
    def dropped(self) -> int:
        """Failed runs over the whole sweep."""
        return int(sum(c["dropped"] for c in self.drop_table))

    def __len__(self) -> int:
        return len(self.values)

    def select(self, terrain: str | None = None, noise: float | None = None) -> Sweep:
        """Runs of one terrain and/or one noise level (unknown ones raise ``ValueError``)."""
        mask = np.ones(len(self), bool)
        if terrain is not None:
            mask &= self.terrain == terrain_index(terrain)
        if noise is not None:
            mask &= np.isclose(self.terrain_noise, _check_level(noise))
        return Sweep(
            values=self.values[mask],
            terrain=self.terrain[mask],
            terrain_noise=self.terrain_noise[mask],
            run=self.run[mask],
            run_seed=self.run_seed[mask],
            features=self.features[mask],
            extras={k: a[mask] for k, a in self.extras.items()},
            drop_table=self.drop_table,
            scale=self.scale,
        )

    def sensor(self, name: str) -> np.ndarray:
        """Values of one sensor, shape (n, 100)."""
        return self.values[:, :, _sensor_index(name)]


def _load_chunk(folder: Path, name: str, extras: bool) -> tuple[dict, dict]:
    js, npz = folder / f"{name}.json", folder / f"{name}.npz"
    meta = _read_chunk_meta(js)
    if not npz.exists():
        raise SimulationDataError(f"sweep chunk {npz} is missing (metadata {js} exists)")
    if sha256_file(npz) != meta.get("npz_sha256"):
        raise SimulationDataError(f"sweep chunk {npz} is corrupt: its sha256 differs from {js}")
    try:
        with np.load(npz, allow_pickle=False) as z:
            keys = set(z.files)
            missing = [k for k in _CHUNK_KEYS if k not in keys]
            if missing:
                raise SimulationDataError(f"sweep chunk {npz} lacks arrays {missing}")
            want = [k for k in _CHUNK_KEYS if extras or not k.startswith("extra_")]
            arrays = {k: z[k] for k in want}
    except (OSError, ValueError) as err:
        raise SimulationDataError(f"cannot read sweep chunk {npz}: {err}") from err
    n_kept = meta.get("n_kept")
    if arrays["values"].shape != (n_kept, N_SAMPLES, len(SENSOR_NAMES)):
        raise SimulationDataError(
            f"sweep chunk {npz}: values shape {arrays['values'].shape} does not match metadata"
        )
    return arrays, meta


def load_sweep(
    scale: Scale | str | None = None,
    *,
    generate: bool = True,
    extras: bool = False,
    n_threads: int | None = None,
    seed: int = SWEEP_SEED,
) -> Sweep:
    """Load the stored sweep of ``scale`` (see the module docstring for the fields).

    Parameters
    ----------
    scale : Scale or str, optional
        Defaults to ``$SCALE``.
    generate : bool
        Generate (or finish) the sweep first if chunks are missing; else raise
        ``FileNotFoundError``.
    extras : bool
        Also load the extra channels (actuator forces, IMU, trunk pose).
    n_threads : int, optional
        Threads for generation.
    seed : int
        Base seed of the sweep.

    Returns
    -------
    Sweep

    Raises
    ------
    SimulationDataError
        A corrupt, foreign or differently configured chunk (named in the message).
    """
    sc = _resolve_scale(scale)
    folder = sweep_dir(sc)
    names = [(t, v, _chunk_name(t, v)) for t in TERRAIN_NAMES for v in TERRAIN_NOISE_LEVELS]
    missing = [n for _, _, n in names if not (folder / f"{n}.json").exists()]
    if missing:
        if not generate:
            raise FileNotFoundError(
                f"sweep {folder} lacks {len(missing)} chunk(s), e.g. {missing[0]}; run "
                f"`SCALE={sc.name} python -m thesislib.simulation`"
            )
        generate_sweep(sc, seed=seed, n_threads=n_threads)
    parts, table = [], []
    for t, v, name in names:
        arrays, meta = _load_chunk(folder, name, extras)
        _check_chunk_meta(folder / f"{name}.json", meta, t, v, int(sc.runs_per_terrain), seed)
        kept = np.flatnonzero(arrays["reasons"] == 0)
        parts.append((t, v, kept, arrays))
        table.append(
            {
                "terrain": t,
                "noise": v,
                "n_runs": meta["n_runs"],
                "dropped": meta["dropped"],
                **meta["drop_reasons"],
            }
        )
    cat = np.concatenate
    return Sweep(
        values=cat([a["values"] for *_, a in parts]),
        terrain=cat([np.full(len(k), terrain_index(t)) for t, _, k, _ in parts]),
        terrain_noise=cat([np.full(len(k), v) for _, v, k, _ in parts]),
        run=cat([k for _, _, k, _ in parts]),
        run_seed=cat([a["run_seed"][k] for *_, k, a in parts]),
        features=cat([a["features"][k] for *_, k, a in parts]),
        extras={e: cat([a[f"extra_{e}"] for *_, a in parts]) for e in EXTRA_NAMES}
        if extras
        else {},
        drop_table=tuple(table),
        scale=sc.name,
    )


def main(argv: list[str] | None = None) -> int:
    """Command line: generate (or resume) the sweep of ``--scale`` (default ``$SCALE``)."""
    parser = argparse.ArgumentParser(
        prog="python -m thesislib.simulation",
        description="Generate the AMOS II terrain sweep (14 terrains x 6 noise levels x runs).",
    )
    parser.add_argument("--scale", default=None, help="quick or full (default: $SCALE or quick)")
    parser.add_argument("--threads", type=int, default=None, help="rollout threads")
    parser.add_argument("--overwrite", action="store_true", help="regenerate mismatched chunks")
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    sc = _resolve_scale(args.scale)
    t0 = time.perf_counter()
    folder = generate_sweep(
        sc, n_threads=args.threads, overwrite=args.overwrite, progress=not args.no_progress
    )
    seconds = time.perf_counter() - t0
    sweep = load_sweep(sc, generate=False)
    total = sum(c["n_runs"] for c in sweep.drop_table)
    reasons = {r: sum(c[r] for c in sweep.drop_table) for r in DROP_REASONS}
    print(f"sweep {sc.name}: {folder}")
    print(f"  {total} runs, {len(sweep)} kept, {sweep.dropped} dropped {reasons}")
    print(f"  {seconds:.1f} s this call (chunks already stored are not redone)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
