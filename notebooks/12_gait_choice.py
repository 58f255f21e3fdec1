# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
#   thesis:
#     needs: []
# ---

# %% [markdown]
# # 12 Choosing the gait by terrain
#
# Section 4.2.3 gives saving energy as the reason to classify terrain at all; the thesis walks
# one gait only. Here the same 2-neuron CPG walks many gaits (`thesislib.robot.gaits`: its
# frequency, the TC/CTr amplitudes p1 and p2, and the leg pattern: tripod, tetrapod, wave), and
# the question is whether knowing the terrain lets the robot spend less energy on a mission:
#
# 1. **Energy** is what the servos draw from the battery (`thesislib.robot.servo`): copper loss
#    `tau^2 R / k_t^2`, the mechanical power drawn over the gear efficiency and the electronics'
#    idle power, with the constants of one real servo's datasheet. The mechanical work stays
#    beside it as a column.
# 2. **Gaits are searched per terrain** on that cost: a Latin-hypercube population of the gait
#    space, then a small evolution strategy per terrain (and one for the best single gait).
# 3. **The candidates walk long**: every candidate gait on every terrain, many seeds of long walks
#    (full scale: 10 x 60 s), falls and foot slip per 100 m with 95 % intervals.
# 4. **The mission**: cross a 4-patch course within a time budget; its cost is the electrical
#    energy per delivered metre, and a fall fails the mission: its energy is spent, its distance
#    is not delivered. The switching controller (acting on the filtered online classifier), an
#    oracle that knows the terrain, the best single fixed gait and the default tripod walk the
#    same seeded courses.

# %%
from dataclasses import asdict, replace

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import seaborn as sns

from thesislib.config import get_scale
from thesislib.experiments.gait import budget as gb
from thesislib.experiments.gait import choice, controllers, mission, search, stats
from thesislib.experiments.online.data import online_budget
from thesislib.robot.servo import SERVO
from thesislib.sim.model import robot_mass
from thesislib.viz.style import save_figure, save_table, setup_style

setup_style()
scale = get_scale()
budget = gb.gait_budget(scale)
print(budget)

# %% [markdown]
# ## The servo model
# The constants are the datasheet's; everything else is derived from them (the module
# docstring says why this servo: AMOS II's own servos have no published stall current or
# winding resistance, the nearest documented servo of the size the simulated robot asks for is
# used). They were fixed before any gait was walked.

# %%
servo = pd.Series(
    {
        **{k: v for k, v in asdict(SERVO).items()},
        "resistance (ohm)": SERVO.resistance,
        "torque constant (N m/A)": SERVO.torque_constant,
        "back-EMF constant (V s/rad)": SERVO.back_emf_constant,
        "gear efficiency": SERVO.gear_efficiency,
        "copper coefficient (W/(N m)^2)": SERVO.copper_coefficient,
        "idle power, 18 servos (W)": 18 * SERVO.idle_power,
        "robot mass (kg)": robot_mass(),
    },
    name="value",
)
save_table(servo.to_frame(), "gait_servo_model")
servo.to_frame()

# %% [markdown]
# ## Searching the gait space per terrain
# Every search walk lasts `search_duration` s after 2 s of settling, one walk per candidate and
# terrain on the terrain's own seed (every candidate walks the same ground, noise and start).
# Its cost: electrical energy per metre, infinite when it fell.

# %%
found = search.search(budget, progress=True)
sw = found.walks
fig, axes = plt.subplots(2, (len(budget.terrains) + 1) // 2, figsize=(16, 6.5), sharex=True)
for ax, t in zip(axes.ravel(), budget.terrains, strict=False):
    d = sw[(sw.terrain == t) & np.isfinite(sw.cost)].copy()
    d["pattern"] = [search.pattern_of(found.gaits[g]) for g in d.gait]
    d["frequency"] = [found.gaits[g].frequency for g in d.gait]
    sns.scatterplot(d, x="frequency", y="cost", hue="pattern", style="stage", ax=ax,
                    legend=ax is axes.ravel()[0], s=25)  # fmt: skip
    ax.set_yscale("log")
    ax.set_title(t, fontsize=10)
    ax.set_ylabel("J per metre")
for ax in axes.ravel()[len(budget.terrains) :]:
    ax.axis("off")
axes.ravel()[0].legend(fontsize=7, loc="upper right")
fig.suptitle("Search walks: electrical cost against the CPG frequency (log scale)")
save_figure(fig, "gait_search.png")
winners = pd.DataFrame(
    [
        {
            "objective": o,
            "gait": g,
            **asdict(found.gaits[g]),
            "pattern": search.pattern_of(found.gaits[g]),
        }
        for o, g in found.winners.items()
    ]
).drop(columns=["offsets", "name"])
save_table(winners.set_index("objective"), "gait_search_winners")
print(f"{len(found.gaits)} gaits, {len(sw)} search walks")
winners

# %% [markdown]
# ## The candidates on every terrain, long
# The default tripod, the search's best single gait and the gaits that lower the summed cost of
# the per-terrain choice most walk `seeds` walks of `duration` s on every terrain. Costs are kJ
# per delivered metre with 95 % bootstrap intervals over the walks; falls per 100 m walked with
# exact Poisson intervals; slip is the distance the feet slide while in contact, per 100 m.

# %%
study = choice.gait_study(budget, progress=True)
print("candidates:", list(study.gaits))
summary = study.summary
save_table(summary.set_index(["terrain", "gait"]), "gait_long_walks")
cost = summary.pivot_table(index="terrain", columns="gait", values="cost")
lo = summary.pivot_table(index="terrain", columns="gait", values="cost_lo")
hi = summary.pivot_table(index="terrain", columns="gait", values="cost_hi")
cost, lo, hi = (x.loc[list(budget.terrains), list(study.gaits)] for x in (cost, lo, hi))
note = cost.map(lambda v: f"{v:.2f}") + "\n[" + lo.map(lambda v: f"{v:.2f}") + ", " + hi.map(
    lambda v: f"{v:.2f}") + "]"  # fmt: skip
fig, ax = plt.subplots(figsize=(3 + 2.2 * len(study.gaits), 0.55 * len(budget.terrains) + 2))
sns.heatmap(np.log10(cost), annot=note, fmt="", cmap="viridis_r", ax=ax, annot_kws={"size": 7},
            cbar_kws={"label": "log10 kJ per delivered metre"})  # fmt: skip
ax.set_title(f"Electrical mission cost per terrain, {budget.seeds} walks x {budget.duration:g} s "
             "(95 % intervals)")  # fmt: skip
ax.set_xticklabels(ax.get_xticklabels(), rotation=20, ha="right", fontsize=8)
save_figure(fig, "gait_cost_heatmap.png")
best = study.best
save_table(best, "gait_best_per_terrain")
k, wins = study.distinct
print(f"best single fixed gait: {study.best_fixed}")
print(f"distinct best gaits (each clearly best on >= 2 terrains): {k} {wins}")
choice_gain = pd.Series(study.gain, name="value")
save_table(choice_gain.to_frame(), "gait_choice_gain")
print(f"on courses of equal distance per terrain the per-terrain choice would save "
      f"{100 * choice_gain.gain:.1f} % [{100 * choice_gain.gain_lo:.1f}, "
      f"{100 * choice_gain.gain_hi:.1f}] against "
      f"the best fixed gait (from the long walks)")  # fmt: skip
best

# %%
fig, axes = plt.subplots(1, 3, figsize=(16, 4.5), sharey=True)
order = list(budget.terrains)
for ax, (col, label) in zip(axes, [("falls_100m", "falls per 100 m"),
                                   ("slip_100m", "slip per 100 m (m)"),
                                   ("speed", "speed (m/s)")], strict=True):  # fmt: skip
    for i, g in enumerate(study.gaits):
        d = summary[summary.gait == g].set_index("terrain").loc[order]
        y = np.arange(len(order)) + (i - len(study.gaits) / 2) * 0.12
        err = None
        if col != "speed":
            err = np.vstack([d[col] - d[f"{col}_lo"], d[f"{col}_hi"] - d[col]])
        ax.errorbar(d[col], y, xerr=err, fmt="o", ms=3, capsize=2, label=g)
    ax.set_xlabel(label)
axes[0].set_yticks(range(len(order)), order)
axes[2].legend(fontsize=7, loc="lower right")
fig.suptitle("Falls and foot slip per 100 m (95 % intervals), speed, per terrain and gait")
save_figure(fig, "gait_falls_slip.png")
walked = summary.groupby("gait").agg(
    walks=("walks", "sum"), falls=("falls", "sum"), failures=("failures", "sum"),
    speed=("speed", "mean"), froude=("froude", "mean"), beyond_envelope=("beyond", "mean"),
)  # fmt: skip
walked["metres"] = study.walks.groupby("gait").walked.sum()
fl = [stats.poisson_interval(int(r.falls), r.metres / 100) for r in walked.itertuples()]
walked[["falls_100m", "falls_100m_lo", "falls_100m_hi"]] = fl
save_table(walked, "gait_falls_per_gait")
walked

# %% [markdown]
# ## One online classifier per gait
# A gait changes every signal the classifier sees: each gait of the table gets its own
# classifier (notebook 11's method: phase-folded 40-tick windows, kitt_nn), trained on that
# gait's long walks cut into pieces.

# %%
classifiers, clf_table = choice.fit_classifiers(study, online_budget(scale))
save_table(clf_table, "gait_classifiers")
clf_table

# %% [markdown]
# ## Missions
# Every controller walks the same seeded courses (same ground, noise and start). The switching
# controller starts with the best single gait, filters its classifier's outputs
# (`TerrainFilter`: 2 terrain changes a minute, evidence weight of one window) and switches to
# the believed terrain's gait, at most once per `DWELL` s of the new gait's classifier outputs;
# the oracle walks the true terrain's gait at once. A mission fails when the robot falls, leaves
# the ground or misses the time budget; its cost is the electrical energy of all missions over
# the metres of the finished ones.

# %%
results = mission.run_missions(
    study.table_gaits, study.fixed_gait, classifiers, budget.courses, budget.course_patches,
    gb.MISSION_SEED, budget.terrains, dwells=budget.dwells, progress=True,
)  # fmt: skip
costs = mission.mission_costs(results)
save_table(costs, "gait_missions")
o, f, s, d = (costs.loc[c, "cost"] for c in ("oracle", "best_fixed", "switching", "default"))
oracle_gain = 1 - o / f
kept = (f - s) / (f - o) if f > o else np.nan  # meaningless unless the oracle is below
print(f"missions: the oracle is below the best fixed gait by {100 * oracle_gain:+.1f} %; "
      f"switching keeps {kept:.2f} of that")  # fmt: skip
print(f"falls: switching {costs.loc['switching', 'falls']}/{costs.loc['switching', 'missions']}, "
      f"best fixed {costs.loc['best_fixed', 'falls']}/{costs.loc['best_fixed', 'missions']}")  # fmt: skip
costs

# %%
fig, axes = plt.subplots(1, 2, figsize=(14, 4.5))
names = list(costs.index)
finite = np.r_[costs.cost_hi, costs.cost][np.isfinite(np.r_[costs.cost_hi, costs.cost])]
top = 1.2 * finite.max() if len(finite) else 1.0
# an infinite cost or bound (no metre delivered, no mission finished) is drawn at the top
shown = np.minimum(costs.cost, top)
lo_err = np.clip(shown - np.minimum(costs.cost_lo, top), 0, None)
hi_err = np.clip(np.minimum(costs.cost_hi, top) - shown, 0, None)
axes[0].bar(names, shown, yerr=[lo_err, hi_err], capsize=4)
axes[0].set_ylim(0, 1.05 * top)
for i, c in enumerate(costs.cost):  # a bar cut at the top says its value
    if not c <= top:
        axes[0].annotate(f"{c:.2f}", (i, top), ha="center", va="bottom", fontsize=8)
axes[0].set_ylabel("kJ per delivered metre")
axes[0].set_title(f"{budget.courses} missions of {budget.course_patches} patches (95 % intervals)")
plt.setp(axes[0].get_xticklabels(), rotation=20, ha="right")  # long names apart
per = results.assign(kj_m=results.electrical / results.distance / 1e3)
per = per.pivot_table(index="course", columns="controller", values="kj_m")
for c in ("switching", "oracle", "best_fixed", "default"):
    axes[1].plot(per.index, per[c], "o-", ms=4, label=c)
failed = results[~results.finished]
axes[1].scatter(failed.course, failed.electrical / failed.distance / 1e3, s=90, facecolors="none",
                edgecolors="r", label="failed mission")  # fmt: skip
axes[1].set_yscale("log")
axes[1].set_xlabel("course")
axes[1].xaxis.set_major_locator(plt.MaxNLocator(integer=True))  # courses are numbered
axes[1].set_ylabel("kJ per metre of the course")
axes[1].legend(fontsize=8)
save_figure(fig, "gait_missions.png")

# %% [markdown]
# ## A mission in rerun
# The switching controller's walk of the first mission, with the filtered belief beside the true
# terrain, the gait switches marked and the power the servos draw:
# `rerun recordings/gait_switching.rrd`.

# %%
from thesislib.sim import REALISTIC_OPTIONS, simulate_course  # noqa: E402
from thesislib.viz.recording import RECORDINGS_DIR, record_crossing  # noqa: E402

m0 = mission.mission(gb.MISSION_SEED, budget.course_patches, budget.terrains)
ctl = controllers.FilteredSwitching(study.table_gaits, classifiers, default=study.fixed_gait)
# the mission's walk up to 3 s past its end (the same draws: a shorter walk is a prefix)
r0 = results[(results.course == 0) & (results.controller == "switching")].iloc[0]
shown = replace(m0.layout, duration=round(min(m0.budget, r0.time + 3.0), 1))
walk = simulate_course(shown, m0.seed, REALISTIC_OPTIONS, controller=ctl)
power = dict(zip(("copper", "motion", "idle"), (walk.electrical_parts / 0.1).T, strict=True))
power["total"] = walk.electrical / 0.1
path = record_crossing(walk, None, RECORDINGS_DIR / "gait_switching.rrd",
                       probs=np.array(ctl.beliefs), probs_label="belief", power=power)  # fmt: skip
print("switches (tick, believed terrain, new gait):", ctl.log)
print(f"{path}: {path.stat().st_size / 1e6:.1f} MB, gaits {walk.gaits}")
fig, axes = plt.subplots(3, 1, figsize=(12, 7), sharex=True)
axes[0].step(walk.time, walk.gait_index, where="post")
axes[0].set_yticks(range(len(walk.gaits)), walk.gaits, fontsize=7)
axes[0].set_title(f"mission 0: {' -> '.join(m0.layout.terrains[: budget.course_patches])} "
                  f"({r0.outcome} at {r0.time:.1f} s; the walk shown to 3 s past it)",
                  fontsize=10)  # fmt: skip
bel = np.array(ctl.beliefs)
true = np.where(walk.truth >= 0, walk.truth, 0)
axes[1].plot(walk.time, bel[np.arange(len(bel)), true], label="belief in the true terrain")
axes[1].plot(walk.time, np.nanmax(bel, axis=1), ":", label="belief of the winner")
axes[1].set_ylim(0, 1.05)
axes[1].legend(fontsize=8)
for name, v in power.items():
    axes[2].plot(walk.time, v, label=name, lw=1.6 if name == "total" else 0.8)
axes[2].set_ylabel("W")
axes[2].set_xlabel("time (s)")
axes[2].legend(fontsize=8, ncol=4)
for ax in axes:
    for b in walk.boundaries:
        ax.axvline(walk.time[b], color="r", ls="--", lw=0.7)
    ax.axvline(r0.time, color="k", lw=0.8)
save_figure(fig, "gait_switching.png")

# %% [markdown]
# ## What it shows
# The tables above carry the numbers; README's *Measured* table quotes the full-scale run. Read
# them with the search's limits in mind: a few dozen candidates per terrain, one search walk
# each, so the per-terrain optima are approximate; the long walks then decide among the
# candidates with intervals.

# %%
print(f"best gait per terrain: {best.best_gait.value_counts().to_dict()}")
print(
    f"clearly separated from the runner-up on {int(best.separated.sum())} of {len(best)} terrains"
)
print(f"mission cost (kJ/m): switching {s:.3f}, oracle {o:.3f}, best fixed {f:.3f} "
      f"({study.best_fixed}), default tripod {d:.3f}")  # fmt: skip
