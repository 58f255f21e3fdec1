"""Single-terrain walks of CPG gaits and what each costs (cached batches).

- :func:`walk_layout`: one square patch of a terrain, the start at its centre, large enough for
  :data:`SPEED_BOUND` in any direction.
- :func:`walk_metrics`: one walk's outcome by the **fall rule** and the **mission rule** (below),
  its electrical energy (by part), mechanical work, distance, time, foot slip.
- :func:`walk_batch`: walks of (gait, seed) pairs on one terrain, simulated in one rollout and
  cached in the store (one entry per batch: an interrupted study resumes batch by batch);
  optionally with the walks cut into pieces as training runs of an online classifier.

**Fall rule** (fixed before any result): a walk falls at the first tick at which the trunk's up
axis tilts more than :data:`FALL_TILT` degrees from the vertical (the simulator's flip test). A
walk also fails when the simulation breaks down (non-finite or unstable state) or when the trunk
leaves the patch. **Mission rule**: a failed walk (a fall included) delivers no distance; the
energy it spent until it failed is paid all the same. A cost in J per metre is the energy of
all walks over the metres of the walks that did not fail (:mod:`.stats`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

from ... import store
from ...checks import check_number, check_seed
from ...config import data_dir
from ...robot.gaits import Gait, get_gait
from ...robot.servo import SERVO
from ...sim import REALISTIC_OPTIONS, RunOptions, model_hash
from ...sim.course import FOOTPRINT_RADIUS, MAX_DURATION, CourseLayout, Patch
from ...sim.walk import simulate_courses
from ...terrains import TERRAIN_NAMES, check_terrain
from ..online.data import EXTRA_NOISE_SCALE, RealisticRuns, noised_extras
from .budget import SETTLE

__all__ = [
    "SPEED_BOUND",
    "FALL_TILT",
    "TICK",
    "METRICS",
    "walk_layout",
    "walk_metrics",
    "WalkBatch",
    "walk_batch",
]

_VERSION = 2
TICK = 0.1  # s, the control interval
#: m/s, the speed a walk's patch is sized for (the fastest gait measured walked 0.27 m/s on
#: concrete; a faster walk that leaves its patch fails, counted apart from falls)
SPEED_BOUND = 0.4
#: degrees: a fall is a trunk tilted beyond this (up axis z < cos 60 deg = 0.5, the simulator's
#: flip test of :data:`~thesislib.sim.walk.COURSE_DROP_REASONS`)
FALL_TILT = 60.0
#: The columns of :func:`walk_metrics` besides ``terrain, gait, seed``.
METRICS = (
    "fell",
    "error",
    "off",
    "failed",
    "end_tick",
    "distance",
    "walked",
    "time",
    "electrical",
    "copper",
    "motion",
    "idle",
    "mechanical",
    "slip",
    "beyond",
    "tau_p99",
)


def walk_layout(
    terrain: str, duration: float, heading: float = 0.0, speed: float = SPEED_BOUND
) -> CourseLayout:
    """One square patch of ``terrain`` centred on the start, ``speed x duration`` plus the
    footprint from the start to every edge."""
    check_terrain(terrain)
    # checked here, before the patch is sized from them (else a bad value reads as bad bounds)
    check_number(duration, "duration", maximum=MAX_DURATION, above=0.0, hint="seconds of walking")
    check_number(speed, "speed", above=0.0, hint="the fastest the patch allows (m/s)")
    check_number(heading, "heading", hint="radians")
    reach = speed * duration + FOOTPRINT_RADIUS + 0.1
    return CourseLayout((Patch(terrain, -reach, reach, -reach, reach),), (0.0, 0.0), heading,
                        duration)  # fmt: skip


def _heading(seed: int) -> float:
    return float(np.random.default_rng([seed, 3]).uniform(-np.pi, np.pi))


def _first(mask: np.ndarray) -> int:
    i = np.flatnonzero(mask)
    return int(i[0]) if len(i) else -1


def walk_metrics(run, settle: float = SETTLE) -> dict:
    """A walk's outcome (module docstring) over its ticks after ``settle`` s.

    Returns a dict of :data:`METRICS`: ``fell`` / ``error`` / ``off`` / ``failed`` (bool),
    ``end_tick`` (the first tick no longer counted: the fall, the breakdown, leaving the patch,
    else the walk's length), ``distance`` (m, the trunk's progress along its start heading from
    the first counted tick to the last, at least 0: a gait that curves or walks backwards
    delivers only what it made along its line, as on a course), ``walked`` (m, the trunk's path
    sampled once a second: the exposure of falls and slip per 100 m), ``time`` (s), ``electrical`` (J, = ``copper + motion +
    idle``), ``mechanical`` (J, absolute work), ``slip`` (m: horizontal distance slid by feet in
    contact at two consecutive ticks, summed over the feet), ``beyond`` (share of joint-steps
    beyond the servo's torque-speed envelope) and ``tau_p99`` (N m, 99th percentile of
    |torque| at the ticks).
    """
    n = len(run.truth)
    settle = check_number(settle, "settle", minimum=0.0, hint="seconds not counted at the start")
    skip = int(round(settle / TICK))
    if not 0 <= skip < n - 1:
        raise ValueError(f"settle ({settle} s) must leave at least 2 ticks of a {n}-tick walk")
    z = run.extras["trunk_zaxis"][:, 2].astype(float)
    fall = _first(~(z >= np.cos(np.radians(FALL_TILT))))  # NaN counts as a fall's tilt too
    error = run.reason in (1, 2)
    off = _first(run.truth < 0)
    ends = [t for t in (fall, off) if t >= 0]
    end = min(ends) if ends else n
    if error:
        end = min(end, run.sound_ticks)
    fell = fall >= 0 and fall == end
    end = max(end, skip + 1)
    ticks = slice(skip, end)
    p = run.extras["trunk_pos"][:, :2].astype(float)
    h = run.layout.heading
    progress = float(np.dot(p[end - 1] - p[skip], [np.cos(h), np.sin(h)]))
    path = p[skip:end:10] if (end - 1 - skip) % 10 == 0 else np.vstack([p[skip:end:10], p[end - 1]])
    walked = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
    parts = np.nan_to_num(run.electrical_parts[ticks]).sum(axis=0)
    feet = run.extras["foot_pos"].reshape(n, 6, 3)[:, :, :2].astype(float)
    contact = run.extras["foot_depth"] > 0
    both = contact[skip + 1 : end] & contact[skip : end - 1]
    step = np.linalg.norm(np.diff(feet[skip:end], axis=0), axis=2)
    tau = np.abs(run.extras["actuator_force"][ticks].astype(float))
    return {
        "fell": bool(fell),
        "error": bool(error),
        "off": bool(off >= 0 and off == end and not fell),
        "failed": bool(fell or error or (off >= 0 and off == end)),
        "end_tick": int(end),
        "distance": max(progress, 0.0),
        "walked": walked,
        "time": (end - 1 - skip) * TICK,
        "electrical": float(parts.sum()),
        "copper": float(parts[0]),
        "motion": float(parts[1]),
        "idle": float(parts[2]),
        "mechanical": float(np.nan_to_num(run.energy[ticks]).sum()),
        "slip": float(np.nan_to_num(step[both]).sum()),
        "beyond": float(np.nanmean(run.beyond_envelope[ticks])),
        "tau_p99": float(np.nanpercentile(tau, 99)) if np.isfinite(tau).any() else np.nan,
    }


@dataclass(frozen=True)
class WalkBatch:
    """The walks of one :func:`walk_batch` call.

    Attributes
    ----------
    metrics : DataFrame
        One row per walk: ``terrain, gait, seed`` and :data:`METRICS`.
    runs : RealisticRuns or None
        The walks cut into pieces (when asked): training runs of the gait's online classifier.
    """

    metrics: pd.DataFrame
    runs: RealisticRuns | None = None


def _pieces(run, metrics: dict, piece_ticks: int, options: RunOptions):
    """Pieces of ``piece_ticks`` ticks from the walk's start that end before it failed."""
    out = []
    last = metrics["end_tick"] if metrics["failed"] else len(run.truth)
    extras = noised_extras(run.extras, run.seed, options.sensor_noise)
    phase = run.phase
    for a in range(0, last - piece_ticks + 1, piece_ticks):
        sl = slice(a, a + piece_ticks)
        out.append((run.values[sl], {k: v[sl] for k, v in extras.items()}, phase[sl]))
    return out


def walk_batch(
    gaits,
    terrain: str,
    seeds,
    duration: float,
    options: RunOptions = REALISTIC_OPTIONS,
    *,
    piece: float | None = None,
    refresh: bool = False,
) -> WalkBatch:
    """Walks on ``terrain``: ``gaits[i]`` with seed ``seeds[i]`` for ``duration`` s (plus the
    settling time) each, heading drawn from the seed; cached.

    ``gaits`` is one gait (a :class:`~thesislib.robot.gaits.Gait` or a name) for every seed or
    one per seed. With ``piece`` (s; one gait only) the walks also come back cut into pieces as
    :class:`~thesislib.experiments.online.data.RealisticRuns` (noised extras, CPG phase).
    """
    check_terrain(terrain)
    check_number(duration, "duration", 0.1, 3600.0)
    seeds = [check_seed(s) for s in seeds]
    if not seeds:
        raise ValueError("seeds must not be empty")
    one = isinstance(gaits, Gait | str)
    glist = [get_gait(gaits)] * len(seeds) if one else [get_gait(g) for g in gaits]
    if len(glist) != len(seeds):
        raise ValueError(f"give one gait or one per seed: {len(glist)} gaits, {len(seeds)} seeds")
    if piece is not None and len({g for g in glist}) != 1:
        raise ValueError("pieces (training runs) need walks of one gait")
    total = round(duration + SETTLE, 1)
    piece_ticks = None if piece is None else int(round(piece / TICK))
    cfg = {
        "gaits": [asdict(g) for g in glist],
        "terrain": terrain,
        "seeds": seeds,
        "duration": total,
        "options": asdict(options),
        "settle": SETTLE,
        "fall_tilt": FALL_TILT,
        "speed_bound": SPEED_BOUND,
        "servo": asdict(SERVO),
        "model": model_hash(),
        "piece": piece_ticks,
        "extra_noise": EXTRA_NOISE_SCALE if piece is not None else None,
    }

    def compute() -> WalkBatch:
        layouts = [walk_layout(terrain, total, _heading(s)) for s in seeds]
        runs = simulate_courses(layouts, seeds, options, gait=glist)
        rows, pieces = [], []
        for g, s, run in zip(glist, seeds, runs, strict=True):
            m = walk_metrics(run)
            rows.append({"terrain": terrain, "gait": g.name, "seed": s, **m})
            if piece_ticks is not None:
                pieces += [(s, *p) for p in _pieces(run, m, piece_ticks, options)]
        training = None
        if piece_ticks is not None:
            training = _as_runs(pieces, terrain, options, cfg)
        return WalkBatch(pd.DataFrame(rows), training)

    name = f"walks-{terrain}-{glist[0].name}" if one else f"walks-{terrain}-{len(glist)}gaits"
    return store.cached(
        data_dir() / "gait",
        name,
        stage="gait_walks",
        version=_VERSION,
        config=cfg,
        compute=compute,
        encode=_encode,
        decode=lambda e: _decode(e, terrain, options, cfg),
        refresh=refresh,
    )


def _as_runs(pieces, terrain, options, cfg) -> RealisticRuns:
    n = len(pieces)
    ticks = int(cfg["piece"])
    return RealisticRuns(
        values=np.stack([p[1] for p in pieces]) if n else np.zeros((0, ticks, 24), np.float32),
        extras={
            k: (np.stack([p[2][k] for p in pieces]) if n else np.zeros((0, ticks, 0), np.float32))
            for k in EXTRA_NOISE_SCALE
        },
        phase=np.stack([p[3] for p in pieces]) if n else np.zeros((0, ticks)),
        y=np.full(n, TERRAIN_NAMES.index(terrain)),
        run_seed=np.array([p[0] for p in pieces], dtype=np.uint64),
        options=options,
        config=cfg,
    )


def _encode(b: WalkBatch) -> store.Entry:
    df = b.metrics
    arrays = {"seed": df.seed.to_numpy(np.int64)}
    for k in METRICS:
        arrays[k] = df[k].to_numpy()
    meta = {"gait": df.gait.tolist()}
    if b.runs is not None:
        r = b.runs
        arrays |= {"values": r.values, "phase": r.phase, "run_seed": r.run_seed}
        arrays |= {f"extra_{k}": v for k, v in r.extras.items()}
    return store.Entry(arrays=arrays, meta=meta)


def _decode(e: store.Entry, terrain, options, cfg) -> WalkBatch:
    a = e.arrays
    df = pd.DataFrame({"terrain": terrain, "gait": e.meta["gait"], "seed": a["seed"]})
    for k in METRICS:
        df[k] = a[k]
    runs = None
    if "values" in a:
        runs = RealisticRuns(
            values=a["values"],
            extras={k: a[f"extra_{k}"] for k in EXTRA_NOISE_SCALE},
            phase=a["phase"],
            y=np.full(len(a["values"]), TERRAIN_NAMES.index(terrain)),
            run_seed=a["run_seed"],
            options=options,
            config=cfg,
        )
    return WalkBatch(df, runs)
