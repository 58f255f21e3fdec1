"""Benchmark: the sweep generator against a bare ``mujoco.rollout`` of the same model and steps.

The peer (the limit) is ``mujoco.rollout`` alone on the very models (terrain parameters set),
initial states and controls of the generator's runs (1000 steps of 0.01 s each), same threads,
everything prepared outside its timing: no seeding, parameter setting, control preparation,
failure checks or sampling. The generator is
``thesislib.simulation.simulate`` (what ``generate_sweep`` calls per chunk) on a mix of terrains.
Prints runs/s of both, the overhead ratio (target <= 1.2) and the projected full-sweep time
(14 x 6 x 500 = 42,000 runs; target <= 15 min on a 2-core machine).

    .venv/bin/python bench/simulation.py [--runs 200] [--threads N]
"""

from __future__ import annotations

import argparse
import copy
import os
import time

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from thesislib import simulation as sim

TERRAINS = ("concrete", "rock", "foam", "ice", "grass", "swamp", "sand")


def bare_rollout(n_runs: int, nthread: int) -> float:
    """Time only ``mujoco.rollout`` on the very models, initial states and controls the
    generator uses (all prepared outside the timing)."""
    base = sim._base()
    per = n_runs // len(TERRAINS)
    datas = [mujoco.MjData(base.model) for _ in range(nthread)]
    pool = mj_rollout.Rollout(nthread=nthread) if nthread > 1 else None
    total = 0.0
    for t in TERRAINS:
        seeds = sim.run_seeds(t, 0.05, per, 123)
        opts = sim.RunOptions()
        draws = [sim._draw(t, 0.05, int(x), opts, base) for x in seeds]
        phys = sim.terrain_physics(np.stack([d["features"] for d in draws]))
        models = [copy.copy(base.model) for _ in range(per)]
        init = np.empty((per, base.nstate))
        runner = sim._Runner(base, 1, 1)
        for i, (m, d) in enumerate(zip(models, draws, strict=True)):
            m.geom_friction[base.floor, 0] = phys["friction"][i]
            m.geom_solref[base.floor] = (phys["timeconst"][i], phys["dampratio"][i])
            amp = float(phys["amplitude"][i])
            m.hfield_data[:] = base.fields[d["field"]].reshape(-1) * (amp / base.elevation)
            init[i] = runner._initial_state(d, base.fields[d["field"]], amp)
        ctrl = sim._targets(sim._commands(opts.cpg, 0)[None], base)
        state = np.empty((per, sim.N_STEPS, base.nstate))
        sens = np.empty((per, sim.N_STEPS, base.model.nsensordata))
        kw = dict(state=state, sensordata=sens, nstep=sim.N_STEPS)
        t0 = time.perf_counter()
        if pool is None:
            mj_rollout.rollout(models, datas, init, ctrl, **kw)
        else:
            pool.rollout(models, datas, init, ctrl, **kw)
        total += time.perf_counter() - t0
    if pool is not None:
        pool.close()
    return total


def generator(n_runs: int, nthread: int) -> float:
    per = n_runs // len(TERRAINS)
    t0 = time.perf_counter()
    for t in TERRAINS:
        sim.simulate(t, per, terrain_noise=0.05, seed=123, n_threads=nthread)
    return time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=210)
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args()
    n = args.runs - args.runs % len(TERRAINS)
    sim._base()  # compile once, outside the timings
    generator(len(TERRAINS), args.threads)  # warm-up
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
        f"overhead ratio (bare rate / generator rate): {bare_rate / gen_rate:.3f} (target <= 1.2)"
    )
    print(
        f"projected full sweep ({full} runs): {full / gen_rate / 60:.1f} min "
        f"(bare rollout limit {full / bare_rate / 60:.1f} min; target <= 15 min)"
    )


if __name__ == "__main__":
    main()
