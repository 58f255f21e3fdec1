"""Data of the online terrain classification (beyond the thesis; notebook 11).

- :data:`ONLINE_BUDGETS` / :func:`online_budget`: every count of the online experiments per
  scale (nothing else sets one).
- :func:`realistic_runs`: single-terrain runs under a protocol (default the realistic one,
  :data:`~thesislib.sim.REALISTIC_OPTIONS`), cached in the store, with the CPG phase of every
  tick (the controller's own knowledge) and the extra channels, noised like the sensors
  (:data:`EXTRA_NOISE_SCALE`).
- :func:`channels`: a run's channel matrix for a channel set of :data:`CHANNEL_SETS`.
- :func:`window_data`: windows of a given length cut from the runs, as phase-folded features
  (:mod:`thesislib.features.online`) or as the thesis's raw vectors (Eq 4.6, Fig 4.14).
- :func:`run_split`: the train / validation / test *runs* of an observation (windows of one run
  never straddle two splits), identical for every classifier.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np

from ... import store
from ...checks import check_count, check_number, check_seed, check_type
from ...config import data_dir, get_scale
from ...features.online import N_PHASE_BINS, cpg_phase, window_features
from ...features.vectors import normalise
from ...robot.cpg import cpg_outputs
from ...robot.sensors import SENSOR_NAMES, sensor_ranges
from ...sim import REALISTIC_OPTIONS, RunOptions, draw_runs, model_hash, simulate
from ...terrains import TERRAIN_NAMES, check_terrain
from ..terrain.classifiers import observation_split

__all__ = [
    "OnlineBudget",
    "ONLINE_BUDGETS",
    "online_budget",
    "CHANNEL_SETS",
    "EXTRA_NOISE_SCALE",
    "RealisticRuns",
    "realistic_runs",
    "channels",
    "channel_names",
    "check_walk_values",
    "window_starts",
    "window_data",
    "run_split",
    "runs_entry",
    "runs_from_entry",
    "noised_extras",
]

_VERSION = 1


@dataclass(frozen=True)
class OnlineBudget:
    """Every count of the online experiments at one scale.

    Attributes
    ----------
    name : str
    runs_per_terrain : int
        Realistic 10 s training/test runs per terrain.
    observations : int
        Re-splits of the runs (80/10/10 by run, seeded) per comparison.
    epochs, patience : int
        kitt_nn: at most ``epochs``, early stop after ``patience`` epochs without a better
        validation accuracy (best weights kept).
    mlp_epochs, forest_trees : int
    window_lengths : tuple of int
        The accuracy-against-window-length study.
    courses : int
        Seeded multi-patch courses of the online evaluation.
    course_patches : int
        Patches per course.
    walk_seconds : float
        Duration of the long single-terrain walks (false switches, unseen heightfields).
    walks_per_terrain : int
        Long walks per terrain.
    study_windows : tuple of int
        Window lengths (ticks) of the course study (each trains a classifier).
    unseen_runs : int
        Fresh runs per terrain and unseen condition.
    """

    name: str
    runs_per_terrain: int
    observations: int
    epochs: int
    patience: int
    mlp_epochs: int
    forest_trees: int
    window_lengths: tuple[int, ...]
    courses: int
    course_patches: int
    walk_seconds: float = 60.0
    walks_per_terrain: int = 3
    study_windows: tuple[int, ...] = (10, 20, 40)
    unseen_runs: int = 20

    def __post_init__(self):
        for f in ("runs_per_terrain", "observations", "epochs", "patience", "mlp_epochs",
                  "forest_trees", "courses", "course_patches"):  # fmt: skip
            check_count(getattr(self, f), f"OnlineBudget.{f}")
        lengths = self.window_lengths
        if isinstance(lengths, int | str) or not hasattr(lengths, "__iter__") or not lengths:
            raise ValueError(
                f"OnlineBudget.window_lengths must be a tuple of ticks, got {lengths!r}"
            )
        for w in lengths:
            check_count(w, "OnlineBudget.window_lengths entry")
        for f in ("walks_per_terrain", "unseen_runs"):
            check_count(getattr(self, f), f"OnlineBudget.{f}")
        check_number(self.walk_seconds, "OnlineBudget.walk_seconds", above=0.0, hint="seconds")
        if isinstance(self.study_windows, int | str) or not self.study_windows:
            raise ValueError(
                f"OnlineBudget.study_windows must be a tuple of ticks, got {self.study_windows!r}"
            )
        for w in self.study_windows:
            check_count(w, "OnlineBudget.study_windows entry")


ONLINE_BUDGETS: dict[str, OnlineBudget] = {
    "quick": OnlineBudget(
        name="quick",
        runs_per_terrain=12,
        observations=1,
        epochs=30,
        patience=8,
        mlp_epochs=30,
        forest_trees=60,
        window_lengths=(10, 40),
        courses=2,
        course_patches=3,
        walk_seconds=12.0,
        walks_per_terrain=1,
        study_windows=(10, 40),
        unseen_runs=2,
    ),
    "full": OnlineBudget(
        name="full",
        runs_per_terrain=200,
        observations=3,
        epochs=200,
        patience=15,
        mlp_epochs=30,
        forest_trees=100,
        window_lengths=(5, 10, 20, 40, 60, 80),
        courses=12,
        course_patches=4,
        walks_per_terrain=1,
    ),
}


def online_budget(scale=None) -> OnlineBudget:
    """The :class:`OnlineBudget` of ``scale`` (a name or a Scale; default ``$SCALE``)."""
    name = getattr(scale, "name", scale)
    return ONLINE_BUDGETS[get_scale(name).name]


#: Channel sets: the 24 sensors of Table 4.1, plus the actuator torques (servo current
#: sensing), plus the trunk IMU (accelerometer and gyroscope).
CHANNEL_SETS: dict[str, tuple[str, ...]] = {
    "thesis": ("sensors",),
    "foot": ("foot",),
    "angle": ("angle",),
    "thesis+force": ("sensors", "actuator_force"),
    "thesis+imu": ("sensors", "imu_accel", "imu_gyro"),
    "thesis+force+imu": ("sensors", "actuator_force", "imu_accel", "imu_gyro"),
}

#: Noise of the extra channels, as ``sensor_noise`` x this scale (their units per unit of the
#: sensors' Table 4.1 range): a torque sensor's range is the servo's force range (+-19.6 N m,
#: amos2.xml), an accelerometer's +-2 g (39 m/s^2), a gyroscope's
#: +-250 deg/s (8.7 rad/s). At the realistic sensor noise 0.01 that is 0.39 N m, 0.39 m/s^2
#: and 0.087 rad/s.
EXTRA_NOISE_SCALE: dict[str, float] = {
    "actuator_force": 39.2,
    "imu_accel": 39.0,
    "imu_gyro": 8.7,
}


@dataclass(frozen=True)
class RealisticRuns:
    """Single-terrain runs with the CPG phase of every tick.

    Attributes
    ----------
    values : ndarray, shape (n, 100, 24), float32
        Table 4.1's sensors (sensor noise included).
    extras : dict of str -> ndarray, shape (n, 100, k), float32
        ``actuator_force``, ``imu_accel``, ``imu_gyro``, noised (:data:`EXTRA_NOISE_SCALE`).
    phase : ndarray, shape (n, 100)
        CPG phase of each tick (rad).
    y : ndarray, shape (n,), int
        Terrain index (:data:`~thesislib.terrains.TERRAIN_NAMES`).
    run_seed : ndarray, shape (n,), uint64
    options : RunOptions
    config : dict
        What produced the runs (their cache key's configuration).
    """

    values: np.ndarray
    extras: dict
    phase: np.ndarray
    y: np.ndarray
    run_seed: np.ndarray
    options: RunOptions
    config: dict = None

    def __post_init__(self):
        v, ph, y = np.shape(self.values), np.shape(self.phase), np.shape(self.y)
        if len(v) != 3 or v[2] != len(SENSOR_NAMES) or ph != v[:2] or y != v[:1]:
            raise ValueError(
                f"RealisticRuns needs values (n, ticks, {len(SENSOR_NAMES)}), phase (n, ticks) and "
                f"y (n,); got values {v}, phase {ph}, y {y}"
            )
        if np.shape(self.run_seed) != v[:1]:
            raise ValueError(f"run_seed must be (n,) = {v[:1]}, got {np.shape(self.run_seed)}")
        if not isinstance(self.extras, dict):
            raise TypeError(
                f"extras must be a dict of (n, ticks, k) arrays, got {self.extras!r:.80}"
            )
        for k, a in self.extras.items():
            if np.shape(a)[:2] != v[:2] or np.ndim(a) != 3:
                raise ValueError(
                    f"extras[{k!r}] must be (n, ticks, k) = {v[:2]} + (k,), got {np.shape(a)}"
                )
        check_type(self.options, "options", RunOptions)

    def __len__(self) -> int:
        return len(self.y)


def realistic_runs(
    runs_per_terrain: int,
    seed: int = 0,
    options: RunOptions = REALISTIC_OPTIONS,
    terrains=TERRAIN_NAMES,
    *,
    terrain_noise: float = 0.0,
    progress: bool = False,
    refresh: bool = False,
    cache: bool = True,
) -> RealisticRuns:
    """``runs_per_terrain`` runs of every terrain under ``options`` at ``terrain_noise``
    (default none), cached in the store (``cache=False``: simulated, not stored).

    Runs are seeded by :func:`~thesislib.sim.run_seeds` with base ``seed`` (use seeds that no
    other study trains on for fresh test runs); failed runs are left out.
    """
    seed = check_seed(seed)
    runs_per_terrain = check_count(runs_per_terrain, "runs_per_terrain")
    terrains = (terrains,) if isinstance(terrains, str) else tuple(terrains)
    for t in terrains:
        check_terrain(t)
    check_type(options, "options", RunOptions)
    from ...terrains import check_terrain_noise

    terrain_noise = check_terrain_noise(terrain_noise)
    cfg = {
        "runs": int(runs_per_terrain),
        "seed": seed,
        "options": asdict(options),
        "terrains": list(terrains),
        "model": model_hash(),
        "extra_noise": EXTRA_NOISE_SCALE,
    }
    if terrain_noise:
        cfg["terrain_noise"] = terrain_noise  # (absent at 0: the stored runs' keys unchanged)
    sim_args = (runs_per_terrain, seed, options, terrains, progress, terrain_noise)
    if not cache:
        return replace(_simulate(*sim_args), config=cfg)
    return store.cached(
        data_dir() / "online",
        "realistic_runs",
        stage="online_runs",
        version=_VERSION,
        config=cfg,
        compute=lambda: replace(_simulate(*sim_args), config=cfg),
        encode=runs_entry,
        decode=lambda e: runs_from_entry(e, options, cfg),
        refresh=refresh,
    )


def runs_entry(runs: RealisticRuns) -> store.Entry:
    """A :class:`RealisticRuns` as a store entry (arrays only; its config is the entry's key)."""
    return store.Entry(
        arrays={
            "values": runs.values,
            "phase": runs.phase,
            "y": runs.y,
            "run_seed": runs.run_seed,
            **{f"extra_{k}": v for k, v in runs.extras.items()},
        },
        meta={},
    )


def runs_from_entry(entry: store.Entry, options: RunOptions, config: dict) -> RealisticRuns:
    """The inverse of :func:`runs_entry`."""
    a = entry.arrays
    return RealisticRuns(
        values=a["values"],
        extras={k: a[f"extra_{k}"] for k in EXTRA_NOISE_SCALE},
        phase=a["phase"],
        y=a["y"],
        run_seed=a["run_seed"],
        options=options,
        config=config,
    )


def noised_extras(extras: dict, seed: int, sensor_noise: float) -> dict:
    """One run's extra channels of :data:`EXTRA_NOISE_SCALE` (arrays (ticks, k)) with sensor
    noise ``sensor_noise`` x each channel's scale, seeded by ``(seed, 2, channel)``; float32."""
    sensor_noise = check_number(sensor_noise, "sensor_noise", 0.0, hint="a fraction of the range")
    seed = check_seed(seed)
    out = {}
    for i, (k, scale) in enumerate(EXTRA_NOISE_SCALE.items()):
        x = np.asarray(extras[k], dtype=float)
        if sensor_noise > 0:
            rng = np.random.default_rng([int(seed), 2, i])
            x = x + rng.standard_normal(x.shape) * sensor_noise * scale
        out[k] = x.astype(np.float32)
    return out


def _terrain_runs(terrain, n_runs, seed, options, terrain_noise=0.0):
    """One terrain's realistic runs (a task of the executor): values, extras, phases, y, seeds."""
    r = simulate(terrain, n_runs, terrain_noise, seed, options=options)
    draws, _, _ = draw_runs(terrain, r.run_seed, terrain_noise, options=options)
    n = len(r.values)
    phases = np.stack(
        [cpg_phase(cpg_outputs(r.values.shape[1], options.cpg, d["warmup"])) for d in draws]
    ).reshape(n, -1)
    noised = [
        noised_extras({k: r.extras[k][i] for k in EXTRA_NOISE_SCALE}, s, options.sensor_noise)
        for i, s in enumerate(r.run_seed)
    ]
    extras = {
        k: np.stack([d[k] for d in noised]).reshape(r.extras[k].shape) for k in EXTRA_NOISE_SCALE
    }
    return r.values, extras, phases, np.full(n, TERRAIN_NAMES.index(terrain)), r.run_seed


def _simulate(n_runs, seed, options, terrains, progress, terrain_noise=0.0) -> RealisticRuns:
    from ...executor import get_executor

    k = len(terrains)
    with get_executor() as ex:  # one terrain a task, on the cores this process may use
        parts = list(ex.map(_terrain_runs, terrains, [n_runs] * k, [seed] * k, [options] * k,
                            [terrain_noise] * k, desc="realistic runs", progress=progress))  # fmt: skip
    vals, extras, phases, ys, seeds = (list(x) for x in zip(*parts, strict=True))
    extras = {key: [e[key] for e in extras] for key in EXTRA_NOISE_SCALE}
    return RealisticRuns(
        values=np.concatenate(vals),
        extras={k: np.concatenate(v) for k, v in extras.items()},
        phase=np.concatenate(phases),
        y=np.concatenate(ys),
        run_seed=np.concatenate(seeds),
        options=options,
    )


def _check_set(channel_set: str) -> tuple[str, ...]:
    if not isinstance(channel_set, str) or channel_set not in CHANNEL_SETS:
        raise ValueError(f"unknown channel set {channel_set!r}; known: {', '.join(CHANNEL_SETS)}")
    return CHANNEL_SETS[channel_set]


def check_walk_values(values, name: str = "values") -> np.ndarray:
    """``values`` as a float array of Table 4.1's 24 sensors per tick, ``(..., 24)``, else a
    ``ValueError`` naming ``name`` and the shape given."""
    try:
        v = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be numbers, (ticks, 24), got {values!r:.80}") from None
    if v.ndim < 1 or v.shape[-1] != len(SENSOR_NAMES):
        raise ValueError(
            f"{name} must hold the {len(SENSOR_NAMES)} sensors of Table 4.1 per tick, shape "
            f"(..., {len(SENSOR_NAMES)}), got {v.shape}"
        )
    return v


def channels(values: np.ndarray, extras: dict, channel_set: str = "thesis") -> np.ndarray:
    """The channels of ``channel_set`` side by side: ``values`` (..., 24) and ``extras``'
    arrays (..., k) -> (..., n_channels), float64."""
    names = _check_set(channel_set)
    if any(p in ("sensors", "angle", "foot") for p in names):
        values = check_walk_values(values)
    parts = []
    for p in names:
        if p == "sensors":
            parts.append(values)
        elif p == "angle":
            parts.append(values[..., :18])
        elif p == "foot":
            parts.append(values[..., 18:])
        else:
            if not isinstance(extras, dict) or p not in extras:
                raise ValueError(f"channel set {channel_set!r} needs the extra channel {p!r}")
            parts.append(extras[p])
    return np.concatenate([np.asarray(a, dtype=float) for a in parts], axis=-1)


def channel_names(channel_set: str = "thesis") -> list[str]:
    """Names of the columns of :func:`channels`."""
    out = []
    for p in _check_set(channel_set):
        if p == "sensors":
            out += list(SENSOR_NAMES)
        elif p == "angle":
            out += list(SENSOR_NAMES[:18])
        elif p == "foot":
            out += list(SENSOR_NAMES[18:])
        else:
            k = {"actuator_force": 18, "imu_accel": 3, "imu_gyro": 3}[p]
            out += [f"{p}[{i}]" for i in range(k)]
    return out


#: First tick of a window (the start-up transient of a run lasts about 1.5 s).
FIRST_TICK = 20


def window_starts(window: int, n_ticks: int = 100, step: int = 10) -> np.ndarray:
    """Start ticks of the windows cut from one 10 s run: every ``step`` ticks from
    :data:`FIRST_TICK`, as many as fit (at least one)."""
    n_ticks = check_count(n_ticks, "n_ticks", minimum=FIRST_TICK + 1)
    step = check_count(step, "step")
    window = check_count(
        window, "window", maximum=n_ticks - FIRST_TICK, hint=f"ticks after the first {FIRST_TICK}"
    )
    return np.arange(FIRST_TICK, n_ticks - window + 1, step)


def window_data(
    runs: RealisticRuns,
    window: int = 40,
    kind: str = "phase",
    channel_set: str = "thesis",
    run_index: np.ndarray | None = None,
    n_bins: int = N_PHASE_BINS,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Windows of ``runs`` (``run_index`` of them, default all) as features.

    ``kind``: ``"phase"`` (phase-folded features of :func:`channels`) or ``"raw"`` (the
    thesis's vector: Table 4.1's 24 sensors, Eq 4.6-4.7, sensor after sensor).

    Returns ``X (n_windows, n_features)``, ``y (n_windows,)`` and ``run (n_windows,)``, the run
    each window came from.
    """
    if kind not in ("phase", "raw"):
        raise ValueError(f"unknown kind {kind!r}: 'phase' or 'raw'")
    check_type(runs, "runs", RealisticRuns)
    _check_set(channel_set)
    idx = np.arange(len(runs)) if run_index is None else np.asarray(run_index, dtype=int)
    starts = window_starts(window, runs.values.shape[1])
    Xs, ys, rs = [], [], []
    for s in starts:
        sl = slice(s, s + window)
        if kind == "raw":
            if channel_set != "thesis":
                raise ValueError("raw windows use the thesis's 24 sensors only")
            v, _ = normalise(runs.values[idx, sl].astype(float), sensor_ranges())
            Xs.append(v.transpose(0, 2, 1).reshape(len(idx), -1))
        else:
            ex = {k: a[idx, sl] for k, a in runs.extras.items()}
            ch = channels(runs.values[idx, sl], ex, channel_set)
            Xs.append(window_features(ch, runs.phase[idx, sl], n_bins))
        ys.append(runs.y[idx])
        rs.append(idx)
    return np.concatenate(Xs), np.concatenate(ys), np.concatenate(rs)


def run_split(runs: RealisticRuns, observation: int):
    """Train / validation / test run indices of ``observation`` (stratified 80/10/10 by
    terrain over runs, seeded by the observation: identical for every classifier)."""
    return observation_split(runs.y, observation)
