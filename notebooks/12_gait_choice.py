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
#     estimate_s: {full: 900, quick: 60}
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
#
# Everything runs on **two physics profiles** (`thesislib.sim.profiles`): `lpzrobots`, the thesis's
# world (servos of 26.75 N m at any speed, soft ground a hard plane 5 mm under the terrain), and
# `field`: every joint the EX-106+ of the energy model as a voltage-limited DC motor (its torque
# falls from 10.9 N m at rest to 0 at 9.5 rad/s), and sand, mud, swamp, snow and foam sinking under
# a foot by Bekker's pressure-sinkage law with published soil parameters. An ablation walks the
# field study's candidates with one part at a time.

# %%
from dataclasses import asdict, replace

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import seaborn as sns

from thesislib.config import get_scale
from thesislib.experiments.gait import budget as gb
from thesislib.experiments.gait import choice, controllers, mission, search, stats
from thesislib.experiments.gait import profiles as gp
from thesislib.experiments.online.data import online_budget
from thesislib.robot.servo import SERVO
from thesislib.sim import profiles as sp
from thesislib.sim.model import _base, robot_mass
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
# ## The field profile's physics
# **Servos**: the same datasheet as a DC motor behind a position loop clipped at the supply
# voltage: the actuator's `forcerange` is the stall torque, the joint's `damping` the back-EMF
# (stall torque / no-load speed; `implicitfast` integrates it implicitly), the targets carry the
# loop's velocity feed-forward (unloaded, a joint follows lpzrobots' path). **Ground**: the foot's
# contact with the soil gets a `solref`/`solimp` fitted to the soil's law (the impedance's width at
# the sinkage under 25 N); below, the law's sinkage of a foot (a plate of the foot's radius) and
# MuJoCo's static sinkage of the fitted contact (the tests check 5, 10 and 20 N within 15 %).

# %%
radius, area, diag = _base().foot
rows = []
for terrain, name in sp.TERRAIN_SOILS.items():
    soil = sp.SOILS[name]
    c = sp.soil_contact(terrain, radius, area, diag)
    row = {"terrain": terrain, "soil": soil.name, "n": soil.n, "k_c (kN/m^(n+1))": soil.k_c / 1e3,
           "k_phi (kN/m^(n+2))": soil.k_phi / 1e3, "source": soil.source}  # fmt: skip
    r = np.geomspace(1e-5, 1.0, 20000)
    f = np.maximum.accumulate(sp.static_load(c["solref"], c["solimp"], diag, r))
    for load in (5.0, 10.0, 20.0):
        row[f"law {load:g} N (mm)"] = 1e3 * float(sp.bekker_sinkage(soil, load, radius, area))
        row[f"MuJoCo {load:g} N (mm)"] = 1e3 * float(np.interp(load, f, r))
    rows.append(row)
soils = pd.DataFrame(rows).set_index("terrain")
save_table(soils, "gait_field_soils")
print("field servos:", {k: round(v, 4) for k, v in sp.servo_parameters().items()})
soils

# %% [markdown]
# ## Searching the gait space per terrain
# The search runs on the field profile: every search walk lasts `search_duration` s after 2 s of
# settling, one walk per candidate and terrain on the terrain's own seed (every candidate walks
# the same ground, noise and start). Its cost: electrical energy per metre, infinite when it
# fell. The search's initial population (a Latin-hypercube sample of the gait space and the named
# gaits) also walks on lpzrobots' profile, with the same seeds: the figure shows the cost against
# the CPG frequency (colour: the lift, the CTr amplitude p2) per terrain on both profiles, the same
# gaits on the same ground: where the servos' limit and the sinkage move the cheapest gait.

# %%
SHOWN = ("lpzrobots", "field")
options = {p: gp.profile_options(p) for p in gp.ABLATION}
found = search.search(budget, options=options["field"], progress=True)
land = pd.concat(
    [gp.landscape(gp.population(budget, options[p], progress=True)).assign(profile=p)
     for p in SHOWN], ignore_index=True,
)  # fmt: skip
terrains = list(budget.terrains)
fig, axes = plt.subplots(len(SHOWN), len(terrains), figsize=(2.2 * len(terrains) + 1, 6.5),
                         sharex=True, squeeze=False, layout="constrained")  # fmt: skip
norm = plt.Normalize(*search.SPACE["p2"])
for i, p in enumerate(SHOWN):
    for j, t in enumerate(terrains):
        ax = axes[i, j]
        d = land[(land.profile == p) & (land.terrain == t)]
        sc = ax.scatter(d.frequency, d.cost, c=d.lift, cmap="viridis", norm=norm, s=12)
        ax.set_yscale("log")
        ax.set_title(f"{t} ({p})", fontsize=8)
        ax.tick_params(which="both", labelsize=6)  # the log axis's minor labels too
        if j == 0:
            ax.set_ylabel("J per metre")
        if i == len(SHOWN) - 1:
            ax.set_xlabel("frequency")
fig.colorbar(sc, ax=axes, label="lift (CTr amplitude p2)", shrink=0.8)
fig.suptitle("The search's initial population: electrical cost against the CPG frequency and "
             "lift, per terrain (rows: physics profile; log scale)")  # fmt: skip
save_figure(fig, "gait_search.png")
winners = pd.DataFrame(
    [
        {
            "objective": o,
            "gait": g,
            **asdict(found.gaits[g]),
            "pattern": search.pattern_of(found.gaits[g]),
        }  # fmt: skip
        for o, g in found.winners.items()
    ]
).drop(columns=["offsets", "name"])
save_table(winners.set_index("objective"), "gait_search_winners")
print(f"field search: {len(found.gaits)} gaits, {len(found.walks)} search walks; on both "
      f"profiles {len(land)} population walks that delivered distance")  # fmt: skip
winners

# %% [markdown]
# ## The candidates on every terrain, long, on both profiles
# The default tripod, the search's best single gait and the gaits that lower the summed cost of
# the per-terrain choice most walk `seeds` walks of `duration` s on every terrain, on the field
# profile and, the same gaits and seeds, on lpzrobots'. Costs are kJ per delivered metre with
# 95 % bootstrap intervals over the walks; falls per 100 m walked with exact Poisson intervals;
# slip is the distance the feet slide while in contact, per 100 m.

# %%
field_study = choice.gait_study(budget, options=options["field"], progress=True)
studies = {"lpzrobots": gp.on_profile(field_study, budget, "lpzrobots", progress=True),
           "field": field_study}  # fmt: skip
summary = pd.concat([studies[p].summary.assign(profile=p) for p in SHOWN], ignore_index=True)
save_table(summary.set_index(["profile", "terrain", "gait"]), "gait_long_walks")
fig, axes = plt.subplots(1, len(SHOWN), figsize=(7 * len(SHOWN), 0.55 * len(terrains) + 2.5))
for ax, p in zip(np.atleast_1d(axes), SHOWN, strict=True):
    st = studies[p]
    piv = {k: st.summary.pivot_table(index="terrain", columns="gait", values=k)
           .loc[terrains, list(st.gaits)] for k in ("cost", "cost_lo", "cost_hi")}  # fmt: skip
    note = piv["cost"].map(lambda v: f"{v:.2f}") + "\n[" + piv["cost_lo"].map(
        lambda v: f"{v:.2f}") + ", " + piv["cost_hi"].map(lambda v: f"{v:.2f}") + "]"  # fmt: skip
    sns.heatmap(np.log10(piv["cost"]), annot=note, fmt="", cmap="viridis_r", ax=ax,
                annot_kws={"size": 6}, cbar_kws={"label": "log10 kJ per delivered metre"})  # fmt: skip
    ax.set_title(f"{p}: {budget.seeds} walks x {budget.duration:g} s (95 % intervals)", fontsize=9)
    ax.set_xticklabels(ax.get_xticklabels(), rotation=20, ha="right", fontsize=7)
fig.suptitle("Electrical mission cost per terrain and candidate gait, per physics profile")
save_figure(fig, "gait_cost_heatmap.png")
best = pd.concat([studies[p].best.assign(profile=p) for p in SHOWN])
save_table(best.reset_index().set_index(["profile", "terrain"]), "gait_best_per_terrain")
gains = pd.DataFrame({p: studies[p].gain for p in SHOWN}).T
gains["best_fixed"] = [studies[p].best_fixed for p in SHOWN]
gains["distinct"] = [studies[p].distinct[0] for p in SHOWN]
gains["wins"] = [str(studies[p].distinct[1]) for p in SHOWN]
save_table(gains, "gait_choice_gain")
for p in SHOWN:
    g = studies[p].gain
    print(f"{p}: best fixed {studies[p].best_fixed}; distinct best gaits {studies[p].distinct}; "
          f"the per-terrain choice saves {100 * g['gain']:.1f} % [{100 * g['gain_lo']:.1f}, "
          f"{100 * g['gain_hi']:.1f}] on courses of equal distance per terrain")  # fmt: skip
best

# %%
fig, axes = plt.subplots(len(SHOWN), 3, figsize=(16, 4.5 * len(SHOWN)), sharey=True,
                         squeeze=False)  # fmt: skip
for row, p in zip(axes, SHOWN, strict=True):
    st = studies[p]
    for ax, (col, label) in zip(row, [("falls_100m", "falls per 100 m"),
                                      ("slip_100m", "slip per 100 m (m)"),
                                      ("speed", "speed (m/s)")], strict=True):  # fmt: skip
        for i, g in enumerate(st.gaits):
            d = st.summary[st.summary.gait == g].set_index("terrain").loc[terrains]
            y = np.arange(len(terrains)) + (i - len(st.gaits) / 2) * 0.12
            err = None
            if col != "speed":
                err = np.vstack([d[col] - d[f"{col}_lo"], d[f"{col}_hi"] - d[col]])
            ax.errorbar(d[col], y, xerr=err, fmt="o", ms=3, capsize=2, label=g)
        ax.set_xlabel(f"{label} ({p})")
    row[0].set_yticks(range(len(terrains)), terrains)
    row[2].legend(fontsize=7, loc="lower right")
fig.suptitle("Falls and foot slip per 100 m (95 % intervals), speed, per terrain and gait; "
             "rows: physics profile")  # fmt: skip
save_figure(fig, "gait_falls_slip.png")
walked = []
for p in SHOWN:
    st = studies[p]
    w = st.summary.groupby("gait").agg(
        walks=("walks", "sum"), falls=("falls", "sum"), failures=("failures", "sum"),
        speed=("speed", "mean"), froude=("froude", "mean"), beyond_envelope=("beyond", "mean"),
    )  # fmt: skip
    w["metres"] = st.walks.groupby("gait").walked.sum()
    fl = [stats.poisson_interval(int(r.falls), r.metres / 100) for r in w.itertuples()]
    w[["falls_100m", "falls_100m_lo", "falls_100m_hi"]] = fl
    walked.append(w.assign(profile=p).reset_index().set_index(["profile", "gait"]))
walked = pd.concat(walked)
save_table(walked, "gait_falls_per_gait")
walked

# %% [markdown]
# ## The ablation: servos alone, ground alone, both
# The candidate gaits' long walks (their first `ablation_seeds` seeds on every profile, equal
# samples) on lpzrobots' physics, with the datasheet servos alone, with the yielding ground alone
# and with both. Per profile: how many gaits are each clearly best on two terrains or more,
# how many terrains' best gaits are separated from the runner-up, the best fixed gait and what
# the per-terrain choice saves against it, and the share of joint-steps beyond the datasheet's
# torque-speed line (0 where the servos are the datasheet's: they cannot go beyond it).

# %%
parts = {p: gp.on_profile(field_study, budget, p, seeds=budget.ablation_seeds, pieces=False,
                          progress=True) for p in ("field_servos", "field_ground")}  # fmt: skip
abl = gp.ablation(studies | parts, budget.ablation_seeds)
save_table(abl["table"], "gait_ablation")
save_table(abl["summary"].set_index(["profile", "terrain", "gait"]), "gait_ablation_walks")
piv = abl["summary"].pivot_table(index="terrain", columns=["profile", "gait"], values="cost")
fig, axes = plt.subplots(1, len(gp.ABLATION), figsize=(4.2 * len(gp.ABLATION), 0.5 * len(terrains)
                         + 2), sharey=True)  # fmt: skip
for ax, p in zip(axes, gp.ABLATION, strict=True):
    d = piv[p].loc[terrains]
    sns.heatmap(np.log10(d), ax=ax, cmap="viridis_r", cbar=ax is axes[-1], annot=d.map(
        lambda v: f"{v:.2f}"), fmt="", annot_kws={"size": 6}, vmin=np.log10(piv.min().min()),
        vmax=np.log10(piv[np.isfinite(piv)].max().max()))  # fmt: skip
    ax.set_title(p, fontsize=9)
    ax.set_xticklabels(ax.get_xticklabels(), rotation=25, ha="right", fontsize=6)
    ax.set_xlabel("")
fig.suptitle("Ablation: kJ per delivered metre of the field study's candidates on each profile")
save_figure(fig, "gait_ablation.png")
abl["table"]

# %% [markdown]
# ## One online classifier per gait
# A gait changes every signal the classifier sees: each gait of the table gets its own
# classifier (notebook 11's method: phase-folded 40-tick windows, kitt_nn), trained on that
# gait's long walks cut into pieces, on its profile.

# %%
classifiers, clf_tables = {}, []
for p in SHOWN:
    classifiers[p], t = choice.fit_classifiers(studies[p], online_budget(scale))
    clf_tables.append(t.assign(profile=p).reset_index().set_index(["profile", "gait"]))
clf_table = pd.concat(clf_tables)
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
# the metres of the finished ones. A walk is simulated until its outcome is decided (first a
# third of the budget, the whole budget when that does not decide it: the same outcome and
# energy). MuJoCo prints `Nan, Inf or huge value in QACC ... The simulation is unstable` below
# when a walk breaks down (after a fall, or driven off the ground): MuJoCo resets it, and the
# mission rule counts it failed from its first broken tick (`sim_error`, or the fall or the
# departure that came first).

# %%
results, costs = {}, {}
for p in SHOWN:
    st = studies[p]
    results[p] = mission.run_missions(
        st.table_gaits, st.fixed_gait, classifiers[p], budget.courses, budget.course_patches,
        gb.MISSION_SEED, budget.terrains, options[p], dwells=budget.dwells, progress=True,
    )  # fmt: skip
    costs[p] = mission.mission_costs(results[p])
all_costs = pd.concat([costs[p].assign(profile=p).reset_index().set_index(["profile", "controller"])
                       for p in SHOWN])  # fmt: skip
save_table(all_costs, "gait_missions")
targets = {}
for p in SHOWN:
    c = costs[p]
    o, f, s, d = (c.loc[k, "cost"] for k in ("oracle", "best_fixed", "switching", "default"))
    targets[p] = {"switching": s, "oracle": o, "best fixed": f, "default tripod": d,
                  "oracle gain": 1 - o / f, "kept": (f - s) / (f - o) if f > o else np.nan,
                  "falls switching": int(c.loc["switching", "falls"]),
                  "falls best fixed": int(c.loc["best_fixed", "falls"]),
                  "missions": int(c.loc["switching", "missions"])}  # fmt: skip
    print(f"{p}: the oracle is below the best fixed gait by {100 * targets[p]['oracle gain']:+.1f} %"
          f"; switching keeps {targets[p]['kept']:.2f} of that (NaN: the oracle is not below); "
          f"falls switching {targets[p]['falls switching']}, best fixed "
          f"{targets[p]['falls best fixed']} of {targets[p]['missions']}")  # fmt: skip
all_costs

# %%
fig, axes = plt.subplots(len(SHOWN), 2, figsize=(14, 4.5 * len(SHOWN)), squeeze=False)
for (ax0, ax1), p in zip(axes, SHOWN, strict=True):
    c, res = costs[p], results[p]
    names = list(c.index)
    finite = np.r_[c.cost_hi, c.cost][np.isfinite(np.r_[c.cost_hi, c.cost])]
    top = 1.2 * finite.max() if len(finite) else 1.0
    # an infinite cost or bound (no metre delivered, no mission finished) is drawn at the top
    shown = np.minimum(c.cost, top)
    lo_err = np.clip(shown - np.minimum(c.cost_lo, top), 0, None)
    hi_err = np.clip(np.minimum(c.cost_hi, top) - shown, 0, None)
    ax0.bar(names, shown, yerr=[lo_err, hi_err], capsize=4)
    ax0.set_ylim(0, 1.05 * top)
    for i, v in enumerate(c.cost):  # a bar cut at the top says its value
        if not v <= top:
            ax0.annotate(f"{v:.2f}", (i, top), ha="center", va="bottom", fontsize=8)
    ax0.set_ylabel("kJ per delivered metre")
    ax0.set_title(f"{p}: {budget.courses} missions of {budget.course_patches} patches "
                  "(95 % intervals)", fontsize=10)  # fmt: skip
    plt.setp(ax0.get_xticklabels(), rotation=20, ha="right")  # long names apart
    per = res.assign(kj_m=res.electrical / res.distance / 1e3)
    per = per.pivot_table(index="course", columns="controller", values="kj_m")
    for k in ("switching", "oracle", "best_fixed", "default"):
        ax1.plot(per.index, per[k], "o-", ms=4, label=k)
    failed = res[~res.finished]
    ax1.scatter(failed.course, failed.electrical / failed.distance / 1e3, s=90,
                facecolors="none", edgecolors="r", label="failed mission")  # fmt: skip
    ax1.set_yscale("log")
    ax1.set_xlabel("course")
    ax1.xaxis.set_major_locator(plt.MaxNLocator(integer=True))  # courses are numbered
    ax1.set_ylabel(f"kJ per metre of the course ({p})")
    ax1.legend(fontsize=8)
save_figure(fig, "gait_missions.png")

# %% [markdown]
# ## A mission in rerun
# The switching controller's walk of a field-profile mission, with the filtered belief beside the
# true terrain, the gait switches marked and the power the servos draw:
# `rerun recordings/gait_switching.rrd`. The mission shown is the first of the computed missions
# in which the controller switched and the robot stayed on the course (if none did, the next
# seeds are walked until one does; the cell says which).

# %%
from thesislib.sim import simulate_course  # noqa: E402
from thesislib.viz.recording import RECORDINGS_DIR, record_crossing  # noqa: E402

rec_p = "field"
st = studies[rec_p]
pick = gp.switching_mission(st, classifiers[rec_p], results[rec_p], budget, gb.MISSION_SEED)
m0 = mission.mission(pick["seed"], budget.course_patches, budget.terrains)
ctl = controllers.FilteredSwitching(st.table_gaits, classifiers[rec_p], default=st.fixed_gait)
r0 = pick["row"]
# the mission's walk up to 3 s past its end (the same draws: a shorter walk is a prefix)
shown = replace(m0.layout, duration=round(min(m0.budget, r0["time"] + 3.0), 1))
walk = simulate_course(shown, m0.seed, options[rec_p], controller=ctl)
power = dict(zip(("copper", "motion", "idle"), (walk.electrical_parts / 0.1).T, strict=True))
power["total"] = walk.electrical / 0.1
title = f"gait switching mission, {rec_p} physics (course {pick['course']}): belief and gait"
path = record_crossing(walk, None, RECORDINGS_DIR / "gait_switching.rrd", probs=np.array(ctl.beliefs),
                       probs_label="belief", power=power, title=title)  # fmt: skip
print(f"recorded course {pick['course']} (seed {pick['seed']}; "
      f"{'one of the computed missions' if pick['computed'] else 'walked for the recording'}): "
      f"{r0['outcome']}, {r0['switches']} switches")  # fmt: skip
print("switches (tick, believed terrain, new gait):", ctl.log)
print(f"{path}: {path.stat().st_size / 1e6:.1f} MB, gaits {walk.gaits}")
fig, axes = plt.subplots(3, 1, figsize=(12, 7), sharex=True)
axes[0].step(walk.time, walk.gait_index, where="post")
axes[0].set_yticks(range(len(walk.gaits)), walk.gaits, fontsize=7)
axes[0].set_title(f"{rec_p} physics, course {pick['course']}: "
                  f"{' -> '.join(m0.layout.terrains[: budget.course_patches])} "
                  f"({r0['outcome']} at {r0['time']:.1f} s; the walk shown to 3 s past it)",
                  fontsize=10)  # fmt: skip
bel = np.array(ctl.beliefs)
true = np.where(walk.truth >= 0, walk.truth, 0)
has = np.isfinite(bel).all(axis=1)  # ticks before the first output have no belief
axes[1].plot(walk.time[has], bel[has][np.arange(has.sum()), true[has]],
             label="belief in the true terrain")  # fmt: skip
axes[1].plot(walk.time[has], bel[has].max(axis=1), ":", label="belief of the winner")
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
    ax.axvline(r0["time"], color="k", lw=0.8)
save_figure(fig, "gait_switching.png")

# %% [markdown]
# ## What it shows
# The tables above carry the numbers; README's *Measured* table quotes the full-scale run. Read
# them with the search's limits in mind: a few dozen candidates per terrain, one search walk
# each, so the per-terrain optima are approximate; the long walks then decide among the
# candidates with intervals. The targets of the field profile (issue 33): at least 3 gaits each
# clearly best on 2 terrains or more, the oracle >= 10 % below the best fixed gait on missions,
# switching keeping >= 80 % of that, switching falling no more often than the best fixed gait.

# %%
for p in SHOWN:
    t = targets[p]
    print(f"{p}: best gait per terrain {studies[p].best.best_gait.value_counts().to_dict()}; "
          f"separated from the runner-up on {int(studies[p].best.separated.sum())} of "
          f"{len(studies[p].best)} terrains")  # fmt: skip
    print(f"  mission cost (kJ/m): switching {t['switching']:.3f}, oracle {t['oracle']:.3f}, "
          f"best fixed {t['best fixed']:.3f} ({studies[p].best_fixed}), default tripod "
          f"{t['default tripod']:.3f}; distinct best gaits {studies[p].distinct[0]}")  # fmt: skip
pd.DataFrame(targets).T
