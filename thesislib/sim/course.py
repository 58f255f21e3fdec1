"""Walking across terrain patches: seeded multi-terrain courses (online classification).

A :class:`CourseLayout` is a ground made of rectangular :class:`Patch` es, each one terrain of
Table 4.3 with its own MuJoCo geom: a heightfield of its own (5 cm cells, a smooth seeded random
field scaled by the terrain's height amplitude and tapered to zero over :data:`EDGE_TAPER` at
the patch's edges, so that neighbouring patches meet without a step) with the floor parameters
of :func:`~thesislib.sim.physics.terrain_physics`. There is no ground outside the patches.
The layout also fixes the robot's start pose and the duration. :func:`strip_course` draws a
seeded layout: strips across the walking direction, a random start pose in the first strip.

:func:`simulate_course` walks AMOS II across a layout with the CPG tripod gait of the runs
(:mod:`thesislib.sim.runs`; random phase, control and sensor noise from :class:`RunOptions`)
and returns a :class:`CourseRun`: the 24 sensors and extra channels at 10 Hz, the CPG outputs
the controller knows, the true terrain under the trunk at every tick and the trajectory.

Bad layouts are refused before any simulation (:class:`ValueError` naming the problem): an
unknown terrain, patches that overlap, a start pose whose footprint is not on the ground, or a
straight path at :data:`MAX_SPEED` for the duration that leaves the ground.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from ..checks import check_seed
from ..robot import AMOS2_SCENE
from ..robot.cpg import cpg_outputs, cpg_period, motor_to_angle, tripod_commands
from ..robot.sensors import N_ANGLES, SENSOR_NAMES, angle_units, foot_contact_units
from ..terrains import TERRAIN_NAMES, check_terrain, check_terrain_noise, terrain_noise
from .batch import RunOptions, _targets
from .model import (
    _STATE_SPEC,
    CONTROL_INTERVAL,
    DT,
    EXTRA_NAMES,
    FIELD_CELL,
    FIELD_SIGMA,
    MAX_JOINT_SPEED,
    STAND_HEIGHT,
    _base,
)
from .physics import terrain_physics

__all__ = [
    "Patch",
    "CourseLayout",
    "CourseRun",
    "COURSE_DROP_REASONS",
    "MAX_SPEED",
    "FOOTPRINT_RADIUS",
    "EDGE_TAPER",
    "NOMINAL_SPEED",
    "strip_course",
    "course_model",
    "simulate_course",
    "GaitController",
]

#: Upper bound of the robot's forward speed (m/s) used to check that a layout's path stays on
#: the ground: 1.4x the fastest gait's speed measured (``tripod_fast`` of
#: :data:`~thesislib.robot.gaits.GAITS`, 0.105 m/s on gravel and mud; the thesis's tripod walks
#: 0.05-0.06 m/s).
MAX_SPEED = 0.15
#: The mean forward speed of the CPG tripod gait (m/s; concrete 0.051 m/s, notebook 09), used to
#: size a course's duration.
NOMINAL_SPEED = 0.05
#: Radius (m) of the robot's footprint (trunk centre to the farthest foot, about 0.3 m) plus a
#: margin: the ground must cover it at the start and along the path.
FOOTPRINT_RADIUS = 0.35
#: Width (m) over which each patch's heightfield falls to zero at its edges.
EDGE_TAPER = 0.1
#: Why a course run is flagged (code = position + 1; 0: fine).
COURSE_DROP_REASONS: tuple[str, ...] = ("nonfinite", "unstable", "flipped", "off_course")


@dataclass(frozen=True)
class Patch:
    """One rectangular terrain patch, ``x0 <= x < x1``, ``y0 <= y < y1`` (metres, world)."""

    terrain: str
    x0: float
    x1: float
    y0: float
    y1: float

    def __post_init__(self):
        check_terrain(self.terrain)
        vals = (self.x0, self.x1, self.y0, self.y1)
        if not all(np.isfinite(v) for v in vals):
            raise ValueError(f"patch {self.terrain}: bounds must be finite, got {vals}")
        if not (self.x1 - self.x0 >= 2 * FIELD_CELL and self.y1 - self.y0 >= 2 * FIELD_CELL):
            raise ValueError(
                f"patch {self.terrain}: needs x0 < x1 and y0 < y1, at least "
                f"{2 * FIELD_CELL} m apart, got x [{self.x0}, {self.x1}], y [{self.y0}, {self.y1}]"
            )

    def contains(self, xy: np.ndarray) -> np.ndarray:
        """Whether points ``xy`` (..., 2) lie on the patch."""
        xy = np.asarray(xy, dtype=float)
        x, y = xy[..., 0], xy[..., 1]
        return (x >= self.x0) & (x < self.x1) & (y >= self.y0) & (y < self.y1)


@dataclass(frozen=True)
class CourseLayout:
    """A ground of terrain patches, the robot's start pose and how long it walks.

    Attributes
    ----------
    patches : tuple of Patch
        Non-overlapping patches (they may touch).
    start : tuple of float
        Start position ``(x, y)`` of the trunk (m).
    heading : float
        Start heading (rad, 0 = +x).
    duration : float
        Walking time (s), a positive multiple of the 0.1 s control interval.
    terrain_noise : float
        ``std_p`` of the terrain noise (Eq 4.3-4.5) drawn for each patch's features.
    """

    patches: tuple[Patch, ...]
    start: tuple[float, float]
    heading: float
    duration: float
    terrain_noise: float = 0.0

    def __post_init__(self):
        patches = tuple(self.patches)
        object.__setattr__(self, "patches", patches)
        if not patches or not all(isinstance(p, Patch) for p in patches):
            raise ValueError("a layout needs at least one Patch (thesislib.sim.course.Patch)")
        check_terrain_noise(self.terrain_noise)
        for i, a in enumerate(patches):
            for j in range(i + 1, len(patches)):
                b = patches[j]
                if min(a.x1, b.x1) > max(a.x0, b.x0) and min(a.y1, b.y1) > max(a.y0, b.y0):
                    raise ValueError(
                        f"patches {i} ({a.terrain}) and {j} ({b.terrain}) overlap: x "
                        f"[{a.x0}, {a.x1}] / [{b.x0}, {b.x1}], y [{a.y0}, {a.y1}] / "
                        f"[{b.y0}, {b.y1}]"
                    )
        start = tuple(float(v) for v in self.start)
        object.__setattr__(self, "start", start)
        if len(start) != 2 or not all(np.isfinite(start)) or not np.isfinite(self.heading):
            raise ValueError(f"start must be a finite (x, y) and heading finite, got {self.start}")
        steps = self.duration / (DT * CONTROL_INTERVAL)
        if not np.isfinite(steps) or steps < 1 or abs(steps - round(steps)) > 1e-6:
            raise ValueError(
                f"duration must be a positive multiple of {DT * CONTROL_INTERVAL} s, got "
                f"{self.duration!r}"
            )
        ring = _disc(np.array(start), FOOTPRINT_RADIUS)
        if (self.patch_at(ring) < 0).any():
            raise ValueError(
                f"the robot's start footprint (radius {FOOTPRINT_RADIUS} m around {start}) is "
                "not on the ground: every point within it must lie on a patch"
            )
        reach = MAX_SPEED * self.duration
        ahead = np.array(start) + np.outer(
            np.linspace(0.0, reach, max(2, int(reach / 0.05) + 1)),
            [np.cos(self.heading), np.sin(self.heading)],
        )
        path = np.concatenate([_disc(c, FOOTPRINT_RADIUS) for c in ahead])
        if (self.patch_at(path) < 0).any():
            raise ValueError(
                f"the layout leaves the robot off the ground: walking {self.duration:g} s at up "
                f"to {MAX_SPEED} m/s from {start} with heading {self.heading:.3f} rad "
                f"({reach:.2f} m) the footprint leaves the patches"
            )

    @property
    def n_samples(self) -> int:
        """10 Hz ticks of the walk."""
        return int(round(self.duration / (DT * CONTROL_INTERVAL)))

    @property
    def terrains(self) -> tuple[str, ...]:
        """Terrain of each patch."""
        return tuple(p.terrain for p in self.patches)

    def patch_at(self, xy) -> np.ndarray:
        """Index of the patch under each point ``xy`` (..., 2), -1 off the ground."""
        xy = np.asarray(xy, dtype=float)
        out = np.full(xy.shape[:-1], -1, dtype=int)
        for i, p in enumerate(self.patches):
            out[(out < 0) & p.contains(xy)] = i
        return out

    def terrain_at(self, xy) -> np.ndarray:
        """Terrain index (:data:`~thesislib.terrains.TERRAIN_NAMES`) under each point, -1 off."""
        idx = self.patch_at(xy)
        lut = np.array([TERRAIN_NAMES.index(t) for t in self.terrains] + [-1])
        return lut[idx]


def _disc(centre: np.ndarray, radius: float, n: int = 16) -> np.ndarray:
    a = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    ring = centre + radius * np.stack([np.cos(a), np.sin(a)], axis=1)
    return np.concatenate([centre[None], ring])


def strip_course(
    seed: int,
    n_patches: int = 4,
    terrains=None,
    length: tuple[float, float] = (0.6, 0.9),
    width: float = 4.0,
    heading_spread: float = np.radians(5.0),
    terrain_noise: float = 0.0,
) -> CourseLayout:
    """A seeded course: ``n_patches`` strips along +x, each a different terrain than the last.

    Strip lengths are uniform in ``length`` (m); terrains are drawn from ``terrains`` (default
    all 14) with no two neighbours equal. The strips are ``width`` wide: the open-loop gait
    does not walk straight (measured: up to 1 m sideways over 2.5 m on 4-patch courses), and
    2 m wide strips let 8 of 30 walks fall off the side. The robot starts :data:`FOOTPRINT_RADIUS` + 5 cm into
    the first strip at a random ``y`` within +-0.1 m and a heading within ``heading_spread`` of
    +x; the duration is the time to reach the middle of the last strip at
    :data:`NOMINAL_SPEED`, and the last strip is long enough for :data:`MAX_SPEED`.
    """
    seed = check_seed(seed)
    if int(n_patches) != n_patches or n_patches < 1:
        raise ValueError(f"n_patches must be a positive integer, got {n_patches!r}")
    pool = list(TERRAIN_NAMES if terrains is None else terrains)
    for t in pool:
        check_terrain(t)
    if n_patches > 1 and len(set(pool)) < 2:
        raise ValueError("a course of several patches needs at least 2 terrains")
    lo, hi = float(length[0]), float(length[1])
    if not (0 < lo <= hi):
        raise ValueError(f"length must be (min, max) with 0 < min <= max, got {length}")
    rng = np.random.default_rng([seed, 7])
    names = []
    for _ in range(int(n_patches)):
        choice = [t for t in pool if not names or t != names[-1]]
        names.append(choice[int(rng.integers(len(choice)))])
    lengths = rng.uniform(lo, hi, int(n_patches))
    y0 = float(rng.uniform(-0.1, 0.1))
    heading = float(rng.uniform(-heading_spread, heading_spread))
    edges = np.concatenate([[0.0], np.cumsum(lengths)])
    x_start = FOOTPRINT_RADIUS + 0.05
    target = 0.5 * (edges[-2] + edges[-1]) if n_patches > 1 else edges[-1] - x_start
    tick = DT * CONTROL_INTERVAL
    duration = max(tick, round(max(target - x_start, 0.1) / NOMINAL_SPEED / tick) * tick)
    reach = x_start + MAX_SPEED * duration + FOOTPRINT_RADIUS + 0.05
    edges[-1] = max(edges[-1], reach)
    half = width / 2
    patches = tuple(
        Patch(t, float(a), float(b), -half, half)
        for t, a, b in zip(names, edges[:-1], edges[1:], strict=True)
    )
    return CourseLayout(
        patches, (x_start, y0), heading, round(duration, 1), terrain_noise=terrain_noise
    )


# ---------------------------------------------------------------------------------------------
# model and simulation
# ---------------------------------------------------------------------------------------------


def _smooth_field(rng: np.random.Generator, nrow: int, ncol: int) -> np.ndarray:
    """A smooth random field in [0, 1] (the recipe of the runs' fields: Gaussian filtered white
    noise, sigma :data:`~thesislib.sim.model.FIELD_SIGMA` cells)."""
    white = rng.standard_normal((nrow, ncol))
    ky = np.fft.fftfreq(nrow)[:, None]
    kx = np.fft.rfftfreq(ncol)[None, :]
    kernel = np.exp(-2.0 * (np.pi * FIELD_SIGMA) ** 2 * (kx**2 + ky**2))
    smooth = np.fft.irfft2(np.fft.rfft2(white) * kernel, s=(nrow, ncol))
    return (smooth - smooth.min()) / max(float(np.ptp(smooth)), 1e-12)


def _taper(n: int, length: float) -> np.ndarray:
    pos = np.linspace(0.0, length, n)
    d = np.minimum(pos, length - pos)
    return np.clip(d / EDGE_TAPER, 0.0, 1.0) ** 2 * (3 - 2 * np.clip(d / EDGE_TAPER, 0.0, 1.0))


@dataclass(frozen=True)
class _CourseDraw:
    features: np.ndarray  # (n_patches, 5) raw noised features
    physics: dict  # terrain_physics of them
    fields: list  # (nrow, ncol) in [0, 1] per patch, tapered
    warmup: int
    ctrl_noise: np.ndarray | None
    sensor_seed: int


def _draw_course(layout: CourseLayout, seed: int, options: RunOptions) -> _CourseDraw:
    rng = np.random.default_rng([seed, 11])
    feat_rng, field_rng, phase_rng, ctrl_rng = rng.spawn(4)
    feats = np.stack(
        [terrain_noise(p.terrain, layout.terrain_noise, seed=feat_rng) for p in layout.patches]
    )
    fields = []
    for p in layout.patches:
        nrow = int(round((p.y1 - p.y0) / FIELD_CELL)) + 1
        ncol = int(round((p.x1 - p.x0) / FIELD_CELL)) + 1
        f = _smooth_field(field_rng, nrow, ncol)
        f *= _taper(nrow, p.y1 - p.y0)[:, None] * _taper(ncol, p.x1 - p.x0)[None, :]
        fields.append(f)
    warmup = 0
    if options.random_phase:
        warmup = 30 + int(phase_rng.integers(int(np.ceil(cpg_period(options.cpg)))))
    n = layout.n_samples
    ctrl = (
        ctrl_rng.standard_normal((n, 18)) * options.control_noise
        if options.control_noise > 0
        else None
    )
    return _CourseDraw(
        features=feats,
        physics=terrain_physics(feats),
        fields=fields,
        warmup=warmup,
        ctrl_noise=ctrl,
        sensor_seed=int(rng.integers(2**63)),
    )


def course_model(layout: CourseLayout, draw: _CourseDraw | None = None) -> mujoco.MjModel:
    """The MuJoCo model of a layout: AMOS II and one heightfield geom per patch.

    Without ``draw`` the patches are flat and carry their terrains' noise-free parameters.
    """
    if draw is None:
        draw = _draw_course(layout, 0, RunOptions())
        draw.fields[:] = [np.zeros_like(f) for f in draw.fields]
    return _compile(layout, draw)


def _compile(layout: CourseLayout, draw: _CourseDraw) -> mujoco.MjModel:
    spec = _spec_template()
    floor = spec.geom("floor")
    solimp = list(floor.solimp)
    material = floor.material
    spec.delete(floor)
    spec.delete(spec.hfield("terrain"))
    for s in SENSOR_NAMES[N_ANGLES:]:
        sensor = spec.sensor(s)  # contact with any patch, not just the geom "floor"
        sensor.reftype = mujoco.mjtObj.mjOBJ_UNKNOWN
        sensor.refname = ""
    phys = draw.physics
    for i, (p, f) in enumerate(zip(layout.patches, draw.fields, strict=True)):
        amp = max(float(phys["amplitude"][i]), 1e-4)
        h = spec.add_hfield()
        h.name = f"patch{i}"
        h.nrow, h.ncol = f.shape
        h.size = [(p.x1 - p.x0) / 2, (p.y1 - p.y0) / 2, amp, 0.05]
        h.userdata = (f * 0 + 0.5).ravel().tolist()  # replaced after compiling (no normalising)
        g = spec.worldbody.add_geom()
        g.name = f"patch{i}_{p.terrain}"
        g.type = mujoco.mjtGeom.mjGEOM_HFIELD
        g.hfieldname = h.name
        g.pos = [(p.x0 + p.x1) / 2, (p.y0 + p.y1) / 2, 0.0]
        g.contype, g.conaffinity, g.priority, g.condim = 1, 2, 1, 3
        g.friction = [float(phys["friction"][i]), 0.005, 0.0001]
        g.solref = [float(phys["timeconst"][i]), float(phys["dampratio"][i])]
        g.solimp = solimp
        g.material = material
    model = spec.compile()
    for i, f in enumerate(draw.fields):
        hid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_HFIELD, f"patch{i}")
        adr = model.hfield_adr[hid]
        model.hfield_data[adr : adr + f.size] = f.ravel()
    return model


def _spec_template() -> mujoco.MjSpec:
    spec = mujoco.MjSpec.from_file(str(AMOS2_SCENE))
    return spec


def _ground_height(layout: CourseLayout, draw: _CourseDraw, xy: np.ndarray) -> np.ndarray:
    """Heightfield surface height (m) under points ``xy`` (n, 2) (0 off the ground)."""
    out = np.zeros(len(xy))
    idx = layout.patch_at(xy)
    for i, (p, f) in enumerate(zip(layout.patches, draw.fields, strict=True)):
        m = idx == i
        if not m.any():
            continue
        c = np.clip(np.rint((xy[m, 0] - p.x0) / FIELD_CELL).astype(int), 0, f.shape[1] - 1)
        r = np.clip(np.rint((xy[m, 1] - p.y0) / FIELD_CELL).astype(int), 0, f.shape[0] - 1)
        out[m] = f[r, c] * max(float(draw.physics["amplitude"][i]), 1e-4)
    return out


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
    gait_index : ndarray, shape (n_samples,), int
        Index into ``gaits`` of the gait whose command each tick sent.
    gaits : tuple of str
    mass : float
        The robot's mass (kg).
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


class GaitController:
    """The interface of a closed-loop gait controller for :func:`simulate_course`.

    The walk calls :meth:`reset` once, then after every tick :meth:`choose` with that tick's
    sensors (noise included), extra channels and CPG phase; it returns the index into
    :attr:`gaits` of the gait whose command the next tick sends. The CPG keeps its state across
    a switch and takes the new gait's weights.
    """

    gaits: tuple = ()
    initial: int = 0

    def reset(self) -> None:  # pragma: no cover - interface
        pass

    def choose(self, tick: int, values: np.ndarray, extras: dict, phase: float) -> int:
        raise NotImplementedError


def _leg_dofs(model: mujoco.MjModel) -> np.ndarray:
    jnt = model.actuator_trnid[:, 0]
    return model.jnt_dofadr[jnt].astype(int)


def _cpg_step(o: np.ndarray, cpg) -> np.ndarray:
    return np.tanh(cpg.weights @ o + cpg.biases)  # Eq 4.1, 4.2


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
        equals the open-loop walk of that gait).
    keep_trajectory : bool
        Keep ``qpos`` and ``model`` (for recordings); False saves memory in large studies.

    Returns
    -------
    CourseRun
    """
    from ..robot.gaits import get_gait

    if not isinstance(layout, CourseLayout):
        raise TypeError(f"layout must be a CourseLayout, got {type(layout).__name__}")
    if gait is not None and controller is not None:
        raise ValueError("give a gait or a controller, not both")
    seed = check_seed(seed)
    options = options or RunOptions()
    if controller is not None:
        gaits = tuple(get_gait(g) for g in controller.gaits)
        if not gaits or not 0 <= int(controller.initial) < len(gaits):
            raise ValueError("the controller needs gaits and a valid initial gait index")
        cpg0 = gaits[int(controller.initial)].cpg
    elif gait is not None:
        gaits = (get_gait(gait),)
        cpg0 = gaits[0].cpg
    else:
        gaits, cpg0 = None, options.cpg
    base = _base()
    draw = _draw_course(layout, seed, replace(options, cpg=cpg0))
    model = _compile(layout, draw)
    if model.nsensordata != base.model.nsensordata or model.nq != base.model.nq:
        raise RuntimeError("course model's sensors differ from the robot's (scene changed?)")
    n = layout.n_samples
    data = mujoco.MjData(model)
    q = base.home_qpos.copy()
    x, y = layout.start
    near = _disc(np.array(layout.start), 0.3, n=32)
    q[0:3] = (x, y, float(_ground_height(layout, draw, near).max()) + STAND_HEIGHT)
    h = layout.heading
    q[3:7] = (np.cos(h / 2), 0.0, 0.0, np.sin(h / 2))
    data.qpos[:] = q
    n_steps = n * CONTROL_INTERVAL
    noise = None
    if options.sensor_noise > 0:
        noise = _sensor_noise(n, options.sensor_noise, draw.sensor_seed)
    gait_index = np.zeros(n, dtype=np.int16)
    if controller is None:
        cpg = cpg_outputs(n, cpg0, warmup=draw.warmup)
        cmd = tripod_commands(cpg, cpg0) if gaits is None else gaits[0].commands(cpg)
        if draw.ctrl_noise is not None:
            cmd = cmd + draw.ctrl_noise
        ctrl = _targets(cmd[None], base)
        init = np.empty(mujoco.mj_stateSize(model, _STATE_SPEC))
        mujoco.mj_getState(model, data, init, _STATE_SPEC)
        state, sens = mj_rollout.rollout(model, data, init[None], ctrl, nstep=n_steps)
        state, sens = state[0], sens[0]
        rows = np.arange(CONTROL_INTERVAL - 1, n_steps, CONTROL_INTERVAL)
        values, extras = _tick_values(base, sens[rows], noise)
    else:
        state, sens, values, extras, cpg, gait_index = _closed_loop(
            model, data, base, gaits, controller, draw, n, noise
        )
    nq, nv = model.nq, model.nv
    qvel = state[:, 1 + nq : 1 + nq + nv][:, _leg_dofs(model)]
    force = sens[:, base.extra_cols["actuator_force"]]
    work = np.abs(force * qvel).sum(axis=1) * DT  # J per physics step
    energy = work.reshape(n, CONTROL_INTERVAL).sum(axis=1)
    trunk = extras["trunk_pos"].astype(float)
    period = cpg_period(cpg0)
    truth = layout.terrain_at(_smooth_path(trunk[:, :2], int(round(period))))
    reason = 0
    if not (np.isfinite(state).all() and np.isfinite(sens).all()):
        reason = 1
    elif np.abs(state[:, 0] - DT * np.arange(1, n_steps + 1)).max() > 1e-6:
        reason = 2  # MuJoCo's instability warning resets the state: time stops advancing by dt
    elif extras["trunk_zaxis"][:, 2].min() < 0.5:
        reason = 3
    elif (truth < 0).any():
        reason = 4
    rows = np.arange(CONTROL_INTERVAL - 1, n_steps, CONTROL_INTERVAL)
    return CourseRun(
        layout=layout,
        seed=seed,
        values=values,
        extras=extras,
        cpg=cpg,
        truth=truth,
        time=(rows + 1) * DT,
        reason=reason,
        features=draw.features,
        qpos=state[:, 1 : 1 + nq].copy() if keep_trajectory else None,
        model=model if keep_trajectory else None,
        energy=energy,
        gait_index=gait_index,
        gaits=tuple(g.name for g in gaits) if gaits else ("tripod",),
        mass=base.mass,
    )


def _sensor_noise(n: int, std: float, seed: int) -> np.ndarray:
    """The sensor noise of a walk, (n, 24): what ``_add_sensor_noise`` adds (same draws)."""
    from ..robot.sensors import sensor_ranges

    rng = np.random.default_rng([seed, 1])
    r = sensor_ranges()
    return rng.standard_normal((n, len(SENSOR_NAMES))) * std * (r[:, 1] - r[:, 0])


def _tick_values(base, s: np.ndarray, noise: np.ndarray | None):
    """Sensors (n, 24) float32 and extras of sensordata rows ``s`` (n, nsensordata)."""
    values = np.empty((len(s), len(SENSOR_NAMES)), np.float32)
    values[:, :N_ANGLES] = angle_units(s[:, base.sensor_cols[:N_ANGLES]], base.angle_limits)
    found, dist = s[:, base.foot_found_cols], s[:, base.foot_dist_cols]
    values[:, N_ANGLES:] = foot_contact_units(found, dist, base.foot_radius)
    extras = {k: s[:, c].astype(np.float32) for k, c in base.extra_cols.items()}
    extras["foot_depth"] = np.where(found > 0, np.maximum(-dist, 0.0), 0.0).astype(np.float32)
    if noise is not None:
        v = values + noise
        v[:, N_ANGLES:] = np.clip(v[:, N_ANGLES:], 0.0, 1.0)
        values = v.astype(np.float32)
    return values, extras


def _closed_loop(model, data, base, gaits, controller, draw, n, noise):
    """Step the walk tick by tick, the controller choosing each tick's gait."""
    nstate = mujoco.mj_stateSize(model, _STATE_SPEC)
    n_steps = n * CONTROL_INTERVAL
    state = np.empty((n_steps, nstate))
    sens = np.empty((n_steps, model.nsensordata))
    cpgs = [g.cpg for g in gaits]
    g = int(controller.initial)
    o = np.array([cpgs[g].o1, cpgs[g].o2], dtype=float)
    for _ in range(draw.warmup):
        o = _cpg_step(o, cpgs[g])
    cur = base.home_ctrl.copy()
    dmax = MAX_JOINT_SPEED * DT
    values = np.empty((n, len(SENSOR_NAMES)), np.float32)
    extras = {k: np.empty((n, c), np.float32) for k, c in EXTRA_NAMES.items()}
    cpg_out = np.empty((n, 2))
    gait_index = np.empty(n, dtype=np.int16)
    controller.reset()
    for k in range(n):
        o = _cpg_step(o, cpgs[g])
        cpg_out[k] = o
        gait_index[k] = g
        cmd = gaits[g].commands(o[None])[0]
        if draw.ctrl_noise is not None:
            cmd = cmd + draw.ctrl_noise[k]
        goal = motor_to_angle(cmd, base.ctrl_low, base.ctrl_high)
        for j in range(CONTROL_INTERVAL):
            cur += np.clip(goal - cur, -dmax, dmax)
            data.ctrl[:] = cur
            mujoco.mj_step(model, data)
            i = k * CONTROL_INTERVAL + j
            mujoco.mj_getState(model, data, state[i], _STATE_SPEC)
            sens[i] = data.sensordata
        v, ex = _tick_values(base, sens[i][None], None if noise is None else noise[k : k + 1])
        values[k] = v[0]
        for key, a in ex.items():
            extras[key][k] = a[0]
        phase = float(np.arctan2(o[1], o[0]))
        g = int(controller.choose(k, values[k], {key: a[k] for key, a in extras.items()}, phase))
        if not 0 <= g < len(gaits):
            raise ValueError(f"controller chose gait {g}; it has {len(gaits)}")
    return state, sens, values, extras, cpg_out, gait_index
