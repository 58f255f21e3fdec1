"""Is a cheaper step the same simulator? The fidelity check of cuts to the model's step (issue 27).

A cut of the step (solver tolerance, iterations, cone, collision pairs, ...) must not change what
the sensors read. :func:`step_statistics` simulates a fixed set of runs (``runs_per_terrain`` per
terrain, no terrain noise, the thesis protocol, seeds :data:`SEED`) and summarises them per
terrain and sensor group with the statistics notebook 09 holds against the thesis's recordings
(:func:`~.signals.window_statistics`), plus the random-forest accuracy of telling the 14
terrains apart on ds_01's features (all 24 sensors, 40 steps after 10). :func:`compare` says
where a candidate leaves :data:`TOLERANCE` of a reference. The reference of today's model is
``tests/reference/step_fidelity.json`` (``python -m thesislib.experiments.fidelity.step
--write``); ``tests/sim/test_step_fidelity.py`` fails when the model drifts beyond it and
``bench/step_cuts.py`` applies the same check to each candidate cut.
"""

from __future__ import annotations

import json
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ...checks import check_count, check_seed
from ...terrains import TERRAIN_NAMES

__all__ = [
    "RUNS_PER_TERRAIN",
    "SEED",
    "TOLERANCE",
    "DROPPED_TOLERANCE",
    "StepStatistics",
    "StepUnstable",
    "step_statistics",
    "compare",
    "read_reference",
    "write_reference",
]

#: Failed runs a cut may add, as a share of the check's runs (at least 2): failures are rare
#: events (1-3 of 840 runs of today's model, by seed set).
DROPPED_TOLERANCE = 0.005
#: Runs per terrain of the check (14 x 20 = 280 runs, about 15 s on one core).
RUNS_PER_TERRAIN = 20
#: Base seed of the check's runs (``thesislib.sim.run_seeds``); no study trains on it.
SEED = 27027
#: How far a cut may move each statistic: per (group, statistic), ``(relative, absolute)``;
#: a value passes when within either of today's. Accuracy: absolute.
TOLERANCE: dict[str, tuple[float, float]] = {
    "std": (0.08, 0.002),  # angles' swing, rad; foot contact's spread
    "mean": (0.05, 0.01),  # posture, rad; foot contact level
    "amplitude": (0.08, 0.005),  # stride profile's peak-to-peak
    "duty": (0.05, 0.02),
    "saturated": (0.05, 0.02),
    "binary": (0.05, 0.02),
    "accuracy": (0.0, 0.04),
}
"""Chaotic dynamics make any change to the step an independent draw of the runs: the tolerances
sit above the seed-to-seed variation of today's model (``bench/step_cuts.py`` prints it as the
row "today, other seeds"). On 60 runs per terrain, other seeds moved the FTi swing by up to
5.8 % (amplitude, wood) and 5.2 % (std), so those two allow 8 %; the accuracy's two-sample
standard deviation is about 0.02 on 60 runs per terrain, 0.035 on 20."""


class StepUnstable(RuntimeError):
    """A candidate step lets most runs of a terrain fail: no statistics to compare."""


@dataclass(frozen=True)
class StepStatistics:
    """What :func:`step_statistics` measured: ``table`` (index terrain, group, statistic;
    column ``value``), the random forest's 5-fold ``accuracy`` and the runs ``dropped`` as failed
    (fallen, flipped or numerically unstable)."""

    table: pd.DataFrame
    accuracy: float
    dropped: int = 0
    runs: int = 0

    def to_dict(self) -> dict:
        rows = self.table.reset_index().to_dict("records")
        return {"accuracy": self.accuracy, "dropped": self.dropped, "runs": self.runs, "rows": rows}

    @classmethod
    def from_dict(cls, d: dict) -> StepStatistics:
        if not isinstance(d, dict) or not {"accuracy", "rows"} <= set(d):
            raise ValueError("a step-fidelity reference holds 'accuracy' and 'rows'")
        table = pd.DataFrame.from_records(d["rows"])
        need = {"terrain", "group", "statistic", "value"}
        if not need <= set(table.columns):
            raise ValueError(f"step-fidelity rows need columns {sorted(need)}")
        return cls(
            table.set_index(["terrain", "group", "statistic"]),
            float(d["accuracy"]),
            int(d.get("dropped", 0)),
            int(d.get("runs", 0)),
        )


def step_statistics(
    runs_per_terrain: int = RUNS_PER_TERRAIN, seed: int = SEED, *, base=None
) -> StepStatistics:
    """Simulate the check's runs on the scene ``base`` (a compiled ``thesislib.sim.model._Base``;
    default today's) and summarise them (see the module docstring)."""
    from ...sim import Runner, run_seeds, simulate_seeds
    from .signals import GROUPS, WINDOW, separability, window_statistics

    n = check_count(runs_per_terrain, "runs_per_terrain", minimum=5)
    seed = check_seed(seed)
    values, terrain, rows, dropped = [], [], [], 0
    with Runner(n, 1, base=base) as runner:
        for t in TERRAIN_NAMES:
            with warnings.catch_warnings():  # an unstable candidate: its runs count as dropped
                warnings.simplefilter("ignore", RuntimeWarning)
                r = simulate_seeds(t, run_seeds(t, 0.0, n, seed), 0.0, _runner=runner)
            dropped += r.dropped
            if len(r.values) < 5:
                raise StepUnstable(f"{t}: {r.dropped} of {n} runs failed")
            values.append(r.values)
            terrain += [t] * len(r.values)
            stats = window_statistics(r.values[:, WINDOW[0] : WINDOW[1]])
            rows += [(t, g, k, v) for g in GROUPS for k, v in stats[g].items()]
    table = pd.DataFrame(rows, columns=["terrain", "group", "statistic", "value"])
    acc = separability(np.concatenate(values), np.array(terrain), sensors=("all",),
                       runs_per_terrain=n, folds=5, trees=100, seed=0)  # fmt: skip
    return StepStatistics(
        table.set_index(["terrain", "group", "statistic"]),
        float(acc.loc["all", "accuracy"]),
        dropped,
        n * len(TERRAIN_NAMES),
    )


def compare(got: StepStatistics, ref: StepStatistics) -> list[str]:
    """Every statistic of ``got`` outside :data:`TOLERANCE` of ``ref``, worst first, as lines
    ``"terrain group statistic: got x, reference y"`` (empty: the cut passes)."""
    extra = max(2, int(DROPPED_TOLERANCE * got.runs))
    if got.dropped > ref.dropped + extra:
        return [
            f"{got.dropped} of {got.runs} runs failed (reference {ref.dropped}, allowed +{extra})"
        ]
    missing = ref.table.index.difference(got.table.index)
    if len(missing):
        return [f"missing statistics: {list(missing[:5])}"]
    out = []
    for key, row in ref.table.iterrows():
        r, g = float(row["value"]), float(got.table.loc[key, "value"])
        rel, ab = TOLERANCE[key[2]]
        err = abs(g - r)
        if err > max(rel * abs(r), ab):
            out.append(
                (err / max(rel * abs(r), ab), f"{' '.join(key)}: got {g:.4f}, reference {r:.4f}")
            )
    rel, ab = TOLERANCE["accuracy"]
    err = abs(got.accuracy - ref.accuracy)
    if err > ab:
        out.append((err / ab, f"accuracy: got {got.accuracy:.3f}, reference {ref.accuracy:.3f}"))
    return [line for _, line in sorted(out, reverse=True)]


def read_reference(path: str | Path) -> StepStatistics:
    """A reference written by :func:`write_reference`; clear errors for a missing or foreign
    file."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"step-fidelity reference not found: {path}")
    try:
        d = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise ValueError(f"{path} is not a step-fidelity reference (not JSON: {err})") from err
    try:
        return StepStatistics.from_dict(d)
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from err


def write_reference(stats: StepStatistics, path: str | Path) -> Path:
    """Write ``stats`` as JSON, atomically."""
    from ...store import atomic_path

    path = Path(path)
    with atomic_path(path) as tmp:
        Path(tmp).write_text(json.dumps(stats.to_dict(), indent=1) + "\n")
    return path


def _main(argv=None) -> int:
    import argparse

    from ...config import ROOT

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="write today's model as the reference")
    ap.add_argument("--reference", default=str(ROOT / "tests" / "reference" / "step_fidelity.json"))
    args = ap.parse_args(argv)
    stats = step_statistics()
    if args.write:
        print(f"wrote {write_reference(stats, args.reference)}")
        return 0
    problems = compare(stats, read_reference(args.reference))
    print("\n".join(problems) if problems else "within tolerance of the reference")
    return 1 if problems else 0


if __name__ == "__main__":
    raise SystemExit(_main())
