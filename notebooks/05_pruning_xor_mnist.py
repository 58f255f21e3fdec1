# %% [markdown]
# # 05 The pruning algorithm: minimal structures on XOR and MNIST (thesis 3.4, 5.2)
#
# The pruning algorithm (section 3.4.2) starts from an oversized, fully connected network
# trained to a required validation accuracy and repeatedly removes the synapses whose weight
# changed least during training (Eq 3.13, against the *true* initial weights), retraining when
# the accuracy drops, lowering the percentile level when it cannot be restored, and stopping
# when even a single synapse cannot go: the last accepted network is the *minimal structure*.
# `thesislib.pruning.prune` implements the loop; the removal criterion is one argument, so
# weight change, weight magnitude (Han et al. 2015) and random removal run through the same
# loop. Expensive runs are cached under `data/pruning/<scale>/`.

# %%
import time

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.ticker import NullFormatter
from threadpoolctl import threadpool_limits

from thesislib import pruning
from thesislib.config import DATA_DIR, get_scale
from thesislib.data import load_mnist, make_xor, train_val_test_split
from thesislib.plotting import save_figure, save_table, setup_style
from thesislib.pruning import MNIST_PROTOCOL, XOR_PROTOCOL

setup_style()
scale = get_scale()
CACHE = DATA_DIR / "pruning" / scale.name
threadpool_limits(1)  # tiny matrices: one BLAS thread is fastest (field notes)
print(f"scale: {scale.name}; cache: {CACHE}")
print(XOR_PROTOCOL)
print(MNIST_PROTOCOL)

# %% [markdown]
# ## XOR: [2, 100, 1] down to a minimal structure (section 5.2.1)
# Parameters as in the thesis: required validation accuracy 0.9, percentile levels
# [50, 20, 5, 0], learning rate 0.5. The thesis states no batch size here; we update after
# every sample (batch 1) because this project's network sums the mini-batch gradient (Eq 3.8),
# and with batches of 10 a [2, 100, 1] sigmoid net saturates at lr 0.5 (see `XOR_PROTOCOL`).
# Each observation draws its own XOR data (seed = observation) split
# 50/25/25 into training, validation and test data, and its own initial weights. After the
# loop the minimal structure is retrained (`final_epochs`), which changes no synapse.

# %%
xor_runs = []
for obs in range(scale.pruning_observations):
    X, y = make_xor(seed=obs)
    Xtr, ytr, Xv, yv, Xte, yte = train_val_test_split(X, y, (0.5, 0.25, 0.25), seed=obs)
    t0 = time.perf_counter()
    res = pruning.cached_prune(
        CACHE,
        {"name": "xor", "criterion": "weight_change", "seed": obs, "init": XOR_PROTOCOL.init},
        XOR_PROTOCOL.network(seed=obs),
        Xtr,
        ytr,
        Xv,
        yv,
        X_test=Xte,
        y_test=yte,
        seed=obs,
        **XOR_PROTOCOL.prune_kwargs(),
    )
    xor_runs.append(res)
    print(
        f"obs {obs}: {res.structure}, {res.history['synapses left'].iloc[0]} -> "
        f"{res.n_synapses} synapses, {len(res.history) - 1} steps, test accuracy "
        f"{res.test_accuracy:.3f} ({time.perf_counter() - t0:.1f} s incl. cache)"
    )
xor_summary = pd.DataFrame(
    {
        "structure": [str(r.structure) for r in xor_runs],
        "synapses": [r.n_synapses for r in xor_runs],
        "steps": [len(r.history) - 1 for r in xor_runs],
        "validation accuracy": [r.validation_accuracy for r in xor_runs],
        "test accuracy": [r.test_accuracy for r in xor_runs],
        "stop reason": [r.stop_reason for r in xor_runs],
    },
    index=pd.Index(range(len(xor_runs)), name="observation"),
)
save_table(xor_summary, "pruning_xor_minimal_structures")
xor_summary


# %% [markdown]
# ## Fig 5.3: structure, synapses and test accuracy per pruning step (XOR)
# The state of the *current* network after every step (a rejected step leaves it unchanged),
# mean +- std over the observations; a finished run keeps its final value.


# %%
def band(ax, mat, label, colour):
    steps = np.arange(mat.shape[1])
    m, s = mat.mean(axis=0), mat.std(axis=0)
    ax.plot(steps, m, color=colour, label=label, marker=".")
    ax.fill_between(steps, m - s, m + s, color=colour, alpha=0.2)


def pruning_progress_figure(runs, title, log_synapses=True):
    hist = [r.history for r in runs]
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.8))
    band(axes[0], pruning.trajectory_matrix(hist, "hidden neurons left"), "hidden", "C0")
    band(axes[0], pruning.trajectory_matrix(hist, "input neurons left"), "input", "C1")
    axes[0].set(title="live neurons", xlabel="pruning step", ylabel="neurons")
    axes[0].legend()
    band(axes[1], pruning.trajectory_matrix(hist, "synapses left"), "synapses", "C2")
    axes[1].set(title="synapses", xlabel="pruning step", ylabel="live synapses")
    if log_synapses:
        axes[1].set_yscale("log")
    band(axes[2], pruning.trajectory_matrix(hist, "test accuracy"), "test", "C3")
    band(axes[2], pruning.trajectory_matrix(hist, "validation accuracy"), "validation", "C4")
    req = runs[0].required_accuracy
    axes[2].axhline(req, color="k", ls="--", lw=1, label=f"required {req}")
    axes[2].set(title="accuracy", xlabel="pruning step", ylabel="accuracy")
    axes[2].legend()
    fig.suptitle(f"{title} ({len(runs)} observations, mean +- std)")
    fig.tight_layout()
    return fig


fig = pruning_progress_figure(xor_runs, "Pruning on XOR, [2, 100, 1]")
save_figure(fig, "fig5.3_pruning_xor")
plt.show()

# %% [markdown]
# ## Fig 5.4: the XOR network before and after pruning
# Red synapses have positive weights, blue negative; width and opacity follow the magnitude.
# Dead neurons are hollow; (b) shows the compacted network (dead neurons physically removed).

# %%
fig, axes = plt.subplots(1, 2, figsize=(12, 5))
pruning.draw_network(
    xor_runs[0].initial_network, axes[0], title="(a) input: trained, fully connected [2, 100, 1]"
)
pruning.draw_network(
    xor_runs[0].network.compact(),
    axes[1],
    title=f"(b) output: minimal structure {xor_runs[0].structure}, "
    f"{xor_runs[0].n_synapses} synapses (compacted)",
)
save_figure(fig, "fig5.4_pruning_xor_networks")
plt.show()

# %% [markdown]
# ## MNIST: [784, 15, 10] (section 5.2.2)
# Required validation accuracy 0.89, learning rate 0.1, levels [50, 35, 20, 10, 5, 0], 10
# epochs of dense training, retraining for at most 20 epochs per step. Initial weights are
# N(0, 1/784) rather than the thesis code's N(0, 1) (see `MNIST_PROTOCOL`). Quick scale uses
# the first `scale.mnist_train` / `mnist_val` / `mnist_test` images.

# %%
Xtr, ytr, Xv, yv, Xte, yte = load_mnist(scale.mnist_train, scale.mnist_val, scale.mnist_test)
mnist_key = {
    "name": "mnist",
    "sizes": [scale.mnist_train, scale.mnist_val, scale.mnist_test],
    "init": MNIST_PROTOCOL.init,
}


def mnist_run(seed, criterion="weight_change"):
    return pruning.cached_prune(
        CACHE,
        {**mnist_key, "criterion": criterion, "seed": seed},
        MNIST_PROTOCOL.network(seed=seed),
        Xtr,
        ytr,
        Xv,
        yv,
        criterion=criterion,
        X_test=Xte,
        y_test=yte,
        seed=seed,
        progress=False,
        **MNIST_PROTOCOL.prune_kwargs(),
    )


mnist_runs = []
for obs in range(scale.pruning_observations):
    t0 = time.perf_counter()
    res = mnist_run(obs)
    mnist_runs.append(res)
    print(
        f"obs {obs}: {res.structure}, 11910 -> {res.n_synapses} synapses, "
        f"{len(res.history) - 1} steps, val {res.validation_accuracy:.4f}, "
        f"test {res.test_accuracy:.4f}, pruning took {res.seconds:.0f} s "
        f"({time.perf_counter() - t0:.1f} s now)"
    )
mnist_summary = pd.DataFrame(
    {
        "structure": [str(r.structure) for r in mnist_runs],
        "synapses": [r.n_synapses for r in mnist_runs],
        "removed %": [100 * (1 - r.n_synapses / 11910) for r in mnist_runs],
        "steps": [len(r.history) - 1 for r in mnist_runs],
        "validation accuracy": [r.validation_accuracy for r in mnist_runs],
        "test accuracy": [r.test_accuracy for r in mnist_runs],
        "seconds": [r.seconds for r in mnist_runs],
    },
    index=pd.Index(range(len(mnist_runs)), name="observation"),
)
save_table(mnist_summary, "pruning_mnist_minimal_structures")
print("thesis: [495, 15, 10], 11910 -> 835 synapses (92.9 %), test 0.888, 76 steps")
mnist_summary

# %% [markdown]
# ## Fig 5.5: pruning progress on MNIST

# %%
fig = pruning_progress_figure(mnist_runs, "Pruning on MNIST, [784, 15, 10]")
save_figure(fig, "fig5.5_pruning_mnist")
plt.show()

# %% [markdown]
# ## Table 5.2: the first steps of one MNIST observation
# As in the thesis, a rejected step's counts describe the rejected candidate; the next step
# starts again from the last accepted network at a lower level. `retrained` is the thesis's
# "retrained?" row (the requirement held, with 0 epochs when no retraining was needed).

# %%
h = mnist_runs[0].history.head(8)
max_ep = MNIST_PROTOCOL.retrain_epochs


def cell(v, fmt="{}"):
    return "X" if pd.isna(v) else fmt.format(v)


table52 = pd.DataFrame(
    {
        "percentile level": h["level"].map("{:g}".format),
        "synapses removed": h["synapses removed"].map(cell),
        "input neurons left": h["input neurons left"].map(str),
        "synapses left": h["synapses left"].map(str),
        "structure": h["structure"],
        "acc. after pruning": h["accuracy after pruning"].map(lambda v: cell(v, "{:.3f}")),
        "retrained?": h["retrained"].map(lambda v: "X" if pd.isna(v) else ("yes" if v else "no")),
        "epochs to retrain": [
            "X"
            if pd.isna(e)
            else (f">={e}" if (not pd.isna(ok) and not ok and e >= max_ep) else str(e))
            for e, ok in zip(h["epochs to retrain"], h["retrained"], strict=True)
        ],
        "validation accuracy": h["validation accuracy"].map("{:.4f}".format),
        "test accuracy": h["test accuracy"].map("{:.4f}".format),
    }
).T
table52.columns = ["0 (initial)"] + [str(c) for c in h["step"].iloc[1:]]
table52.columns.name = "step"
save_table(table52, "table5.2_pruning_mnist")
print(
    "thesis: levels 50 50 50 50 50 35 20 20; synapses left 11910 5955 2977 1488 744 967 1190 "
    "952; retrained X yes yes yes no no yes yes; epochs X 0 4 63 >100 >100 8 12"
)
table52

# %% [markdown]
# ## Fig 5.6: the MNIST network before and after pruning

# %%
fig, axes = plt.subplots(1, 2, figsize=(14, 7))
pruning.draw_network(
    mnist_runs[0].initial_network, axes[0], title="(a) input: fully connected [784, 15, 10]"
)
pruning.draw_network(
    mnist_runs[0].network.compact(),
    axes[1],
    title=f"(b) output: minimal structure {mnist_runs[0].structure}, "
    f"{mnist_runs[0].n_synapses} synapses (compacted)",
)
save_figure(fig, "fig5.6_pruning_mnist_networks")
plt.show()

# %% [markdown]
# ## Fig 5.7: what the minimal structure reveals (section 3.4.4)
# (a) Eq 5.1: the live connections of every input pixel to the 15 hidden neurons, as a grey
# level `255 n_con / 15`. (b) In white, the pixels with a live path to output neuron 7.
# Below each: the same maps summed over all observations.

# %%
net = mnist_runs[0].network
intensity = pruning.connection_intensity(net).reshape(28, 28)
to7 = np.zeros(784, bool)
to7[pruning.inputs_connected_to(net, 7)] = True
all_con = sum(pruning.input_connections(r.network) for r in mnist_runs).reshape(28, 28)
all_7 = sum(pruning.reachability(r.network)[:, 7].astype(int) for r in mnist_runs).reshape(28, 28)
fig, axes = plt.subplots(2, 2, figsize=(8, 8.5))
for ax, img, title, vmax in [
    (
        axes[0, 0],
        intensity,
        f"(a) Eq 5.1 grey level, {int((intensity > 0).sum())} live pixels\n(colour scale up to "
        f"the largest, {intensity.max():.0f} of 255)",
        max(float(intensity.max()), 1.0),
    ),
    (axes[0, 1], to7.reshape(28, 28), f"(b) pixels reaching class 7: {int(to7.sum())}", 1),
    (axes[1, 0], all_con, f"live connections, sum of {len(mnist_runs)} runs", None),
    (axes[1, 1], all_7, f"runs in which a pixel reaches 7 (of {len(mnist_runs)})", None),
]:
    im = ax.imshow(img, cmap="gray", vmin=0, vmax=vmax)
    ax.set_title(title, fontsize=10)
    ax.set_xticks([])
    ax.set_yticks([])
    fig.colorbar(im, ax=ax, fraction=0.046)
fig.tight_layout()
save_figure(fig, "fig5.7_pruning_mnist_pixels")
plt.show()
table = pruning.connectivity_table(
    net, input_names=[f"px{r}_{c}" for r in range(28) for c in range(28)]
)
print("most connected pixels:")
table.sort_values("connections", ascending=False).head(8)

# %% [markdown]
# ## Weight change against magnitude against random removal
# The same loop, parameters and data; only the removal criterion differs. Left: test accuracy
# of every accepted network against its live synapses. Right: validation accuracy right after
# a removal (before any retraining) against the synapses left, i.e. how much each criterion's
# choice hurts. Random removal is the control.

# %%
crit_runs = {c: [] for c in pruning.CRITERIA}
for c in pruning.CRITERIA:
    for seed in range(scale.pruning_criterion_observations):
        r = mnist_runs[seed] if (c == "weight_change" and seed < len(mnist_runs)) else None
        crit_runs[c].append(r if r is not None else mnist_run(seed, c))
fig, axes = plt.subplots(1, 2, figsize=(13, 4.5), sharey=False)
for k, (c, runs) in enumerate(crit_runs.items()):
    for i, r in enumerate(runs):
        a = r.accepted
        axes[0].plot(
            a["synapses left"], a["test accuracy"], marker=".", color=f"C{k}",
            alpha=0.8, label=f"{c} (final {np.mean([x.n_synapses for x in runs]):.0f})" if i == 0 else None,
        )  # fmt: skip
        hh = r.history[r.history["step"] > 0]
        axes[1].scatter(
            hh["synapses left"], hh["accuracy after pruning"], s=12, color=f"C{k}",
            label=c if i == 0 else None,
        )  # fmt: skip
for ax in axes:
    ax.set_xscale("log")
    ax.invert_xaxis()
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.axhline(
        MNIST_PROTOCOL.required_accuracy, color="k", ls="--", lw=1, label="required (validation)"
    )
    ax.set_xlabel("live synapses (log, fewer to the right)")
    ax.legend()
axes[0].set(ylabel="test accuracy", title="accepted networks")
axes[1].set(ylabel="validation accuracy after removal", title="damage of each removal step")
fig.suptitle(f"MNIST pruning by criterion ({scale.pruning_criterion_observations} run(s) each)")
fig.tight_layout()
save_figure(fig, "pruning_criteria_comparison_mnist")
plt.show()
crit_table = pd.DataFrame(
    {
        c: {
            "synapses (mean)": np.mean([r.n_synapses for r in runs]),
            "input neurons (mean)": np.mean([r.structure[0] for r in runs]),
            "test accuracy (mean)": np.mean([r.test_accuracy for r in runs]),
            "steps (mean)": np.mean([len(r.history) - 1 for r in runs]),
        }
        for c, runs in crit_runs.items()
    }
).T
save_table(crit_table, "pruning_criteria_comparison_mnist")
crit_table

# %% [markdown]
# ## The compacted minimal network against the full one
# `compact()` physically drops dead neurons (PyTorch's pruning only masks). Prediction time on
# the test images and one training epoch, best of several repeats, one BLAS thread. The masked
# minimal network computes exactly what the compacted one does, at the full network's cost.


# %%
def best_time(fn, repeat=5):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


full = mnist_runs[0].initial_network
masked = mnist_runs[0].network
small = masked.compact()
assert (small.predict(Xte) == masked.predict(Xte)).all()
n_ep = min(len(Xtr), 5000)
rows = {}
for name, n in [
    ("full [784, 15, 10]", full),
    ("pruned, masked", masked),
    (f"compacted {small.structure}", small),
]:
    Xin = Xte if n is not small else Xte[:, small.input_indices]
    Xfit = Xtr[:n_ep] if n is not small else Xtr[:n_ep][:, small.input_indices]
    rows[name] = {
        "synapses": n.n_synapses,
        "predict ms": 1e3 * best_time(lambda n=n, Xin=Xin: n.predict(Xin)),
        f"epoch of {n_ep} samples, ms": 1e3
        * best_time(
            lambda n=n, Xfit=Xfit: n.copy().fit(Xfit, ytr[:n_ep], epochs=1, monitor=False), 3
        ),
    }
speed = pd.DataFrame(rows).T
speed["predict speed-up"] = speed["predict ms"].iloc[0] / speed["predict ms"]
speed["epoch speed-up"] = speed.iloc[:, 2].iloc[0] / speed.iloc[:, 2]
save_table(speed, "pruning_speed_compacted_vs_full")
fig, ax = plt.subplots(figsize=(7, 3.2))
speed[["predict speed-up", "epoch speed-up"]].plot.barh(ax=ax)
ax.set(xlabel="speed-up over the full network (x)", title="Compacted minimal network vs full")
fig.tight_layout()
save_figure(fig, "pruning_speed_compacted_vs_full")
plt.show()
speed

# %% [markdown]
# ## Summary
# The loop keeps the required validation accuracy by construction (every accepted network meets
# it; `tests/test_pruning.py` checks the invariants). On XOR it shrinks [2, 100, 1] to a few
# hidden neurons (see the table above); the thesis reports [2, 2, 1] (6 synapses), which our
# runs do not reach: the last accepted nets keep a third hidden neuron. On MNIST it removes far more
# than the thesis's 92.9 %: mostly input pixels at the image border go first, and the pixels
# that stay are the centre of the digit field (Fig 5.7). Weight change and weight magnitude end
# close to each other; random removal, the control, stalls much earlier, so the criterion, not
# the retraining alone, finds the redundant synapses.
