# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
#   thesis:
#     needs: [mnist]
#     estimate_s: {full: 700, quick: 60}
#     timed:
#     - pruning_speed_compacted_vs_full.csv
#     - pruning_speed_compacted_vs_full.md
#     - pruning_speed_compacted_vs_full.png
# ---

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
# loop. Beyond the thesis, the last section compares five pruning methods at matched
# live-synapse counts (lottery-ticket rewinding and L1 thresholding among them). Expensive runs
# are cached under `data/pruning/<scale>/`.

# %%
import time
from dataclasses import replace

import matplotlib.pyplot as plt
from threadpoolctl import threadpool_limits

from thesislib import pruning
from thesislib.config import data_dir, get_scale
from thesislib.experiments.pruning import figures as pruning_figures
from thesislib.experiments.pruning import methods, methods_tables, study
from thesislib.pruning import MNIST_PROTOCOL, XOR_PROTOCOL
from thesislib.viz.style import save_figure, save_table, setup_style
from thesislib.xor_mnist import load_mnist, make_xor

setup_style()
scale = get_scale()
CACHE = data_dir() / "pruning" / scale.name
threadpool_limits(1)  # tiny matrices: one BLAS thread is fastest (field notes)
print(f"scale: {scale.name}; cache: {CACHE}")
print(XOR_PROTOCOL)
print(MNIST_PROTOCOL)

# %% [markdown]
# ## XOR: [2, 100, 1] down to a minimal structure (section 5.2.1)
# Parameters as in the thesis: required validation accuracy 0.9, percentile levels
# [50, 20, 5, 0], learning rate 0.5. The thesis states no batch size here; we update after
# every sample (batch 1) because this project's network sums the mini-batch gradient (Eq 3.8),
# and with batches of 10 a [2, 100, 1] sigmoid net diverges at lr 0.5 (see `XOR_PROTOCOL`).
# Retraining follows the thesis's code: a candidate below the requirement is retrained up to
# 100 epochs, giving up once its validation error is the worst of the last 10 epochs (the
# stability threshold of the thesis code's `try_to_train`); an accepted one is trained on while
# its validation accuracy still improves, so the kept net is the best its structure reaches.
# Each observation draws its own XOR data (seed = observation) split 50/25/25 into training,
# validation and test data, and its own initial weights (N(0, 1/n_in), the network's default).
# The observations run in lockstep, their networks of one shape trained as one stack
# (`thesislib.pruning.prune_many`: every run bit for bit what it is alone).

# %%
t0 = time.perf_counter()
xor_runs = study.xor_protocol_runs(scale.pruning_observations, CACHE)  # in lockstep, stacked
for obs, res in enumerate(xor_runs):
    print(
        f"obs {obs}: {res.structure}, {res.history['synapses left'].iloc[0]} -> "
        f"{res.n_synapses} synapses, {len(res.history) - 1} steps, test accuracy "
        f"{res.test_accuracy:.3f}"
    )
print(f"{len(xor_runs)} runs in {time.perf_counter() - t0:.1f} s now (cached runs are read)")
xor_summary = study.xor_summary_table(xor_runs)
save_table(xor_summary, "pruning_xor_minimal_structures")
xor_summary


# %% [markdown]
# ## Fig 3.12a: the minimal XOR networks that pruning found
# Two of the observations' minimal networks, compacted, and the two lines their hidden neurons
# draw in the input plane: the structure the thesis expects ("two lines in 2D space").

# %%
xor_datasets = [make_xor(seed=obs) for obs in range(len(xor_runs))]
fig = pruning_figures.minimal_xor_figure(xor_runs, xor_datasets)
save_figure(fig, "fig3.12_minimal_xor_networks")
plt.show()


# %% [markdown]
# ## Fig 5.3: structure, synapses and test accuracy per pruning step (XOR)
# The state of the *current* network after every step (a rejected step leaves it unchanged),
# mean +- std over the observations; a finished run keeps its final value.


# %%
fig = study.progress_figure(xor_runs, "Pruning on XOR, [2, 100, 1]")
save_figure(fig, "fig5.3_pruning_xor")
plt.show()

# %% [markdown]
# ## Fig 5.4: the XOR network before and after pruning
# Red synapses have positive weights, blue negative; width and opacity follow the magnitude.
# Dead neurons are hollow; (b) shows the compacted network (dead neurons physically removed).

# %%
fig = study.networks_figure(
    xor_runs[0], "(a) input: trained, fully connected [2, 100, 1]", figsize=(12, 5)
)
save_figure(fig, "fig5.4_pruning_xor_networks")
plt.show()

# %% [markdown]
# ## MNIST: [784, 15, 10] (section 5.2.2)
# Required validation accuracy 0.89, learning rate 0.1, levels [50, 35, 20, 10, 5, 0], 10
# epochs of dense training, retraining as in the thesis's code (up to 100 epochs, the error
# window of 10 epochs, and stopping as soon as the requirement holds, as `try_to_train` does;
# training accepted nets on while they improve kept more synapses here). Initial weights are
# N(0, 1/784) rather than the thesis code's N(0, 1) (see `MNIST_PROTOCOL`). Quick scale uses
# the first `scale.mnist_train` / `mnist_val` / `mnist_test` images.

# %%
mnist_data = load_mnist(scale.mnist_train, scale.mnist_val, scale.mnist_test)
Xtr, ytr, Xv, yv, Xte, yte = mnist_data
DENSE = MNIST_PROTOCOL.dense_synapses  # [784, 15, 10]: 784 * 15 + 15 * 10 = 11910
t0 = time.perf_counter()
mnist_runs = study.mnist_protocol_runs(scale)  # the seeds side by side, on every core
for obs, res in enumerate(mnist_runs):
    print(
        f"obs {obs}: {res.structure}, {DENSE} -> {res.n_synapses} synapses, "
        f"{len(res.history) - 1} steps, val {res.validation_accuracy:.4f}, "
        f"test {res.test_accuracy:.4f}, pruning took {res.seconds:.0f} s"
    )
print(f"{len(mnist_runs)} runs in {time.perf_counter() - t0:.1f} s now (cached runs are read)")
mnist_summary = study.mnist_summary_table(mnist_runs, DENSE)
save_table(mnist_summary, "pruning_mnist_minimal_structures")
print("thesis: [495, 15, 10], 11910 -> 835 synapses (92.9 %), test 0.888, 76 steps")
mnist_summary

# %% [markdown]
# ## Fig 5.5: pruning progress on MNIST

# %%
fig = study.progress_figure(mnist_runs, "Pruning on MNIST, [784, 15, 10]")
save_figure(fig, "fig5.5_pruning_mnist")
plt.show()

# %% [markdown]
# ## Table 5.2: the first steps of one MNIST observation
# As in the thesis, a rejected step's counts describe the rejected candidate; the next step
# starts again from the last accepted network at a lower level. `retrained` is the thesis's
# "retrained?" row (the requirement held, with 0 epochs when no retraining was needed).

# %%
table52 = study.table_5_2(mnist_runs[0].history, MNIST_PROTOCOL.retrain_epochs)
save_table(table52, "table5.2_pruning_mnist")
print(
    "thesis: levels 50 50 50 50 50 35 20 20; synapses left 11910 5955 2977 1488 744 967 1190 "
    "952; retrained X yes yes yes no no yes yes; epochs X 0 4 63 >100 >100 8 12"
)
table52

# %% [markdown]
# ## Fig 5.6: the MNIST network before and after pruning

# %%
fig = study.networks_figure(
    mnist_runs[0], "(a) input: fully connected [784, 15, 10]", figsize=(14, 7)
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
fig = study.pixel_maps_figure(mnist_runs, output=7)
save_figure(fig, "fig5.7_pruning_mnist_pixels")
plt.show()
table = pruning.connectivity_table(
    net, input_names=[f"px{r}_{c}" for r in range(28) for c in range(28)]
)
print("most connected pixels:")
table.sort_values("connections", ascending=False).head(8)

# %% [markdown]
# ## Fig 3.14: a '5' traced through the pruned network
# Which pixels of a test image of a 5 can reach the output neuron '5' at all, and how the
# surviving paths weigh them.

# %%
fig = pruning_figures.traced_digit_figure(mnist_runs[0], Xte, yte, digit=5)
save_figure(fig, "fig3.14_traced_digit_5")
plt.show()

# %% [markdown]
# ## Do different starting structures end at the same minimal structure?
# The thesis's open question (section 5.2.2), for MNIST: [784, 15, 10], [784, 30, 10] and
# [784, 50, 10], `scale.pruning_criterion_observations` seeds each, the same protocol otherwise.
# For every pair of runs: the surviving input pixels (overlap, Jaccard index) and the hidden
# neurons left.

# %%
starts = {"[784, 15, 10]": mnist_runs[: scale.pruning_criterion_observations]}
for hidden in (30, 50):
    proto = replace(MNIST_PROTOCOL, structure=(784, hidden, 10))
    starts[f"[784, {hidden}, 10]"] = study.mnist_protocol_runs(
        scale, n=scale.pruning_criterion_observations, protocol=proto
    )
pairs = study.structure_comparison(starts)
save_table(pairs, "pruning_mnist_starting_structures")
summary = (
    pairs.assign(same_start=pairs["start a"] == pairs["start b"])
    .groupby("same_start")[["jaccard", "shared pixels"]]
    .agg(["mean", "min", "max"])
)
print({k: [str(r.structure) for r in v] for k, v in starts.items()})
summary


# %% [markdown]
# ## Weight change against magnitude against random removal
# The same loop, parameters and data; only the removal criterion differs. Left: test accuracy
# of every accepted network against its live synapses. Right: validation accuracy right after
# a removal (before any retraining) against the synapses left, i.e. how much each criterion's
# choice hurts. Random removal is the control.

# %%
crit_runs = {  # weight change: the runs above, read from the cache
    c: study.mnist_protocol_runs(scale, n=scale.pruning_criterion_observations, criterion=c)
    for c in pruning.CRITERIA
}
fig = study.criteria_figure(crit_runs, MNIST_PROTOCOL.required_accuracy)
save_figure(fig, "pruning_criteria_comparison_mnist")
plt.show()
crit_table = study.criteria_table(crit_runs)
save_table(crit_table, "pruning_criteria_comparison_mnist")
crit_table

# %% [markdown]
# ## The compacted minimal network against the full one
# `compact()` physically drops dead neurons (PyTorch's pruning only masks). Prediction time on
# the test images and one training epoch, best of several repeats, one BLAS thread. The masked
# minimal network computes exactly what the compacted one does, at the full network's cost.


# %%
full = mnist_runs[0].initial_network
masked = mnist_runs[0].network
speed = study.speed_table(full, masked, Xte, Xtr, ytr, n_epoch=min(len(Xtr), 5000))
save_table(speed, "pruning_speed_compacted_vs_full")
fig = study.speed_figure(speed)
save_figure(fig, "pruning_speed_compacted_vs_full")
plt.show()
speed

# %% [markdown]
# ## Does weight change find what matters? Five methods at matched live-synapse counts
# Beyond the thesis (issue 28). The criterion comparison above runs every criterion through the
# thesis's loop, which stops each one wherever it can no longer hold 0.89: it compares where the
# loop ends, not the accuracy at a given size. Here every method walks **the same schedule of
# live-synapse counts** from the same trained dense network per seed (the start of the thesis
# loop above), with **the same retraining budget at every count** (`methods_budget(scale)`:
# at most `retrain_epochs` epochs, stopping after `patience` epochs without a better validation
# accuracy, best weights kept; lr 0.1, batches of 10), on the same splits, each count's
# shuffles seeded by the seed and the count (random's scores are drawn from that generator first):
#
# - **weight change** `|w - w_init|` (the thesis's criterion, Eq 3.13), fine-tuned;
# - **magnitude** `|w|` (Han et al. 2015), fine-tuned;
# - **random** (the control), fine-tuned;
# - **lottery ticket** (Frankle and Carbin 2019): keep the largest `|w|`, rewind the survivors and
#   the biases to their initial values, retrain (iterative magnitude pruning with rewinding);
# - **L1**: the network trained from the same initial weights with an L1 penalty (proximal SGD,
#   as many epochs as the dense training), its largest `|w|` kept at each count (one shot), then
#   fine-tuned.
#
# **Counts are live synapses** (weights with their mask on, after dropping the synapses that
# cannot reach an output); **biases are not counted**. Each method keeps as many synapses as it
# can without exceeding the count. The thesis loop itself (grey, one line per seed) is drawn
# beside: its accepted networks are only retrained until they hold 0.89 on the validation data,
# so it reads its test accuracy at the requirement, not at its best. For scale, a linear
# classifier: LeCun et al. (1998) give 7,850 weights (784 x 10 + 10 biases) for 0.88; ours is
# kitt_nn [784, 10] trained like the dense network. Every step is cached in the store (keyed by
# the method, count, seed, budget, the data's content hash and the network it starts from).

# %%
t0 = time.perf_counter()
mbudget = methods.methods_budget(scale)
print(mbudget)
mstudy = methods_tables.mnist_methods_study(
    scale, loop_runs=mnist_runs[: mbudget.seeds], data=mnist_data, progress=False
)
fig = pruning_figures.methods_figure(mstudy)
save_figure(fig, "pruning_mnist_methods.png")
plt.show()
matched = methods_tables.matched_table(mstudy)
save_table(matched, "pruning_mnist_methods")
save_table(mstudy.curves, "pruning_mnist_methods_runs")
print(f"method comparison: {time.perf_counter() - t0:.1f} s (cached steps are read); the "
      f"steps took {mstudy.curves['seconds'].sum():.0f} s when computed; linear [784, 10]: "
      f"{mstudy.linear}")  # fmt: skip
matched

# %% [markdown]
# The fewest live synapses at which each method holds the threshold test accuracy: the smallest
# count of the schedule whose mean over the seeds reaches it, and seed by seed the fewest
# synapses that do (for the thesis loop: its accepted networks). Below: every method minus weight
# change, paired by seed, at every count (`wins`: seeds where the method is better).

# %%
fewest = methods_tables.fewest_synapses(mstudy)
save_table(fewest, "pruning_mnist_methods_fewest")
paired = methods_tables.paired_differences(mstudy)
save_table(paired, "pruning_mnist_methods_paired")
for m, row in fewest.iterrows():
    print(f"{m}: mean test accuracy >= {mbudget.threshold} down to "
          f"{row['fewest count (mean over seeds)']} synapses of the schedule; seed by seed the "
          f"fewest {row['per seed: mean']:.0f} ({row['seeds reaching it']} seeds)")  # fmt: skip
for m in [m for m in mstudy.methods if m != "weight_change"]:
    d = paired[(paired["method"] == m) & (paired["target"] < paired["target"].max())]
    better = d[d["mean"] > 0]
    print(f"{m} beats weight change at {len(better)} of {len(d)} counts"
          + (": " + ", ".join(f"{t} (+{v:.3f}, {w})" for t, v, w in
                              zip(better["target"], better["mean"], better["wins"], strict=True))
             if len(better) else ""))  # fmt: skip
fewest

# %% [markdown]
# ## Summary
# The loop keeps the required validation accuracy by construction (every accepted network meets
# it; `tests/pruning/test_pruning.py` checks the invariants). On XOR it shrinks [2, 100, 1] to a few
# hidden neurons (see the table above): with the thesis's data layout (two lines separate the
# classes) and its retraining rules it reaches the thesis's [2, 2, 1] with 6 synapses. On MNIST it removes far more
# than the thesis's 92.9 %: mostly input pixels at the image border go first, and the pixels
# that stay are the centre of the digit field (Fig 5.7). Weight change and weight magnitude end
# close to each other; random removal, the control, stalls much earlier, so the criterion, not
# the retraining alone, finds the redundant synapses.
#
# **At matched counts** (full scale, 5 seeds, the tables above print this run's numbers), weight
# change does not beat the field's methods: it is indistinguishable from magnitude pruning at
# every count (paired differences within +-0.006), lottery-ticket rewinding is better at 500
# synapses and below (at 200-300 on every seed, by 0.010-0.020) and L1 thresholding is better at
# 200-300 but worse from 500 up. The fewest synapses at a mean test accuracy of 0.89 on the
# schedule: lottery ticket 250, L1 300, weight change and magnitude 500 (both 0.887 at 300).
# The thesis loop's own minimal networks (210-254 synapses) hold 0.89 on the validation data
# but 0.876-0.884 on the test data. A linear classifier needs 7,840 synapses (+ 10 biases) for
# 0.917 here (LeCun et al.: 0.88). So weight change finds what matters about as well as weight
# magnitude does, no better, and rewinding or an L1 penalty finds smaller networks at the
# same accuracy.
