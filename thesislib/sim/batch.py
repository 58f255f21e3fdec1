"""Rollout batches: the per-run random draws and the engine that simulates runs in batches.

:func:`draw_runs` turns run seeds into everything random about each run (noised terrain
features, heightfield, start pose, CPG warm-up, control noise; drawn in a fixed order from the
run's seed) and the floor parameters of :mod:`thesislib.sim.physics`. A :class:`Runner` keeps a
pool of models, datas and buffers and simulates up to ``batch`` runs per ``mujoco.rollout``
call: :meth:`Runner.prepare` sets the models, initial states and open-loop controls (the CPG's
10 Hz commands, held and rate limited to the servo speed), :meth:`Runner.rollout` is
``mujoco.rollout`` alone and :meth:`Runner.run` adds the failure checks and the 10 Hz sampling.
It is what :func:`~thesislib.sim.runs.simulate` runs on, public for benchmarks and custom
studies. :class:`RunOptions` are the protocol's optional variations.
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass, field, fields

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from ..checks import check_count, env_count
from ..robot.cpg import (
    TABLE_4_2,
    CPGParams,
    cpg_outputs,
    cpg_period,
    motor_to_angle,
    tripod_commands,
)
from ..robot.sensors import N_ANGLES, angle_units, foot_contact_units
from ..terrains import check_terrain, check_terrain_noise, terrain_noise
from .failures import check_runs
from .model import (
    _STATE_SPEC,
    CONTROL_INTERVAL,
    DROP_HEIGHT,
    DT,
    N_FIELDS,
    N_SAMPLES,
    N_STEPS,
    START_HALF_WIDTH,
    VELOCITY_GAIN,
    _Base,
    _base,
)
from .physics import terrain_physics
from .profiles import (
    DEFAULT_PROFILE,
    apply_servos,
    check_profile,
    feedforward,
    ground_physics,
    profile_fingerprint,
    profile_parts,
)

__all__ = [
    "BATCH",
    "RunOptions",
    "ProfileOptions",
    "REALISTIC_OPTIONS",
    "PreparedBatch",
    "Runner",
    "draw_runs",
    "servo_targets",
    "set_contacts",
    "readout",
    "mesh_depth",
]

BATCH = 100  # runs per mujoco.rollout call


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
        range (:data:`~thesislib.robot.sensors.SENSOR_RANGES`), >= 0.
    cpg : CPGParams
        CPG initial state and parameters (Table 4.2).
    physics : str
        The physics profile (:data:`~thesislib.sim.profiles.PROFILES`): ``"lpzrobots"`` (the
        default, the thesis's world) or ``"field"`` (datasheet servos and ground that yields;
        ``"field_servos"`` / ``"field_ground"`` one part alone). Options of another profile
        than lpzrobots' are a :class:`ProfileOptions` (made by ``RunOptions(physics=...)``),
        whose ``physics`` and ``physics_key`` fields are in ``asdict`` and in every store key
        made from the options; lpzrobots' options have neither field, so their store keys and
        stored results are those of before the profiles existed.
    """

    random_phase: bool = False
    control_noise: float = 0.0
    sensor_noise: float = 0.0
    cpg: CPGParams = TABLE_4_2

    def __new__(cls, *args, physics: str = DEFAULT_PROFILE, **kwargs):
        physics = check_profile(physics)
        if physics == DEFAULT_PROFILE:
            if cls is RunOptions:
                return object.__new__(RunOptions)
            return RunOptions(*args, **kwargs)  # replace(field options, physics="lpzrobots")
        return object.__new__(ProfileOptions)

    def __init__(self, random_phase: bool = False, control_noise: float = 0.0,
                 sensor_noise: float = 0.0, cpg: CPGParams = TABLE_4_2, *,
                 physics: str = DEFAULT_PROFILE):  # fmt: skip
        for k, v in (("random_phase", random_phase), ("control_noise", control_noise),
                     ("sensor_noise", sensor_noise), ("cpg", cpg)):  # fmt: skip
            object.__setattr__(self, k, v)
        self.__post_init__()

    def __post_init__(self):
        for name in ("control_noise", "sensor_noise"):
            v = getattr(self, name)
            if not np.isfinite(v) or v < 0:
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")

    def __reduce__(self):
        kw = {f.name: getattr(self, f.name) for f in fields(self) if f.init}
        return (_make_options, (kw,))

    @property
    def physics(self) -> str:
        """The physics profile (:data:`~thesislib.sim.profiles.PROFILES`)."""
        return DEFAULT_PROFILE


@dataclass(frozen=True)
class ProfileOptions(RunOptions):
    """:class:`RunOptions` of a physics profile other than lpzrobots' (``RunOptions(physics=
    "field")`` makes one). ``physics_key`` fingerprints the profile's constants
    (:func:`~thesislib.sim.profiles.profile_fingerprint`), so a stored result of the profile is
    recomputed when one of them changes."""

    physics: str = "field"
    physics_key: str = field(init=False, default="")

    def __post_init__(self):
        super().__post_init__()
        check_profile(self.physics)
        if self.physics == DEFAULT_PROFILE:
            raise ValueError(
                "ProfileOptions are for profiles other than lpzrobots': use RunOptions()"
            )
        from ..store import fingerprint

        object.__setattr__(self, "physics_key", fingerprint(profile_fingerprint(self.physics))[:16])


def _make_options(kwargs: dict) -> RunOptions:
    return RunOptions(**kwargs)


#: The realistic protocol of the online classification (notebook 11): a random CPG start phase
#: (a robot walks onto a terrain at any phase of its gait), control noise 0.02 and sensor noise
#: 0.01. In degrees: a motor command's unit is half the joint's range (60-75 deg), so control
#: noise 0.02 is 1.2-1.5 deg per command, about a hobby servo's dead band plus gear backlash
#: (1-2 deg); Table 4.1's angle range is half the joint range, so sensor noise 0.01 of it is
#: 0.6-0.75 deg, about a servo potentiometer's noise and resolution (a 10-bit reading over
#: 300 deg is 0.3 deg), and 0.01 on the foot contacts' [0, 1].
REALISTIC_OPTIONS = RunOptions(random_phase=True, control_noise=0.02, sensor_noise=0.01)


def _check_noise(terrain_noise: float) -> float:
    """A terrain-noise level in ``[0, MAX_TERRAIN_NOISE]`` (ValueError naming ``terrain_noise``)."""
    return check_terrain_noise(terrain_noise)


def _n_threads(n_threads: int | None) -> int:
    """Rollout threads: ``n_threads``, else ``$THESIS_SIM_THREADS``, else the CPU count."""
    if n_threads is None:
        return env_count("THESIS_SIM_THREADS", os.cpu_count() or 1, "simulation threads")
    return check_count(n_threads, "n_threads")


def _draw(terrain: str, std: float, seed: int, options: RunOptions, base: _Base) -> dict:
    """Every random quantity of one run, drawn in a fixed order from its seed."""
    rng = np.random.default_rng(seed)
    out = {"features": terrain_noise(terrain, std, seed=rng, distribution="uniform",
                                     simulated=True)}  # fmt: skip
    out["field"] = int(rng.integers(N_FIELDS))
    out["xy"] = rng.uniform(-START_HALF_WIDTH, START_HALF_WIDTH, 2)
    out["heading"] = 0.0  # the thesis's robot faced +x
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


def draw_runs(
    terrain: str,
    seeds: np.ndarray,
    terrain_noise: float = 0.0,
    *,
    options: RunOptions | None = None,
    features: np.ndarray | None = None,
) -> tuple[list[dict], np.ndarray, dict[str, np.ndarray]]:
    """The random draws, raw terrain features and floor parameters of runs (seeds (n,), uint64).

    Returns ``(draws, features, physics)``: one dict per run of everything random (noised
    features, field, start pose, CPG warm-up, control noise), the features (n, 5) and their
    :func:`~thesislib.sim.physics.terrain_physics` (with the yielding ground of
    :func:`~thesislib.sim.profiles.ground_physics` when ``options.physics`` has it), what
    :meth:`Runner.run` takes. ``features`` (n, 5) overrides the noised features (the seeds
    still fix the rest).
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
    phys = ground_physics(terrain_physics(feats), [terrain] * n, options.physics, base.foot)
    return draws, feats, phys


@functools.cache
def _period(cpg: CPGParams) -> float:
    return cpg_period(cpg)


@functools.cache
def _commands(cpg: CPGParams, warmup: int) -> np.ndarray:
    return tripod_commands(cpg_outputs(N_SAMPLES, cpg, warmup=warmup), cpg)


def servo_targets(commands: np.ndarray, base: _Base, start: np.ndarray | None = None) -> np.ndarray:
    """Per-physics-step joint targets from 10 Hz commands: lpzrobots' unloaded servo response.

    The command of control step ``k`` is sent at its end (lpzrobots reads the sensors, then the
    controller's motors apply from the next step on); before the first, every motor is 0 (the
    middle of its range). Each physics step a velocity servo moves ``VELOCITY_GAIN x dt`` of the
    way to its set point (``PID::stepVelocity``, never overshooting): the joint's path when
    nothing loads it, which the model's stiff position servos then follow.

    Parameters
    ----------
    commands : ndarray, shape (b, n, 18)
        ``n`` control steps (N_SAMPLES for a run), normalised commands.
    start : ndarray, shape (b, 18) or (18,), optional
        Joint angles at the start (default: the thesis's drop pose, ``base.drop_ctrl``).

    Returns
    -------
    ndarray, shape (b, n * CONTROL_INTERVAL, 18), radians
    """
    goal = motor_to_angle(commands, base.ctrl_low, base.ctrl_high, signs=base.command_signs)
    b, n = goal.shape[:2]
    neutral = motor_to_angle(np.zeros(goal.shape[2]), base.ctrl_low, base.ctrl_high)
    goal = np.concatenate([np.broadcast_to(neutral, (b, 1, goal.shape[2])), goal[:, :-1]], axis=1)
    out = np.empty((b, n * CONTROL_INTERVAL, goal.shape[2]))
    cur = np.array(np.broadcast_to(base.drop_ctrl if start is None else start, goal[:, 0].shape))
    gain = min(VELOCITY_GAIN * DT, 1.0)
    for k in range(n):
        g = goal[:, k]
        for j in range(CONTROL_INTERVAL):
            cur += gain * (g - cur)
            out[:, k * CONTROL_INTERVAL + j] = cur
    return out


_targets = servo_targets


@dataclass(frozen=True)
class PreparedBatch:
    """The inputs of one ``mujoco.rollout`` call, set up by :meth:`Runner.prepare`.

    Attributes
    ----------
    draws : list of dict
        The runs' random draws (:func:`draw_runs`).
    physics : dict of str -> ndarray (b,)
        Their floor parameters (:func:`~thesislib.sim.physics.terrain_physics`).
    models : list of mujoco.MjModel
        One model per run, floor and heightfield set.
    init : ndarray, shape (b, nstate)
        Initial full-physics states.
    ctrl : ndarray, shape (b or 1, N_STEPS, 18)
        Joint targets after every physics step (one row shared by all runs when it can be).
    """

    draws: list
    physics: dict = field(repr=False)
    models: list = field(repr=False)
    init: np.ndarray = field(repr=False)
    ctrl: np.ndarray = field(repr=False)


class Runner:
    """A pool of models, datas and output buffers for rollout batches of up to ``batch`` runs.

    What :func:`simulate` runs on. :meth:`run` = :meth:`prepare` (each model's floor and
    heightfield, the initial states, the controls) + :meth:`rollout` (``mujoco.rollout`` alone)
    + the failure checks and the 10 Hz sampling. ``n_threads`` defaults as in :func:`simulate`
    and does not change the results. Use as a context manager, or call :meth:`close`.
    """

    def __init__(self, batch: int, n_threads: int | None = None, *, base: _Base | None = None):
        base = _base() if base is None else base
        nthread = _n_threads(n_threads)
        self.base = base
        self.models = [_copy_model(base.model) for _ in range(batch)]
        self.datas = [mujoco.MjData(base.model) for _ in range(nthread)]
        self.state = np.empty((batch, N_STEPS, base.nstate))
        self.sens = np.empty((batch, N_STEPS, base.model.nsensordata))
        self.tmp = mujoco.MjData(base.model)
        self.pool = mj_rollout.Rollout(nthread=nthread) if nthread > 1 else None

    def close(self) -> None:
        """Free the rollout threads (the runner can still run, on one thread)."""
        if self.pool is not None:
            self.pool.close()
            self.pool = None

    def __enter__(self) -> Runner:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def run(self, draws: list[dict], phys: dict, options: RunOptions | None = None):
        """Simulate a batch: ``(values (b, 100, 24) float32, extras dict, reasons (b,) int8)``.

        ``draws`` and ``phys`` as :func:`draw_runs` gives them; ``reasons`` as in
        :attr:`SimResult.reasons` (failed runs' values are returned too).
        """
        batch = self.prepare(draws, phys, options)
        state, sens = self.rollout(batch)
        return self._postprocess(draws, phys, state, sens)

    def prepare(
        self, draws: list[dict], phys: dict, options: RunOptions | None = None
    ) -> PreparedBatch:
        """Set up the models, initial states and controls of a batch (no stepping)."""
        options = options or RunOptions()
        base = self.base
        b = len(draws)
        if b > len(self.models):
            raise ValueError(f"batch of {b} runs exceeds the runner's {len(self.models)} models")
        models = self.models[:b]
        init = np.empty((b, base.nstate))
        for i, (m, d) in enumerate(zip(models, draws, strict=True)):
            set_contacts(m, base, phys, i)
            apply_servos(m, base, options.physics)
            amp = float(phys["amplitude"][i])
            m.hfield_data[:] = base.fields[d["field"]].reshape(-1) * (amp / base.elevation)
            init[i] = self._initial_state(d)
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
        if profile_parts(options.physics)[0]:  # the datasheet servos' velocity feed-forward
            ctrl = feedforward(ctrl, models[0], DT, base.drop_ctrl)
        return PreparedBatch(draws=draws, physics=phys, models=models, init=init, ctrl=ctrl)

    def rollout(self, batch: PreparedBatch) -> tuple[np.ndarray, np.ndarray]:
        """``mujoco.rollout`` of a prepared batch, nothing else: ``(state, sensordata)`` after
        every step, shapes (b, N_STEPS, nstate) and (b, N_STEPS, nsensordata), views of the
        runner's buffers (overwritten by the next batch)."""
        b = len(batch.models)
        state, sens = self.state[:b], self.sens[:b]
        args = (batch.models, self.datas, batch.init, batch.ctrl)
        if self.pool is not None:
            self.pool.rollout(*args, state=state, sensordata=sens, nstep=N_STEPS)
        else:
            mj_rollout.rollout(*args, state=state, sensordata=sens, nstep=N_STEPS)
        return state, sens

    def _initial_state(self, draw: dict) -> np.ndarray:
        base, d = self.base, self.tmp
        mujoco.mj_resetData(base.model, d)
        q = base.drop_qpos.copy()
        x, y = draw["xy"]
        q[0:3] = (x, y, DROP_HEIGHT)
        h = draw["heading"]
        q[3:7] = (np.cos(h / 2), 0.0, 0.0, np.sin(h / 2))
        d.qpos[:] = q
        out = np.empty(base.nstate)
        mujoco.mj_getState(base.model, d, out, _STATE_SPEC)
        return out

    def _postprocess(self, draws, phys, state, sens):
        base = self.base
        reasons = check_runs(base, draws, phys, state, sens)
        s = sens[:, np.arange(CONTROL_INTERVAL - 1, N_STEPS, CONTROL_INTERVAL)]
        md = np.full(s.shape[:2] + (6,), np.nan)
        for i, d in enumerate(draws):
            if not phys["supported"][i]:  # the mesh is not collided: its depth from geometry
                md[i] = mesh_depth(base, base.fields[d["field"]], float(phys["amplitude"][i]),
                                   s[i][:, base.foot_cols])  # fmt: skip
        values, extras = readout(base, s, md)
        return values, extras, reasons


def set_contacts(model: mujoco.MjModel, base: _Base, phys: dict, i: int) -> None:
    """Set run ``i``'s contact pairs (:func:`~thesislib.sim.physics.terrain_physics`) in
    ``model``; a mesh that cannot carry the feet is moved out of reach (the robot stands on the
    plane)."""
    for (ground, part), ids in base.pairs.items():
        key = f"{part}_{ground}"
        model.pair_friction[ids, 0] = phys[f"{key}_friction"][i]
        model.pair_friction[ids, 1] = phys[f"{key}_friction"][i]
        model.pair_solref[ids] = phys[f"{key}_solref"][i]
        if f"{key}_solimp" in phys:  # the yielding ground's impedance (profiles.ground_physics)
            model.pair_solimp[ids] = phys[f"{key}_solimp"][i]
        else:  # lpzrobots' (dmin = dmax; the rest the scene's: a runner's models are reused)
            model.pair_solimp[ids, 0] = phys[f"{key}_impedance"][i]
            model.pair_solimp[ids, 1] = phys[f"{key}_impedance"][i]
            model.pair_solimp[ids, 2:] = base.model.pair_solimp[ids, 2:]
    model.geom_pos[base.floor, 2] = base.floor_z if phys["supported"][i] else -1.0


def mesh_depth(base: _Base, field01: np.ndarray, amplitude: float, foot_pos: np.ndarray,
               centre=(0.0, 0.0), half=None) -> np.ndarray:  # fmt: skip
    """Penetration (m) of each foot into a terrain mesh that is not collided, from the geometry:
    the mesh surface (bilinear over its cells, ``floor_z`` above the plane) above the foot
    sphere's bottom; NaN outside the mesh. ``foot_pos`` (..., 6, 3) foot centres (world)."""
    half = base.half if half is None else np.asarray(half, dtype=float)
    nrow, ncol = field01.shape
    x = (foot_pos[..., 0] - centre[0] + half[0]) / (2 * half[0]) * (ncol - 1)
    y = (foot_pos[..., 1] - centre[1] + half[1]) / (2 * half[1]) * (nrow - 1)
    inside = (x >= 0) & (x <= ncol - 1) & (y >= 0) & (y <= nrow - 1)
    c0 = np.clip(np.floor(x).astype(int), 0, ncol - 2)
    r0 = np.clip(np.floor(y).astype(int), 0, nrow - 2)
    fx, fy = np.clip(x - c0, 0, 1), np.clip(y - r0, 0, 1)
    f = field01
    h = (f[r0, c0] * (1 - fx) * (1 - fy) + f[r0, c0 + 1] * fx * (1 - fy)
         + f[r0 + 1, c0] * (1 - fx) * fy + f[r0 + 1, c0 + 1] * fx * fy)  # fmt: skip
    surface = base.floor_z + amplitude * h
    depth = surface - (foot_pos[..., 2] - base.foot_radius)
    return np.where(inside, depth, np.nan)


def readout(base: _Base, s: np.ndarray, md: np.ndarray | None = None) -> tuple[np.ndarray, dict]:
    """The 24 sensors (lpzrobots' units, float32) and the extra channels of sensordata rows.

    ``s`` (b, n, nsensordata); ``md`` (b, n, 6), where finite, the feet's penetration of a
    terrain mesh too soft to be collided (:func:`mesh_depth`), else NaN (or None: none).
    """
    values = np.empty(s.shape[:2] + (len(base.sensor_cols),), np.float32)
    values[:, :, :N_ANGLES] = angle_units(s[:, :, base.sensor_cols[:N_ANGLES]], base.angle_limits)
    found, dist = s[:, :, base.foot_found_cols], s[:, :, base.foot_dist_cols]
    pfound, pdist = s[:, :, base.plane_found_cols], s[:, :, base.plane_dist_cols]
    values[:, :, N_ANGLES:] = foot_contact_units(found, dist, base.foot_radius, pfound, pdist, md)
    extras = {k: s[:, :, c].astype(np.float32) for k, c in base.extra_cols.items()}
    mesh = np.where(found > 0, -dist, 0.0)
    if md is not None:
        mesh = np.where(np.isfinite(md), np.nan_to_num(md), mesh)
    depth = np.maximum(mesh, np.where(pfound > 0, -pdist, 0.0))
    extras["foot_depth"] = np.maximum(depth, 0.0).astype(np.float32)
    return values, extras


def _copy_model(model: mujoco.MjModel) -> mujoco.MjModel:
    import copy

    return copy.copy(model)
