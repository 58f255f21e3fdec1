"""Grounds of terrain patches: seeded multi-terrain courses (online classification).

A :class:`CourseLayout` is a ground made of rectangular :class:`Patch` es, each one terrain of
Table 4.3 with its own MuJoCo geom: a heightfield of its own (the runs' terraced ground,
:func:`~thesislib.sim.model.terraced_field`, seeded per patch and scaled by the terrain's
height; patches meet with the steps of their terraces, as two plateaus do) with the contact
pairs of :func:`~thesislib.sim.physics.terrain_physics`, 5 mm above the ground plane, which
carries the robot where a patch is too soft and outside the patches.
The layout also fixes the robot's start pose and the duration. :func:`strip_course` draws a
seeded layout: strips across the walking direction, a random start pose in the first strip.

:func:`~thesislib.sim.course_build.course_model` compiles a layout into a MuJoCo model (AMOS II
and one heightfield geom per patch); :func:`thesislib.sim.walk.simulate_course` walks the robot
across it.

Bad layouts are refused before any simulation (:class:`ValueError` / :class:`TypeError` naming
the problem): an unknown terrain, a bound, start, heading or duration that is no finite number,
patches that overlap, a start pose whose footprint is not on the ground, a straight path at
:data:`MAX_SPEED` for the duration that leaves the ground (checked exactly against the union of
the patches: a gap of any width across the path is found), more than :data:`MAX_PATCHES`
patches, more than :data:`MAX_GROUND_CELLS` heightfield cells, or a walk longer than
:data:`MAX_DURATION`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..checks import check_count, check_number, check_seed, check_vector
from ..terrains import TERRAIN_NAMES, check_terrain, check_terrain_noise
from .ground import Ground
from .model import (
    CONTROL_INTERVAL,
    DT,
    FIELD_CELL,
)

__all__ = [
    "Patch",
    "CourseLayout",
    "MAX_SPEED",
    "FOOTPRINT_RADIUS",
    "NOMINAL_SPEED",
    "MAX_PATCHES",
    "MAX_GROUND_CELLS",
    "MAX_DURATION",
    "STRIP_LENGTH",
    "OUTDOOR_LENGTH",
    "OUTDOOR_WIDTH",
    "OUTDOOR_BEHIND",
    "strip_course",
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
#: Most patches in a layout (one MuJoCo geom and heightfield each; the studies' courses have 1-4,
#: a 100-patch strip course is 60-90 m long).
MAX_PATCHES = 100
#: Most heightfield cells (0.098 m, :data:`~thesislib.sim.model.FIELD_CELL`) over all patches: a
#: ground of about 200 m x 200 m, 32 MB of float64 fields (and MuJoCo's float32 copy). Larger
#: grounds are refused naming the largest patch before anything is allocated.
MAX_GROUND_CELLS = 4_000_000
#: Longest walk (s): one hour, 36,000 ticks and 360,000 physics steps (the trajectory alone is
#: 72 MB); the studies walk 5-60 s.
MAX_DURATION = 3600.0
#: strip_course's default strip length (m): barely longer than the footprint plus one 40-tick
#: window (a stress case; the gait missions walk it). Outdoor patches are metres long:
STRIP_LENGTH = (0.6, 0.9)
OUTDOOR_LENGTH = (2.0, 6.0)
#: Width (m) of outdoor courses: the open-loop gait turns 20-70 degrees per 5 s on gravel, rock
#: and sand (lateral drift up to 7 m in 200-370 s on 8 courses of 4 patches of 2-6 m); and ground
#: behind the start (m), so that a robot that turns round does not fall off the back.
OUTDOOR_WIDTH = 30.0
OUTDOOR_BEHIND = 5.0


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
        for k in ("x0", "x1", "y0", "y1"):
            check_number(getattr(self, k), f"patch {self.terrain}: {k}", hint="a bound in metres")
        if not (self.x1 - self.x0 >= 2 * FIELD_CELL and self.y1 - self.y0 >= 2 * FIELD_CELL):
            raise ValueError(
                f"patch {self.terrain}: needs x0 < x1 and y0 < y1, at least "
                f"{2 * FIELD_CELL} m apart, got x [{self.x0}, {self.x1}], y [{self.y0}, {self.y1}]"
            )
        if self.n_cells > MAX_GROUND_CELLS:
            raise ValueError(
                f"patch {self.terrain} x [{self.x0}, {self.x1}], y [{self.y0}, {self.y1}] is too "
                f"large: {self.n_cells:.3g} heightfield cells of {FIELD_CELL} m, at most "
                f"{MAX_GROUND_CELLS:,} (MAX_GROUND_CELLS, a 100 m x 100 m ground)"
            )

    @property
    def n_cells(self) -> int:
        """Heightfield cells of the patch (rows x columns at :data:`FIELD_CELL`)."""
        nrow = int(round((float(self.y1) - float(self.y0)) / FIELD_CELL)) + 1
        ncol = int(round((float(self.x1) - float(self.x0)) / FIELD_CELL)) + 1
        return nrow * ncol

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
        if isinstance(self.patches, Patch):
            raise TypeError(
                "patches must be a sequence of Patch: a layout of one patch is (patch,)"
            )
        if isinstance(self.patches, str | bytes) or not hasattr(self.patches, "__iter__"):
            raise TypeError(
                f"patches must be a sequence of Patch, got {type(self.patches).__name__} "
                f"{self.patches!r:.80}"
            )
        patches = tuple(self.patches)
        object.__setattr__(self, "patches", patches)
        if not patches or not all(isinstance(p, Patch) for p in patches):
            raise ValueError("a layout needs at least one Patch (thesislib.sim.course.Patch)")
        if len(patches) > MAX_PATCHES:
            raise ValueError(f"a layout has at most {MAX_PATCHES} patches, got {len(patches)}")
        cells = sum(p.n_cells for p in patches)
        if cells > MAX_GROUND_CELLS:
            big = max(range(len(patches)), key=lambda i: patches[i].n_cells)
            raise ValueError(
                f"the layout's ground is too large: {cells:,} heightfield cells, at most "
                f"{MAX_GROUND_CELLS:,} (MAX_GROUND_CELLS); the largest is patch {big} "
                f"({patches[big].terrain}, {patches[big].n_cells:,} cells)"
            )
        check_terrain_noise(self.terrain_noise)
        start = check_vector(self.start, "start", 2, hint="the trunk's start (x, y) in metres")
        object.__setattr__(self, "start", start)
        check_number(self.heading, "heading", hint="the start heading in radians")
        tick = DT * CONTROL_INTERVAL
        check_number(
            self.duration, "duration", maximum=MAX_DURATION, above=0.0,
            hint=f"seconds of walking, a multiple of the {tick:g} s control interval",
        )  # fmt: skip
        steps = self.duration / tick
        if steps < 1 or abs(steps - round(steps)) > 1e-6:
            raise ValueError(
                f"duration must be a positive multiple of {tick} s, got {self.duration!r}"
            )
        for i, a in enumerate(patches):
            for j in range(i + 1, len(patches)):
                b = patches[j]
                if min(a.x1, b.x1) > max(a.x0, b.x0) and min(a.y1, b.y1) > max(a.y0, b.y0):
                    raise ValueError(
                        f"patches {i} ({a.terrain}) and {j} ({b.terrain}) overlap: x "
                        f"[{a.x0}, {a.x1}] / [{b.x0}, {b.x1}], y [{a.y0}, {a.y1}] / "
                        f"[{b.y0}, {b.y1}]"
                    )
        ground = Ground([(p.x0, p.x1, p.y0, p.y1) for p in patches])
        hole = ground.uncovered(start, start, FOOTPRINT_RADIUS)
        if hole:
            raise ValueError(
                f"the robot's start footprint (radius {FOOTPRINT_RADIUS} m around {start}) is "
                f"not on the ground: every point within it must lie on a patch ({hole})"
            )
        reach = MAX_SPEED * self.duration
        end = (start[0] + reach * np.cos(self.heading), start[1] + reach * np.sin(self.heading))
        hole = ground.uncovered(start, end, FOOTPRINT_RADIUS)
        if hole:
            raise ValueError(
                f"the layout leaves the robot off the ground: walking {self.duration:g} s at up "
                f"to {MAX_SPEED} m/s from {start} with heading {self.heading:.3f} rad "
                f"({reach:.2f} m) the footprint leaves the patches ({hole})"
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
    length: tuple[float, float] = STRIP_LENGTH,
    width: float = 4.0,
    heading_spread: float = np.radians(5.0),
    terrain_noise: float = 0.0,
    behind: float = 0.0,
) -> CourseLayout:
    """A seeded course: ``n_patches`` strips along +x, each a different terrain than the last.

    Strip lengths are uniform in ``length`` (m); terrains are drawn from ``terrains`` (default
    all 14) with no two neighbours equal. The strips are ``width`` wide: the open-loop gait
    does not walk straight (measured: up to 1 m sideways over 2.5 m on 4-patch courses), and
    2 m wide strips let 8 of 30 walks fall off the side. The robot starts :data:`FOOTPRINT_RADIUS` + 5 cm into
    the first strip at a random ``y`` within +-0.1 m and a heading within ``heading_spread`` of
    +x; the duration is the time to reach the middle of the last strip at
    :data:`NOMINAL_SPEED`, and the last strip is long enough for :data:`MAX_SPEED`. ``behind``
    (m) extends the first strip behind its start (its drawn length counts from 0); outdoor
    courses use :data:`OUTDOOR_LENGTH`, :data:`OUTDOOR_WIDTH` and :data:`OUTDOOR_BEHIND`. Bad
    lengths (not finite, ``min <= 0``, ``max < min``) raise ``ValueError`` naming the value.
    """
    seed = check_seed(seed)
    n_patches = check_count(n_patches, "n_patches", maximum=MAX_PATCHES)
    if isinstance(terrains, str):
        terrains = (terrains,)
    if terrains is not None and not hasattr(terrains, "__iter__"):
        raise TypeError(f"terrains must be terrain names, got {terrains!r}")
    pool = list(TERRAIN_NAMES if terrains is None else terrains)
    for t in pool:
        check_terrain(t)
    if not pool:
        raise ValueError("terrains is empty: give terrain names (default: all 14)")
    if n_patches > 1 and len(set(pool)) < 2:
        raise ValueError(
            f"a course of several patches needs at least 2 terrains, got terrains={pool}"
        )
    lo, hi = check_vector(length, "length", 2, hint="(min, max) strip length in metres")
    if not (0 < lo <= hi):
        raise ValueError(
            f"length must be (min, max) strip lengths in metres with 0 < min <= max, got "
            f"{tuple(length)}" + (": max < min" if lo > 0 and hi < lo else ": min <= 0")
        )
    width = check_number(width, "width", above=0.0, hint="the strips' width in metres")
    behind = check_number(behind, "behind", 0.0, hint="metres of ground behind the first strip")
    heading_spread = check_number(
        heading_spread, "heading_spread", 0.0, np.pi, hint="radians either side of +x"
    )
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
    if behind > 0:
        edges[0] = -behind
    patches = tuple(
        Patch(t, float(a), float(b), -half, half)
        for t, a, b in zip(names, edges[:-1], edges[1:], strict=True)
    )
    return CourseLayout(
        patches, (x_start, y0), heading, round(duration, 1), terrain_noise=terrain_noise
    )
