"""MuJoCo simulation of AMOS II on the 14 terrains and the stored sensor sweep (chapter 4).

This replaces the thesis's lpzrobots/ODE simulation. The package's modules, bottom up:
:mod:`~thesislib.sim.physics` (terrain features onto floor parameters),
:mod:`~thesislib.sim.profiles` (the physics profiles: lpzrobots', the default, and ``field``),
:mod:`~thesislib.sim.model` (the compiled scene, protocol constants, model hash),
:mod:`~thesislib.sim.failures` (why runs are dropped), :mod:`~thesislib.sim.batch` (seeded
draws and the rollout-batch engine :class:`Runner`), :mod:`~thesislib.sim.runs`
(:func:`simulate` and friends), :mod:`~thesislib.sim.sweep` (the stored sweep and the command
line ``python -m thesislib.sim``) and :mod:`~thesislib.sim.course` (grounds of terrain
patches) with :mod:`~thesislib.sim.walk` (walks across them: :func:`~thesislib.sim.walk.simulate_course`). The public names of all of them are re-exported here.
"""

from ..mujoco_log import route_mujoco_log
from ..robot.sensors import SENSOR_NAMES, SENSOR_RANGES
from .batch import BATCH, REALISTIC_OPTIONS, PreparedBatch, Runner, RunOptions, draw_runs
from .course import CourseLayout, Patch, strip_course
from .failures import DROP_REASONS, MIN_VALID
from .model import (
    CONTROL_INTERVAL,
    DT,
    EXTRA_NAMES,
    MAX_JOINT_SPEED,
    N_SAMPLES,
    N_STEPS,
    load_model,
    model_hash,
)
from .physics import MAX_AMPLITUDE, ClippedFeatureWarning, clipped_counts, terrain_physics
from .runs import RunTrajectory, SimResult, run_seeds, simulate, simulate_run, simulate_seeds
from .sweep import (
    SWEEP_SEED,
    SimulationDataError,
    Sweep,
    generate_sweep,
    load_sweep,
    main,
    sweep_dir,
    sweep_fingerprint,
)
from .walk import CourseRun, simulate_course

route_mujoco_log()  # MuJoCo's warnings to build/mujoco.log, not MUJOCO_LOG.TXT in the cwd

__all__ = [
    "SENSOR_NAMES",
    "SENSOR_RANGES",
    "EXTRA_NAMES",
    "DROP_REASONS",
    "SWEEP_SEED",
    "DT",
    "CONTROL_INTERVAL",
    "N_SAMPLES",
    "N_STEPS",
    "MIN_VALID",
    "MAX_JOINT_SPEED",
    "MAX_AMPLITUDE",
    "BATCH",
    "RunOptions",
    "REALISTIC_OPTIONS",
    "SimResult",
    "RunTrajectory",
    "Sweep",
    "SimulationDataError",
    "Runner",
    "PreparedBatch",
    "load_model",
    "model_hash",
    "terrain_physics",
    "clipped_counts",
    "ClippedFeatureWarning",
    "run_seeds",
    "draw_runs",
    "simulate",
    "simulate_seeds",
    "simulate_run",
    "generate_sweep",
    "load_sweep",
    "sweep_dir",
    "sweep_fingerprint",
    "main",
    "Patch",
    "CourseLayout",
    "CourseRun",
    "strip_course",
    "simulate_course",
]
