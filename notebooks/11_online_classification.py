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
#     estimate_s: {full: 400, quick: 60}
#     timed:
#     - online_detection.csv
#     - online_detection.md
# ---

# %% [markdown]
# # 11 Terrain sensing a robot can act on
#
# Section 4.2 names online classification, so that the robot can choose its gait, as the goal;
# the thesis never did it. Under the thesis's protocol every run starts the CPG from the same
# state, so every 40-step window sees the gait at the same phase. A robot that walks onto a new
# terrain does not. This notebook:
#
# 1. defines a **realistic protocol** (random CPG phase, control and sensor noise) and measures
#    the same classifiers under it and under the thesis's protocol (the ceiling);
# 2. walks AMOS II across seeded **courses of outdoor patch sizes** (4 strips of 2-6 m) and
#    measures where the previous pipeline (one phase-folded window of all 24 sensors, an HMM
#    filter) loses its ticks;
# 3. builds **evidence per leg and per stride** (stance duration and duty, angles at touchdown
#    and liftoff, FTi deflection under load, contact depth at mid-stance, swing clearance;
#    Best et al. 2013 did this for a hexapod) and one kitt_nn network shared by the legs;
# 4. makes **kitt_nn as good as the best classifier** on the window features, step by step;
# 5. **fuses** the legs' likelihoods with the robot's geometry (the front legs reach a patch
#    first) and the window classifier in one filter: per-tick accuracy, settled accuracy, time
#    to detect, false switches and the whole tick's time, against the previous pipeline;
# 6. writes a rerun recording of one crossing with the per-leg beliefs.

# %%
from dataclasses import asdict

import matplotlib.pyplot as plt
import pandas as pd
from IPython.display import display

from thesislib.config import get_scale
from thesislib.experiments.online import classifier as online
from thesislib.experiments.online import course_studies, sensor_studies
from thesislib.experiments.online import evaluation as online_eval
from thesislib.experiments.online import studies as online_studies
from thesislib.experiments.online.data import online_budget, realistic_runs
from thesislib.experiments.online.filtering import decide, switches_per_minute
from thesislib.experiments.online.training import SENSOR, fit_sensor, with_fusion
from thesislib.sim import REALISTIC_OPTIONS
from thesislib.sim.course import OUTDOOR_LENGTH, STRIP_LENGTH
from thesislib.terrains import TERRAIN_NAMES
from thesislib.viz.style import save_figure, save_table, setup_style

setup_style()
scale = get_scale()
budget = online_budget(scale)
print(budget)
print(REALISTIC_OPTIONS)
print(SENSOR)
runs = realistic_runs(budget.runs_per_terrain, seed=0, progress=True)
print(f"{len(runs)} realistic runs ({budget.runs_per_terrain} per terrain requested)")
study_key = {"runs": runs.config, "budget": asdict(budget), "sensor": asdict(SENSOR)}

# %% [markdown]
# ## The protocols and their ceiling
# `REALISTIC_OPTIONS`: the CPG starts at a random phase; control noise 0.02 (1.2-1.5 degrees per
# command: a hobby servo's dead band plus gear backlash); sensor noise 0.01 of Table 4.1's range
# (0.6-0.75 degrees on an angle; 0.01 on a foot contact). The controller knows its CPG's phase,
# `atan2(o2, o1)`, so a window's features are, per channel, its mean in 8 phase bins, its mean
# and its std (`thesislib.features.online`). The same classifiers (kitt_nn [n, 64, 14],
# standardised, early stopping; a random forest), the same number of runs per terrain and the
# same 80/10/10 split by run under: the thesis's protocol (ds_01 of this simulator: fixed start
# phase, no noise, the raw 40-step vector after 10 steps), the realistic protocol with 40- and
# 80-tick windows, and the thesis's networks on the realistic runs' raw vectors.

# %%
ceiling = online_studies.cached_study(
    "ceiling", study_key, lambda: sensor_studies.ceiling_table(runs, budget, scale)
).set_index("protocol")
save_table(ceiling, "online_protocols")
ceiling.round(3)

# %% [markdown]
# ## Courses of outdoor patch sizes, and where the previous pipeline loses its ticks
# Seeded courses of 4 strips of 2-6 m (`strip_course(..., length=(2, 6))`, 30 m wide, 5 m of
# ground behind the start: the open-loop gait turns 20-70 degrees per 5 s on gravel, rock and
# sand, and must not walk off the side), each patch its own heightfield with its terrain's
# contact parameters; never used in training. The truth is the terrain under at least 4 of the
# 6 feet (a boundary is the tick the 4th foot stands on the new patch), detection needs 1 s of
# the new terrain in a row, false switches are counted on 60 s walks on one fresh patch of each
# terrain. The previous pipeline: kitt_nn [240, 20, 14] on the phase-folded 40-tick window of
# the 24 sensors and the HMM filter (2 changes per minute).

# %%
course_runs = online_eval.simulate_courses(budget.courses, budget.course_patches,
                                           **online_eval.OUTDOOR)  # fmt: skip
walks = online_eval.single_terrain_walks(duration=budget.walk_seconds,
                                         per_terrain=budget.walks_per_terrain)  # fmt: skip
print(f"{len(course_runs)} courses of {OUTDOOR_LENGTH[0]:g}-{OUTDOOR_LENGTH[1]:g} m strips "
      f"({budget.courses - len(course_runs)} left out: fell or left the ground), "
      f"{len(walks)} walks of {budget.walk_seconds:g} s")  # fmt: skip
previous, previous_info = online.fit_online(runs, budget)


def previous_decisions(walk_runs):
    out = [
        decide(previous.predict_run(r), "filter", window_ticks=previous.window) for r in walk_runs
    ]
    return [b for _, b in out], [p for p, _ in out]


prev_beliefs, prev_pred = previous_decisions(course_runs)
losses = online_studies.cached_study(
    "losses", {**study_key, "courses": budget.courses},
    lambda: sensor_studies.loss_table(prev_beliefs, prev_pred, course_runs),
).set_index("where")  # fmt: skip
save_table(losses, "online_losses")
losses.round(3)

# %% [markdown]
# ## Evidence per leg and per stride
# Each leg's stride runs from one mid-swing to the next (its phase is the CPG's, shifted by pi
# for the tripod LF, RM, LH), so it holds one whole stance. Per stride and leg,
# `thesislib.features.strides` computes 54 values from that leg's TC, CTr and FTi angles and
# its foot contact: the profile over the stride (8 bins), mean and std, stance duration and duty
# factor, the progress and angles at touchdown and at liftoff, the FTi deflection under load
# (stance minus swing), the contact depth at mid-stance and over the stance, and the swing's
# clearance. One kitt_nn ensemble is shared by the six legs (the leg is a one-hot input); its
# output is that leg's likelihood of the terrain under its foot.

# %%
sensor, sensor_info = fit_sensor(runs, budget, SENSOR)
legs_table = online_studies.cached_study(
    "legs", study_key, lambda: sensor_studies.leg_table(sensor.legs, runs)
).set_index("evidence")  # fmt: skip
save_table(legs_table, "online_legs")
legs_table.round(3)

# %%
from thesislib.experiments.online.legs import stride_data  # noqa: E402
from thesislib.features.strides import stride_feature_labels  # noqa: E402

strides = stride_data(runs)
labels = stride_feature_labels()
shown = ["duty", "FTi deflection under load", "contact depth mid-stance", "swing clearance (CTr)"]
fig, axes = plt.subplots(1, len(shown), figsize=(15, 4.2), sharey=True)
for ax, name in zip(axes, shown, strict=True):
    col = strides.X[:, labels.index(name)]
    ax.boxplot([col[strides.y == k] for k in range(len(TERRAIN_NAMES))],
               orientation="horizontal", showfliers=False)  # fmt: skip
    ax.set_title(name, fontsize=10)
    ax.set_xlabel("Table 4.1 units" if name != "duty" else "fraction of the stride")
axes[0].set_yticks(range(1, len(TERRAIN_NAMES) + 1), TERRAIN_NAMES)
fig.suptitle(f"Per-stride features by terrain ({len(strides)} strides of {len(runs)} runs)")
fig.tight_layout()
save_figure(fig, "online_stride_features.png")

# %% [markdown]
# ## kitt_nn as good as the best classifier
# The window classifier's steps, one change at a time, on the same phase-folded 40-tick windows
# and split (observation 0), beside the random forest on the same standardised features (the
# ceiling table's). More runs per terrain: from 50 to 100 to 200 they raised a single
# [240, 64, 14] from 0.777 to 0.809 to 0.828 and the forest from 0.845 to 0.865 to 0.876 (one
# split, measured while building this study); 400 would add about 0.02 for 143 s more of
# simulation, short of 0.90, so the realistic runs stay at 200 per terrain.

# %%
steps = online_studies.cached_study(
    "kitt_steps", study_key,
    lambda: sensor_studies.kitt_steps(runs, budget, sensor.window, ceiling.reset_index()),
).set_index("step")  # fmt: skip
save_table(steps, "online_kitt_steps")
steps.round(3)

# %% [markdown]
# ## The fused sensor on the courses
# `thesislib.experiments.online.sensor.TerrainSensor`: at every tripod event (twice per gait
# period) the three strides just finished go through the leg ensemble and the window ending
# there through the window ensemble; both feed one HMM over the terrain along the middle legs'
# path (`fusion.LegFusionFilter`, 2 changes per minute, 0.5 s steps). A stride counts for the
# place its leg stood: the front legs 0.15 m ahead of the middle ones, the hind legs 0.19 m
# behind (amosIIconf.cpp), i.e. 3 s and 3.8 s at 0.05 m/s. The belief at a tick is the smoothed
# one (forward over every step, backward from the front legs' latest strides), so a boundary is
# decided when the middle legs reach it, on what the front legs felt before. The decision holds
# until another terrain is believed at least 0.5. The evidence weights (0.5 per stride, 0.5 per
# window's worth of ticks) were chosen on 8 tuning courses with other seeds (70,000+) before
# these were walked. A boundary counts for the time to detect when the robot then stays on the
# new patch at least 5 s (the p90 target plus the 1 s hold): the open-loop robot wanders, and a
# shorter visit is counted apart as a brief visit. Rows: the previous
# pipeline, the legs alone without and with their places, and the sensor (legs with their
# places and the window ensemble); the whole tick of each, in microseconds on this machine.

# %%
variants = {
    "previous: 40-tick window, HMM filter": None,
    "legs, no geometry": with_fusion(sensor, window=None, geometry=False),
    "legs with their places": with_fusion(sensor, window=None),
    "sensor: legs with their places + window": sensor,
}


def sensor_decisions(s, walk_runs):
    beliefs = [s.predict_run(r) for r in walk_runs]
    return beliefs, [s.decisions(b) for b in beliefs]


def detect_rows():
    rows = []
    for name, s in variants.items():
        if s is None:
            b, p = prev_beliefs, prev_pred
            w = previous_decisions(walks)[1]
            tick = online_eval.tick_time(previous, course_runs[0])["whole_us"]
        else:
            b, p = sensor_decisions(s, course_runs)
            w = sensor_decisions(s, walks)[1]
            tick = online_eval.sensor_tick_time(s, course_runs[0])["whole_us"]
        rows.append({**sensor_studies.course_summary(name, b, p, course_runs, w),
                     "whole tick (us)": tick})  # fmt: skip
    return pd.DataFrame(rows)


detect_table = online_studies.cached_study(
    "detection", {**study_key, "courses": budget.courses}, detect_rows
).set_index("decision")  # fmt: skip
save_table(detect_table, "online_detection")
detect_table.round(3)

# %% [markdown]
# How sensitive the sensor is to its fusion's choices (the same courses and walks): the
# evidence weight per stride, the window's weight, the expected changes per minute, the
# decision's hysteresis and the speed that turns the legs' places into time.

# %%
grid = {
    "defaults": {},
    "stride evidence 1.0": {"evidence": 1.0},
    "window evidence 2": {"window_evidence": 2.0},
    "0.5 changes per minute": {"per_minute": 0.5},
    "decision at belief 0.8": {"switch_at": 0.8},
    "speed 0.08 m/s": {"speed": 0.08},
}


def fusion_rows():
    rows = []
    for name, kw in grid.items():
        s = with_fusion(sensor, **kw)
        b, p = sensor_decisions(s, course_runs)
        rows.append(sensor_studies.course_summary(name, b, p, course_runs,
                                                  sensor_decisions(s, walks)[1]))  # fmt: skip
    return pd.DataFrame(rows)


fusion = online_studies.cached_study(
    "fusion", {**study_key, "courses": budget.courses, "grid": grid}, fusion_rows
).set_index("decision")  # fmt: skip
save_table(fusion, "online_fusion")
fusion.round(3)

# %% [markdown]
# False switches of the sensor per terrain (the 60 s walks on fresh heightfields), and the
# stress case: the same sensor and the previous pipeline on strips of 0.6-0.9 m (barely longer
# than the footprint plus one window; no target).


# %%
def switch_rows():
    rows = []
    for w in walks:
        pred = sensor.decisions(sensor.predict_run(w))
        t = int(w.truth[0])
        ok = pred >= 0
        rows.append({"terrain": TERRAIN_NAMES[t], "accuracy": float((pred[ok] == t).mean()),
                     "switches per min": switches_per_minute(pred)})  # fmt: skip
    return pd.DataFrame(rows)


switches = online_studies.cached_study("sensor_switches", {**study_key, "walks": len(walks)},
                                       switch_rows).set_index("terrain")  # fmt: skip
save_table(switches, "online_false_switches")
stress_runs = online_eval.simulate_courses(budget.courses, budget.course_patches,
                                           seed=course_studies.STRIP_SEED, length=STRIP_LENGTH,
                                           width=10.0)  # fmt: skip


def stress_rows():
    rows = []
    b, p = previous_decisions(stress_runs)
    rows.append(sensor_studies.course_summary("previous: 40-tick window, HMM filter", b, p,
                                              stress_runs, []))  # fmt: skip
    b, p = sensor_decisions(sensor, stress_runs)
    rows.append(sensor_studies.course_summary("sensor", b, p, stress_runs, []))
    return pd.DataFrame(rows).drop(columns=["false switches per min"])


stress = online_studies.cached_study("stress", {**study_key, "courses": budget.courses},
                                     stress_rows).set_index("decision")  # fmt: skip
save_table(stress, "online_stress")
display(switches.round(3).T)
stress.round(3)

# %%
show = min(3, len(course_runs))
fig, axes = plt.subplots(
    show, 1, figsize=(12, 2.8 * show), squeeze=False, sharex=False, layout="constrained"
)  # titles clear of the row above
shown_beliefs, shown_pred = sensor_decisions(sensor, course_runs[:show])
ev_sensor = online_eval.evaluate_beliefs(shown_beliefs, course_runs[:show], "feet", shown_pred)
for c in range(show):
    ax = axes[c, 0]
    t = ev_sensor.ticks[ev_sensor.ticks.course == c]
    ax.step(t.time, t.truth, where="post", color="k", lw=2, label="true terrain (4 of 6 feet)")
    sc = ax.scatter(t.time, t.pred, c=t.confidence, cmap="viridis", s=6, vmin=0, vmax=1)
    used = sorted(set(t.truth) | set(t.pred))
    ax.set_yticks(used, [TERRAIN_NAMES[i] for i in used])
    ax.set_ylabel("terrain")
    if c == show - 1:
        ax.set_xlabel("time (s)")
    ax.set_title(f"course {c}: {' -> '.join(course_runs[c].layout.terrains)}", fontsize=10)
axes[0, 0].legend(loc="upper left")
fig.colorbar(sc, ax=axes[:, 0], label="belief of the decided terrain")
save_figure(fig, "online_crossing_timeline.png")

# %% [markdown]
# ## A crossing in rerun
# One course: the robot, the patches in their terrain colours, the sensor's decision with its
# belief beside the true terrain, and every leg's belief (its strides' likelihood of the
# terrain it decides) on the same timeline. Open it with `rerun recordings/online_crossing.rrd`.

# %%
from thesislib.sim import simulate_course  # noqa: E402
from thesislib.viz.recording import RECORDINGS_DIR, record_crossing  # noqa: E402

layout = online_eval.course_layouts(1, 2, **online_eval.OUTDOOR)[0]  # one boundary
crossing = simulate_course(layout, online_eval.COURSE_SEED, REALISTIC_OPTIONS)
beliefs = sensor.predict_run(crossing)
path = record_crossing(crossing, None, RECORDINGS_DIR / "online_crossing.rrd", probs=beliefs,
                       probs_label="belief", title="walk across patches: the terrain sensor",
                       leg_beliefs=sensor.leg_beliefs(crossing),
                       about="the terrain sensor: per-leg strides (a kitt_nn ensemble shared by "
                             "the legs) and a 40-tick window ensemble, fused with the legs' "
                             "places")  # fmt: skip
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
