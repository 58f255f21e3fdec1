"""Figures 3.12 and 3.14: the minimal networks pruning found, drawn and traced (section 3.4.4),
and the pruning methods compared on MNIST.

:func:`minimal_xor_figure` draws minimal XOR networks with the two lines their hidden neurons
draw in the input plane; :func:`traced_digit_figure` traces one MNIST test image through the
pruned network. Both are used by ``notebooks/05_pruning_xor_mnist.py`` beside the runs of
:mod:`thesislib.experiments.pruning.study` (which draws no figure of this module: the study
owns the runs, this module the drawings). :func:`methods_figure` draws test accuracy against
live synapses for every method of :mod:`~thesislib.experiments.pruning.methods`;
:func:`selection_figure` the input-selection study of
:mod:`~thesislib.experiments.pruning.selection`.
"""

from __future__ import annotations

import numpy as np

from ...pruning import inputs_connected_to

__all__ = ["minimal_xor_figure", "traced_digit_figure", "methods_figure", "selection_figure"]


def minimal_xor_figure(runs, datasets, n: int = 2):
    """Fig 3.12a from the nets pruning found: up to ``n`` minimal XOR networks, compacted, and
    below each, its data with the two lines its hidden neurons draw (w1 x1 + w2 x2 + b = 0).

    ``datasets`` holds each run's ``(X, y)`` (the full XOR data of that observation).
    """
    import matplotlib.pyplot as plt

    from ...viz.network import draw_network

    picked = [i for i, r in enumerate(runs) if r.structure == [2, 2, 1]][:n] or [0]
    fig, axes = plt.subplots(2, len(picked), figsize=(5.5 * len(picked), 10), squeeze=False)
    grid = np.linspace(0, 1, 201)
    for col, i in enumerate(picked):
        run, (X, y) = runs[i], datasets[i]
        net = run.network.compact()
        draw_network(net, axes[0, col], title=f"observation {i}: {run.structure}, "
                     f"{run.n_synapses} synapses, test {run.test_accuracy:.3f}")  # fmt: skip
        ax = axes[1, col]
        xx, yy = np.meshgrid(grid, grid)
        out = net.forward(np.column_stack([xx.ravel(), yy.ravel()]))[:, 0].reshape(xx.shape)
        ax.contourf(xx, yy, out, levels=[0, 0.5, 1], colors=["#c6dbef", "#fcbba1"], alpha=0.7)
        for label, colour in ((0, "tab:blue"), (1, "tab:red")):
            ax.scatter(*X[y == label].T, s=2, c=colour, label=f"class {label}")
        w, b = net.weights[0], net.biases[0]
        for h in range(w.shape[1]):  # the line of hidden neuron h
            if abs(w[1, h]) > 1e-12:
                ax.plot(grid, -(w[0, h] * grid + b[h]) / w[1, h], "k--", lw=1)
        ax.set(xlim=(0, 1), ylim=(0, 1), xlabel="$x_1$", ylabel="$x_2$", aspect="equal")
        ax.set_title("hidden neurons' lines (dashed), output > 0.5 shaded", fontsize=10)
        ax.legend(loc="upper center", fontsize=8, markerscale=4)
    fig.suptitle("Fig 3.12a: minimal XOR networks found by pruning [2, 100, 1]")
    fig.tight_layout()
    return fig


def traced_digit_figure(run, X_test, y_test, digit: int = 5):
    """Fig 3.14: one test image of ``digit`` traced through the pruned MNIST network.

    (a) the image; (b) the pixels with a live path to the output ``digit``; (c) the image's
    pixels on those paths, coloured by the summed path weight sum_h w_ih w_h,digit (red: pushes
    towards ``digit``, blue: against), scaled by the pixel's value.
    """
    import matplotlib.pyplot as plt

    net = run.network
    pred = net.predict(X_test)
    hits = np.flatnonzero((y_test == digit) & (pred == digit))
    idx = int(hits[0]) if hits.size else int(np.flatnonzero(y_test == digit)[0])
    img = X_test[idx]
    reach = np.zeros(784, bool)
    reach[inputs_connected_to(net, digit)] = True
    masked = [w * m for w, m in zip(net.weights, net.masks, strict=True)]
    path = masked[0]
    for w in masked[1:]:
        path = path @ w
    contrib = np.where(reach, img * path[:, digit], 0.0)
    lim = max(float(np.abs(contrib).max()), 1e-12)
    fig, axes = plt.subplots(1, 3, figsize=(12, 4.3))
    axes[0].imshow(img.reshape(28, 28), cmap="gray_r")
    axes[0].set_title(f"(a) test image {idx}: a {digit} (predicted {pred[idx]})")
    axes[1].imshow(reach.reshape(28, 28), cmap="gray_r")
    axes[1].set_title(f"(b) {int(reach.sum())} pixels reach output {digit}")
    im = axes[2].imshow(contrib.reshape(28, 28), cmap="RdBu_r", vmin=-lim, vmax=lim)
    axes[2].set_title("(c) the image on those paths: pixel x path weight")
    fig.colorbar(im, ax=axes[2], fraction=0.046)
    for ax in axes:
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle(f"Fig 3.14: a '{digit}' traced through the pruned network {run.structure}")
    fig.tight_layout()
    return fig


def methods_figure(study):
    """Test accuracy against live synapses for every method (mean +- std over the seeds, at
    the schedule's counts; x = the mean live synapses there), the thesis loop's accepted
    networks (one thin line per seed), the threshold and a linear classifier for scale; right:
    each method minus weight change, seed by seed (mean +- std)."""
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter

    from .methods import METHODS
    from .methods_tables import LECUN_LINEAR, LOOP, loop_curve, paired_differences

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(15, 6.6), width_ratios=(1.35, 1))
    for i, m in enumerate(study.methods):
        g = study.curves[study.curves["method"] == m].groupby("target")
        mean, std = g[["synapses", "test accuracy"]].mean(), g["test accuracy"].std(ddof=1)
        ax.errorbar(mean["synapses"], mean["test accuracy"], yerr=std.fillna(0), marker="o",
                    ms=4, capsize=2, color=f"C{i}", label=METHODS[m].label)  # fmt: skip
    for j, r in enumerate(study.loop):
        lc = loop_curve(r)
        ax.plot(lc["synapses"], lc["test accuracy"], color="0.35", lw=0.7, marker=".", ms=3,
                alpha=0.6, label=f"{LOOP} (MNIST_PROTOCOL), one line per seed" if j == 0 else None)  # fmt: skip
    lin = study.linear
    ax.scatter([lin["synapses"]], [lin["test accuracy"]], marker="s", color="k", zorder=5,
               label=f"linear [784, 10] here: {lin['synapses']} synapses + 10 biases")  # fmt: skip
    ax.scatter([LECUN_LINEAR["weights"]], [LECUN_LINEAR["test accuracy"]], marker="D",
               facecolor="none", edgecolor="k", zorder=5,
               label="linear classifier, LeCun et al. 1998 (7,850 weights)")  # fmt: skip
    thr = study.budget.threshold
    ax.axhline(thr, color="k", ls="--", lw=1)
    ax.text(0.01, thr + 0.004, f"test accuracy {thr}", fontsize=9,
            transform=ax.get_yaxis_transform())  # fmt: skip
    ax.set_xscale("log")
    ax.invert_xaxis()
    ax.xaxis.set_minor_formatter(NullFormatter())
    c = study.curves
    others = c[c["method"] != "random"].groupby(["method", "target"])["test accuracy"].mean()
    lo = max(0.0, float(others.min()) - 0.05) if len(others) else 0.0
    rnd = c[c["method"] == "random"].groupby("target")["test accuracy"].mean()
    if (rnd < lo).any():
        ax.text(0.99, 0.02, f"random: mean below {lo:.2f} at <= {rnd[rnd < lo].index.max()} "
                "synapses (see the table)", transform=ax.transAxes, ha="right", fontsize=8)  # fmt: skip
    ax.set(xlabel="live synapses (log; biases not counted; fewer to the right)",
           ylabel="test accuracy", ylim=(lo, 1.0),
           title=f"MNIST [784, 15, 10]: {len(study.loop)} seeds, mean ± std")  # fmt: skip
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2)
    diff = paired_differences(study)
    for i, m in enumerate(study.methods):
        d = diff[diff["method"] == m]
        if d.empty:
            continue
        bx.errorbar(d["target"] * (1 + 0.03 * (i - 2)), d["mean"], yerr=d["std"], marker="o",
                    ms=4, capsize=2, color=f"C{i}", label=METHODS[m].label)  # fmt: skip
    bx.axhline(0, color="C0", lw=1.5)
    rest = diff[diff["method"] != "random"]
    if len(rest):
        span = float((rest["mean"].abs() + rest["std"]).max()) * 1.3 + 0.005
        bx.set_ylim(-span, span)
        bx.text(0.99, 0.02, "random: off the axis below (see the table)", fontsize=8,
                transform=bx.transAxes, ha="right")  # fmt: skip
    bx.set_xscale("log")
    bx.invert_xaxis()
    bx.xaxis.set_minor_formatter(NullFormatter())
    bx.set(xlabel="target live synapses (log)", ylabel="test accuracy minus weight change's",
           title="paired by seed: above 0 = better than the thesis criterion")  # fmt: skip
    bx.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=1)
    fig.tight_layout()
    return fig


def selection_figure(studies):
    """Per dataset (columns): test accuracy of a fresh network on each method's top k inputs
    against k (mean +- std over the splits; dashed: all inputs), and below, the Jaccard index of
    the selections across splits (dotted: two random selections)."""
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter

    from .selection import SELECTION_METHODS
    from .selection_tables import ALL_INPUTS, stability_table

    fig, axes = plt.subplots(2, len(studies), figsize=(6.5 * len(studies), 8), squeeze=False)
    for col, st in enumerate(studies):
        r, ax, bx = st.results, axes[0, col], axes[1, col]
        stab = stability_table([st]).reset_index()
        for i, m in enumerate(SELECTION_METHODS):
            g = r[r["method"] == m].groupby("k")["test accuracy"]
            if g.ngroups == 0:
                continue
            x = np.array(sorted(g.groups)) * (1 + 0.025 * (i - 2.5))
            ax.errorbar(x, g.mean(), yerr=g.std(ddof=1).fillna(0), marker="o", ms=4, capsize=2,
                        color=f"C{i}", label=m, ls="--" if m == "random" else "-")  # fmt: skip
            s = stab[stab["method"] == m]
            bx.plot(s["k"], s["jaccard (mean)"], marker="o", color=f"C{i}", label=m,
                    ls="--" if m == "random" else "-")  # fmt: skip
        dense = r[r["method"] == ALL_INPUTS]["test accuracy"]
        ax.axhline(dense.mean(), color="k", ls="--", lw=1,
                   label=f"{ALL_INPUTS} ({st.data.n_features}): {dense.mean():.3f}")  # fmt: skip
        sel = r[~r["method"].isin([ALL_INPUTS, "random"])].groupby(["method", "k"])
        floor = float((sel["test accuracy"].mean() - sel["test accuracy"].std().fillna(0)).min())
        lo, hi = floor - 0.03, max(ax.get_ylim()[1], dense.mean() + 0.01)
        ax.set_ylim(lo, hi + 0.05 * (hi - lo))
        rnd = r[r["method"] == "random"].groupby("k")["test accuracy"].mean()
        if (rnd < lo).any():
            ax.text(0.02, 0.02, "random below the axis: " + ", ".join(
                f"k = {k}: {v:.2f}" for k, v in rnd[rnd < lo].items()), fontsize=8,
                transform=ax.transAxes)  # fmt: skip
        exp = stab.drop_duplicates("k")
        bx.plot(exp["k"], exp["random expectation"], color="0.5", ls=":", label="random, expected")
        for a in (ax, bx):
            a.set_xscale("log")
            a.xaxis.set_minor_formatter(NullFormatter())
            a.set_xticks(sorted(set(r["k"]) - {st.data.n_features}))
            a.set_xticklabels([str(k) for k in sorted(set(r["k"]) - {st.data.n_features})])
            a.set_xlabel("inputs selected (k)")
        ax.set(ylabel="test accuracy, fresh network on the k inputs",
               title=f"{st.data.name}: {st.data.n_features} inputs, {st.budget.splits} splits")  # fmt: skip
        bx.set(ylabel="Jaccard index across splits", ylim=(0, 1.02),
               title="stability of the selection")  # fmt: skip
        ax.legend(fontsize=8)
        bx.legend(fontsize=8)
    fig.tight_layout()
    return fig
