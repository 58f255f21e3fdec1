"""Walks across a course of terrain patches: :func:`simulate_course` (open or closed loop).

:func:`simulate_course` walks AMOS II across a :class:`~thesislib.sim.course.CourseLayout` with a
CPG gait (the tripod of the runs, :mod:`thesislib.sim.runs`, or any gait of
:mod:`thesislib.robot.gaits`; random phase, control and sensor noise from :class:`RunOptions`),
open loop (one ``mujoco.rollout``) or with a :class:`GaitController` that picks the gait tick by
tick from what the robot senses. It returns a :class:`CourseRun`: the 24 sensors and extra
channels at 10 Hz, the CPG outputs the controller knows, the true terrain under the trunk at
every tick, the actuators' mechanical work and the servos' electrical energy per tick
(:mod:`thesislib.robot.servo`) and the trajectory. :func:`simulate_courses` walks several
layouts open loop in one ``mujoco.rollout`` call (threads; the same bytes as one by one).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field, replace

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from ..checks import check_index, check_seed, check_type
from ..robot.cpg import cpg_outputs, cpg_period, motor_to_angle, tripod_commands
from ..robot.sensors import N_ANGLES, SENSOR_NAMES
from ..robot.servo import beyond_envelope, servo_power
from .batch import RunOptions, _n_threads, readout, servo_targets
from .controller import GaitController, controller_gaits
from .course import CourseLayout
from .course_build import _compile, _draw_course, _mesh_depth
from .model import (
    _STATE_SPEC,
    CONTROL_INTERVAL,
    DROP_HEIGHT,
    DT,
    EXTRA_NAMES,
    VELOCITY_GAIN,
    _base,
)
from .profiles import apply_servos, feedforward, profile_parts

__all__ = [
    "CourseRun",
    "GaitController",
    "COURSE_DROP_REASONS",
    "ENERGY_PARTS",
    "simulate_course",
    "simulate_courses",
]

#: Why a course run is flagged (code = position + 1; 0: fine).
COURSE_DROP_REASONS: tuple[str, ...] = ("nonfinite", "unstable", "flipped", "off_course")
#: Columns of :attr:`CourseRun.electrical_parts` (:func:`~thesislib.robot.servo.servo_power`).
ENERGY_PARTS: tuple[str, ...] = ("copper", "motion", "idle")


def _smooth_path(xy: np.ndarray, width: int) -> np.ndarray:
    """Centred moving average of a path (n, 2) over ``width`` ticks (shorter at the ends): the
    trunk surges back and forth within a stride, which would make the terrain under it flicker
    at a boundary."""
    n = len(xy)
    half = max(int(width) // 2, 0)
    c = np.concatenate([np.zeros((1, 2)), np.cumsum(xy, axis=0)])
    lo = np.clip(np.arange(n) - half, 0, n)
    hi = np.clip(np.arange(n) + half + 1, 0, n)
    return (c[hi] - c[lo]) / (hi - lo)[:, None]


@dataclass(frozen=True)
class CourseRun:
    """One walk across a course (:func:`simulate_course`).

    Attributes
    ----------
    layout : CourseLayout
    seed : int
    values : ndarray, shape (n_samples, 24), float32
        The sensors of Table 4.1 at 10 Hz in lpzrobots' units, sensor noise added.
    extras : dict of str -> ndarray, shape (n_samples, k), float32
        The extra channels of :data:`~thesislib.sim.model.EXTRA_NAMES` (noise free).
    cpg : ndarray, shape (n_samples, 2)
        The CPG outputs ``(o1, o2)`` behind each tick's command (the controller knows them).
    truth : ndarray, shape (n_samples,), int
        Terrain index under the trunk at each tick (-1 off the ground); the trunk's position is
        averaged over one CPG period (centred) first, so that a boundary is crossed once.
    time : ndarray, shape (n_samples,)
        Time of each tick (s).
    reason : int
        0, else 1 + index into :data:`COURSE_DROP_REASONS`.
    features : ndarray, shape (n_patches, 5)
        The patches' noised raw terrain features.
    qpos : ndarray, shape (n_steps, nq)
        Generalised positions after every physics step (for recordings).
    model : mujoco.MjModel
    energy : ndarray, shape (n_samples,)
        Mechanical work of the 18 actuators in each tick, ``sum |torque x joint velocity| dt``
        over its physics steps (J).
    electrical_parts : ndarray, shape (n_samples, 3)
        Electrical energy the 18 servos draw in each tick (J), by :data:`ENERGY_PARTS`: copper
        loss, mechanical power drawn, idle (:func:`~thesislib.robot.servo.servo_power` of every
        physics step's torques and joint speeds, with :data:`~thesislib.robot.servo.SERVO`).
    sound_ticks : int
        Ticks before the simulation first broke down (a non-finite or reset state; the walk's
        length when it never did): nothing after it is physics.
    beyond_envelope : ndarray, shape (n_samples,)
        Share of the tick's joint-steps whose torque and speed lie beyond the datasheet servo's
        torque-speed line (:func:`~thesislib.robot.servo.beyond_envelope`).
    gait_index : ndarray, shape (n_samples,), int
        Index into ``gaits`` of the gait whose command each tick sent.
    gaits : tuple of str
    mass : float
        The robot's mass (kg).
    physics : str
        The physics profile it walked on (:data:`~thesislib.sim.profiles.PROFILES`).
    """

    layout: CourseLayout
    seed: int
    values: np.ndarray
    extras: dict = field(repr=False)
    cpg: np.ndarray = field(repr=False)
    truth: np.ndarray = field(repr=False)
    time: np.ndarray = field(repr=False)
    reason: int = 0
    features: np.ndarray = field(repr=False, default=None)
    qpos: np.ndarray = field(repr=False, default=None)
    model: mujoco.MjModel = field(repr=False, default=None)
    energy: np.ndarray = field(repr=False, default=None)
    gait_index: np.ndarray = field(repr=False, default=None)
    gaits: tuple = ("tripod",)
    mass: float = float("nan")
    electrical_parts: np.ndarray = field(repr=False, default=None)
    beyond_envelope: np.ndarray = field(repr=False, default=None)
    sound_ticks: int = -1
    physics: str = "lpzrobots"

    @property
    def electrical(self) -> np.ndarray:
        """Electrical energy of each tick (J), shape (n_samples,)."""
        return self.electrical_parts.sum(axis=1)

    def cost_of_transport(self, ticks: slice = slice(None)) -> float:
        """Mechanical cost of transport over ``ticks``: the actuators' absolute work
        (``energy``, J) over mass x g x the trunk's horizontal displacement (m)."""
        e = float(self.energy[ticks].sum())
        p = self.extras["trunk_pos"][ticks, :2].astype(float)
        d = float(np.hypot(*(p[-1] - p[0]))) if len(p) > 1 else 0.0
        return e / (self.mass * 9.81 * d) if d > 0 else float("inf")

    @property
    def boundaries(self) -> np.ndarray:
        """Ticks at which the terrain under the trunk changes (the first tick on the new one)."""
        t = self.truth
        return np.flatnonzero((t[1:] != t[:-1]) & (t[1:] >= 0) & (t[:-1] >= 0)) + 1

    @property
    def phase(self) -> np.ndarray:
        """CPG phase ``atan2(o2, o1)`` of every tick (rad), shape (n_samples,)."""
        return np.arctan2(self.cpg[:, 1], self.cpg[:, 0])


_period = functools.cache(cpg_period)  # a CPG's period (frozen parameters), once per process


def _leg_dofs(model: mujoco.MjModel) -> np.ndarray:
    jnt = model.actuator_trnid[:, 0]
    return model.jnt_dofadr[jnt].astype(int)


def _cpg_step(o: np.ndarray, cpg) -> np.ndarray:
    return np.tanh(cpg.weights @ o + cpg.biases)  # Eq 4.1, 4.2


@dataclass
class _Walk:
    """One walk set up for simulation (:func:`_prepare`)."""

    layout: CourseLayout
    seed: int
    options: RunOptions
    gaits: tuple | None
    cpg0: object
    base: object
    draw: object
    model: mujoco.MjModel
    data: mujoco.MjData
    noise: np.ndarray | None


def _prepare(layout, seed, options, gait, controller) -> _Walk:
    from ..robot.gaits import get_gait

    if not isinstance(layout, CourseLayout):
        raise TypeError(f"layout must be a CourseLayout, got {type(layout).__name__}")
    if gait is not None and controller is not None:
        raise ValueError("give a gait or a controller, not both")
    seed = check_seed(seed)
    options = RunOptions() if options is None else options
    check_type(options, "options", RunOptions, "a RunOptions (e.g. REALISTIC_OPTIONS) or None")
    if controller is not None:
        gaits = controller_gaits(controller, layout)
        cpg0 = gaits[int(controller.initial)].cpg
    elif gait is not None:
        gaits = (get_gait(gait),)
        cpg0 = gaits[0].cpg
    else:
        gaits, cpg0 = None, options.cpg
    base = _base()
    draw = _draw_course(layout, seed, replace(options, cpg=cpg0))
    model = _compile(layout, draw)
    apply_servos(model, base, options.physics)
    if model.nsensordata != base.model.nsensordata or model.nq != base.model.nq:
        raise RuntimeError("course model's sensors differ from the robot's (scene changed?)")
    data = mujoco.MjData(model)
    q = base.drop_qpos.copy()  # the thesis's start: dropped with the legs straight out
    x, y = layout.start
    q[0:3] = (x, y, DROP_HEIGHT)
    h = layout.heading
    q[3:7] = (np.cos(h / 2), 0.0, 0.0, np.sin(h / 2))
    data.qpos[:] = q
    noise = None
    if options.sensor_noise > 0:
        noise = _sensor_noise(layout.n_samples, options.sensor_noise, draw.sensor_seed)
    return _Walk(layout, seed, options, gaits, cpg0, base, draw, model, data, noise)


def _open_loop_inputs(w: _Walk):
    """Initial state (nstate,), joint targets (n_steps, 18) and CPG outputs of an open walk."""
    n = w.layout.n_samples
    cpg = cpg_outputs(n, w.cpg0, warmup=w.draw.warmup)
    cmd = tripod_commands(cpg, w.cpg0) if w.gaits is None else w.gaits[0].commands(cpg)
    if w.draw.ctrl_noise is not None:
        cmd = cmd + w.draw.ctrl_noise
    ctrl = servo_targets(cmd[None], w.base)[0]
    if profile_parts(w.options.physics)[0]:  # the datasheet servos' velocity feed-forward
        ctrl = feedforward(ctrl, w.model, DT, w.base.drop_ctrl)
    init = np.empty(mujoco.mj_stateSize(w.model, _STATE_SPEC))
    mujoco.mj_getState(w.model, w.data, init, _STATE_SPEC)
    return init, ctrl, cpg


def _finish(w: _Walk, state, sens, cpg, gait_index, keep_trajectory, values=None, extras=None):
    """The :class:`CourseRun` of a simulated walk (its physics steps' states and sensors)."""
    n = w.layout.n_samples
    n_steps = n * CONTROL_INTERVAL
    rows = np.arange(CONTROL_INTERVAL - 1, n_steps, CONTROL_INTERVAL)
    if values is None:
        values, extras = _tick_values(w.base, w.layout, w.draw, sens[rows], w.noise)
    model, base = w.model, w.base
    nq, nv = model.nq, model.nv
    qvel = state[:, 1 + nq : 1 + nq + nv][:, _leg_dofs(model)]
    force = sens[:, base.extra_cols["actuator_force"]]
    damping = model.dof_damping[_leg_dofs(model)]
    if damping.any():  # datasheet servos: the output torque is the loop's minus the back-EMF's
        force = force - damping * qvel
    work = np.abs(force * qvel).sum(axis=1) * DT  # J per physics step
    energy = work.reshape(n, CONTROL_INTERVAL).sum(axis=1)
    finite = np.isfinite(force).all(axis=1) & np.isfinite(qvel).all(axis=1)
    p = servo_power(np.where(finite[:, None], force, 0.0), np.where(finite[:, None], qvel, 0.0))
    parts = np.stack([p[k] for k in ENERGY_PARTS], axis=1) * DT
    electrical = parts.reshape(n, CONTROL_INTERVAL, len(ENERGY_PARTS)).sum(axis=1)
    beyond = beyond_envelope(np.where(finite[:, None], force, 0.0),
                             np.where(finite[:, None], qvel, 0.0),
                             tolerance=1e-9 if damping.any() else 0.0)  # fmt: skip
    beyond = beyond.reshape(n, CONTROL_INTERVAL * beyond.shape[1]).mean(axis=1)
    trunk = extras["trunk_pos"].astype(float)
    period = _period(w.cpg0)
    truth = w.layout.terrain_at(_smooth_path(trunk[:, :2], int(round(period))))
    bad = ~(np.isfinite(state).all(axis=1) & np.isfinite(sens).all(axis=1))
    # MuJoCo's instability warning resets the state: time stops advancing by dt
    reset = np.abs(state[:, 0] - DT * np.arange(1, n_steps + 1)) > 1e-6
    broken = np.flatnonzero(bad | reset)
    sound = int(broken[0]) // CONTROL_INTERVAL if len(broken) else n
    reason = 0
    if bad.any():
        reason = 1
    elif reset.any():
        reason = 2
    elif extras["trunk_zaxis"][:, 2].min() < 0.5:
        reason = 3
    elif (truth < 0).any():
        reason = 4
    return CourseRun(
        layout=w.layout,
        seed=w.seed,
        values=values,
        extras=extras,
        cpg=cpg,
        truth=truth,
        time=(rows + 1) * DT,
        reason=reason,
        features=w.draw.features,
        qpos=state[:, 1 : 1 + nq].copy() if keep_trajectory else None,
        model=model if keep_trajectory else None,
        energy=energy,
        gait_index=gait_index,
        gaits=tuple(g.name for g in w.gaits) if w.gaits else ("tripod",),
        mass=base.mass,
        electrical_parts=electrical,
        beyond_envelope=beyond,
        sound_ticks=sound,
        physics=w.options.physics,
    )


def simulate_course(
    layout: CourseLayout,
    seed: int = 0,
    options: RunOptions | None = None,
    *,
    gait=None,
    controller: GaitController | None = None,
    keep_trajectory: bool = True,
) -> CourseRun:
    """Walk AMOS II across ``layout`` with a CPG gait.

    Parameters
    ----------
    layout : CourseLayout
    seed : int
        Seeds every random draw of the walk (patch features, heightfields, CPG phase, control
        and sensor noise), in a fixed order: the same seed gives the same bytes.
    options : RunOptions, optional
        Random CPG phase, control and sensor noise (default: the thesis protocol). Its ``cpg``
        drives the walk when neither ``gait`` nor ``controller`` is given (the tripod).
    gait : Gait or str, optional
        A gait of :data:`thesislib.robot.gaits.GAITS` (or any :class:`~thesislib.robot.gaits.Gait`)
        for the whole walk (open loop, one ``mujoco.rollout``).
    controller : GaitController, optional
        Chooses the gait tick by tick from what the robot senses (closed loop, stepped tick by
        tick: the same physics as the open loop; with a controller that never switches the walk
        equals the open-loop walk of that gait). A choice that is not an integer index into
        its ``gaits`` raises ``ValueError``.
    keep_trajectory : bool
        Keep ``qpos`` and ``model`` (for recordings); False saves memory in large studies.

    Returns
    -------
    CourseRun
    """
    check_type(keep_trajectory, "keep_trajectory", bool | np.bool_, "True or False")
    w = _prepare(layout, seed, options, gait, controller)
    n = layout.n_samples
    if controller is None:
        init, ctrl, cpg = _open_loop_inputs(w)
        state, sens = mj_rollout.rollout(
            w.model, w.data, init[None], ctrl[None], nstep=n * CONTROL_INTERVAL
        )
        return _finish(w, state[0], sens[0], cpg, np.zeros(n, np.int16), keep_trajectory)
    state, sens, values, extras, cpg, gait_index = _closed_loop(
        w.model, w.data, w.base, w.gaits, controller, w.draw, n, w.noise, layout,
        profile_parts(w.options.physics)[0],
    )  # fmt: skip
    return _finish(w, state, sens, cpg, gait_index, keep_trajectory, values, extras)


def simulate_courses(
    layouts,
    seeds,
    options: RunOptions | None = None,
    *,
    gait=None,
    n_threads: int | None = None,
    keep_trajectory: bool = False,
) -> list[CourseRun]:
    """Open-loop walks of several layouts in one ``mujoco.rollout`` call.

    Each walk equals :func:`simulate_course` ``(layouts[i], seeds[i], options, gait=gaits[i])``
    byte for byte, whatever ``n_threads`` (default ``$THESIS_SIM_THREADS``, else the CPU
    count). ``gait`` is one gait for every walk or a sequence of one per layout. The layouts
    must compile to models of the same sizes (e.g. patches of the same shape) and have the same
    duration.
    """
    layouts = list(layouts)
    seeds = list(seeds)
    if len(layouts) != len(seeds) or not layouts:
        raise ValueError(
            f"layouts and seeds must be non-empty and of equal length, got {len(layouts)} "
            f"layouts and {len(seeds)} seeds"
        )
    if isinstance(gait, list | tuple):
        if len(gait) != len(layouts):
            raise ValueError(f"give one gait per layout: {len(gait)} gaits, {len(layouts)} layouts")
        gaits = list(gait)
    else:
        gaits = [gait] * len(layouts)
    walks = [
        _prepare(lay, s, options, g, None) for lay, s, g in zip(layouts, seeds, gaits, strict=True)
    ]
    n = {lay.n_samples for lay in layouts}
    if len(n) != 1:
        raise ValueError(f"the layouts must have one duration, got {sorted(n)} ticks")
    n = n.pop()
    inputs = [_open_loop_inputs(w) for w in walks]
    nthread = min(_n_threads(n_threads), len(walks))
    datas = [mujoco.MjData(walks[0].model) for _ in range(nthread)]
    init, ctrl = np.stack([i[0] for i in inputs]), np.stack([i[1] for i in inputs])
    try:
        models = [w.model for w in walks]
        state, sens = mj_rollout.rollout(models, datas, init, ctrl, nstep=n * CONTROL_INTERVAL)
    except ValueError as err:
        raise ValueError(f"simulate_courses: the layouts' models differ in size ({err})") from err
    return [
        _finish(w, state[i], sens[i], inp[2], np.zeros(n, np.int16), keep_trajectory)
        for i, (w, inp) in enumerate(zip(walks, inputs, strict=True))
    ]


def _sensor_noise(n: int, std: float, seed: int) -> np.ndarray:
    """The sensor noise of a walk, (n, 24): what ``_add_sensor_noise`` adds (same draws)."""
    from ..robot.sensors import sensor_ranges

    rng = np.random.default_rng([seed, 1])
    r = sensor_ranges()
    return rng.standard_normal((n, len(SENSOR_NAMES))) * std * (r[:, 1] - r[:, 0])


def _tick_values(base, layout, draw, s: np.ndarray, noise: np.ndarray | None):
    """Sensors (n, 24) float32 and extras of sensordata rows ``s`` (n, nsensordata)."""
    md = _mesh_depth(layout, draw, s[:, base.foot_cols])
    values, extras = readout(base, s[None], md[None])
    values, extras = values[0], {k: a[0] for k, a in extras.items()}
    if noise is not None:
        v = values + noise
        v[:, N_ANGLES:] = np.clip(v[:, N_ANGLES:], 0.0, 1.0)
        values = v.astype(np.float32)
    return values, extras


def _closed_loop(model, data, base, gaits, controller, draw, n, noise, layout, servos=False):
    """Step the walk tick by tick, the controller choosing each tick's gait (``servos``: the
    datasheet servos' velocity feed-forward, as :func:`~thesislib.sim.profiles.feedforward`)."""
    nstate = mujoco.mj_stateSize(model, _STATE_SPEC)
    n_steps = n * CONTROL_INTERVAL
    state = np.empty((n_steps, nstate))
    sens = np.empty((n_steps, model.nsensordata))
    cpgs = [g.cpg for g in gaits]
    g = int(controller.initial)
    cls = type(controller).__name__
    o = np.array([cpgs[g].o1, cpgs[g].o2], dtype=float)
    for _ in range(draw.warmup):
        o = _cpg_step(o, cpgs[g])
    cur = base.drop_ctrl.copy()  # the servos' unloaded path (servo_targets), step by step
    gain = min(VELOCITY_GAIN * DT, 1.0)
    # the first interval holds every motor at 0; a tick's command applies in the next interval
    goal = motor_to_angle(np.zeros(base.model.nu), base.ctrl_low, base.ctrl_high)
    values = np.empty((n, len(SENSOR_NAMES)), np.float32)
    extras = {k: np.empty((n, c), np.float32) for k, c in EXTRA_NAMES.items()}
    cpg_out = np.empty((n, 2))
    gait_index = np.empty(n, dtype=np.int16)
    controller.reset()
    ff = None
    if servos:
        jnt = model.actuator_trnid[:, 0]
        ff = model.dof_damping[model.jnt_dofadr[jnt]] / model.actuator_gainprm[:, 0] / DT
    for k in range(n):
        o = _cpg_step(o, cpgs[g])
        cpg_out[k] = o
        gait_index[k] = g
        cmd = gaits[g].commands(o[None])[0]
        if draw.ctrl_noise is not None:
            cmd = cmd + draw.ctrl_noise[k]
        for j in range(CONTROL_INTERVAL):
            prev = cur.copy()
            cur += gain * (goal - cur)
            data.ctrl[:] = cur if ff is None else cur + ff * (cur - prev)
            mujoco.mj_step(model, data)
            i = k * CONTROL_INTERVAL + j
            mujoco.mj_getState(model, data, state[i], _STATE_SPEC)
            sens[i] = data.sensordata
        goal = motor_to_angle(cmd, base.ctrl_low, base.ctrl_high, signs=base.command_signs)
        v, ex = _tick_values(base, layout, draw, sens[i][None],
                             None if noise is None else noise[k : k + 1])  # fmt: skip
        values[k] = v[0]
        for key, a in ex.items():
            extras[key][k] = a[0]
        phase = float(np.arctan2(o[1], o[0]))
        g = controller.choose(k, values[k], {key: a[k] for key, a in extras.items()}, phase)
        try:
            g = check_index(g, f"{cls}.choose's return", len(gaits), "controller.gaits")
        except (TypeError, ValueError) as err:
            raise type(err)(f"controller chose gait {g!r} at tick {k}: {err}") from None
        g = int(g)
    return state, sens, values, extras, cpg_out, gait_index
