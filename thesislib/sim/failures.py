"""Failed runs: the checks that drop a simulated run, and the heightfield ground helpers.

A run is dropped, counted per reason in :data:`DROP_REASONS` and never kept silently, when its
rollout is ``nonfinite`` (NaN/Inf), ``unstable`` (MuJoCo's instability warning, which resets the
state: detected by the time column of the state), ``flipped`` (trunk tilted more than 60 degrees)
or has ``few_valid`` samples (fewer than :data:`MIN_VALID` of 100; a sample is invalid when a foot
or the trunk has passed through the ground: a foot more than its radius below the surface that
carries it, the terrain or, where the terrain is too soft, the plane; feet in a soft terrain and
a trunk resting on a terrace are the thesis's physics, not failures).
:func:`check_runs` gives the code of every run of a rollout batch.
"""

from __future__ import annotations

import numpy as np

from .model import CONTROL_INTERVAL, DT, N_SAMPLES, N_STEPS, _Base

__all__ = ["DROP_REASONS", "MIN_VALID", "check_runs"]

#: Why runs fail (code = position + 1; 0 means kept).
DROP_REASONS: tuple[str, ...] = ("nonfinite", "unstable", "flipped", "few_valid")

MIN_VALID = 95  # fewer valid samples -> run dropped (the thesis's clean_txt_data)


def check_runs(base: _Base, draws: list[dict], phys: dict, state: np.ndarray, sens: np.ndarray
               ) -> np.ndarray:  # fmt: skip
    """Drop code of each run of a rollout batch, shape (b,), int8 (0: kept, else 1 + index
    into :data:`DROP_REASONS`; the first failing check in that order wins).

    ``draws`` are the runs' random draws (their ``"field"``), ``phys`` their
    :func:`~thesislib.sim.physics.terrain_physics` (``amplitude``, ``supported``), ``state``
    (b, N_STEPS, nstate) and ``sens`` (b, N_STEPS, nsensordata) the rollout's full-physics
    states and sensor data after every step.
    """
    b = len(draws)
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
    feet = sens[:, :, base.foot_cols]  # (b, steps, 6, 3)
    trunk = sens[:, :, base.extra_cols["trunk_pos"]]
    bad = np.zeros((b, N_STEPS), bool)
    for i, d in enumerate(draws):
        if phys["supported"][i]:
            f01 = base.fields[d["field"]]
            amp = float(phys["amplitude"][i])
            ground_feet = (
                base.floor_z + _ground_min(base, f01, feet[i, :, :, 0], feet[i, :, :, 1]) * amp
            )
            ground_trunk = (
                base.floor_z + _ground_min(base, f01, trunk[i, :, 0], trunk[i, :, 1]) * amp
            )
        else:
            ground_feet = ground_trunk = 0.0
        sunk = (feet[i, :, :, 2] < ground_feet - base.foot_radius).any(axis=1)
        if "yielding" in phys and phys["yielding"][i]:  # sinkage is the soil's physics there
            sunk = np.zeros_like(sunk)
        low = trunk[i, :, 2] < np.minimum(ground_trunk, 0.0) + 0.01  # the trunk through the plane
        bad[i] = sunk | low
    bad_samples = bad.reshape(b, N_SAMPLES, CONTROL_INTERVAL).any(axis=2)
    few = (N_SAMPLES - bad_samples.sum(axis=1)) < MIN_VALID
    reasons[(reasons == 0) & few] = 4
    return reasons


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
