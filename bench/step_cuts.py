"""Benchmark: candidate cuts of the model's step, each timed against today's model and checked
for fidelity (issue 27).

The peer is today's model (``thesislib/robot/amos2/scene.xml`` as committed), stepped by
``mujoco.rollout`` on the very models, initial states and controls of the candidate's runs, in
the same process, interleaved. A candidate changes only ``MjModel.opt`` (solver tolerance,
iterations, friction cone). For each it prints the step-time ratio (candidate / today) and the
fidelity check of ``tests/sim/test_step_fidelity.py``: the per-terrain sensor statistics of
``thesislib.experiments.fidelity.step.step_statistics`` within its tolerances of today's, and the
random-forest accuracy on ds_01's features (all sensors, 40 steps after 10) within 0.04. A cut
is kept only if it passes; those that fail are printed as such.

    .venv/bin/python bench/step_cuts.py [--runs 20]
"""

from __future__ import annotations

import argparse
import os

import mujoco
from simulation import bare_rollout  # bench/simulation.py, beside this script

from thesislib.experiments.fidelity import step as fidelity
from thesislib.sim.model import _Base, load_model

CANDIDATES: dict[str, dict] = {
    "tolerance 1e-4": {"tolerance": 1e-4, "ls_tolerance": 0.1},
    "iterations 8": {"iterations": 8},
    "tolerance 1e-6": {"tolerance": 1e-6},
    "pyramidal cones": {"cone": int(mujoco.mjtCone.mjCONE_PYRAMIDAL)},
    "pyramidal cones, impratio 1": {"cone": int(mujoco.mjtCone.mjCONE_PYRAMIDAL), "impratio": 1.0},
}


def base_with(opt: dict) -> _Base:
    """Today's compiled scene with ``opt`` set on its options."""
    m = load_model()
    for k, v in opt.items():
        setattr(m.opt, k, v)
    return _Base(m)


def step_seconds(base: _Base, runs: int) -> float:
    """Seconds of ``mujoco.rollout`` alone for ``runs`` runs on a terrain mix (one thread)."""
    return bare_rollout(runs, 1, base=base)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=60, help="per terrain (the test: 20)")
    ap.add_argument("--time-runs", type=int, default=70)
    args = ap.parse_args()
    today = base_with({})
    ref = fidelity.step_statistics(args.runs, base=today)
    print(f"load average {os.getloadavg()[0]:.2f}; fidelity on {args.runs} runs per terrain")
    print(f"today: RF accuracy (ds_01 features) {ref.accuracy:.3f}")
    other = fidelity.step_statistics(args.runs, fidelity.SEED + 1, base=today)
    problems = fidelity.compare(other, ref)
    print(
        f"{'today, other seeds (the noise floor)':38s} step time ratio 1.000  RF accuracy "
        f"{other.accuracy:.3f}  fidelity {'PASS' if not problems else 'FAIL'}"
    )
    for p in problems[:5]:
        print(f"    {p}")
    kept = []
    for name, opt in CANDIDATES.items():
        cand = base_with(opt)
        t_a = t_b = 0.0
        for _ in range(2):  # interleaved: the machine's load falls on both alike
            t_a += step_seconds(today, args.time_runs // 2)
            t_b += step_seconds(cand, args.time_runs // 2)
        try:
            got = fidelity.step_statistics(args.runs, base=cand)
        except fidelity.StepUnstable as err:
            print(f"{name:38s} step time ratio {t_b / t_a:.3f}  unstable ({err})  fidelity FAIL")
            continue
        problems = fidelity.compare(got, ref)
        verdict = "PASS" if not problems else "FAIL"
        print(
            f"{name:38s} step time ratio {t_b / t_a:.3f}  RF accuracy {got.accuracy:.3f}  "
            f"fidelity {verdict}"
        )
        for p in problems[:5]:
            print(f"    {p}")
        if not problems:
            kept.append((t_b / t_a, name))
    best = min(kept) if kept else None
    print(
        "step cuts: "
        + (
            f"best passing cut '{best[1]}' at {best[0]:.3f} of today's step time"
            if best
            else "none passes the fidelity check"
        )  # fmt: skip
    )


if __name__ == "__main__":
    main()
