"""The realistic protocol's window accuracy on each physics profile (notebook 11's last table).

:func:`profile_accuracy` simulates the realistic runs (:func:`~.data.realistic_runs`: random CPG
phase, control and sensor noise) on lpzrobots' physics and on the ``field`` profile (datasheet
servos, ground that yields: :mod:`thesislib.sim.profiles`), the same seeds and counts on both,
and trains notebook 11's classifier (:func:`~.classifier.fit_online`: phase-folded 40-tick
windows, kitt_nn) on each: how the window accuracy changes when soft ground yields. Only the
public API of the online study is used; the profile is the ``physics`` of the options.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pandas as pd

from ...checks import check_count
from ...sim import REALISTIC_OPTIONS
from ...sim.profiles import TERRAIN_SOILS, check_profile
from ...terrains import TERRAIN_NAMES
from .classifier import fit_online
from .data import OnlineBudget, realistic_runs

__all__ = ["PROFILE_RUNS", "PROFILE_SEED", "profile_accuracy"]

#: Runs per terrain and profile at most (the budget's count when smaller): a few hundred runs of
#: each profile, so that the table costs little beside notebook 11's own runs.
PROFILE_RUNS = 30
#: The runs' seed base (not notebook 11's 0: these runs are simulated for this table).
PROFILE_SEED = 31_000


def profile_accuracy(
    budget: OnlineBudget,
    physics=("lpzrobots", "field"),
    runs_per_terrain: int | None = None,
    *,
    progress: bool = False,
) -> pd.DataFrame:
    """Window test accuracy of the realistic protocol on each profile of ``physics``.

    Returns one row per profile: ``runs`` (kept runs), ``accuracy`` (mean over the budget's
    observations), ``std``, ``soft`` (accuracy on the windows of the terrains that yield on
    the field profile, :data:`~thesislib.sim.profiles.TERRAIN_SOILS`), ``hard`` (the others),
    and one column per yielding terrain (its test accuracy).
    """
    n = min(budget.runs_per_terrain, PROFILE_RUNS) if runs_per_terrain is None else (
        check_count(runs_per_terrain, "runs_per_terrain"))  # fmt: skip
    soft = [TERRAIN_NAMES.index(t) for t in sorted(TERRAIN_SOILS)]
    rows = []
    for p in physics:
        options = replace(REALISTIC_OPTIONS, physics=check_profile(p))
        runs = realistic_runs(n, PROFILE_SEED, options, progress=progress)
        accs, preds = [], []
        for obs in range(budget.observations):
            clf, info = fit_online(runs, budget, observation=obs)
            x, y = info["data"][4], info["data"][5]
            accs.append(info["test_accuracy"])
            preds.append((clf.network.predict(x), y))
        pred = np.concatenate([q for q, _ in preds])
        true = np.concatenate([y for _, y in preds])
        on_soft = np.isin(true, soft)
        row = {"profile": p, "runs": len(runs), "accuracy": float(np.mean(accs)),
               "std": float(np.std(accs)), "soft": float((pred == true)[on_soft].mean()),
               "hard": float((pred == true)[~on_soft].mean())}  # fmt: skip
        for t in sorted(TERRAIN_SOILS):
            m = true == TERRAIN_NAMES.index(t)
            row[t] = float((pred[m] == true[m]).mean()) if m.any() else np.nan
        rows.append(row)
    return pd.DataFrame(rows).set_index("profile")
