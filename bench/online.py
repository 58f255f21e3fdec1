"""Benchmark the terrain sensor on fresh realistic walks across patches of outdoor size.

Trains (or reads from the store, where notebook 11 put it) the terrain sensor of
``thesislib.experiments.online.training.SENSOR`` on the full scale's realistic training runs
(``realistic_runs(200, seed=0)``): a kitt_nn ensemble on phase-folded 40-tick windows and a
kitt_nn ensemble per leg and stride, fused with the legs' places. Then it simulates *fresh*
data, seeded from ``$THESIS_BENCH_SEED`` (default 0) and disjoint from every seed used in
training or in notebook 11:

- 10 realistic 10 s runs per terrain (base seed ``TEST_SEED + bench seed``): window accuracy of
  the window ensemble on all their 40-tick windows, beside a random forest trained on the same
  features of the same training runs (targets >= 0.90 and >= the forest's - 0.01);
- 10 seeded courses of 4 strips of ``--length MIN MAX`` metres (default 2-6 m, 30 m wide;
  seeds ``COURSE_SEED + 1000 (bench seed + 1) + i``), boundaries by the feet (4 of 6 on the new
  patch): per-tick accuracy of the sensor's decision (target >= 0.85), settled accuracy (from
  one stride after all six feet stand on the patch, target >= 0.92), median and p90 time to
  detect (targets <= 2.0 s and <= 4.0 s, nothing undetected);
- one 60 s walk on every terrain (seeds ``WALK_SEED + 100 bench seed + k``): changes of the
  decision per minute (false switches, target <= 0.3);
- the whole tick a robot runs (stride tracking, window features, both ensembles and the fusion;
  target <= 50 us here), best of 5 passes over one course, beside the previous pipeline (the
  running window features, one network and the HMM filter) in the same run.

Run: ``python bench/online.py [--length MIN MAX]`` (a few minutes with the store filled by
notebook 11 at full scale; otherwise the training runs are simulated and the networks trained
first). ``--scale quick`` trains on the quick scale's runs (a smoke test; targets not expected).
Prints as its last line ``online: window accuracy 0.NNN, per-tick accuracy 0.NNN, settled 0.NNN,
median time to detect N.N s, p90 N.N s, false switches N.NN per min, whole tick NN us, patches
A-B m``; exits 1 when a target is missed.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from thesislib.experiments.online import evaluation as online_eval
from thesislib.experiments.online.data import online_budget, realistic_runs, run_split, window_data
from thesislib.experiments.online.filtering import switches_per_minute
from thesislib.experiments.online.training import SENSOR, fit_sensor
from thesislib.experiments.terrain.classifiers import make_classifier

TEST_SEED = 1_000_003  # base seed of the fresh test runs (training uses 0)
TEST_RUNS = 10  # per terrain
COURSES = 10
PATCHES = 4
WALK_SEED = 3_000_003  # base seed of the fresh 60 s single-terrain walks
TARGETS = {"window": 0.90, "forest_margin": 0.01, "per_tick": 0.85, "settled": 0.92,
           "detect_s": 2.0, "p90_s": 4.0, "switches": 0.3, "tick_us": 50.0}  # fmt: skip


def _forest_accuracy(runs, budget, sensor, X_test, y_test) -> float:
    tr, _, _ = run_split(runs, 0)
    X, y, _ = window_data(runs, sensor.window.window, "phase", "thesis", tr)
    rf = make_classifier("random_forest", 0, n_estimators=budget.forest_trees).fit(X, y)
    return float((rf.predict(X_test) == y_test).mean())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scale", default="full", help="scale of the training runs (full)")
    parser.add_argument("--length", nargs=2, type=float, default=list(online_eval.OUTDOOR_LENGTH),
                        metavar=("MIN", "MAX"), help="strip lengths in metres (2 6)")  # fmt: skip
    args = parser.parse_args(argv)
    lo, hi = args.length
    strips = {**online_eval.OUTDOOR, "length": (lo, hi)}
    try:  # bad lengths are refused before anything is trained or simulated
        online_eval.course_layouts(1, PATCHES, online_eval.COURSE_SEED, **strips)
    except ValueError as err:
        parser.error(f"--length {lo:g} {hi:g}: {err}")
    seed = int(os.environ.get("THESIS_BENCH_SEED", "0") or 0)
    if seed < 0:
        raise SystemExit(f"THESIS_BENCH_SEED must be >= 0, got {seed}")
    t0 = time.perf_counter()
    budget = online_budget(args.scale)
    runs = realistic_runs(budget.runs_per_terrain, seed=0, progress=True)
    sensor, info = fit_sensor(runs, budget, SENSOR)
    print(
        f"training: {len(runs)} runs ({budget.name}), window ensemble {sensor.window.n_synapses} "
        f"synapses (test {info['window']['test_accuracy']:.3f}), leg ensemble "
        f"{sensor.legs.n_synapses} (test per stride {info['legs']['test_accuracy']:.3f}), "
        f"{time.perf_counter() - t0:.0f} s"
    )
    t1 = time.perf_counter()
    fresh = realistic_runs(TEST_RUNS, seed=TEST_SEED + seed, cache=False)
    X, y, _ = window_data(fresh, sensor.window.window, "phase", "thesis")
    acc = float((sensor.window.predict_features(X) == y).mean())
    forest = _forest_accuracy(runs, budget, sensor, X, y)
    courses = online_eval.simulate_courses(
        COURSES, PATCHES, seed=online_eval.COURSE_SEED + 1000 * (seed + 1), **strips
    )
    beliefs = [sensor.predict_run(r) for r in courses]
    ev = online_eval.evaluate_beliefs(
        beliefs, courses, "feet", [sensor.decisions(b) for b in beliefs]
    )
    walks = online_eval.single_terrain_walks(duration=60.0, seed=WALK_SEED + 100 * seed)
    rate = float(np.mean([switches_per_minute(sensor.decisions(sensor.predict_run(w)))
                          for w in walks]))  # fmt: skip
    tick = online_eval.sensor_tick_time(sensor, courses[0], repeat=5)
    d = ev.counted().detect_s
    undetected = int(np.isinf(d).sum())
    brief = ev.detections[ev.detections.visit_s < online_eval.MIN_VISIT]
    detect, p90 = ev.detect_quantile(0.5), ev.detect_quantile(0.9)
    settled = ev.settled_on_patch()
    print(
        f"fresh data (bench seed {seed}): {len(fresh)} runs, {len(y)} windows, {len(courses)} "
        f"courses of {PATCHES} strips of {lo:g}-{hi:g} m ({COURSES - len(courses)} left out), "
        f"{len(d)} boundaries (and {len(brief)} brief visits shorter than "
        f"{online_eval.MIN_VISIT:g} s, {int(np.isfinite(brief.detect_s).sum())} of them "
        f"detected), {len(walks)} walks of 60 s, {time.perf_counter() - t1:.0f} s"
    )
    print(
        f"  window accuracy {acc:.3f} (random forest on the same features {forest:.3f}); "
        f"per-tick accuracy {ev.accuracy:.3f}, settled {settled:.3f} (raw >= 4 s after a "
        f"boundary {ev.settled_accuracy(4.0):.3f}), detect median {detect:.1f} s, p90 "
        f"{p90:.1f} s, undetected {undetected}, false switches {rate:.2f} per min"
    )
    print(
        f"  per tick: the sensor {tick['whole_us']:.1f} us (strides, window features, "
        f"{len(sensor.legs.networks)} + {1 + len(sensor.window.ensemble)} networks, fusion); the "
        f"previous pipeline (running window features, one network, HMM filter) "
        f"{tick['previous_us']:.1f} us in the same run ({tick['whole_us'] / tick['previous_us']:.2f}x)"
    )
    missed = [
        name
        for name, ok in (
            ("window accuracy", acc >= TARGETS["window"]),
            ("window vs forest", acc >= forest - TARGETS["forest_margin"]),
            ("per-tick accuracy", ev.accuracy >= TARGETS["per_tick"]),
            ("settled accuracy", settled >= TARGETS["settled"]),
            ("median detect", detect <= TARGETS["detect_s"]),
            ("p90 detect", p90 <= TARGETS["p90_s"]),
            ("undetected", undetected == 0),
            ("false switches", rate <= TARGETS["switches"]),
            ("whole tick", tick["whole_us"] <= TARGETS["tick_us"]),
        )
        if not ok
    ]
    if missed:
        print(f"missed target(s): {', '.join(missed)} (targets {TARGETS})")
    print(
        f"online: window accuracy {acc:.3f}, per-tick accuracy {ev.accuracy:.3f}, settled "
        f"{settled:.3f}, median time to detect {detect:.1f} s, p90 {p90:.1f} s, false switches "
        f"{rate:.2f} per min, whole tick {tick['whole_us']:.0f} us, patches {lo:g}-{hi:g} m"
    )
    return 1 if missed else 0


if __name__ == "__main__":
    raise SystemExit(main())
