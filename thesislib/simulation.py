"""The former home of the simulation, now :mod:`thesislib.sim`: its public names, re-exported.

``python -m thesislib.simulation [--scale quick|full] [--threads N] [--overwrite]`` still
generates the sweep (the same as ``python -m thesislib.sim``).
"""

import sys

from .sim import (
    CONTROL_INTERVAL,
    DROP_REASONS,
    DT,
    EXTRA_NAMES,
    N_SAMPLES,
    N_STEPS,
    SENSOR_NAMES,
    SENSOR_RANGES,
    SWEEP_SEED,
    RunOptions,
    RunTrajectory,
    SimResult,
    SimulationDataError,
    Sweep,
    generate_sweep,
    load_model,
    load_sweep,
    main,
    model_hash,
    run_seeds,
    simulate,
    simulate_run,
    simulate_seeds,
    sweep_dir,
    terrain_physics,
)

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
    "RunOptions",
    "SimResult",
    "RunTrajectory",
    "Sweep",
    "SimulationDataError",
    "load_model",
    "model_hash",
    "terrain_physics",
    "run_seeds",
    "simulate",
    "simulate_seeds",
    "simulate_run",
    "generate_sweep",
    "load_sweep",
    "sweep_dir",
    "main",
]

if __name__ == "__main__":
    sys.exit(main())
