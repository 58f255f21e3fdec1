"""Benchmark: the sweep generator against a bare ``mujoco.rollout`` of the same model and steps.

The peer (the limit) is ``mujoco.rollout`` alone (``thesislib.sim.Runner.rollout``) on the very
models (terrain parameters set), initial states and controls of the generator's runs (1000 steps
of 0.01 s each), same threads, everything prepared outside its timing (``Runner.prepare``): no
seeding, parameter setting, control preparation, failure checks or sampling. The generator is
``thesislib.sim.simulate`` (what ``generate_sweep`` calls per chunk) on a mix of terrains.
Prints runs/s of both, the overhead ratio (target <= 1.05) and the projected full-sweep time
(14 x 6 x 500 = 42,000 runs; target <= 10 min on a 2-core machine). Then the step cost of the
physics profiles: the bare rollout of the same runs on the ``field`` profile (datasheet servos,
ground that yields) against lpzrobots' (the peer), interleaved (target <= 1.3x).

    .venv/bin/python bench/simulation.py [--runs 1400] [--threads N]
"""

from __future__ import annotations

import argparse
import os
import time

from thesislib import sim

TERRAINS = ("concrete", "rock", "foam", "ice", "grass", "swamp", "sand")


def bare_rollout(n_runs: int, nthread: int, base=None, physics: str = "lpzrobots") -> float:
    """Time only ``mujoco.rollout`` (:meth:`Runner.rollout`) on the very models, initial states
    and controls the generator uses (:meth:`Runner.prepare`, outside the timing); ``base``: the
    compiled scene (default today's; ``bench/step_cuts.py`` passes its candidates); ``physics``:
    the profile (lpzrobots' by default)."""
    per = max(1, n_runs // len(TERRAINS))
    total = 0.0
    options = sim.RunOptions(physics=physics)
    with sim.Runner(per, nthread, base=base) as runner:
        for t in TERRAINS:
            seeds = sim.run_seeds(t, 0.05, per, 123)
            draws, _, phys = sim.draw_runs(t, seeds, 0.05, options=options)
            batch = runner.prepare(draws, phys, options)
            t0 = time.perf_counter()
            runner.rollout(batch)
            total += time.perf_counter() - t0
    return total


def generator(n_runs: int, nthread: int) -> float:
    per = n_runs // len(TERRAINS)
    t0 = time.perf_counter()
    for t in TERRAINS:
        sim.simulate(t, per, terrain_noise=0.05, seed=123, n_threads=nthread)
    return time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser()
    # 100 runs per simulate call, closer to the sweep's 500-run chunks: at 15 a call (--runs 210)
    # the per-call set-up and the threads' imbalance over a small batch show as overhead
    ap.add_argument("--runs", type=int, default=1400)
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args()
    n = args.runs - args.runs % len(TERRAINS)
    generator(len(TERRAINS), args.threads)  # warm-up (compiles the model once)
    # interleave to share the machine's load between both fairly
    g1 = generator(n // 2, args.threads)
    b1 = bare_rollout(n // 2, args.threads)
    g2 = generator(n // 2, args.threads)
    b2 = bare_rollout(n // 2, args.threads)
    gen_rate, bare_rate = n / (g1 + g2), n / (b1 + b2)
    full = 14 * 6 * 500
    print(f"threads: {args.threads}, runs per side: {n}, load average: {os.getloadavg()[0]:.2f}")
    print(f"bare mujoco.rollout (same models and steps): {bare_rate:6.1f} runs/s")
    print(f"generator (simulate, {len(TERRAINS)} terrains)       : {gen_rate:6.1f} runs/s")
    print(
        f"overhead ratio (bare rate / generator rate): {bare_rate / gen_rate:.3f} (target <= 1.05)"
    )
    print(
        f"projected full sweep ({full} runs): {full / gen_rate / 60:.1f} min "
        f"(bare rollout limit {full / bare_rate / 60:.1f} min; target <= 10 min)"
    )
    n2 = max(len(TERRAINS), n // 2)
    lpz = fld = 0.0
    for _ in range(2):  # interleaved, as above
        lpz += bare_rollout(n2 // 2, args.threads)
        fld += bare_rollout(n2 // 2, args.threads, physics="field")
    print(f"step cost, bare rollout of {n2} runs on each profile: lpzrobots "
          f"{lpz / n2 / 1000 * 1e6:.1f} us/step, field {fld / n2 / 1000 * 1e6:.1f} us/step "
          f"(wall, {args.threads} threads)")  # fmt: skip
    print(f"field / lpzrobots step cost: {fld / lpz:.3f} (target <= 1.3)")


if __name__ == "__main__":
    main()
