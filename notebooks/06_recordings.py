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
# # 06 Recordings: gait sessions and the network's training and pruning (rerun)
#
# The thesis had a GUI that showed the network and its training live (section 3.3). Here the
# same views are [rerun](https://rerun.io) recordings: open them with `rerun <file>.rrd`.
# `make recordings` writes one gait session per terrain; this notebook writes one gait session
# and the XOR training and pruning views, then reads each file back and draws a still of it
# with matplotlib, from the logged data, for readers without the viewer.

# %%
import matplotlib.pyplot as plt
import numpy as np

from thesislib.config import get_scale
from thesislib.sim import SENSOR_NAMES
from thesislib.viz.recording import (
    RECORDINGS_DIR,
    logged,
    read_rrd,
    record_gait,
    record_xor_views,
)
from thesislib.viz.style import save_figure, setup_style

setup_style()
scale = get_scale()
print(f"scale {scale.name}; recordings go to {RECORDINGS_DIR}")

# %% [markdown]
# ## A gait session on gravel
# The recording holds the heightfield, every body of the robot after each 10 ms physics step,
# the 24 sensors of Table 4.1 at 10 Hz and the two CPG outputs, on one `sim_time` timeline.

# %%
TERRAIN = "gravel"
gait_path = RECORDINGS_DIR / "gait_gravel.rrd"
values = record_gait(TERRAIN, gait_path, seed=0)
rec = read_rrd(gait_path)
print(f"{gait_path.name}: {len(rec)} entities, {gait_path.stat().st_size / 1e6:.1f} MB")

# %%
t_still = 5.0  # s
bodies = {k: v for k, v in rec.items() if k.startswith("/world/robot/") and k.count("/") == 3}
k_still = int(np.argmin(np.abs(rec["/world/robot/trunk"]["sim_time"].to_numpy() - t_still * 1e9)))
pos = {
    k.rsplit("/", 1)[1]: logged(v, "Transform3D:translation")[k_still] for k, v in bodies.items()
}
mesh = rec["/world/terrain"]
verts = logged(mesh, "Mesh3D:vertex_positions", row=0)
centre = pos["trunk"]
near = np.all(np.abs(verts[:, :2] - centre[:2]) < 0.45, axis=1)

fig = plt.figure(figsize=(14, 5.5))
ax = fig.add_subplot(1, 2, 1, projection="3d")
v = verts[near]
ax.plot_trisurf(v[:, 0], v[:, 1], v[:, 2], cmap="copper", alpha=0.6, linewidth=0)
for leg in ("rf", "rm", "rh", "lf", "lm", "lh"):
    chain = np.stack(
        [
            pos["trunk"],
            pos[f"coxa_{leg}"],
            pos[f"femur_{leg}"],
            pos[f"tibia_{leg}"],
            pos[f"foot_{leg}"],
        ]
    )
    ax.plot(*chain.T, "-o", ms=3, lw=2.5, color="C0" if leg in ("rf", "lm", "rh") else "C1")
ax.scatter(*pos["trunk"], s=80, color="k")
ax.set_box_aspect((1, 1, 0.5))
ax.set_title(f"AMOS II on {TERRAIN} at t = {t_still:.0f} s (bodies from the recording)")
ax2 = fig.add_subplot(1, 2, 2)
for name in ("ATRf", "ACRf", "AFRf"):
    group = {"T": "thoraco_TC", "C": "coxa_CTr", "F": "femur_FTi"}[name[1]]
    s = rec[f"/sensors/angles/{group}/{name}"]
    ax2.plot(s["sim_time"] / 1e9, logged(s, "Scalars:scalars"), label=name)
s = rec["/sensors/foot_contact/FRf"]
ax2.plot(
    s["sim_time"] / 1e9,
    logged(s, "Scalars:scalars"),
    label="FRf (contact)",
    color="k",
    lw=0.8,
)
ax2.axvline(t_still, color="0.5", ls="--")
ax2.set_xlabel("sim_time (s)")
ax2.set_ylabel("sensor value (lpzrobots units)")
ax2.legend(ncols=4, fontsize=8)
ax2.set_title("logged series, right front leg")
save_figure(fig, "recording_gait_still")
# the logged values are the simulation's
atrf = logged(rec["/sensors/angles/thoraco_TC/ATRf"], "Scalars:scalars")
assert np.array_equal(atrf, values[:, SENSOR_NAMES.index("ATRf")].astype(float))

# %% [markdown]
# ## XOR: training and pruning as live views
# `xor_training.rrd` draws the [2, 100, 1] network per epoch (red positive, blue negative
# weights; width by magnitude), the data of Fig 3.11 over the decision regions, and the
# accuracy and error curves; `xor_pruning.rrd` replays the pruning run of section 5.2.1 on a
# `pruning_step` timeline: lines vanish as synapses are removed, dead neurons disappear, and
# each step is logged as accepted or rejected with the live structure (a rejected step's
# accuracy dip is the candidate's; the network drawn is the one kept).

# %%
train_path, prune_path = record_xor_views(RECORDINGS_DIR, seed=0)
tr = read_rrd(train_path)
pr = read_rrd(prune_path)


def draw_logged_network(ax, rec, row, title):
    strips = rec["/network/synapses"]["LineStrips2D:strips"].iloc[row]
    colours = rec["/network/synapses"]["LineStrips2D:colors"].iloc[row]
    radii = rec["/network/synapses"]["LineStrips2D:radii"].iloc[row]
    for strip, c, r in zip(strips, colours, radii, strict=True):
        xy = np.asarray([np.asarray(p) for p in strip])
        rgba = [(int(c) >> s & 255) / 255 for s in (24, 16, 8, 0)]
        ax.plot(xy[:, 0], xy[:, 1], color=rgba[:3], lw=0.3 + 40 * r, alpha=0.7)
    pts = logged(rec["/network/neurons"], "Points2D:positions", row=row)
    # radii: scene units scaled to the spacing, or negative = UI points (a fixed size on screen)
    radii = np.asarray(rec["/network/neurons"]["Points2D:radii"].iloc[row])
    size = np.where(radii < 0, 30.0, 30 * (np.abs(radii) / 0.08) ** 2)
    ax.scatter(pts[:, 0], pts[:, 1], s=size, color="k", zorder=3)
    ax.set_title(title)
    ax.axis("off")


fig, axes = plt.subplots(1, 4, figsize=(18, 4.2))
draw_logged_network(
    axes[0], tr, -1, f"trained [2, 100, 1] (epoch {len(tr['/network/synapses']) - 1})"
)
img = tr["/xor/regions"]
buf = np.frombuffer(bytes(img["Image:buffer"].iloc[-1][0]), dtype=np.uint8).reshape(64, 64, 3)
axes[1].imshow(buf)
data = tr["/xor/data"]
xy = logged(data, "Points2D:positions", row=0)
cls = np.asarray([(int(c) >> 24) & 255 for c in data["Points2D:colors"].iloc[0]]) > 150  # red
axes[1].scatter(xy[:, 0], xy[:, 1], s=2, c=np.where(cls, "tab:red", "tab:blue"))
axes[1].set_title("data and decision regions (last epoch)")
axes[1].axis("off")
draw_logged_network(axes[2], pr, -1, "minimal structure (last pruning step)")
for key, label, style in (
    ("synapses_left", "candidate (Table 5.2 'synapses left')", "o"),
    ("accepted_net", "accepted network (drawn)", "-"),
):
    s = pr[f"/pruning/synapses/{key}"]  # logged as log10 of the count
    axes[3].plot(s["pruning_step"], 10 ** logged(s, "Scalars:scalars"), style, label=label)
axes[3].set_yscale("log")
axes[3].set_xlabel("pruning_step")
axes[3].set_ylabel("synapses left")
ax3 = axes[3].twinx()
s = pr["/pruning/accuracy/validation"]
ax3.plot(
    s["pruning_step"],
    logged(s, "Scalars:scalars"),
    "-s",
    color="C2",
    label="validation accuracy",
)
rejected = pr.get("/pruning/accuracy/rejected_step")  # the steps the loop rejected
if rejected is not None:
    ax3.plot(
        rejected["pruning_step"],
        logged(rejected, "Scalars:scalars"),
        "x",
        color="tab:red",
        ms=9,
        mew=2,
        label="rejected step (network kept)",
    )
handles = [h for ax in (axes[3], ax3) for h in ax.get_legend_handles_labels()[0]]
ax3.legend(handles=handles, fontsize=8, loc="lower left")
ax3.set_ylim(0.5, 1.01)
ax3.set_ylabel("validation accuracy", color="C2")
axes[3].set_title("pruning run (logged series)")
save_figure(fig, "recording_xor_still")
# the recording's step log: accepted or rejected, and the live structure
for line in pr["/pruning/log"]["TextLog:text"].iloc[-3:]:
    print(line[0])

# %% [markdown]
# To watch them: `rerun recordings/gait_gravel.rrd`, `rerun recordings/xor_training.rrd`,
# `rerun recordings/xor_pruning.rrd` (scrub the `sim_time`, `epoch` or `pruning_step`
# timeline).
