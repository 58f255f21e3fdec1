"""Section 5.2's pruning study: the tables and figures of ``notebooks/05_pruning_xor_mnist.py``.

Runs (:func:`cached_protocol_run`), summary tables of the minimal structures, Table 5.2
(:func:`table_5_2`), the progress figures (Figs 5.3, 5.5), the networks before and after
(Figs 5.4, 5.6), the pixel maps (Fig 5.7), the criterion comparison and the speed of the
compacted network (:func:`speed_table`). matplotlib is imported by the figure functions only.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ...pruning import (
    cached_prune,
    connection_intensity,
    input_connections,
    inputs_connected_to,
    reachability,
    trajectory_matrix,
)
from ..timing import best_time

__all__ = [
    "structure_comparison",
    "mnist_key",
    "mnist_protocol_runs",
    "mnist_run_task",
    "mnist_runs_task",
    "protocol_run_args",
    "xor_protocol_runs",
    "cached_protocol_run",
    "xor_summary_table",
    "mnist_summary_table",
    "table_5_2",
    "criteria_table",
    "progress_figure",
    "networks_figure",
    "pixel_maps_figure",
    "criteria_figure",
    "speed_table",
    "speed_figure",
]


def cached_protocol_run(protocol, cache_dir, key: dict, data, seed: int, **kwargs):
    """One cached run of ``protocol`` (:func:`thesislib.pruning.cached_prune`) on ``data``.

    ``data`` is ``(X_train, y_train, X_val, y_val, X_test, y_test)``; the network is
    ``protocol.network(seed)``, the run's seed ``seed`` (added to ``key``); ``kwargs`` go to
    :func:`~thesislib.pruning.prune` beside ``protocol.prune_kwargs()``.
    """
    X_tr, y_tr, X_va, y_va, X_te, y_te = data
    return cached_prune(
        cache_dir,
        {**key, "seed": seed},
        protocol.network(seed=seed),
        X_tr,
        y_tr,
        X_va,
        y_va,
        X_test=X_te,
        y_test=y_te,
        seed=seed,
        **kwargs,
        **protocol.prune_kwargs(),
    )


def mnist_key(scale, protocol=None) -> dict:
    """The cache label of an MNIST pruning run at ``scale`` (data sizes and initialisation)."""
    from ...pruning import MNIST_PROTOCOL

    protocol = protocol or MNIST_PROTOCOL
    return {
        "name": "mnist" if protocol.structure == (784, 15, 10) else f"mnist{protocol.structure[1]}",
        "sizes": [scale.mnist_train, scale.mnist_val, scale.mnist_test],
        "init": protocol.init,
    }


def mnist_protocol_runs(
    scale,
    n: int | None = None,
    criterion: str = "weight_change",
    protocol=None,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
):
    """``n`` (default ``scale.pruning_observations``) cached MNIST pruning runs of ``protocol``
    (default :data:`~thesislib.pruning.MNIST_PROTOCOL`) on the scale's MNIST sizes, seeds
    0 .. n-1, cached under ``data/pruning/<scale>/``.

    The seeds go through :func:`thesislib.executor.get_executor`: in this process by default,
    on Dask with ``workers`` (a local cluster) or ``scheduler`` (default ``$THESIS_SCHEDULER``).
    On Dask each seed is one task (:func:`mnist_run_task`) that reads MNIST and writes its cache
    entry itself, so the workers must see this process's MNIST and data folders (a local cluster
    does; a remote one needs them on a shared file system). Cache entries are keyed by
    everything that produced them and written atomically under a lock, so a redone task (a lost
    worker) or a concurrent writer never leaves half an entry, and the result is the same bytes
    wherever it ran."""
    from ...checks import check_count
    from ...config import data_dir
    from ...cores import cores
    from ...executor import InProcessExecutor, get_executor
    from ...pruning import MNIST_PROTOCOL
    from ...xor_mnist import mnist_dir

    protocol = protocol or MNIST_PROTOCOL
    cache = data_dir() / "pruning" / scale.name
    n = check_count(scale.pruning_observations if n is None else n, "n", hint="seeds 0 .. n-1")
    with get_executor(workers, scheduler) as ex:
        # the seeds in lockstep, their epochs stacked (bit for bit each seed's lone run): one
        # chunk per core, a chunk of seeds a task
        chunks = 1 if isinstance(ex, InProcessExecutor) else min(n, max(1, cores()))
        seeds = [list(range(n))[c::chunks] for c in range(chunks)]
        parts = list(
            ex.map(
                mnist_runs_task,
                [scale] * chunks,
                [protocol] * chunks,
                [criterion] * chunks,
                seeds,
                [str(cache.resolve())] * chunks,
                [str(mnist_dir().resolve())] * chunks,
                desc="MNIST pruning runs",
                progress=not isinstance(ex, InProcessExecutor),
            )
        )
    by_seed = {
        s: r for chunk, rs in zip(seeds, parts, strict=True) for s, r in zip(chunk, rs, strict=True)
    }
    return [by_seed[s] for s in range(n)]


def mnist_run_task(scale, protocol, criterion: str, seed: int, cache_dir: str, mnist_folder: str):
    """One MNIST pruning run as a Dask task (:func:`mnist_runs_task` for one seed)."""
    return mnist_runs_task(scale, protocol, criterion, [seed], cache_dir, mnist_folder)[0]


def mnist_runs_task(scale, protocol, criterion: str, seeds, cache_dir: str, mnist_folder: str):
    """MNIST pruning runs of ``seeds`` as one task: MNIST read from ``mnist_folder`` (once per
    worker process), the runs cached under ``cache_dir``; the stored ones are read and the
    others run in lockstep (:func:`thesislib.pruning.cached_prune_many`)."""
    from ...pruning import cached_prune_many

    data = _worker_mnist(scale.mnist_train, scale.mnist_val, scale.mnist_test, mnist_folder)
    key = {**mnist_key(scale, protocol), "criterion": criterion}
    return cached_prune_many(cache_dir, [protocol_run_args(protocol, key, data, s,
                                                          criterion=criterion, progress=False)
                                         for s in seeds])  # fmt: skip


def protocol_run_args(protocol, key: dict, data, seed: int, **kwargs) -> tuple:
    """The arguments of :func:`cached_protocol_run`, as one run of
    :func:`thesislib.pruning.cached_prune_many`."""
    X_tr, y_tr, X_va, y_va, X_te, y_te = data
    kw = {"X_test": X_te, "y_test": y_te, "seed": seed, **kwargs, **protocol.prune_kwargs()}
    return ({**key, "seed": seed}, protocol.network(seed=seed), X_tr, y_tr, X_va, y_va, kw)


def xor_protocol_runs(n: int, cache_dir, protocol=None) -> list:
    """``n`` cached XOR pruning runs of ``protocol`` (default
    :data:`~thesislib.pruning.XOR_PROTOCOL`): observation ``obs`` draws its own XOR data
    (``make_xor(seed=obs)``, split 50/25/25 with that seed) and its network; the runs not stored
    go in lockstep (:func:`thesislib.pruning.cached_prune_many`)."""
    from ...pruning import XOR_PROTOCOL, cached_prune_many
    from ...xor_mnist import make_xor, train_val_test_split

    protocol = protocol or XOR_PROTOCOL
    key = {"name": "xor", "criterion": "weight_change", "init": protocol.init}
    runs = []
    for obs in range(n):
        X, y = make_xor(seed=obs)
        data = train_val_test_split(X, y, (0.5, 0.25, 0.25), seed=obs)
        runs.append(protocol_run_args(protocol, key, data, obs))
    return cached_prune_many(cache_dir, runs)


_MNIST_CACHE: dict = {}


def _worker_mnist(n_train, n_val, n_test, folder):
    from ...xor_mnist import load_mnist

    k = (n_train, n_val, n_test, folder)
    if k not in _MNIST_CACHE:
        _MNIST_CACHE.clear()
        _MNIST_CACHE[k] = load_mnist(n_train, n_val, n_test, folder=folder)
    return _MNIST_CACHE[k]


def _observations(n: int) -> pd.Index:
    return pd.Index(range(n), name="observation")


def xor_summary_table(runs) -> pd.DataFrame:
    """One row per XOR run: minimal structure, synapses, steps, accuracies, stop reason."""
    return pd.DataFrame(
        {
            "structure": [str(r.structure) for r in runs],
            "synapses": [r.n_synapses for r in runs],
            "steps": [len(r.history) - 1 for r in runs],
            "validation accuracy": [r.validation_accuracy for r in runs],
            "test accuracy": [r.test_accuracy for r in runs],
            "stop reason": [r.stop_reason for r in runs],
        },
        index=_observations(len(runs)),
    )


def mnist_summary_table(runs, dense_synapses: int) -> pd.DataFrame:
    """One row per MNIST run; ``removed %`` relative to the ``dense_synapses`` of the start."""
    return pd.DataFrame(
        {
            "structure": [str(r.structure) for r in runs],
            "synapses": [r.n_synapses for r in runs],
            "removed %": [100 * (1 - r.n_synapses / dense_synapses) for r in runs],
            "steps": [len(r.history) - 1 for r in runs],
            "validation accuracy": [r.validation_accuracy for r in runs],
            "test accuracy": [r.test_accuracy for r in runs],
            "seconds": [r.seconds for r in runs],
        },
        index=_observations(len(runs)),
    )


def _cell(v, fmt="{}"):
    return "X" if pd.isna(v) else fmt.format(v)


def table_5_2(history: pd.DataFrame, max_epochs: int, n_steps: int = 8) -> pd.DataFrame:
    """Table 5.2: the first ``n_steps`` history rows, formatted as in the thesis.

    ``X`` marks what does not apply; a rejected step that used all ``max_epochs`` retraining
    epochs shows ``>=max_epochs``.
    """
    h = history.head(n_steps)
    table = pd.DataFrame(
        {
            "percentile level": h["level"].map("{:g}".format),
            "synapses removed": h["synapses removed"].map(_cell),
            "input neurons left": h["input neurons left"].map(str),
            "synapses left": h["synapses left"].map(str),
            "structure": h["structure"],
            "acc. after pruning": h["accuracy after pruning"].map(lambda v: _cell(v, "{:.3f}")),
            "retrained?": h["retrained"].map(
                lambda v: "X" if pd.isna(v) else ("yes" if v else "no")
            ),
            "epochs to retrain": [
                "X"
                if pd.isna(e)
                else (f">={e}" if (not pd.isna(ok) and not ok and e >= max_epochs) else str(e))
                for e, ok in zip(h["epochs to retrain"], h["retrained"], strict=True)
            ],
            "validation accuracy": h["validation accuracy"].map("{:.4f}".format),
            "test accuracy": h["test accuracy"].map("{:.4f}".format),
        }
    ).T
    table.columns = ["0 (initial)"] + [str(c) for c in h["step"].iloc[1:]]
    table.columns.name = "step"
    return table


def criteria_table(crit_runs: dict) -> pd.DataFrame:
    """Per criterion: mean synapses, input neurons, test accuracy and steps of its runs."""
    return pd.DataFrame(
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


def _band(ax, mat, label, colour):
    steps = np.arange(mat.shape[1])
    m, s = mat.mean(axis=0), mat.std(axis=0)
    ax.plot(steps, m, color=colour, label=label, marker=".")
    ax.fill_between(steps, m - s, m + s, color=colour, alpha=0.2)


def progress_figure(runs, title: str, log_synapses: bool = True):
    """Figs 5.3, 5.5: live neurons, synapses and accuracy of the current network per step,
    mean +- std over the runs (a finished run keeps its final value)."""
    import matplotlib.pyplot as plt

    hist = [r.history for r in runs]
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.8))
    _band(axes[0], trajectory_matrix(hist, "hidden neurons left"), "hidden", "C0")
    _band(axes[0], trajectory_matrix(hist, "input neurons left"), "input", "C1")
    axes[0].set(title="live neurons", xlabel="pruning step", ylabel="neurons")
    axes[0].legend()
    _band(axes[1], trajectory_matrix(hist, "synapses left"), "synapses", "C2")
    axes[1].set(title="synapses", xlabel="pruning step", ylabel="live synapses")
    if log_synapses:
        axes[1].set_yscale("log")
    _band(axes[2], trajectory_matrix(hist, "test accuracy"), "test", "C3")
    _band(axes[2], trajectory_matrix(hist, "validation accuracy"), "validation", "C4")
    req = runs[0].required_accuracy
    axes[2].axhline(req, color="k", ls="--", lw=1, label=f"required {req}")
    axes[2].set(title="accuracy", xlabel="pruning step", ylabel="accuracy")
    axes[2].legend()
    fig.suptitle(f"{title} ({len(runs)} observations, mean +- std)")
    fig.tight_layout()
    return fig


def networks_figure(run, input_title: str, figsize=(12, 5)):
    """Figs 5.4, 5.6: (a) the trained dense network, (b) the minimal structure, compacted."""
    import matplotlib.pyplot as plt

    from ...viz.network import draw_network

    fig, axes = plt.subplots(1, 2, figsize=figsize)
    draw_network(run.initial_network, axes[0], title=input_title)
    draw_network(
        run.network.compact(),
        axes[1],
        title=f"(b) output: minimal structure {run.structure}, "
        f"{run.n_synapses} synapses (compacted)",
    )
    return fig


def structure_comparison(runs_by_structure: dict) -> pd.DataFrame:
    """Do different starting structures and seeds end at the same minimal structure?

    ``runs_by_structure`` maps a starting structure (e.g. ``"[784, 15, 10]"``) to its runs. One
    row per pair of runs: the surviving input pixels' overlap and Jaccard index, and the hidden
    neurons left in each.
    """
    flat = [(k, i, r) for k, runs in runs_by_structure.items() for i, r in enumerate(runs)]
    live = {(k, i): set(np.flatnonzero(input_connections(r.network) > 0)) for k, i, r in flat}
    rows = []
    for a in range(len(flat)):
        for b in range(a + 1, len(flat)):
            (ka, ia, ra), (kb, ib, rb) = flat[a], flat[b]
            sa, sb = live[(ka, ia)], live[(kb, ib)]
            union = len(sa | sb)
            rows.append(
                {
                    "start a": ka,
                    "seed a": ia,
                    "start b": kb,
                    "seed b": ib,
                    "minimal a": str(ra.structure),
                    "minimal b": str(rb.structure),
                    "pixels a": len(sa),
                    "pixels b": len(sb),
                    "shared pixels": len(sa & sb),
                    "jaccard": len(sa & sb) / union if union else float("nan"),
                    "hidden left a": ra.structure[1],
                    "hidden left b": rb.structure[1],
                }
            )
    return pd.DataFrame(rows)


def pixel_maps_figure(runs, output: int = 7):
    """Fig 5.7: (a) Eq 5.1's grey level per pixel and (b) the pixels reaching class ``output``
    for the first run; below, both summed over all runs (MNIST, 28 x 28 inputs)."""
    import matplotlib.pyplot as plt

    net = runs[0].network
    intensity = connection_intensity(net).reshape(28, 28)
    to_out = np.zeros(784, bool)
    to_out[inputs_connected_to(net, output)] = True
    all_con = sum(input_connections(r.network) for r in runs).reshape(28, 28)
    all_out = sum(reachability(r.network)[:, output].astype(int) for r in runs).reshape(28, 28)
    fig, axes = plt.subplots(2, 2, figsize=(8, 8.5))
    for ax, img, title, vmax in [
        (
            axes[0, 0],
            intensity,
            f"(a) Eq 5.1 grey level, {int((intensity > 0).sum())} live pixels\n(colour scale up "
            f"to the largest, {intensity.max():.0f} of 255)",
            max(float(intensity.max()), 1.0),
        ),
        (
            axes[0, 1],
            to_out.reshape(28, 28),
            f"(b) pixels reaching class {output}: {int(to_out.sum())}",
            1,
        ),
        (axes[1, 0], all_con, f"live connections, sum of {len(runs)} runs", None),
        (axes[1, 1], all_out, f"runs in which a pixel reaches {output} (of {len(runs)})", None),
    ]:
        im = ax.imshow(img, cmap="gray", vmin=0, vmax=vmax)
        ax.set_title(title, fontsize=10)
        ax.set_xticks([])
        ax.set_yticks([])
        fig.colorbar(im, ax=ax, fraction=0.046)
    fig.tight_layout()
    return fig


def criteria_figure(crit_runs: dict, required_accuracy: float):
    """Test accuracy of every accepted network, and validation accuracy right after each
    removal, against the live synapses, per removal criterion."""
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter

    fig, axes = plt.subplots(1, 2, figsize=(13, 4.5), sharey=False)
    for k, (c, runs) in enumerate(crit_runs.items()):
        for i, r in enumerate(runs):
            a = r.accepted
            final = np.mean([x.n_synapses for x in runs])
            axes[0].plot(
                a["synapses left"], a["test accuracy"], marker=".", color=f"C{k}",
                alpha=0.8, label=f"{c} (final {final:.0f})" if i == 0 else None,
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
        ax.axhline(required_accuracy, color="k", ls="--", lw=1, label="required (validation)")
        ax.set_xlabel("live synapses (log, fewer to the right)")
        ax.legend()
    axes[0].set(ylabel="test accuracy", title="accepted networks")
    axes[1].set(ylabel="validation accuracy after removal", title="damage of each removal step")
    n_runs = max(len(runs) for runs in crit_runs.values())
    fig.suptitle(f"MNIST pruning by criterion ({n_runs} run(s) each)")
    fig.tight_layout()
    return fig


def speed_table(full, masked, X_test, X_train, y_train, n_epoch: int) -> pd.DataFrame:
    """Prediction time on ``X_test`` and one training epoch on ``n_epoch`` samples (best of
    several calls) of the full network, the pruned (masked) one and its compacted copy."""
    small = masked.compact()
    assert (small.predict(X_test) == masked.predict(X_test)).all()
    rows = {}
    for name, n in [
        (f"full {full.structure}", full),
        ("pruned, masked", masked),
        (f"compacted {small.structure}", small),
    ]:
        Xin = X_test if n is not small else X_test[:, small.input_indices]
        Xfit = X_train[:n_epoch] if n is not small else X_train[:n_epoch][:, small.input_indices]
        rows[name] = {
            "synapses": n.n_synapses,
            "predict ms": 1e3 * best_time(lambda n=n, Xin=Xin: n.predict(Xin)),
            f"epoch of {n_epoch} samples, ms": 1e3
            * best_time(
                lambda n=n, Xfit=Xfit: n.copy().fit(
                    Xfit, y_train[:n_epoch], epochs=1, monitor=False
                ),
                3,
            ),
        }
    speed = pd.DataFrame(rows).T
    speed["predict speed-up"] = speed["predict ms"].iloc[0] / speed["predict ms"]
    speed["epoch speed-up"] = speed.iloc[:, 2].iloc[0] / speed.iloc[:, 2]
    return speed


def speed_figure(speed: pd.DataFrame):
    """The speed-ups of :func:`speed_table` as bars."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.2))
    speed[["predict speed-up", "epoch speed-up"]].plot.barh(ax=ax)
    ax.set(xlabel="speed-up over the full network (x)", title="Compacted minimal network vs full")
    fig.tight_layout()
    return fig
