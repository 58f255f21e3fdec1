# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
#   thesis:
#     needs: [datasets, realistic_runs]
#     timed:
#     - online_detection.csv
#     - online_detection.md
# ---

# %% [markdown]
# # 11 Online terrain classification while walking
#
# Section 4.2 names online classification, so that the robot can choose its gait, as the
# ultimate goal; the thesis never did it. Under the thesis's protocol every run starts the CPG
# from the same state, so every 40-step window sees the gait at the same phase. A robot that
# walks onto a new terrain does not. This notebook:
#
# 1. defines a realistic protocol (random CPG phase, control and sensor noise) and measures the
#    thesis's classifier under it;
# 2. makes classification work again with windows folded by the robot's own CPG phase, compares
#    kitt_nn with scikit-learn's classifiers on identical splits, and studies the channels
#    (extra sensors) and the window length;
# 3. walks AMOS II across seeded courses of terrain patches and predicts the terrain at every
#    10 Hz tick: accuracy, time to detect a new terrain, and the per-tick inference time of the
#    full and the pruned network;
# 4. turns the per-tick outputs into decisions a robot can act on (debouncing, majority, a
#    recursive Bayes filter) and measures their false switches on long single-terrain walks;
# 5. studies the evidence (window length in gait periods), why course accuracy sits below
#    single-terrain accuracy, and conditions never seen in training;
# 6. writes a rerun recording of one crossing.

# %%
from dataclasses import asdict

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from thesislib.config import get_scale
from thesislib.experiments.online import classifier as online
from thesislib.experiments.online import course_studies
from thesislib.experiments.online import evaluation as online_eval
from thesislib.experiments.online import studies as online_studies
from thesislib.experiments.online.data import (
    CHANNEL_SETS,
    EXTRA_NOISE_SCALE,
    online_budget,
    realistic_runs,
)
from thesislib.sim import REALISTIC_OPTIONS
from thesislib.terrains import TERRAIN_NAMES
from thesislib.viz.style import save_figure, save_table, setup_style

setup_style()
scale = get_scale()
budget = online_budget(scale)
print(budget)
print(REALISTIC_OPTIONS)
runs = realistic_runs(budget.runs_per_terrain, seed=0, progress=True)
print(f"{len(runs)} realistic runs ({budget.runs_per_terrain} per terrain requested)")
study_key = {"runs": runs.config, "budget": asdict(budget)}

# %% [markdown]
# ## The realistic protocol, and the thesis's classifier under it
# `REALISTIC_OPTIONS`: the CPG starts at a random phase; control noise 0.02 (1.2-1.5 degrees per
# command: a hobby servo's dead band plus gear backlash); sensor noise 0.01 of Table 4.1's range
# (0.6-0.75 degrees on an angle, about a servo potentiometer's noise and resolution; 0.01 on a
# foot contact). First measured: kitt_nn trained on ds_01 (the thesis protocol) and tested on
# the thesis's 40-step vectors of realistic runs.

# %%
transfer = online_studies.cached_study(
    "thesis_transfer",
    study_key,
    lambda: pd.DataFrame([online_studies.thesis_transfer(runs, budget, scale)]),
)
transfer.round(3)

# %% [markdown]
# ## Phase-folded windows
# The controller knows the phase of its CPG, `atan2(o2, o1)`. Each window's features are, per
# channel, its mean in each of 8 phase bins (a stride profile, averaged over the window's
# strides), its mean and its standard deviation (`thesislib.features.online`). The same run
# splits (80/10/10 by run, seeded per observation) for every classifier; windows of one run
# never straddle two splits.

# %%
compare = online_studies.compare_classifiers(
    runs, budget, [{"kind": "raw"}, {"kind": "phase"}], progress=True, cache=study_key
)
summary = compare.groupby(["kind", "classifier"]).accuracy.agg(["mean", "std", "count"]).round(3)
table = summary.reset_index().rename(columns={"kind": "features"})
table.insert(0, "protocol", "realistic")
thesis_rows = pd.DataFrame(
    [
        {
            "protocol": "thesis (ds_01) -> thesis",
            "features": "raw",
            "classifier": "kitt",
            "mean": transfer.thesis_test_accuracy[0],
        },
        {
            "protocol": "thesis (ds_01) -> realistic",
            "features": "raw",
            "classifier": "kitt",
            "mean": transfer.realistic_accuracy[0],
        },
    ]
)
table = pd.concat([thesis_rows, table], ignore_index=True)
table = table.set_index(["protocol", "features", "classifier"])
save_table(table, "online_protocols")
table

# %%
fig, ax = plt.subplots(figsize=(8, 4))
piv = compare.pivot_table(index="classifier", columns="kind", values="accuracy", aggfunc="mean")
err = compare.pivot_table(index="classifier", columns="kind", values="accuracy", aggfunc="std")
piv.plot.bar(ax=ax, yerr=err, capsize=3, rot=0)
ax.axhline(0.85, color="k", ls="--", lw=1, label="target 0.85")
ax.axhline(1 / 14, color="grey", ls=":", lw=1, label="chance")
ax.set_ylabel("test accuracy (40-step windows)")
ax.set_title(f"Realistic protocol, 14 terrains: raw vs phase-folded windows ({scale.name})")
ax.set_ylim(0, 1.05)
ax.legend(title="features", loc="upper left", bbox_to_anchor=(1.01, 1.0))
fig.tight_layout()
save_figure(fig, "online_classifiers.png")

# %% [markdown]
# ## Channels and window length
# The extra channels a robot could have: the actuator torques (servo current sensing) and the
# trunk's IMU, noised like the sensors at the same fraction of their range
# (`EXTRA_NOISE_SCALE`). Then kitt_nn's accuracy against the window length.

# %%
print("extra-channel noise scale (units per unit of range):", EXTRA_NOISE_SCALE)
sensors = online_studies.compare_classifiers(
    runs, budget, [{"channel_set": c} for c in CHANNEL_SETS], classifiers=("kitt",), cache=study_key
)
windows = online_studies.compare_classifiers(
    runs, budget, [{"window": w} for w in budget.window_lengths], classifiers=("kitt",),
    cache=study_key,
)  # fmt: skip
sens_table = sensors.groupby("channel_set").accuracy.agg(["mean", "std"]).round(3)
win_table = windows.groupby("window").accuracy.agg(["mean", "std"]).round(3)
save_table(sens_table, "online_channels")
save_table(win_table, "online_window_length")
fig, axes = plt.subplots(1, 2, figsize=(12, 4))
sens_table["mean"].reindex(list(CHANNEL_SETS)).plot.barh(
    ax=axes[0], xerr=sens_table["std"].reindex(list(CHANNEL_SETS)), capsize=3
)
axes[0].set_xlabel("kitt_nn test accuracy")
axes[0].set_title("Channels (realistic protocol, 40-step windows)")
axes[1].errorbar(win_table.index, win_table["mean"], yerr=win_table["std"], marker="o", capsize=3)
axes[1].set_xlabel("window length (ticks at 10 Hz)")
axes[1].set_ylabel("kitt_nn test accuracy")
axes[1].set_title("Accuracy against window length")
axes[1].axhline(0.85, color="k", ls="--", lw=1)
save_figure(fig, "online_channels_window_length.png")
pd.concat({"channels": sens_table, "window": win_table})

# %% [markdown]
# ## The online classifier, full and pruned
# kitt_nn [240, 20, 14] on phase-folded 40-step windows of the 24 sensors, trained on
# observation 0's training runs, then pruned with section 3.4's algorithm (the terrain
# protocol's levels and learning rate) to the dense validation accuracy minus 0.02, and
# compacted (dead inputs and neurons dropped).

# %%
clf, fit_info = online.fit_online(runs, budget)
pruned, prune_result = online.prune_online(clf, fit_info["data"], key={"scale": scale.name})
nets = pd.DataFrame(
    [
        {"network": "full", "synapses": clf.n_synapses, **clf.info},
        {"network": "pruned", **pruned.info},
    ]
).set_index("network")
save_table(nets, "online_networks")
nets

# %% [markdown]
# ## Walking across terrain patches
# Seeded courses of strips (each patch its own MuJoCo heightfield geom with its terrain's
# contact parameters and amplitude; `thesislib.sim.course`), never used in training. The robot
# starts in the first strip at a random pose and walks the realistic protocol. At every tick
# the classifier predicts from the most recent window. The true terrain is the one under the
# trunk; a new terrain counts as detected once it is predicted for 1 s in a row
# (`DETECTION_HOLD`), and the time to detect runs from the boundary to the start of that run.
# Walks that flip or leave the ground are dropped and counted. The per-tick accuracy counts
# every tick, the 4 s after each boundary too (the window still holds the old terrain); the
# settled accuracy only ticks at least 4 s past the last boundary.

# %%
course_runs = online_eval.simulate_courses(budget.courses, budget.course_patches)
evals = online_eval.evaluate_courses({"full": clf, "pruned": pruned}, course_runs)
timing = {
    name: online_eval.tick_time(c, course_runs[0])
    for name, c in (("full", clf), ("pruned", pruned))
}
rows = []
for name, ev in evals.items():
    d = ev.detections.detect_s
    rows.append(
        {
            "network": name,
            "courses": len(course_runs),
            "dropped courses": budget.courses - len(course_runs),
            "boundaries": len(d),
            "per-tick accuracy": ev.accuracy,
            "settled accuracy (>= 4 s after a boundary)": ev.settled_accuracy(4.0),
            "median detect (s)": ev.median_detect,
            "p90 detect (s)": ev.p90_detect,
            "undetected": int(np.isinf(d).sum()),
            "network per tick (us)": timing[name]["network_us"],
            "tick with features (us)": timing[name]["tick_us"],
        }
    )
detect_table = pd.DataFrame(rows).set_index("network")
save_table(detect_table, "online_detection")
detect_table

# %%
show = min(3, len(course_runs))
fig, axes = plt.subplots(show, 1, figsize=(12, 2.6 * show), squeeze=False, sharex=True)
ticks = evals["full"].ticks
for c in range(show):
    ax = axes[c, 0]
    t = ticks[ticks.course == c]
    ax.step(t.time, t.truth, where="post", color="k", lw=2, label="true terrain")
    sc = ax.scatter(t.time, t.pred, c=t.confidence, cmap="viridis", s=8, vmin=0, vmax=1)
    for b in course_runs[c].boundaries:
        ax.axvline(course_runs[c].time[b], color="r", lw=0.8, ls="--")
    used = sorted(set(t.truth) | set(t.pred))
    ax.set_yticks(used, [TERRAIN_NAMES[i] for i in used])
    ax.set_ylabel("terrain")
    ax.set_title(f"course {c}: {' -> '.join(course_runs[c].layout.terrains)}", fontsize=10)
axes[0, 0].legend(loc="upper left")
axes[-1, 0].set_xlabel("time (s)")
fig.colorbar(sc, ax=axes[:, 0], label="confidence (winning output share)")
save_figure(fig, "online_crossing_timeline.png")

# %%
fig, ax = plt.subplots(figsize=(7, 4))
for name, ev in evals.items():
    d = ev.detections.detect_s
    ax.hist(np.where(np.isinf(d), -1, d), bins=np.arange(-1.5, 20, 0.5), alpha=0.6, label=name)
ax.axvline(4.0, color="k", ls="--", lw=1, label="target 4 s")
ax.set_xlabel("time to detect after the boundary (s); -1 = never")
ax.set_ylabel("boundaries")
ax.set_title("Time to detect a new terrain")
ax.legend()
save_figure(fig, "online_detection_times.png")

# %% [markdown]
# ## Decisions a robot can act on
# A robot acts on the sequence of predictions, not on one window. Four rules turn the per-tick
# outputs into a decision (`thesislib.experiments.online.filtering`): the raw winner; switching
# only after 3 equal winners in a row (DogSurf's debouncing); the most frequent winner of the
# last second; and a recursive Bayes (HMM forward) filter whose terrain-persistence prior comes
# from one physical parameter, the expected terrain changes per minute (default 2: a change
# every 1.5 m at the robot's 3 m a minute, a densely varied ground; not taken from the courses,
# whose strips change 3-5 times a minute), and which counts each tick's data once across the
# overlapping windows (evidence weight 1 / window ticks). Boundaries are where at least 4 of
# the 6 feet stand on the new patch; latencies in seconds and in gait periods (one period is
# about 2.65 s). False switches: 60 s walks on one fresh patch of every terrain.

# %%
walks = online_eval.single_terrain_walks(duration=budget.walk_seconds,
                                         per_terrain=budget.walks_per_terrain)  # fmt: skip
print(f"{len(walks)} single-terrain walks of {budget.walk_seconds:g} s")
decision_key = {**study_key, "courses": budget.courses, "walks": budget.walks_per_terrain,
                "walk_s": budget.walk_seconds}  # fmt: skip
decisions = online_studies.cached_study(
    "decisions", decision_key,
    lambda: course_studies.decision_table(clf, course_runs, walks).reset_index(names="rule"),
).set_index("rule")  # fmt: skip
save_table(decisions, "online_decisions")
decisions

# %%
hazard = online_studies.cached_study(
    "filter_hazard", decision_key,
    lambda: course_studies.hazard_sensitivity(clf, course_runs, walks).reset_index(),
).set_index("changes per minute")  # fmt: skip
save_table(hazard, "online_filter_hazard")
fig, axes = plt.subplots(1, 2, figsize=(11, 3.6))
axes[0].plot(hazard.index, hazard["per-tick accuracy"], "o-", label="per-tick accuracy")
axes[0].plot(hazard.index, hazard["settled accuracy (>= 4 s)"], "s-", label="settled (>= 4 s)")
axes[0].set(xscale="log", xlabel="expected terrain changes per minute (the filter's prior)",
            ylabel="accuracy", title="Accuracy on the courses")  # fmt: skip
axes[0].legend()
axes[1].plot(hazard.index, hazard["median detect (s)"], "o-", label="median time to detect")
axes[1].plot(hazard.index, hazard["false switches per min"], "s-", label="false switches / min")
axes[1].set(xscale="log", xlabel="expected terrain changes per minute (the filter's prior)",
            ylabel="seconds, or switches per minute", title="Speed against false alarms")  # fmt: skip
axes[1].legend()
fig.suptitle("The filter's one parameter")
fig.tight_layout()
save_figure(fig, "online_filter_hazard.png")

# %%
switches = online_studies.cached_study(
    "false_switches", decision_key, lambda: course_studies.switch_table(clf, walks)
)
save_table(switches.set_index("terrain"), "online_false_switches")
switches.set_index("terrain").round(3)

# %% [markdown]
# ## Finer evidence: the window against the gait period
# Shorter windows react sooner but see less of the stride; the filter fuses them over time.
# Each window length trains its own classifier (same runs, same splits).

# %%
windows = online_studies.cached_study(
    "window_study", {**decision_key, "windows": list(budget.study_windows)},
    lambda: course_studies.window_study(runs, budget, course_runs,
                                        budget.study_windows).reset_index(),
).set_index("window (ticks)")  # fmt: skip
save_table(windows, "online_window_study")
fig, ax = plt.subplots(figsize=(7, 4))
x = windows["window (gait periods)"]
ax.plot(x, windows["window accuracy"], "o-", label="window accuracy (single-terrain runs)")
ax.plot(x, windows["per-tick accuracy (raw)"], "s--", label="per-tick on courses, raw")
ax.plot(x, windows["per-tick accuracy (filtered)"], "s-", label="per-tick on courses, filtered")
ax.set(xlabel="window length (gait periods of 2.65 s)", ylabel="accuracy",
       title="Window length against accuracy")  # fmt: skip
ax.legend()
save_figure(fig, "online_window_study.png")
windows.round(3)

# %% [markdown]
# ## The course gap
# Why is the accuracy on courses lower than on single-terrain runs, even once a window lies
# wholly on one patch? The same classifier on windows of the training protocol's test runs
# (on the training heightfields), on long walks on fresh heightfields, and on the courses'
# ticks at least 4 s after a boundary, by the trunk's and by the feet's boundaries.

# %%
from thesislib.experiments.online.data import run_split  # noqa: E402

gap = online_studies.cached_study(
    "course_gap", decision_key,
    lambda: course_studies.course_gap(clf, runs, run_split(runs, 0)[2], course_runs,
                                      walks).reset_index(names="setting"),
).set_index("setting")  # fmt: skip
save_table(gap, "online_course_gap")
gap.round(3)

# %% [markdown]
# The default strips (0.6-0.9 m) are barely longer than the robot's footprint plus one window,
# so much of a course is walked with feet or window on two patches, near a terraced edge. The
# same classifier on courses of 3 strips of growing length (the same seeds, raw winners,
# boundaries by the feet):

# %%
strips = online_studies.cached_study(
    "strip_lengths", {**study_key, "courses": budget.courses},
    lambda: course_studies.strip_length_study(clf, budget.courses),
).set_index("strip length (m)")  # fmt: skip
save_table(strips, "online_strip_lengths")
strips.round(3)

# %% [markdown]
# ## Conditions never seen in training
# Fresh runs at twice the training's sensor noise, at terrain noise 0.05 (training had none),
# and the long walks on heightfields that no training run stood on.

# %%
unseen = online_studies.cached_study(
    "unseen_conditions", decision_key,
    lambda: course_studies.unseen_conditions(clf, budget, walks,
                                             budget.unseen_runs).reset_index(names="condition"),
).set_index("condition")  # fmt: skip
save_table(unseen, "online_unseen_conditions")
unseen.round(3)

# %% [markdown]
# ## A crossing in rerun
# One course: the robot, the patches in their terrain colours, the prediction with its
# confidence beside the true terrain on the same timeline. Open it with
# `rerun recordings/online_crossing.rrd`.

# %%
from thesislib.sim import simulate_course  # noqa: E402
from thesislib.viz.recording import RECORDINGS_DIR, record_crossing  # noqa: E402

layout = online_eval.course_layouts(1, budget.course_patches)[0]
crossing = simulate_course(layout, online_eval.COURSE_SEED, REALISTIC_OPTIONS)
path = record_crossing(crossing, pruned, RECORDINGS_DIR / "online_crossing.rrd")
print(f"{path}: {path.stat().st_size / 1e6:.1f} MB")

# %% [markdown]
# ## On the field physics profile
# The realistic protocol's window accuracy on lpzrobots' physics and on the `field` profile
# (datasheet servos; sand, mud, swamp, snow and foam sinking by Bekker's law:
# `thesislib.sim.profiles`), the same seeds and a few hundred runs on each
# (`thesislib.experiments.online.profiles`): how the accuracy changes when soft ground yields
# (`soft`: the windows of the five yielding terrains, `hard`: the others).

# %%
from thesislib.experiments.online.profiles import profile_accuracy  # noqa: E402

by_profile = profile_accuracy(budget, progress=True)
save_table(by_profile, "online_physics_profiles")
by_profile.round(3)
