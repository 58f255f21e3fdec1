"""Benchmark the gait choice: switching on the filtered classifier against the oracle, the best
single fixed gait and the default tripod, on fresh missions.

Reads (or computes, and stores) notebook 12's study at the given scale and physics profile
(``--physics``, default ``field``: datasheet servos and ground that yields; ``lpzrobots``: the
thesis's world; the ablation's ``field_servos``, ``field_ground``) (default full: the gait
search, the candidates' long walks, the best gait of each terrain, the best single fixed gait),
trains each gait's online classifier, then walks fresh seeded missions (4-patch courses within
their time budget; seeds ``BENCH_SEED + 1000 (bench seed + 1) + i``, the bench seed from
``$THESIS_BENCH_SEED``, default 0; never stored), each with the same ground, noise and start for
the four controllers:

- ``switching``: the online classifier of the gait being walked, filtered (``TerrainFilter``),
  the believed terrain's gait after the minimum dwell;
- ``oracle``: the true terrain's gait at once;
- ``best fixed``: the one gait of lowest mean cost over the terrains, throughout;
- ``default tripod``: Table 4.2's gait throughout.

The unit of every cost is kJ of electrical energy (the servo model of ``thesislib.robot.servo``)
per delivered metre: all missions' energy over the metres of the finished ones (a fall fails a
mission: its energy is spent, its distance is not delivered). Targets (issue 24): at least 3
gaits each clearly best on 2 terrains or more, the oracle >= 10 % below the best fixed gait,
switching keeping >= 80 % of that gain, switching falling no more often than the best fixed
gait. Prints the costs with 95 % intervals and, as its last line, ``gait choice: switching
N.NNN, oracle N.NNN, best fixed N.NNN (NAME), default tripod N.NNN, distinct best gaits K,
falls switching N/M best fixed N/M, physics PROFILE``; exits 1 when a target is missed.
"""

from __future__ import annotations

import argparse
import os
import time

from thesislib.experiments.gait import budget as gb
from thesislib.experiments.gait import choice, mission
from thesislib.experiments.gait.profiles import profile_options
from thesislib.experiments.online.data import online_budget
from thesislib.sim.profiles import PROFILES

PATCHES = 4


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scale", default="full", help="scale of the study (full)")
    parser.add_argument("--courses", type=int, default=16, help="fresh missions (16)")
    parser.add_argument("--physics", default="field", choices=PROFILES,
                        help="physics profile (field)")  # fmt: skip
    args = parser.parse_args(argv)
    raw = os.environ.get("THESIS_BENCH_SEED", "0").strip() or "0"
    if not raw.isdigit() or args.courses < 1:
        raise SystemExit(f"THESIS_BENCH_SEED must be an integer >= 0 (got {raw!r}) and "
                         f"--courses >= 1 (got {args.courses})")  # fmt: skip
    seed = int(raw)
    t0 = time.perf_counter()
    budget = gb.gait_budget(args.scale)
    options = profile_options(args.physics)
    study = choice.gait_study(budget, options=options, progress=True)  # cached by notebook 12
    classifiers, info = choice.fit_classifiers(study, online_budget(args.scale))
    k, wins = study.distinct
    print(f"study ({budget.name}, {args.physics} physics): candidates {list(study.gaits)}; best per terrain "
          f"{study.best.best_gait.value_counts().to_dict()}; best fixed {study.best_fixed}; "
          f"distinct best gaits {k} {wins}; classifier test accuracy "
          + ", ".join(f"{g} {a:.3f}" for g, a in info.test_accuracy.items())
          + f"; {time.perf_counter() - t0:.0f} s")  # fmt: skip
    g = study.gain
    print(f"from the long walks: the per-terrain choice against the best fixed gait on courses "
          f"of equal distance per terrain: {g['table_cost']:.3f} vs {g['fixed_cost']:.3f} kJ/m, "
          f"saving {100 * g['gain']:.1f} % [{100 * g['gain_lo']:.1f}, {100 * g['gain_hi']:.1f}]")  # fmt: skip
    t1 = time.perf_counter()
    res = mission.run_missions(
        study.table_gaits, study.fixed_gait, classifiers, args.courses, PATCHES,
        gb.BENCH_SEED + 1000 * (seed + 1), budget.terrains, options, progress=True, cache=False,
    )  # fmt: skip
    costs = mission.mission_costs(res)
    print(f"{args.courses} fresh missions of {PATCHES} patches (bench seed {seed}), "
          f"{time.perf_counter() - t1:.0f} s; unit: kJ of electrical energy per delivered "
          "metre, 95 % bootstrap intervals over the missions")  # fmt: skip
    label = {"best_fixed": f"best fixed ({study.best_fixed})", "default": "default tripod"}
    for name, r in costs.iterrows():
        print(f"  {label.get(name, name)}: {r.cost:.3f} [{r.cost_lo:.3f}, {r.cost_hi:.3f}], "
              f"finished {int(r.finished)}/{int(r.missions)}, falls {int(r.falls)}, mean "
              f"switches {r.switches:.1f}, speed {r.speed:.3f} m/s")  # fmt: skip
    sw, orc, fx, df = (
        costs.loc[c, "cost"] for c in ("switching", "oracle", "best_fixed", "default")
    )
    gain = 1 - orc / fx
    kept = (fx - sw) / (fx - orc) if fx > orc else float("nan")
    keeps = f"{kept:.2f}" if fx > orc else "n/a (the oracle is not below the best fixed gait)"
    print(f"  oracle below the best fixed gait by {100 * gain:+.1f} %; switching keeps {keeps}")
    fs, fb = (int(costs.loc[c, "falls"]) for c in ("switching", "best_fixed"))
    n = int(costs.loc["switching", "missions"])
    missed = []
    if k < 3:
        missed.append(f"distinct best gaits {k} < 3")
    if not gain >= 0.10:
        missed.append("oracle >= 10 % below the best fixed gait")
    if not kept >= 0.8:
        missed.append("switching keeps >= 80 % of the oracle's gain")
    if fs > fb:
        missed.append("switching falls no more often than the best fixed gait")
    if missed:
        print("missed target(s): " + "; ".join(missed))
    print(f"gait choice: switching {sw:.3f}, oracle {orc:.3f}, best fixed {fx:.3f} "
          f"({study.best_fixed}), default tripod {df:.3f}, distinct best gaits {k}, falls "
          f"switching {fs}/{n} best fixed {fb}/{n}, physics {args.physics}")  # fmt: skip
    return 1 if missed else 0


if __name__ == "__main__":
    raise SystemExit(main())
