"""The network pruning algorithm of section 3.4 and the minimal-structure analysis of 3.4.4.

The algorithm (section 3.4.2, Figs 3.7-3.10) starts from a fully connected, oversized network
trained to a required validation accuracy, and repeats:

1. copy the current network;
2. remove from the copy every live synapse whose score is below the current percentile of the
   live synapses' scores (at percentile level 0: only the single lowest-scoring synapse). The
   thesis's score is the weight change ``|w_init - w_current|`` (Eq 3.13), measured against the
   network's *true* initial weights (``network.initial_weights``; the original code compared a
   reloaded net against a fresh random draw, a bug we do not copy);
3. check the validation accuracy; if it dropped below the requirement, retrain the copy on the
   training data (up to ``retrain_epochs``, giving up after ``patience`` epochs without
   improvement: the thesis's stability threshold);
4. if the requirement holds, the copy becomes the current network and the level stays; if not,
   the level goes down one step (``levels`` is strictly decreasing); if even a single synapse
   could not be removed (or the last level failed), stop: the current network is the minimal
   structure.

The removal criterion is one argument: :data:`CRITERIA` holds the thesis's weight change, the
weight magnitude of Han et al. (2015) and a random control, all run through the same loop.

After every removal, synapses that cannot influence any output are removed as well (``cleanup``):
synapses into a hidden neuron with no outgoing synapse, and the outgoing synapses of a hidden
neuron with no incoming synapse (its constant output is folded into the next layer's biases).
Both are exact: the network computes the same function, with fewer synapses (section 3.4.2,
"if there is a neuron with no connections left, it is removed as well").

Minimal-structure analysis (section 3.4.4, Fig 3.14, Eq 5.1, Fig 5.7): :func:`reachability`
(which input reaches which output through live synapses), :func:`path_counts`,
:func:`input_connections` (live connections of each input, Eq 5.1's ``n_con``),
:func:`connection_intensity` (Eq 5.1), :func:`inputs_connected_to` and
:func:`connectivity_table`. They are generic over the number of inputs and take optional input
and output names (pixels for MNIST, sensor-timestep pairs for the terrain data).

Speed: when fewer than ``compact_below`` of the inputs are live, retraining runs on a physically
smaller copy (dead neurons dropped) and writes the weights back: the same computation (tested),
about 1.5x faster on MNIST. The experiments' parameters live in :data:`XOR_PROTOCOL` and
:data:`MNIST_PROTOCOL` (with the deviations from the thesis noted there); :func:`trajectory`,
:func:`trajectory_matrix` and :func:`cached_prune` serve the figures; :func:`save_result` and
:func:`load_result` store a result as npz + JSON (no pickle).
"""

from __future__ import annotations

import inspect
import json
import math
import numbers
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ._io import atomic_write

__all__ = [
    "CRITERIA",
    "DEFAULT_LEVELS",
    "XOR_LEVELS",
    "MNIST_LEVELS",
    "HISTORY_COLUMNS",
    "PruningProtocol",
    "XOR_PROTOCOL",
    "MNIST_PROTOCOL",
    "PruningResult",
    "prune",
    "select_synapses",
    "remove_dangling",
    "reachability",
    "path_counts",
    "input_connections",
    "connection_intensity",
    "inputs_connected_to",
    "connectivity_table",
    "draw_network",
    "save_result",
    "load_result",
    "trajectory",
    "trajectory_matrix",
    "cached_prune",
]

DEFAULT_LEVELS: tuple[float, ...] = (75, 50, 20, 5, 1)
"""Percentile levels by default (section 3.4.2)."""

XOR_LEVELS: tuple[float, ...] = (50, 20, 5, 0)
"""Percentile levels of the XOR run (section 5.2.1)."""

MNIST_LEVELS: tuple[float, ...] = (50, 35, 20, 10, 5, 0)
"""Percentile levels of the MNIST run (section 5.2.2; also the original code's default)."""


@dataclass(frozen=True)
class PruningProtocol:
    """The parameters of one pruning experiment of section 5.2, in one place.

    Attributes
    ----------
    name : str
    structure : tuple of int
        The oversized, fully connected start.
    required_accuracy : float
    levels : tuple of float
    learning_rate : float
        What we use with this project's network (summed mini-batch gradient, Eq 3.8).
    thesis_learning_rate : float
        What the thesis states; differs from ``learning_rate`` where noted.
    batch_size, train_epochs, retrain_epochs, patience, retrain_until, final_epochs
        As in :func:`prune`.
    init : {"normal", "scaled"}
        Initial weights of :meth:`network`: N(0, 1) (the thesis's code) or N(0, 1/n_in).
    """

    name: str
    structure: tuple[int, ...]
    required_accuracy: float
    levels: tuple[float, ...]
    learning_rate: float
    thesis_learning_rate: float
    retrain_learning_rate: float | None = None
    batch_size: int = 10
    train_epochs: int = 10
    retrain_epochs: int = 20
    patience: int | None = None
    retrain_until: str = "required"
    final_epochs: int = 0
    init: str = "normal"

    def network(self, seed: int = 0):
        """A fresh fully connected :class:`~thesislib.network.FeedForwardNetwork`."""
        from .network import FeedForwardNetwork

        return FeedForwardNetwork(list(self.structure), seed=seed, init=self.init)

    def prune_kwargs(self, **overrides) -> dict:
        """Keyword arguments of :func:`prune` (``required_accuracy``, ``levels``, ...)."""
        kw = {
            "required_accuracy": self.required_accuracy,
            "levels": self.levels,
            "learning_rate": self.learning_rate,
            "retrain_learning_rate": self.retrain_learning_rate,
            "batch_size": self.batch_size,
            "train_epochs": self.train_epochs,
            "retrain_epochs": self.retrain_epochs,
            "patience": self.patience,
            "retrain_until": self.retrain_until,
            "final_epochs": self.final_epochs,
        }
        kw.update(overrides)
        return kw


XOR_PROTOCOL = PruningProtocol(
    name="xor",
    structure=(2, 100, 1),
    required_accuracy=0.9,
    levels=XOR_LEVELS,
    # Section 5.2.1 states learning rate 0.5 but no batch size. This project's network sums the
    # mini-batch gradient (Eq 3.8), and with batches of 10 a [2, 100, 1] sigmoid net with N(0, 1)
    # weights saturates at 0.5 (validation accuracy stuck at 0.52 on 5 of 5 seeds). With
    # single-sample updates lr 0.5 trains, and pruning reached [2, 3, 1] on 10 of 10 seeds
    # (batch 10 with lr 0.2: 7 of 10).
    learning_rate=0.5,
    thesis_learning_rate=0.5,
    batch_size=1,
    train_epochs=30,
    retrain_epochs=20,
    patience=5,
    final_epochs=20,
)
"""Section 5.2.1: XOR, [2, 100, 1], required 0.9, levels [50, 20, 5, 0]."""

MNIST_PROTOCOL = PruningProtocol(
    name="mnist",
    structure=(784, 15, 10),
    required_accuracy=0.89,
    levels=MNIST_LEVELS,
    learning_rate=0.1,
    thesis_learning_rate=0.1,
    train_epochs=10,
    retrain_epochs=20,
    patience=None,
    final_epochs=0,
    # The thesis's code drew N(0, 1) weights. With 784 inputs that saturates the hidden sigmoids,
    # and the weight change then mostly measures which of those large random weights training
    # happened to move: the loop stalled at 295-313 synapses (N(0, 1), seed 0) against 219 with
    # N(0, 1/784) at the same accuracy. The weight-change criterion itself is unchanged.
    init="scaled",
)
"""Section 5.2.2: MNIST, [784, 15, 10], required 0.89, levels [50, 35, 20, 10, 5, 0]."""


HISTORY_COLUMNS: tuple[str, ...] = (
    "step",
    "level",
    "synapses removed",
    "input neurons left",
    "synapses left",
    "structure",
    "accuracy after pruning",
    "retrained",
    "epochs to retrain",
    "validation accuracy",
    "test accuracy",
    "seconds",
)
"""Columns of :attr:`PruningResult.history`: Table 5.2's rows, plus the step's wall time.

``retrained`` follows the thesis's "retrained?" row: True when the requirement held after the
step (with ``epochs to retrain`` = 0 when no retraining was needed), False when the step was
rejected. For a rejected step the counts describe the rejected candidate, as in Table 5.2.
Step 0 is the trained, fully connected network."""


# --------------------------------------------------------------------------------------------
# Removal criteria: score per synapse, lowest removed first.
# --------------------------------------------------------------------------------------------


def _weight_change(network, rng: np.random.Generator) -> list[np.ndarray]:
    """Eq 3.13: ``|w_init - w_current|`` against the network's true initial weights."""
    return [
        np.abs(np.asarray(w) - np.asarray(w0))
        for w, w0 in zip(network.weights, network.initial_weights, strict=True)
    ]


def _magnitude(network, rng: np.random.Generator) -> list[np.ndarray]:
    """``|w_current|`` (Han et al. 2015)."""
    return [np.abs(np.asarray(w)) for w in network.weights]


def _random(network, rng: np.random.Generator) -> list[np.ndarray]:
    """Uniform random scores: the control, same loop."""
    return [rng.random(np.shape(w)) for w in network.weights]


CRITERIA: dict[str, Callable[[object, np.random.Generator], list[np.ndarray]]] = {
    "weight_change": _weight_change,
    "magnitude": _magnitude,
    "random": _random,
}
"""Removal criteria: ``f(network, rng) -> scores`` (one array per weight matrix, its shape);
the live synapses with the lowest scores are removed first."""

_TRANSFER_VALUE: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "sigmoid": lambda z: 1.0 / (1.0 + np.exp(-z)),
    "tanh": np.tanh,
}


# --------------------------------------------------------------------------------------------
# Result
# --------------------------------------------------------------------------------------------


@dataclass
class PruningResult:
    """The outcome of :func:`prune`.

    Attributes
    ----------
    network : FeedForwardNetwork
        The minimal network (the last accepted one).
    history : pandas.DataFrame
        One row per pruning step (:data:`HISTORY_COLUMNS`), step 0 = the trained dense net.
    structure : list of int
        Live neurons per layer of the minimal network.
    initial_network : FeedForwardNetwork
        The trained, fully connected network the loop started from.
    required_accuracy : float
    criterion : str
    levels : tuple of float
    stop_reason : str
        Why the loop ended.
    seconds : float
        Wall time of the whole call (initial training included).
    params : dict
        The other parameters of the call (learning rate, epochs, patience, seed, ...).
    validation_accuracy, test_accuracy : float
        Of the minimal network (after the optional final retraining; test NaN without test
        data).
    final_epochs_run : int
        Epochs of the final retraining of the minimal structure (0 without ``final_epochs``).
    """

    network: object
    history: pd.DataFrame
    structure: list[int]
    initial_network: object
    required_accuracy: float
    criterion: str
    levels: tuple[float, ...]
    stop_reason: str
    seconds: float
    params: dict = field(default_factory=dict)
    validation_accuracy: float = float("nan")
    test_accuracy: float = float("nan")
    final_epochs_run: int = 0

    @property
    def n_synapses(self) -> int:
        """Live synapses of the minimal network."""
        return int(self.network.n_synapses)

    @property
    def dead_neurons(self):
        """The minimal network's dead neurons (``network.dead_neurons()``)."""
        return self.network.dead_neurons()

    @property
    def accepted(self) -> pd.DataFrame:
        """The accepted steps (step 0 included)."""
        h = self.history
        return h[(h["step"] == 0) | (h["retrained"] == True)]  # noqa: E712 (nullable bool)


# --------------------------------------------------------------------------------------------
# Structure helpers
# --------------------------------------------------------------------------------------------


def _masks(network) -> list[np.ndarray]:
    return [np.asarray(m, dtype=bool) for m in network.masks]


def select_synapses(
    scores: Sequence[np.ndarray], masks: Sequence[np.ndarray], level: float
) -> list[np.ndarray]:
    """Choose the live synapses to remove at one percentile level (Fig 3.9).

    Parameters
    ----------
    scores : sequence of float arrays, shapes (n_l, n_{l+1})
        Criterion scores; lower is removed first.
    masks : sequence of bool arrays, same shapes
        Live synapses (True).
    level : float
        Percentile in [0, 100). Every live synapse scoring strictly below the ``level``-th
        percentile of the live scores (all layers together) is chosen; at level 0, or when the
        percentile chooses nothing (ties), only the single lowest-scoring synapse (the first in
        layer, row, column order among ties).

    Returns
    -------
    list of bool arrays, the masks' shapes
        True = remove. All False when nothing is live.
    """
    masks = [np.asarray(m, dtype=bool) for m in masks]
    scores = [np.asarray(s, dtype=float) for s in scores]
    for s, m in zip(scores, masks, strict=True):
        if s.shape != m.shape:
            raise ValueError(f"score shape {s.shape} does not match mask shape {m.shape}")
    remove = [np.zeros_like(m) for m in masks]
    live = np.concatenate([s[m] for s, m in zip(scores, masks, strict=True)])
    if live.size == 0:
        return remove
    if not np.all(np.isfinite(live)):
        raise ValueError("criterion returned non-finite scores for live synapses")
    n_chosen = 0
    if level > 0:
        threshold = np.percentile(live, level)
        for i, (s, m) in enumerate(zip(scores, masks, strict=True)):
            remove[i] = m & (s < threshold)
            n_chosen += int(remove[i].sum())
    if n_chosen == 0:
        lowest = live.min()
        for i, (s, m) in enumerate(zip(scores, masks, strict=True)):
            hits = np.flatnonzero(m & (s == lowest))
            if hits.size:
                remove[i].flat[hits[0]] = True
                break
    return remove


def remove_dangling(network) -> int:
    """Remove the synapses that cannot influence any output (exact, in place).

    Repeats until nothing changes: synapses into a hidden neuron with no outgoing synapse are
    removed; a hidden neuron with outgoing but no incoming synapses outputs the constant
    ``f(bias)``, which is folded into the next layer's biases before its outgoing synapses are
    removed (only for the known transfers, sigmoid and tanh).

    Parameters
    ----------
    network : FeedForwardNetwork

    Returns
    -------
    int
        Number of synapses removed.
    """
    before = int(network.n_synapses)
    f = _TRANSFER_VALUE.get(str(getattr(network, "transfer", "sigmoid")))
    n_layers = len(network.masks)
    changed = True
    while changed:
        changed = False
        # hidden layer h: the outputs of weights[h - 1], the inputs of weights[h]
        for h in range(1, n_layers):
            m_in, m_out = _masks(network)[h - 1], _masks(network)[h]
            has_in, has_out = m_in.any(axis=0), m_out.any(axis=1)
            no_out = ~has_out & has_in
            if no_out.any():
                cut = np.zeros_like(m_in)
                cut[:, no_out] = m_in[:, no_out]
                network.remove_synapses(h - 1, cut)
                changed = True
            no_in = ~has_in & has_out
            if f is not None and no_in.any():
                const = f(np.asarray(network.biases[h - 1], dtype=float)[no_in])
                w = np.asarray(network.weights[h], dtype=float)[no_in] * m_out[no_in]
                network.biases[h][...] = np.asarray(network.biases[h]) + const @ w
                cut = np.zeros_like(m_out)
                cut[no_in, :] = m_out[no_in, :]
                network.remove_synapses(h, cut)
                changed = True
    return before - int(network.n_synapses)


# --------------------------------------------------------------------------------------------
# Validation
# --------------------------------------------------------------------------------------------


def _check_levels(levels) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in levels)
    except (TypeError, ValueError) as err:
        raise ValueError(f"levels must be a sequence of percentiles, got {levels!r}") from err
    if not values:
        raise ValueError("levels is empty: give at least one percentile level, e.g. [50, 20, 5, 0]")
    bad = [v for v in values if not (math.isfinite(v) and 0 <= v < 100)]
    if bad:
        raise ValueError(f"levels must lie in [0, 100), got {bad}")
    if any(b >= a for a, b in zip(values, values[1:], strict=False)):
        raise ValueError(
            f"levels must be strictly decreasing (the level only goes down), got {list(values)}"
        )
    return values


def _check_xy(network, X, y, name: str) -> tuple[np.ndarray, np.ndarray]:
    X = np.asarray(X, dtype=float)
    y = np.asarray(y)
    if X.ndim != 2:
        raise ValueError(f"X_{name} must be 2-D (n_samples, n_inputs), got shape {X.shape}")
    if X.shape[1] != network.structure[0]:
        raise ValueError(
            f"X_{name} has {X.shape[1]} columns but the network has {network.structure[0]} inputs"
        )
    if y.ndim != 1 or len(y) != len(X):
        raise ValueError(
            f"y_{name} must be 1-D with one label per row of X_{name}: shapes {X.shape}, {y.shape}"
        )
    if len(X) == 0:
        raise ValueError(f"X_{name} is empty")
    if not np.all(np.isfinite(X)):
        raise ValueError(f"X_{name} contains NaN or inf")
    n_classes = max(2, int(network.structure[-1]))
    if not np.issubdtype(y.dtype, np.integer):
        if not np.all(np.isfinite(y.astype(float))) or np.any(y.astype(float) % 1):
            raise ValueError(f"y_{name} must hold class indices (integers)")
        y = y.astype(np.int64)
    if y.min() < 0 or y.max() >= n_classes:
        raise ValueError(f"y_{name} holds labels outside 0..{n_classes - 1}")
    return X, y


# --------------------------------------------------------------------------------------------
# Retraining (optionally on the compacted network)
# --------------------------------------------------------------------------------------------


def _snapshot(net) -> tuple[list[np.ndarray], list[np.ndarray]]:
    return [np.array(w, copy=True) for w in net.weights], [
        np.array(b, copy=True) for b in net.biases
    ]


def _restore(net, snap) -> None:
    for w, w_s in zip(net.weights, snap[0], strict=True):
        np.copyto(w, w_s)
    for b, b_s in zip(net.biases, snap[1], strict=True):
        np.copyto(b, b_s)


def _keep_indices(net) -> list[np.ndarray] | None:
    """Indices of live neurons per layer (outputs all kept); None when a layer would be empty."""
    masks = _masks(net)
    keep = [np.flatnonzero(masks[0].any(axis=1))]
    for i in range(1, len(masks)):
        keep.append(np.flatnonzero(masks[i - 1].any(axis=0) | masks[i].any(axis=1)))
    keep.append(np.arange(masks[-1].shape[1]))
    if any(k.size == 0 for k in keep):
        return None
    return keep


class _Compacted:
    """A smaller copy of ``net`` holding only live neurons, trained and written back."""

    def __init__(self, net, keep: list[np.ndarray]):
        self.net, self.keep = net, keep
        structure = [int(k.size) for k in keep]
        self.sub = type(net)(structure, transfer=getattr(net, "transfer", "sigmoid"), seed=0)
        for i in range(len(net.weights)):
            ix = np.ix_(keep[i], keep[i + 1])
            mask = np.asarray(net.masks[i], dtype=bool)[ix]
            np.copyto(self.sub.weights[i], np.asarray(net.weights[i])[ix])
            np.copyto(self.sub.biases[i], np.asarray(net.biases[i])[keep[i + 1]])
            if (~mask).any():
                self.sub.remove_synapses(i, ~mask)

    def write_back(self) -> None:
        for i in range(len(self.net.weights)):
            ix = np.ix_(self.keep[i], self.keep[i + 1])
            self.net.weights[i][ix] = self.sub.weights[i]
            self.net.biases[i][self.keep[i + 1]] = self.sub.biases[i]


def _fit_extras(net) -> dict:
    """``monitor=False`` where ``fit`` supports it: we evaluate the validation set ourselves."""
    try:
        params = inspect.signature(net.fit).parameters
    except (TypeError, ValueError):
        return {}
    return {"monitor": False} if "monitor" in params else {}


def _retrain(
    net,
    data: dict,
    required: float,
    max_epochs: int,
    patience: int | None,
    learning_rate: float,
    batch_size: int,
    rng: np.random.Generator,
    until: str,
    compact_below: float,
) -> tuple[int, float]:
    """Retrain ``net`` in place; returns (epochs run, validation accuracy at the end)."""
    X, y, Xv, yv = data["X_train"], data["y_train"], data["X_val"], data["y_val"]
    target = net
    keep = _keep_indices(net) if compact_below > 0 else None
    sub = None
    if keep is not None and keep[0].size < compact_below * net.structure[0]:
        sub = _Compacted(net, keep)
        target = sub.sub
        X, Xv = X[:, keep[0]], Xv[:, keep[0]]
    best_acc = float(target.accuracy(Xv, yv))
    best = _snapshot(target)
    stale = 0
    epochs = 0
    acc = best_acc
    extra = _fit_extras(target)
    for _ in range(max_epochs):
        epochs += 1
        target.fit(
            X,
            y,
            epochs=1,
            learning_rate=learning_rate,
            batch_size=batch_size,
            seed=int(rng.integers(2**31 - 1)),
            **extra,
        )
        acc = float(target.accuracy(Xv, yv))
        if acc > best_acc:
            best_acc, best, stale = acc, _snapshot(target), 0
        else:
            stale += 1
        if until == "required" and acc >= required:
            break
        if patience is not None and stale >= patience:
            break
    if acc < best_acc:
        _restore(target, best)
        acc = best_acc
    if sub is not None:
        sub.write_back()
    return epochs, acc


# --------------------------------------------------------------------------------------------
# The loop
# --------------------------------------------------------------------------------------------


def _row(step, level, removed, net, acc_after, retrained, epochs, val_acc, test_acc, seconds):
    structure = [int(v) for v in net.live_structure()]
    return {
        "step": int(step),
        "level": float(level),
        "synapses removed": int(removed) if removed is not None else None,
        "input neurons left": structure[0],
        "synapses left": int(net.n_synapses),
        "structure": str(structure),
        "accuracy after pruning": acc_after,
        "retrained": retrained,
        "epochs to retrain": epochs,
        "validation accuracy": float(val_acc),
        "test accuracy": float(test_acc),
        "seconds": float(seconds),
    }


def _history_frame(rows: list[dict]) -> pd.DataFrame:
    df = pd.DataFrame(rows, columns=list(HISTORY_COLUMNS))
    df["synapses removed"] = df["synapses removed"].astype("Int64")
    df["epochs to retrain"] = df["epochs to retrain"].astype("Int64")
    df["retrained"] = df["retrained"].astype("boolean")
    df["accuracy after pruning"] = df["accuracy after pruning"].astype(float)
    for col in ("step", "input neurons left", "synapses left"):
        df[col] = df[col].astype(np.int64)
    return df


def prune(
    network,
    X_train,
    y_train,
    X_val,
    y_val,
    required_accuracy: float,
    levels: Sequence[float] = DEFAULT_LEVELS,
    criterion: str | Callable = "weight_change",
    *,
    X_test=None,
    y_test=None,
    learning_rate: float = 0.1,
    retrain_learning_rate: float | None = None,
    batch_size: int = 10,
    train_epochs: int = 10,
    retrain_epochs: int = 100,
    patience: int | None = 10,
    retrain_until: str = "required",
    cleanup: bool = True,
    compact_below: float = 0.5,
    max_steps: int | None = None,
    final_epochs: int = 0,
    seed: int = 0,
    progress: bool = False,
    callback: Callable | None = None,
) -> PruningResult:
    """Prune a network to a minimal structure keeping the required validation accuracy.

    Parameters
    ----------
    network : FeedForwardNetwork
        The fully connected (or already pruned) start; not modified (the loop works on copies).
        If its validation accuracy is below ``required_accuracy`` it is first trained for
        ``train_epochs`` epochs (from its current weights; its ``initial_weights`` stay the
        reference of the weight-change criterion).
    X_train, y_train : arrays, shapes (n, n_inputs) and (n,)
        Retraining data; ``y`` as class indices.
    X_val, y_val : arrays, shapes (m, n_inputs) and (m,)
        Validation data: the requirement is checked on it.
    required_accuracy : float in (0, 1]
        Validation accuracy every accepted network keeps (thesis: 0.9 XOR, 0.89 MNIST).
    levels : sequence of float
        Strictly decreasing percentile levels in [0, 100) (default :data:`DEFAULT_LEVELS`).
    criterion : str or callable
        A key of :data:`CRITERIA` or ``f(network, rng) -> scores``.
    X_test, y_test : arrays, optional
        Test data, evaluated per step (the ``test accuracy`` column; NaN without it).
    learning_rate, batch_size : float, int
        SGD parameters of the initial training and of retraining.
    retrain_learning_rate : float, optional
        Learning rate of the retraining after a pruning step (and of the final retraining);
        default ``learning_rate``. Han et al. (2015) retrain at a tenth of it.
    train_epochs : int
        Epochs of the initial training, when the network does not meet the requirement yet.
    retrain_epochs : int
        Most epochs to retrain after one pruning step (thesis code: 100).
    patience : int or None
        Stability threshold: give up retraining after this many epochs without improvement of
        the validation accuracy (thesis code: 10). None: never give up early.
    retrain_until : {"required", "stable"}
        ``"required"`` stops retraining as soon as the requirement holds; ``"stable"`` keeps
        training until ``patience`` epochs bring no improvement (or ``retrain_epochs``), keeping
        the best weights, which leaves headroom for the next step.
    cleanup : bool
        Remove synapses that cannot influence an output after each step (:func:`remove_dangling`).
    compact_below : float in [0, 1]
        Retrain on the compacted network (dead neurons physically dropped) when fewer than this
        fraction of the inputs is live; 0 disables. Same algorithm, fewer FLOPs.
    max_steps : int, optional
        Stop after this many steps (a safety net; the loop is finite without it).
    final_epochs : int
        After the loop, retrain the minimal structure until ``patience`` epochs bring no
        improvement (at most ``final_epochs``), keeping the best validation weights: the
        structure is unchanged and the validation accuracy can only rise. 0 (default): the
        thesis's loop, which stops at the last accepted net.
    seed : int
        Seeds every random draw (retraining order, random criterion).
    progress : bool
        Show a tqdm progress bar.
    callback : callable, optional
        ``callback(step, network, row)`` for step 0 (the trained dense net) and after every
        step, with the *current* network (the accepted one; unchanged after a rejected step; do
        not modify it, copy it) and the step's history row (a dict). One call per history row.

    Returns
    -------
    PruningResult

    Raises
    ------
    ValueError
        For bad parameters (empty or unsorted levels, unknown criterion, accuracy outside (0, 1],
        mismatched or non-finite data) or when the network cannot reach ``required_accuracy``.
    """
    t_start = time.perf_counter()
    levels = _check_levels(levels)
    if not (
        isinstance(required_accuracy, numbers.Real)
        and not isinstance(required_accuracy, bool)
        and 0 < float(required_accuracy) <= 1
    ):
        raise ValueError(f"required_accuracy must lie in (0, 1], got {required_accuracy!r}")
    required = float(required_accuracy)
    if isinstance(criterion, str):
        if criterion not in CRITERIA:
            raise ValueError(f"unknown criterion {criterion!r}: choose one of {sorted(CRITERIA)}")
        crit_name, crit = criterion, CRITERIA[criterion]
    elif callable(criterion):
        crit_name, crit = getattr(criterion, "__name__", "custom"), criterion
    else:
        raise ValueError(f"criterion must be a name in {sorted(CRITERIA)} or a callable")
    if retrain_until not in ("required", "stable"):
        raise ValueError(f"retrain_until must be 'required' or 'stable', got {retrain_until!r}")
    for name, value in (
        ("train_epochs", train_epochs),
        ("retrain_epochs", retrain_epochs),
        ("final_epochs", final_epochs),
    ):
        if not isinstance(value, int | np.integer) or value < 0:
            raise ValueError(f"{name} must be a non-negative integer, got {value!r}")
    if patience is not None and (not isinstance(patience, int | np.integer) or patience < 1):
        raise ValueError(f"patience must be a positive integer or None, got {patience!r}")
    if not (math.isfinite(learning_rate) and learning_rate > 0):
        raise ValueError(f"learning_rate must be positive, got {learning_rate!r}")
    if retrain_learning_rate is None:
        retrain_learning_rate = learning_rate
    if not (math.isfinite(retrain_learning_rate) and retrain_learning_rate > 0):
        raise ValueError(f"retrain_learning_rate must be positive, got {retrain_learning_rate!r}")
    if not (0 <= compact_below <= 1):
        raise ValueError(f"compact_below must lie in [0, 1], got {compact_below!r}")
    if callback is not None and not callable(callback):
        raise ValueError("callback must be callable: callback(step, network, row)")
    if max_steps is not None and max_steps < 0:
        raise ValueError(f"max_steps must be >= 0, got {max_steps!r}")
    X_train, y_train = _check_xy(network, X_train, y_train, "train")
    X_val, y_val = _check_xy(network, X_val, y_val, "val")
    if (X_test is None) != (y_test is None):
        raise ValueError("give both X_test and y_test, or neither")
    has_test = X_test is not None
    if has_test:
        X_test, y_test = _check_xy(network, X_test, y_test, "test")
    data = {"X_train": X_train, "y_train": y_train, "X_val": X_val, "y_val": y_val}
    rng = np.random.default_rng(seed)

    def test_acc(net) -> float:
        return float(net.accuracy(X_test, y_test)) if has_test else float("nan")

    # Initial training (Fig 3.7), unless the network already meets the requirement.
    net = network.copy()
    acc = float(net.accuracy(X_val, y_val))
    trained_epochs = 0
    if acc < required and train_epochs > 0:
        trained_epochs, acc = _retrain(
            net,
            data,
            required,
            train_epochs,
            None,
            learning_rate,
            batch_size,
            rng,
            "stable",
            0.0,
        )
    if acc < required:
        raise ValueError(
            f"the network reaches validation accuracy {acc:.4f} after {trained_epochs} training "
            f"epochs, below required_accuracy={required}: lower the requirement, train longer "
            "(train_epochs) or change the learning rate"
        )
    if cleanup:
        remove_dangling(net)
    initial = net.copy()
    rows = [_row(0, levels[0], None, net, float("nan"), None, None, acc, test_acc(net), 0.0)]
    if callback is not None:
        callback(0, net, dict(rows[-1]))

    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(desc=f"pruning ({crit_name})", unit="step")
    level_i, step, stop_reason = 0, 0, ""
    params = {
        "learning_rate": learning_rate,
        "retrain_learning_rate": retrain_learning_rate,
        "batch_size": batch_size,
        "train_epochs": train_epochs,
        "retrain_epochs": retrain_epochs,
        "patience": patience,
        "retrain_until": retrain_until,
        "cleanup": cleanup,
        "compact_below": compact_below,
        "max_steps": max_steps,
        "final_epochs": final_epochs,
        "seed": seed,
    }
    while True:
        if max_steps is not None and step >= max_steps:
            stop_reason = f"max_steps={max_steps} reached"
            break
        if net.n_synapses == 0:
            stop_reason = "no synapses left"
            break
        t0 = time.perf_counter()
        level = levels[level_i]
        chosen = select_synapses(crit(net, rng), net.masks, level)
        n_chosen = int(sum(int(c.sum()) for c in chosen))
        candidate = net.copy()
        for layer, cut in enumerate(chosen):
            if cut.any():
                candidate.remove_synapses(layer, cut)
        if cleanup:
            remove_dangling(candidate)
        removed = int(net.n_synapses) - int(candidate.n_synapses)
        acc_after = float(candidate.accuracy(X_val, y_val))
        epochs, val_acc = 0, acc_after
        if acc_after < required and retrain_epochs > 0:
            epochs, val_acc = _retrain(
                candidate,
                data,
                required,
                retrain_epochs,
                patience,
                retrain_learning_rate,
                batch_size,
                rng,
                retrain_until,
                compact_below,
            )
        ok = val_acc >= required
        step += 1
        rows.append(
            _row(
                step,
                level,
                removed,
                candidate,
                acc_after,
                ok,
                epochs,
                val_acc,
                test_acc(candidate),
                time.perf_counter() - t0,
            )
        )
        if bar is not None:
            bar.update(1)
            bar.set_postfix(level=level, synapses=int((candidate if ok else net).n_synapses))
        if ok:
            net = candidate
        if callback is not None:
            callback(step, net, dict(rows[-1]))
        if ok:
            continue
        if n_chosen <= 1:
            stop_reason = "removing a single synapse broke the required accuracy"
            break
        if level_i == len(levels) - 1:
            stop_reason = f"the last level ({level:g}) broke the required accuracy"
            break
        level_i += 1
    if bar is not None:
        bar.close()
    final_run = 0
    if final_epochs > 0:
        polished = net.copy()
        final_run, _ = _retrain(
            polished,
            data,
            required,
            final_epochs,
            patience,
            retrain_learning_rate,
            batch_size,
            rng,
            "stable",
            compact_below,
        )
        net = polished
    return PruningResult(
        network=net,
        history=_history_frame(rows),
        structure=[int(v) for v in net.live_structure()],
        initial_network=initial,
        required_accuracy=required,
        criterion=crit_name,
        levels=levels,
        stop_reason=stop_reason,
        seconds=time.perf_counter() - t_start,
        params=params,
        validation_accuracy=float(net.accuracy(X_val, y_val)),
        test_accuracy=test_acc(net),
        final_epochs_run=int(final_run),
    )


# --------------------------------------------------------------------------------------------
# Trajectories and cached runs (for the figures)
# --------------------------------------------------------------------------------------------


def trajectory(history: pd.DataFrame) -> pd.DataFrame:
    """The *current* network after every step (a rejected step leaves it unchanged).

    Parameters
    ----------
    history : pandas.DataFrame
        :attr:`PruningResult.history`.

    Returns
    -------
    pandas.DataFrame
        Index ``step``; columns ``synapses left``, ``input neurons left``, ``structure`` (list),
        ``hidden neurons left`` (sum over hidden layers), ``validation accuracy``,
        ``test accuracy``, ``level``.
    """
    out, current = [], None
    for _, row in history.iterrows():
        ok = row["retrained"]
        if current is None or (ok is not pd.NA and bool(ok)):
            current = row
        structure = json.loads(current["structure"])
        out.append(
            {
                "step": int(row["step"]),
                "level": float(row["level"]),
                "synapses left": int(current["synapses left"]),
                "input neurons left": int(current["input neurons left"]),
                "hidden neurons left": int(sum(structure[1:-1])),
                "structure": structure,
                "validation accuracy": float(current["validation accuracy"]),
                "test accuracy": float(current["test accuracy"]),
            }
        )
    return pd.DataFrame(out).set_index("step")


def trajectory_matrix(histories: Sequence[pd.DataFrame], column: str) -> np.ndarray:
    """One :func:`trajectory` column per run, padded with each run's final value.

    Returns
    -------
    ndarray, shape (n_runs, max_steps + 1)
    """
    rows = [trajectory(h)[column].to_numpy(dtype=float) for h in histories]
    n = max(len(r) for r in rows)
    return np.vstack([np.concatenate([r, np.full(n - len(r), r[-1])]) for r in rows])


def cached_prune(
    cache_dir: str | Path,
    key: dict,
    network,
    X_train,
    y_train,
    X_val,
    y_val,
    **kwargs,
) -> PruningResult:
    """:func:`prune`, cached as ``.npz`` under ``cache_dir`` keyed by ``key`` and ``kwargs``.

    ``key`` names what ``kwargs`` cannot show (data set, scale, sizes, network seed). A file
    that cannot be read is recomputed.
    """
    import hashlib

    def plain(v):
        if isinstance(v, np.ndarray):
            return hashlib.sha256(np.ascontiguousarray(v).tobytes()).hexdigest()[:16]
        if isinstance(v, tuple | list):
            return [plain(x) for x in v]
        if callable(v):
            return getattr(v, "__name__", "callable")
        return v

    spec = {"key": key, "kwargs": {k: plain(v) for k, v in sorted(kwargs.items())}}
    digest = hashlib.sha256(json.dumps(spec, sort_keys=True, default=str).encode()).hexdigest()
    name = "_".join(str(key.get(k, "")) for k in ("name", "criterion", "seed") if k in key)
    path = Path(cache_dir) / f"{name or 'prune'}_{digest[:12]}.npz"
    if path.exists():
        try:
            return load_result(path)
        except ValueError:
            pass
    result = prune(network, X_train, y_train, X_val, y_val, **kwargs)
    save_result(result, path)
    return result


# --------------------------------------------------------------------------------------------
# Minimal-structure analysis (section 3.4.4)
# --------------------------------------------------------------------------------------------


def path_counts(network) -> np.ndarray:
    """Number of distinct input -> output paths through live synapses (Fig 3.14).

    Parameters
    ----------
    network : FeedForwardNetwork (or anything with ``masks``)

    Returns
    -------
    ndarray of int64, shape (n_inputs, n_outputs)
    """
    masks = _masks(network)
    counts = masks[0].astype(np.int64)
    for m in masks[1:]:
        counts = counts @ m.astype(np.int64)
    return counts


def reachability(network) -> np.ndarray:
    """Which input reaches which output through live synapses.

    Returns
    -------
    ndarray of bool, shape (n_inputs, n_outputs)
    """
    masks = _masks(network)
    reach = masks[0]
    for m in masks[1:]:
        reach = (reach.astype(np.int64) @ m.astype(np.int64)) > 0
    return reach


def input_connections(network, effective: bool = True) -> np.ndarray:
    """Live connections of each input to the first hidden layer (Eq 5.1's ``n_con``).

    Parameters
    ----------
    network : FeedForwardNetwork
    effective : bool
        Count only synapses into neurons that reach some output (default); False counts every
        live synapse.

    Returns
    -------
    ndarray of int64, shape (n_inputs,)
    """
    masks = _masks(network)
    m0 = masks[0]
    if effective and len(masks) > 1:
        downstream = np.ones(masks[-1].shape[1], dtype=bool)
        for m in reversed(masks[1:]):
            downstream = (m & downstream[None, :]).any(axis=1)
        m0 = m0 & downstream[None, :]
    return m0.sum(axis=1).astype(np.int64)


def connection_intensity(network, effective: bool = True) -> np.ndarray:
    """Eq 5.1: ``255 * n_con / n_first_hidden`` per input, a grey level in [0, 255].

    Returns
    -------
    ndarray of float, shape (n_inputs,)
    """
    n_con = input_connections(network, effective=effective)
    return 255.0 * n_con / float(network.structure[1])


def _resolve_output(output, output_names, n_outputs: int) -> int:
    if output_names is not None and not isinstance(output, int | np.integer):
        names = list(output_names)
        if output not in names:
            raise ValueError(f"unknown output {output!r}: choose one of {names}")
        return names.index(output)
    if not isinstance(output, int | np.integer) or not (0 <= output < n_outputs):
        raise ValueError(f"output must be an index in 0..{n_outputs - 1}, got {output!r}")
    return int(output)


def _check_names(names, n: int, what: str) -> list | None:
    if names is None:
        return None
    names = list(names)
    if len(names) != n:
        raise ValueError(f"{what} has {len(names)} names but the network has {n}")
    return names


def inputs_connected_to(network, output, input_names=None, output_names=None) -> np.ndarray:
    """Inputs with at least one live path to one output (Fig 5.7b: class 7).

    Parameters
    ----------
    network : FeedForwardNetwork
    output : int or name
        Output index, or a name in ``output_names``.
    input_names, output_names : sequence, optional

    Returns
    -------
    ndarray
        Input indices (ints), or their names when ``input_names`` is given.
    """
    reach = reachability(network)
    input_names = _check_names(input_names, reach.shape[0], "input_names")
    output_names = _check_names(output_names, reach.shape[1], "output_names")
    j = _resolve_output(output, output_names, reach.shape[1])
    idx = np.flatnonzero(reach[:, j])
    if input_names is None:
        return idx
    return np.asarray([input_names[i] for i in idx], dtype=object)


def connectivity_table(network, input_names=None, output_names=None) -> pd.DataFrame:
    """Per input: live connections (Eq 5.1), grey level, and which outputs it reaches.

    Parameters
    ----------
    network : FeedForwardNetwork
    input_names, output_names : sequence, optional
        Row and column labels (defaults: indices).

    Returns
    -------
    pandas.DataFrame
        Index: inputs; columns ``connections``, ``intensity``, ``outputs reached`` and one bool
        column per output.
    """
    reach = reachability(network)
    input_names = _check_names(input_names, reach.shape[0], "input_names")
    output_names = _check_names(output_names, reach.shape[1], "output_names")
    df = pd.DataFrame(
        {
            "connections": input_connections(network),
            "intensity": connection_intensity(network),
            "outputs reached": reach.sum(axis=1),
        },
        index=pd.Index(
            input_names if input_names is not None else range(reach.shape[0]), name="input"
        ),
    )
    labels = output_names if output_names is not None else list(range(reach.shape[1]))
    for j, name in enumerate(labels):
        df[name] = reach[:, j]
    return df


def draw_network(network, ax=None, max_width: float = 2.0, show_dead: bool = True, title=None):
    """Draw a network: neurons as points per layer, live synapses as lines (Figs 5.4, 5.6).

    Line colour is the weight's sign (red positive, blue negative), width and opacity its
    magnitude. Dead neurons are drawn hollow (``show_dead``) or left out.

    Returns
    -------
    matplotlib.axes.Axes
    """
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    if ax is None:
        _, ax = plt.subplots(figsize=(6, 4))
    masks = _masks(network)
    structure = list(network.structure)
    alive = [np.ones(n, dtype=bool) for n in structure]
    for a, dead in zip(alive, network.dead_neurons(), strict=True):
        a[np.asarray(dead, dtype=int)] = False
    ys = [np.linspace(0, 1, n) if n > 1 else np.array([0.5]) for n in structure]
    segs, colours, widths = [], [], []
    wmax = max(
        (
            float(np.abs(np.asarray(w)[m]).max())
            for w, m in zip(network.weights, masks, strict=True)
            if m.any()
        ),
        default=1.0,
    )
    for i, (w, m) in enumerate(zip(network.weights, masks, strict=True)):
        r, c = np.nonzero(m)
        vals = np.asarray(w)[r, c]
        for a, b, v in zip(r, c, vals, strict=True):
            segs.append(((i, ys[i][a]), (i + 1, ys[i + 1][b])))
            mag = abs(v) / wmax if wmax > 0 else 0.0
            colours.append(
                (0.8, 0.1, 0.1, 0.15 + 0.85 * mag) if v > 0 else (0.1, 0.2, 0.8, 0.15 + 0.85 * mag)
            )
            widths.append(0.2 + max_width * mag)
    n_lines = len(segs)
    if n_lines > 2000:  # thin lines for big nets
        widths = [w * 0.25 for w in widths]
    ax.add_collection(LineCollection(segs, colors=colours, linewidths=widths, zorder=1))
    for i, n in enumerate(structure):
        size = 30 if n <= 50 else max(2, 600 / n)
        live_y, dead_y = ys[i][alive[i]], ys[i][~alive[i]]
        ax.scatter(np.full(live_y.size, i), live_y, s=size, c="k", zorder=2)
        if show_dead and dead_y.size:
            ax.scatter(
                np.full(dead_y.size, i),
                dead_y,
                s=size,
                facecolors="none",
                edgecolors="0.7",
                zorder=2,
            )
    ax.set_xlim(-0.3, len(structure) - 0.7)
    ax.set_ylim(-0.05, 1.05)
    ax.set_xticks(range(len(structure)))
    live = [int(v) for v in network.live_structure()]
    ax.set_xticklabels([f"layer {i}\n{live[i]}/{n}" for i, n in enumerate(structure)])
    ax.set_yticks([])
    for side in ("top", "right", "left"):
        ax.spines[side].set_visible(False)
    ax.set_title(title or f"{live} live neurons, {int(network.n_synapses)} synapses")
    return ax


# --------------------------------------------------------------------------------------------
# Save / load (npz + json, no pickle)
# --------------------------------------------------------------------------------------------

_FORMAT = "thesislib.pruning.PruningResult/1"


def _net_arrays(prefix: str, net) -> dict[str, np.ndarray]:
    out = {}
    for i in range(len(net.weights)):
        out[f"{prefix}_w{i}"] = np.asarray(net.weights[i])
        out[f"{prefix}_b{i}"] = np.asarray(net.biases[i])
        out[f"{prefix}_m{i}"] = np.asarray(net.masks[i], dtype=bool)
        out[f"{prefix}_w0{i}"] = np.asarray(net.initial_weights[i])
    return out


def _net_from_arrays(arrays, prefix: str, structure, transfer):
    from .network import FeedForwardNetwork

    net = FeedForwardNetwork(list(structure), transfer=transfer, seed=0)
    for i in range(len(net.weights)):
        mask = arrays[f"{prefix}_m{i}"]
        np.copyto(net.weights[i], arrays[f"{prefix}_w{i}"])
        np.copyto(net.biases[i], arrays[f"{prefix}_b{i}"])
        np.copyto(net.initial_weights[i], arrays[f"{prefix}_w0{i}"])
        if (~mask).any():
            net.remove_synapses(i, ~mask)
    return net


def _jsonable(v):
    if v is None or v is pd.NA:
        return None
    if isinstance(v, float | np.floating):
        return None if not math.isfinite(float(v)) else float(v)
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    return v


def _nan(v) -> float:
    return float("nan") if v is None else float(v)


def save_result(result: PruningResult, path: str | Path) -> Path:
    """Write a :class:`PruningResult` as one ``.npz`` (arrays + a JSON header), atomically.

    Returns
    -------
    Path
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    rows = [{k: _jsonable(v) for k, v in r.items()} for r in result.history.to_dict("records")]
    meta = {
        "format": _FORMAT,
        "structure": [int(v) for v in result.network.structure],
        "transfer": str(getattr(result.network, "transfer", "sigmoid")),
        "history": rows,
        "required_accuracy": result.required_accuracy,
        "criterion": result.criterion,
        "levels": list(result.levels),
        "stop_reason": result.stop_reason,
        "seconds": result.seconds,
        "params": result.params,
        "validation_accuracy": _jsonable(result.validation_accuracy),
        "test_accuracy": _jsonable(result.test_accuracy),
        "final_epochs_run": int(result.final_epochs_run),
    }
    arrays = {"meta": np.array(json.dumps(meta))}
    arrays.update(_net_arrays("final", result.network))
    arrays.update(_net_arrays("initial", result.initial_network))
    return atomic_write(path, lambda fh: np.savez_compressed(fh, **arrays))


def load_result(path: str | Path) -> PruningResult:
    """Read a file written by :func:`save_result`.

    Raises
    ------
    ValueError
        When the file is not a pruning result (foreign or corrupt).
    """
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        meta = json.loads(str(arrays["meta"]))
    except (OSError, ValueError, KeyError, json.JSONDecodeError) as err:
        raise ValueError(f"{path} is not a readable pruning result: {err}") from err
    if not isinstance(meta, dict) or meta.get("format") != _FORMAT:
        raise ValueError(f"{path} is not a pruning result (format {meta.get('format')!r})")
    try:
        final = _net_from_arrays(arrays, "final", meta["structure"], meta["transfer"])
        initial = _net_from_arrays(arrays, "initial", meta["structure"], meta["transfer"])
    except KeyError as err:
        raise ValueError(f"{path} is missing array {err}") from err
    rows = [
        {k: (float("nan") if v is None and k.endswith("accuracy") else v) for k, v in r.items()}
        for r in meta["history"]
    ]
    return PruningResult(
        network=final,
        history=_history_frame(rows),
        structure=[int(v) for v in final.live_structure()],
        initial_network=initial,
        required_accuracy=float(meta["required_accuracy"]),
        criterion=str(meta["criterion"]),
        levels=tuple(float(v) for v in meta["levels"]),
        stop_reason=str(meta["stop_reason"]),
        seconds=float(meta["seconds"]),
        params=dict(meta["params"]),
        validation_accuracy=_nan(meta.get("validation_accuracy")),
        test_accuracy=_nan(meta.get("test_accuracy")),
        final_epochs_run=int(meta.get("final_epochs_run", 0)),
    )
