"""Benchmark the online terrain classifier on fresh realistic walks (notebook 11's setting).

Trains (or reads from the store) kitt_nn [240, 20, 14] on phase-folded 40-step windows of the
full scale's realistic training runs (``realistic_runs(200, seed=0)``) and its pruned network,
then simulates *fresh* data, seeded from ``$THESIS_BENCH_SEED`` (default 0) and disjoint from
every seed used in training:

- 10 realistic 10 s runs per terrain (base seed ``TEST_SEED + bench seed``): window accuracy of
  the full network on all their 40-step windows (target >= 0.92);
- 10 seeded courses of ``strip_course``'s default 4 strips (seeds ``COURSE_SEED + 1000 (bench
  seed + 1) + i``), decided by the HMM filter (notebook 11's default rule), boundaries by the
  feet (4 of 6 on the new patch): per-tick accuracy (target >= 0.85), median and p90 time to
  detect (targets <= 2.0 s and <= 4.0 s, nothing undetected);
- one 60 s walk on every terrain (seeds ``WALK_SEED + 100 bench seed + k``): changes of the
  filtered decision per minute (false switches, target <= 0.2);
- the whole tick a robot runs with the pruned network (feature update + network + filter; target
  <= 50 us here), best of 5 passes over one walk; beside it the network alone and the full one.

Run: ``python bench/online.py`` (a few minutes with the store filled by notebook 11 at full
scale; otherwise the training runs are simulated and the network pruned first).
``--scale quick`` trains on the quick scale's runs (fast, for a smoke test; targets not expected).
Prints as its last line ``online: window accuracy 0.NNN, per-tick accuracy 0.NNN, median time to
detect N.N s, p90 N.N s, false switches N.NN per min, whole tick NN us``; exits 1 when a target
is missed.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from thesislib.experiments.online import classifier as online
from thesislib.experiments.online import evaluation as online_eval
from thesislib.experiments.online.data import online_budget, realistic_runs, window_data
from thesislib.experiments.online.filtering import decide, switches_per_minute

TEST_SEED = 1_000_003  # base seed of the fresh test runs (training uses 0)
TEST_RUNS = 10  # per terrain
COURSES = 10
PATCHES = 4
WALK_SEED = 3_000_003  # base seed of the fresh 60 s single-terrain walks
TARGETS = {"window": 0.92, "per_tick": 0.85, "detect_s": 2.0, "p90_s": 4.0, "switches": 0.2,
           "tick_us": 50.0}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scale", default="full", help="scale of the training runs (full)")
    args = parser.parse_args(argv)
    seed = int(os.environ.get("THESIS_BENCH_SEED", "0") or 0)
    if seed < 0:
        raise SystemExit(f"THESIS_BENCH_SEED must be >= 0, got {seed}")
    t0 = time.perf_counter()
    budget = online_budget(args.scale)
    runs = realistic_runs(budget.runs_per_terrain, seed=0, progress=True)
    clf, info = online.fit_online(runs, budget)
    pruned, _ = online.prune_online(clf, info["data"], key={"scale": budget.name})
    print(
        f"training: {len(runs)} runs ({budget.name}), full {clf.n_synapses} synapses "
        f"(test {clf.info['test_accuracy']:.3f}), pruned {pruned.n_synapses} "
        f"(test {pruned.info['test_accuracy']:.3f}), {time.perf_counter() - t0:.0f} s"
    )
    t1 = time.perf_counter()
    fresh = realistic_runs(TEST_RUNS, seed=TEST_SEED + seed, cache=False)
    X, y, _ = window_data(fresh, clf.window, "phase", clf.channel_set)
    acc = float((clf.predict_features(X) == y).mean())
    acc_p = float((pruned.predict_features(X) == y).mean())
    courses = online_eval.simulate_courses(
        COURSES, PATCHES, seed=online_eval.COURSE_SEED + 1000 * (seed + 1)
    )
    clfs = {"full": clf, "pruned": pruned}
    ev = online_eval.evaluate_courses(clfs, courses, "filter", truth="feet")
    walks = online_eval.single_terrain_walks(duration=60.0, seed=WALK_SEED + 100 * seed)
    rates = {
        n: float(np.mean([switches_per_minute(decide(c.predict_run(w), "filter",
                                                     window_ticks=c.window)[0]) for w in walks]))
        for n, c in clfs.items()
    }  # fmt: skip
    full_t = online_eval.tick_time(clf, courses[0], repeat=5)
    pr_t = online_eval.tick_time(pruned, courses[0], repeat=5)
    print(
        f"fresh data (bench seed {seed}): {len(fresh)} runs, {len(y)} windows, {len(courses)} "
        f"courses, {len(ev['full'].detections)} boundaries, {len(walks)} walks of 60 s, "
        f"{time.perf_counter() - t1:.0f} s"
    )
    undetected = {}
    for name, e in ev.items():
        d = e.detections.detect_s
        undetected[name] = int(np.isinf(d).sum())
        print(
            f"  {name}: window accuracy {acc if name == 'full' else acc_p:.3f}, per-tick accuracy "
            f"{e.accuracy:.3f} (settled {e.settled_accuracy(4.0):.3f}), detect median "
            f"{e.median_detect:.1f} s, p90 {e.p90_detect:.1f} s, undetected {undetected[name]}, "
            f"false switches {rates[name]:.2f} per min"
        )
    print(
        f"  per tick: full network {full_t['network_us']:.1f} us ({full_t['whole_us']:.1f} us "
        f"with features and filter), pruned network {pr_t['network_us']:.1f} us "
        f"({pr_t['tick_us']:.1f} us with features, {pr_t['whole_us']:.1f} us with the filter)"
    )
    e = ev["full"]
    tick, detect, p90, rate = pr_t["whole_us"], e.median_detect, e.p90_detect, rates["full"]
    missed = [
        name
        for name, ok in (
            ("window accuracy", acc >= TARGETS["window"]),
            ("per-tick accuracy", e.accuracy >= TARGETS["per_tick"]),
            ("median detect", detect <= TARGETS["detect_s"]),
            ("p90 detect", p90 <= TARGETS["p90_s"]),
            ("undetected", undetected["full"] == 0),
            ("false switches", rate <= TARGETS["switches"]),
            ("whole tick", tick <= TARGETS["tick_us"]),
        )
        if not ok
    ]
    if missed:
        print(f"missed target(s): {', '.join(missed)} (targets {TARGETS})")
    print(
        f"online: window accuracy {acc:.3f}, per-tick accuracy {e.accuracy:.3f}, median time to "
        f"detect {detect:.1f} s, p90 {p90:.1f} s, false switches {rate:.2f} per min, whole tick "
        f"{tick:.0f} us"
    )
    return 1 if missed else 0


if __name__ == "__main__":
    raise SystemExit(main())
