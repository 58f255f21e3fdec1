"""Implementation of kitt_nn, the thesis's feedforward network (chapter 3, appendix A2.2).

Public names are re-exported by :mod:`thesislib.network`; read that module's docstring first.

Conventions (thesis section 3.2.2, transposed to "batches as rows"):

- ``weights[l]`` has shape ``(n_l, n_{l+1})`` and ``Z^{(l+1)} = a^{(l)} @ W^{(l)} + b^{(l)}``
  (Eq 3.3-3.4), ``a^{(l)} = f(Z^{(l)})`` (Eq 3.5), ``y_hat = f(Z^{(L)})`` (Eq 3.6).
- The cost of a batch is the sum of squared errors ``J = sum_k 1/2 ||y_k - y_hat_k||^2`` (Eq 3.7);
  the gradient of a mini-batch is the *sum* of the per-sample gradients (Eq 3.8), so one update is
  ``W -= learning_rate * dJ/dW`` with ``dJ/dW = a^T @ delta`` (Eq 3.11-3.12).
- Reported errors (``error()``, ``history``) are that cost divided by the number of samples, so
  they are comparable between data sets of different sizes.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.special import expit

from ._io import atomic_write

__all__ = [
    "Transfer",
    "TRANSFERS",
    "FeedForwardNetwork",
    "sigmoid",
    "sigmoid_derivative",
    "tanh",
    "tanh_derivative",
]

FORMAT_NAME = "kitt_nn"
FORMAT_VERSION = 1


# --------------------------------------------------------------------------------------------
# Transfer functions (Eq 3.1-3.2 and tanh, Fig 3.2)
# --------------------------------------------------------------------------------------------
def sigmoid(z: np.ndarray) -> np.ndarray:
    """Logistic sigmoid ``f(z) = 1 / (1 + exp(-z))`` (Eq 3.1)."""
    return expit(z)


def sigmoid_derivative(z: np.ndarray) -> np.ndarray:
    """``f'(z) = f(z) (1 - f(z))`` (Eq 3.2)."""
    a = expit(z)
    return a * (1.0 - a)


def tanh(z: np.ndarray) -> np.ndarray:
    """Hyperbolic tangent, the thesis's second transfer function (section 3.1)."""
    return np.tanh(z)


def tanh_derivative(z: np.ndarray) -> np.ndarray:
    """``tanh'(z) = 1 - tanh(z)^2``."""
    return 1.0 - np.tanh(z) ** 2


def _sigmoid_inplace(z: np.ndarray) -> None:
    expit(z, out=z)


def _tanh_inplace(z: np.ndarray) -> None:
    np.tanh(z, out=z)


def _sigmoid_grad_from_a(a: np.ndarray, out: np.ndarray) -> None:
    # f' = a - a^2, written into ``out`` without temporaries
    np.multiply(a, a, out=out)
    np.subtract(a, out, out=out)


def _tanh_grad_from_a(a: np.ndarray, out: np.ndarray) -> None:
    np.multiply(a, a, out=out)
    np.subtract(1.0, out, out=out)


@dataclass(frozen=True)
class Transfer:
    """A transfer function with its derivative, in the forms the network needs.

    Attributes
    ----------
    name : str
    f, df : callable
        ``f(z)`` and ``f'(z)`` on arrays (used for plots and reference computations).
    inplace : callable
        ``inplace(z)`` overwrites ``z`` with ``f(z)``.
    grad_from_a : callable
        ``grad_from_a(a, out)`` writes ``f'(z)`` expressed through ``a = f(z)`` into ``out``.
    low, high : float
        Range of ``f`` (used to map outputs to pseudo-probabilities).
    """

    name: str
    f: Callable[[np.ndarray], np.ndarray]
    df: Callable[[np.ndarray], np.ndarray]
    inplace: Callable[[np.ndarray], None]
    grad_from_a: Callable[[np.ndarray, np.ndarray], None]
    low: float
    high: float


TRANSFERS: dict[str, Transfer] = {
    "sigmoid": Transfer(
        "sigmoid", sigmoid, sigmoid_derivative, _sigmoid_inplace, _sigmoid_grad_from_a, 0.0, 1.0
    ),
    "tanh": Transfer("tanh", tanh, tanh_derivative, _tanh_inplace, _tanh_grad_from_a, -1.0, 1.0),
}
"""Registry of transfer functions (thesis section 3.1, Fig 3.2)."""


def _get_transfer(name: str) -> Transfer:
    if not isinstance(name, str) or name not in TRANSFERS:
        raise ValueError(f"unknown transfer function {name!r}: choose one of {sorted(TRANSFERS)}")
    return TRANSFERS[name]


# --------------------------------------------------------------------------------------------
# Input validation
# --------------------------------------------------------------------------------------------
def _check_structure(structure) -> list[int]:
    try:
        sizes = [int(s) for s in structure]
    except (TypeError, ValueError):
        raise ValueError(
            f"structure must be a sequence of positive ints [n_in, h1, ..., n_out], got {structure!r}"
        ) from None
    if len(sizes) < 2:
        raise ValueError(f"structure needs at least an input and an output layer, got {sizes}")
    if any(s < 1 for s in sizes) or any(int(s) != s for s in structure):
        raise ValueError(f"structure entries must be positive integers, got {list(structure)}")
    return sizes


def _check_X(X, n_in: int, what: str = "X") -> np.ndarray:
    X = np.asarray(X)
    if X.dtype == object or not (
        np.issubdtype(X.dtype, np.number) or np.issubdtype(X.dtype, np.bool_)
    ):
        raise ValueError(f"{what} must be numeric, got dtype {X.dtype}")
    if np.iscomplexobj(X):
        raise ValueError(f"{what} must be real, got complex values")
    if X.ndim != 2:
        raise ValueError(f"{what} must be 2-D (n_samples, n_features), got shape {X.shape}")
    if X.shape[1] != n_in:
        raise ValueError(
            f"{what} has {X.shape[1]} features but the network's input layer has {n_in} neurons"
        )
    X = np.ascontiguousarray(X, dtype=np.float64)
    # a sum reads X once without a temporary; only a non-finite sum needs the element check
    if not np.isfinite(np.sum(X)) and not np.isfinite(X).all():
        raise ValueError(f"{what} contains NaN or infinite values")
    return X


def _targets(y, n: int, n_out: int, what: str = "y") -> np.ndarray:
    """Targets ``T`` of shape (n, n_out) from class indices or one-hot rows."""
    y = np.asarray(y)
    if y.dtype == object or not (
        np.issubdtype(y.dtype, np.number) or np.issubdtype(y.dtype, np.bool_)
    ):
        raise ValueError(f"{what} must be numeric class indices or one-hot rows, got {y.dtype}")
    if y.ndim == 2 and y.shape[1] == 1 and n_out == 1:
        y = y[:, 0]
    if y.shape[0] != n:
        raise ValueError(f"{what} has {y.shape[0]} rows but X has {n}")
    if y.ndim == 2:
        if y.shape[1] != n_out:
            raise ValueError(
                f"{what} is 2-D with {y.shape[1]} columns but the output layer has {n_out} neurons"
            )
        T = np.ascontiguousarray(y, dtype=np.float64)
        if not np.isfinite(T).all():
            raise ValueError(f"{what} contains NaN or infinite values")
        return T
    if y.ndim != 1:
        raise ValueError(f"{what} must be 1-D class indices or 2-D one-hot, got shape {y.shape}")
    yf = y.astype(np.float64)
    if not np.isfinite(yf).all():
        raise ValueError(f"{what} contains NaN or infinite values")
    idx = yf.astype(np.int64)
    if not np.array_equal(idx, yf):
        raise ValueError(f"{what} must hold integer class indices, got non-integer values")
    n_classes = 2 if n_out == 1 else n_out
    bad = (idx < 0) | (idx >= n_classes)
    if bad.any():
        raise ValueError(
            f"{what} has labels outside the classes 0..{n_classes - 1} of a network with "
            f"{n_out} output neuron(s): {np.unique(idx[bad])[:10].tolist()}"
        )
    if n_out == 1:
        return yf.reshape(-1, 1).copy()
    T = np.zeros((n, n_out))
    T[np.arange(n), idx] = 1.0
    return T


def _labels_from_targets(T: np.ndarray) -> np.ndarray:
    if T.shape[1] == 1:
        return (T[:, 0] > 0.5).astype(np.int64)
    return np.argmax(T, axis=1)


# --------------------------------------------------------------------------------------------
# The network
# --------------------------------------------------------------------------------------------
class FeedForwardNetwork:
    """A fully connected feedforward network whose single synapses can be removed.

    Parameters
    ----------
    structure : sequence of int
        Neurons per layer, ``[n_in, h1, ..., n_out]`` (appendix A2.2).
    transfer : {"sigmoid", "tanh"}
        Transfer function of every hidden and output neuron (Eq 3.1, Fig 3.2).
    seed : int
        Seed of the initial weights and biases, both drawn from N(0, 1) as in the thesis's code
        (``init="normal"``), or from N(0, 1/n_in) with ``init="scaled"``. Also the default seed of
        the mini-batch shuffling (see :meth:`fit`).
    init : {"normal", "scaled"}

    Attributes
    ----------
    structure : list of int
        The constructed structure (never changes; see :meth:`live_structure`).
    weights : list of ndarray, shape (n_l, n_{l+1}), float64
    biases : list of ndarray, shape (n_{l+1},), float64
    masks : list of ndarray of bool, same shapes as ``weights``
        ``False`` marks a removed synapse; its weight is exactly 0 and stays 0.
    initial_weights : list of ndarray
        Copies of the weights at construction (restricted like the weights after
        :meth:`compact`); training never changes them (the pruning criterion Eq 3.13 needs them).
    initial_biases : list of ndarray
    history : list of dict
        One dict per trained epoch: ``epoch, train_accuracy, train_error, val_accuracy, val_error,
        seconds`` (``seconds`` is the time of the SGD pass alone; NaN where not measured).
    input_indices : ndarray of int, shape (structure[0],)
        Indices of this network's inputs among the original network's inputs (``arange`` unless
        :meth:`compact` dropped dead inputs).
    n_features_original : int
        Input size of the original network; :meth:`forward` accepts either width.
    """

    def __init__(
        self,
        structure: Sequence[int],
        transfer: str = "sigmoid",
        seed: int = 0,
        init: str = "normal",
    ):
        self.structure = _check_structure(structure)
        self._transfer = _get_transfer(transfer)
        self.transfer = transfer
        if init not in ("normal", "scaled"):
            raise ValueError(f"unknown init {init!r}: choose 'normal' (thesis) or 'scaled'")
        self.init = init
        self.seed = int(seed)
        rng = np.random.default_rng(self.seed)
        self.weights: list[np.ndarray] = []
        self.biases: list[np.ndarray] = []
        for n_a, n_b in zip(self.structure[:-1], self.structure[1:], strict=True):
            scale = 1.0 if init == "normal" else 1.0 / np.sqrt(n_a)
            self.weights.append(rng.standard_normal((n_a, n_b)) * scale)
            self.biases.append(rng.standard_normal(n_b))
        self.masks = [np.ones(w.shape, dtype=bool) for w in self.weights]
        self.initial_weights = [w.copy() for w in self.weights]
        self.initial_biases = [b.copy() for b in self.biases]
        self.history: list[dict] = []
        self.input_indices = np.arange(self.structure[0])
        self.n_features_original = self.structure[0]

    # ---------------------------------------------------------------- basic properties
    @property
    def n_layers(self) -> int:
        """Number of weight matrices (layers minus one)."""
        return len(self.weights)

    @property
    def n_synapses(self) -> int:
        """Number of live (not removed) synapses."""
        return int(sum(int(m.sum()) for m in self.masks))

    def n_synapses_per_layer(self) -> list[int]:
        """Live synapses per weight matrix."""
        return [int(m.sum()) for m in self.masks]

    def __repr__(self) -> str:
        return (
            f"FeedForwardNetwork(structure={self.structure}, transfer={self.transfer!r}, "
            f"seed={self.seed}, live_synapses={self.n_synapses})"
        )

    # ---------------------------------------------------------------- forward pass
    def _prepare_X(self, X, what: str = "X") -> np.ndarray:
        X_arr = np.asarray(X)
        if (
            X_arr.ndim == 2
            and X_arr.shape[1] == self.n_features_original
            and X_arr.shape[1] != self.structure[0]
        ):
            X_arr = X_arr[:, self.input_indices]
        return _check_X(X_arr, self.structure[0], what)

    def _forward_checked(self, X: np.ndarray) -> np.ndarray:
        f = self._transfer.inplace
        a = X
        for W, b in zip(self.weights, self.biases, strict=True):
            z = a @ W
            z += b
            f(z)
            a = z
        return a

    def forward(self, X) -> np.ndarray:
        """Output activations (Eq 3.3-3.6).

        Parameters
        ----------
        X : array-like, shape (n_samples, n_in)
            For a compacted network, ``n_in`` may also be the original network's input size; the
            kept columns (``input_indices``) are then selected.

        Returns
        -------
        ndarray, shape (n_samples, n_out)
        """
        return self._forward_checked(self._prepare_X(X))

    def activations(self, X) -> list[np.ndarray]:
        """Activations of every layer, ``[X, a^(2), ..., y_hat]``."""
        a = self._prepare_X(X)
        out = [a]
        for W, b in zip(self.weights, self.biases, strict=True):
            a = self._transfer.f(a @ W + b)
            out.append(a)
        return out

    @staticmethod
    def _classes(out: np.ndarray) -> np.ndarray:
        if out.shape[1] == 1:
            return (out[:, 0] > 0.5).astype(np.int64)
        return np.argmax(out, axis=1)

    def predict(self, X) -> np.ndarray:
        """Class indices, shape (n_samples,): argmax of the outputs, or ``output > 0.5`` for a
        single output neuron (two classes 0/1)."""
        return self._classes(self.forward(X))

    def accuracy(self, X, y) -> float:
        """Fraction of correctly classified samples (``y`` as class indices or one-hot)."""
        X = self._prepare_X(X)
        T = _targets(y, X.shape[0], self.structure[-1])
        return float(np.mean(self._classes(self._forward_checked(X)) == _labels_from_targets(T)))

    def error(self, X, y) -> float:
        """SSE cost (Eq 3.7) divided by the number of samples: ``mean_k 1/2 ||y_k - y_hat_k||^2``."""
        X = self._prepare_X(X)
        T = _targets(y, X.shape[0], self.structure[-1])
        return float(_mean_sse(self._forward_checked(X), T))

    def _evaluate(self, X: np.ndarray, T: np.ndarray, labels: np.ndarray) -> tuple[float, float]:
        out = self._forward_checked(X)
        return float(np.mean(self._classes(out) == labels)), float(_mean_sse(out, T))

    # ---------------------------------------------------------------- gradients (reference)
    def gradients(self, X, y) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Gradients of the summed cost ``J`` (Eq 3.7) by backpropagation (Eq 3.8-3.12).

        Removed synapses get a zero gradient. Used by the tests against finite differences; the
        training loop in :meth:`fit` uses the same equations on preallocated buffers.

        Returns
        -------
        dW : list of ndarray, shapes of ``weights``
        db : list of ndarray, shapes of ``biases``
        """
        X = self._prepare_X(X)
        T = _targets(y, X.shape[0], self.structure[-1])
        acts = [X]
        a = X
        for W, b in zip(self.weights, self.biases, strict=True):
            a = self._transfer.f(a @ W + b)
            acts.append(a)
        fprime = np.empty_like(acts[-1])
        self._transfer.grad_from_a(acts[-1], fprime)
        delta = (acts[-1] - T) * fprime
        dW: list[np.ndarray] = [None] * self.n_layers  # type: ignore[list-item]
        db: list[np.ndarray] = [None] * self.n_layers  # type: ignore[list-item]
        for layer in range(self.n_layers - 1, -1, -1):
            dW[layer] = (acts[layer].T @ delta) * self.masks[layer]
            db[layer] = delta.sum(axis=0)
            if layer > 0:
                fprime = np.empty_like(acts[layer])
                self._transfer.grad_from_a(acts[layer], fprime)
                delta = (delta @ self.weights[layer].T) * fprime
        return dW, db

    # ---------------------------------------------------------------- training
    def fit(
        self,
        X,
        y,
        epochs: int = 10,
        learning_rate: float = 0.03,
        batch_size: int = 10,
        X_val=None,
        y_val=None,
        stop_error: float | None = None,
        patience: int | None = None,
        seed: int | None = None,
        verbose: bool = False,
        monitor: bool = True,
    ) -> FeedForwardNetwork:
        """Train by mini-batch stochastic gradient descent on the SSE cost (section 3.2).

        Training continues from the current weights (so a pruned network can be retrained).
        Removed synapses stay exactly zero: their gradient is multiplied by a 0/1 mask.

        Parameters
        ----------
        X : array-like, shape (n_samples, n_in)
        y : array-like, shape (n_samples,) class indices, or (n_samples, n_out) one-hot targets
        epochs : int
            T2, the maximum number of epochs (section 3.2).
        learning_rate : float
            Step on the *summed* mini-batch gradient (Eq 3.8).
        batch_size : int
            Mini-batch size (thesis: 10, section 3.2.1). The last batch may be smaller.
        X_val, y_val : array-like, optional
            Validation data, recorded in ``history`` and used by ``patience``.
        stop_error : float, optional
            T1: stop after the first epoch whose training error (mean SSE per sample, see
            :meth:`error`) is below this threshold.
        patience : int, optional
            The stability threshold of section 3.4.2: stop once the validation accuracy (training
            accuracy when no validation data is given) has not improved for ``patience``
            consecutive epochs, then **restore the best weights seen**, counting the weights at
            the start of this call as a candidate (so retraining never makes the network worse on
            that criterion). ``history`` keeps every trained epoch.
        seed : int, optional
            Seed of the shuffling in this call. Default: each epoch's order is drawn from the
            network's ``seed`` and the epoch's number, so training in several calls gives the
            same weights as training in one.
        verbose : bool
            Print one line per epoch.
        monitor : bool
            Evaluate training (and validation) accuracy and error after every epoch. With
            ``False`` they are NaN in ``history`` (a little faster; T1 and patience need it).

        Returns
        -------
        self
        """
        X = self._prepare_X(X)
        n = X.shape[0]
        n_out = self.structure[-1]
        T = _targets(y, n, n_out)
        labels = _labels_from_targets(T)
        if int(epochs) != epochs or epochs < 0:
            raise ValueError(f"epochs must be a non-negative integer, got {epochs!r}")
        if int(batch_size) != batch_size or batch_size < 1:
            raise ValueError(f"batch_size must be a positive integer, got {batch_size!r}")
        if not np.isfinite(learning_rate) or learning_rate <= 0:
            raise ValueError(f"learning_rate must be a positive finite number, got {learning_rate}")
        if patience is not None and (int(patience) != patience or patience < 1):
            raise ValueError(f"patience must be a positive integer, got {patience!r}")
        if (X_val is None) != (y_val is None):
            raise ValueError("give both X_val and y_val, or neither")
        if not monitor and (stop_error is not None or patience is not None):
            raise ValueError("stop_error and patience need monitor=True")
        if n == 0:
            raise ValueError("X has no samples")
        epochs, batch_size = int(epochs), int(batch_size)
        if X_val is not None:
            X_val = self._prepare_X(X_val, "X_val")
            T_val = _targets(y_val, X_val.shape[0], n_out, "y_val")
            labels_val = _labels_from_targets(T_val)

        rng = np.random.default_rng(seed) if seed is not None else None
        trainer = _Trainer(self, batch_size, float(learning_rate))
        best = None
        if patience is not None:
            if X_val is not None:
                best_acc = self._evaluate(X_val, T_val, labels_val)[0]
            else:
                best_acc = self._evaluate(X, T, labels)[0]
            best = ([w.copy() for w in self.weights], [b.copy() for b in self.biases])
            since_best = 0

        for _ in range(epochs):
            if rng is None:  # one stream per epoch number: fit(1) + fit(2) == fit(3)
                order = np.random.default_rng([self.seed, len(self.history), 7919]).permutation(n)
            else:
                order = rng.permutation(n)
            t0 = time.perf_counter()
            trainer.epoch(X, T, order)
            seconds = time.perf_counter() - t0
            rec = {
                "epoch": len(self.history) + 1,
                "train_accuracy": np.nan,
                "train_error": np.nan,
                "val_accuracy": np.nan,
                "val_error": np.nan,
                "seconds": seconds,
            }
            if monitor:
                rec["train_accuracy"], rec["train_error"] = self._evaluate(X, T, labels)
                if X_val is not None:
                    rec["val_accuracy"], rec["val_error"] = self._evaluate(X_val, T_val, labels_val)
            self.history.append(rec)
            if verbose:
                print(
                    f"epoch {rec['epoch']:4d}  train acc {rec['train_accuracy']:.4f} "
                    f"err {rec['train_error']:.5f}  val acc {rec['val_accuracy']:.4f}  "
                    f"{seconds:.3f} s"
                )
            if not np.isfinite(rec["train_error"]) and monitor:
                raise FloatingPointError(
                    f"training diverged at epoch {rec['epoch']} (error {rec['train_error']}); "
                    "lower the learning rate"
                )
            if stop_error is not None and rec["train_error"] < stop_error:
                break
            if patience is not None:
                acc = rec["val_accuracy"] if X_val is not None else rec["train_accuracy"]
                if acc > best_acc:
                    best_acc, since_best = acc, 0
                    best = ([w.copy() for w in self.weights], [b.copy() for b in self.biases])
                else:
                    since_best += 1
                    if since_best >= patience:
                        break
        if best is not None:
            for w, wb in zip(self.weights, best[0], strict=True):
                w[...] = wb
            for b, bb in zip(self.biases, best[1], strict=True):
                b[...] = bb
        return self

    def history_frame(self):
        """``history`` as a pandas DataFrame (one row per epoch)."""
        import pandas as pd

        cols = ["epoch", "train_accuracy", "train_error", "val_accuracy", "val_error", "seconds"]
        return pd.DataFrame(self.history, columns=cols)

    # ---------------------------------------------------------------- synapse removal
    def remove_synapses(self, layer: int, mask) -> FeedForwardNetwork:
        """Remove synapses of one weight matrix: their weights become 0 and stay 0.

        Parameters
        ----------
        layer : int
            Index of the weight matrix, ``0 .. n_layers - 1``.
        mask : array-like of bool, shape ``weights[layer].shape``
            ``True`` = remove this synapse (already removed ones may be included).

        Returns
        -------
        self
        """
        if not (isinstance(layer, int | np.integer) and 0 <= layer < self.n_layers):
            raise ValueError(f"layer must be an int in 0..{self.n_layers - 1}, got {layer!r}")
        mask = np.asarray(mask)
        if mask.dtype != bool:
            raise ValueError(f"mask must be boolean (True = remove), got dtype {mask.dtype}")
        if mask.shape != self.weights[layer].shape:
            raise ValueError(
                f"mask shape {mask.shape} does not match weights[{layer}] shape "
                f"{self.weights[layer].shape}"
            )
        self.masks[layer] &= ~mask
        self.weights[layer][mask] = 0.0
        return self

    def _liveness(self) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """(variable, useful) flags per layer.

        ``variable[l][j]``: neuron j depends on the inputs through live synapses (inputs always
        do). ``useful[l][j]``: neuron j reaches an output neuron through live synapses (outputs
        always do). A neuron is alive when it is both; a hidden neuron that is not variable
        outputs a constant (its bias through f), which :meth:`compact` folds into the next
        biases.
        """
        L = self.n_layers
        variable = [np.ones(self.structure[0], dtype=bool)]
        for layer in range(L):
            variable.append(self.masks[layer][variable[layer]].any(axis=0))
        useful = [None] * (L + 1)
        useful[L] = np.ones(self.structure[-1], dtype=bool)
        for layer in range(L - 1, -1, -1):
            useful[layer] = self.masks[layer][:, useful[layer + 1]].any(axis=1)
        return variable, useful

    def _alive(self) -> list[np.ndarray]:
        variable, useful = self._liveness()
        return [v & u for v, u in zip(variable, useful, strict=True)]

    def live_structure(self) -> list[int]:
        """Number of live neurons per layer.

        A neuron is dead when no live path of synapses connects it to the inputs (hidden and
        output neurons: no live incoming synapse from a live neuron) or to the outputs (input and
        hidden neurons: no live outgoing synapse to a live neuron); deadness propagates.
        """
        return [int(a.sum()) for a in self._alive()]

    def dead_neurons(self) -> list[np.ndarray]:
        """Indices of the dead neurons in every layer (see :meth:`live_structure`)."""
        return [np.flatnonzero(~a) for a in self._alive()]

    def compact(self) -> FeedForwardNetwork:
        """A new, smaller network with dead neurons physically removed.

        Hidden neurons and inputs that are dead are dropped; all output neurons are kept (they
        are the classes). The constant output of a hidden neuron that has lost all its inputs is
        folded into the biases of the next layer, so the outputs are the same as this network's
        (up to floating-point rounding of the summation order) and predictions are identical.
        ``input_indices`` maps the kept inputs to the original inputs. ``initial_weights`` and
        ``history`` are carried over.
        """
        variable, useful = self._liveness()
        L = self.n_layers
        keep = [variable[layer] & useful[layer] for layer in range(L + 1)]
        keep[L] = np.ones(self.structure[-1], dtype=bool)
        # constants of the non-variable neurons, propagated forward
        const = [np.zeros(self.structure[0])]
        for layer in range(L):
            wm = self.weights[layer]
            c_in = np.where(variable[layer], 0.0, const[layer])
            const.append(self._transfer.f(c_in @ wm + self.biases[layer]))
        new = object.__new__(FeedForwardNetwork)
        new.transfer = self.transfer
        new._transfer = self._transfer
        new.init = self.init
        new.seed = self.seed
        new.structure = [int(k.sum()) for k in keep]
        if any(s == 0 for s in new.structure):
            # a layer lost every neuron: keep one constant-free placeholder is meaningless here
            raise ValueError(
                f"cannot compact: a layer has no live neuron (live structure {new.structure}); "
                "the network no longer depends on its inputs"
            )
        new.weights, new.biases, new.masks = [], [], []
        new.initial_weights, new.initial_biases = [], []
        for layer in range(L):
            rows, cols = keep[layer], keep[layer + 1]
            folded = np.where(~variable[layer], const[layer], 0.0) @ self.weights[layer]
            new.weights.append(self.weights[layer][np.ix_(rows, cols)].copy())
            new.biases.append((self.biases[layer] + folded)[cols].copy())
            new.masks.append(self.masks[layer][np.ix_(rows, cols)].copy())
            new.initial_weights.append(self.initial_weights[layer][np.ix_(rows, cols)].copy())
            new.initial_biases.append(self.initial_biases[layer][cols].copy())
        new.history = [dict(h) for h in self.history]
        new.input_indices = self.input_indices[keep[0]].copy()
        new.n_features_original = self.n_features_original
        return new

    # ---------------------------------------------------------------- copies, persistence
    def copy(self) -> FeedForwardNetwork:
        """A deep, independent copy."""
        new = object.__new__(FeedForwardNetwork)
        new.__dict__.update(self.__dict__)
        new.structure = list(self.structure)
        for name in ("weights", "biases", "masks", "initial_weights", "initial_biases"):
            setattr(new, name, [a.copy() for a in getattr(self, name)])
        new.history = [dict(h) for h in self.history]
        new.input_indices = self.input_indices.copy()
        return new

    def _meta(self) -> dict:
        return {
            "format": FORMAT_NAME,
            "version": FORMAT_VERSION,
            "structure": self.structure,
            "transfer": self.transfer,
            "seed": self.seed,
            "init": self.init,
            "n_features_original": int(self.n_features_original),
            "history": self.history,
        }

    def save(self, path: str | os.PathLike) -> Path:
        """Save as one ``.npz`` file (arrays plus a JSON header; no pickle), written atomically.

        Returns the path written (``.npz`` is appended when missing).
        """
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_name(path.name + ".npz")
        arrays = {"meta_json": np.frombuffer(json.dumps(self._meta()).encode(), dtype=np.uint8)}
        for name in ("weights", "biases", "masks", "initial_weights", "initial_biases"):
            for i, a in enumerate(getattr(self, name)):
                arrays[f"{name}_{i}"] = a
        arrays["input_indices"] = self.input_indices
        return atomic_write(path, lambda fh: np.savez(fh, **arrays))

    @classmethod
    def load(cls, path: str | os.PathLike) -> FeedForwardNetwork:
        """Load a network written by :meth:`save` (exact round trip).

        Raises
        ------
        ValueError
            When the file is not a kitt_nn network file or its contents are inconsistent.
        """
        path = Path(path)
        if not path.exists() and path.with_name(path.name + ".npz").exists():
            path = path.with_name(path.name + ".npz")
        try:
            with np.load(path, allow_pickle=False) as z:
                data = {k: z[k] for k in z.files}
        except (OSError, ValueError) as exc:
            raise ValueError(f"{path} is not a readable kitt_nn network file: {exc}") from exc
        if "meta_json" not in data:
            raise ValueError(f"{path} is not a kitt_nn network file (no meta_json entry)")
        try:
            meta = json.loads(data["meta_json"].tobytes().decode())
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise ValueError(f"{path}: corrupt kitt_nn header: {exc}") from exc
        if meta.get("format") != FORMAT_NAME or meta.get("version") != FORMAT_VERSION:
            raise ValueError(
                f"{path}: unsupported format {meta.get('format')!r} version {meta.get('version')!r}"
            )
        net = object.__new__(cls)
        net.structure = _check_structure(meta["structure"])
        net.transfer = meta["transfer"]
        net._transfer = _get_transfer(net.transfer)
        net.seed = int(meta["seed"])
        net.init = meta.get("init", "normal")
        net.n_features_original = int(meta["n_features_original"])
        net.history = list(meta["history"])
        L = len(net.structure) - 1
        try:
            for name in ("weights", "biases", "masks", "initial_weights", "initial_biases"):
                setattr(net, name, [data[f"{name}_{i}"] for i in range(L)])
            net.input_indices = data["input_indices"]
        except KeyError as exc:
            raise ValueError(f"{path}: missing array {exc}") from None
        for i in range(L):
            shape = (net.structure[i], net.structure[i + 1])
            for name in ("weights", "masks", "initial_weights"):
                if getattr(net, name)[i].shape != shape:
                    raise ValueError(f"{path}: {name}_{i} has shape {getattr(net, name)[i].shape}")
            for name in ("biases", "initial_biases"):
                if getattr(net, name)[i].shape != shape[1:]:
                    raise ValueError(f"{path}: {name}_{i} has shape {getattr(net, name)[i].shape}")
            if net.masks[i].dtype != bool:
                raise ValueError(f"{path}: masks_{i} is not boolean")
            if np.any(net.weights[i][~net.masks[i]] != 0):
                raise ValueError(f"{path}: removed synapses with non-zero weights in layer {i}")
        if net.input_indices.shape != (net.structure[0],):
            raise ValueError(f"{path}: input_indices has shape {net.input_indices.shape}")
        return net

    def summary(self) -> str:
        """A readable description: structure, live neurons and synapses per layer."""
        live = self.live_structure()
        per_layer = self.n_synapses_per_layer()
        lines = [
            f"kitt_nn FeedForwardNetwork, transfer={self.transfer}, seed={self.seed}",
            f"  structure      {self.structure}",
            f"  live structure {live}",
            f"  live synapses  {self.n_synapses} of {sum(w.size for w in self.weights)}",
        ]
        for i, (w, k) in enumerate(zip(self.weights, per_layer, strict=True)):
            lines.append(
                f"    layer {i}: {w.shape[0]:>5} -> {w.shape[1]:<5} {k:>8} / {w.size:<8} "
                f"({100.0 * k / w.size:5.1f} %)"
            )
        if self.structure[0] != self.n_features_original:
            lines.append(f"  inputs kept    {self.structure[0]} of {self.n_features_original}")
        if self.history:
            h = self.history[-1]
            lines.append(
                f"  trained epochs {len(self.history)}; last train acc {h['train_accuracy']:.4f}, "
                f"val acc {h['val_accuracy']:.4f}"
            )
        return "\n".join(lines)


def _mean_sse(out: np.ndarray, T: np.ndarray) -> float:
    d = out - T
    return 0.5 * float(np.einsum("ij,ij->", d, d)) / max(out.shape[0], 1)


class _Trainer:
    """One mini-batch SGD pass with preallocated float64 buffers (no per-batch allocation)."""

    def __init__(self, net: FeedForwardNetwork, batch_size: int, learning_rate: float):
        self.net = net
        self.batch_size = batch_size
        self.lr = learning_rate
        # float 0/1 masks only for layers that have removed synapses
        self.fmasks = [None if m.all() else m.astype(np.float64) for m in net.masks]
        self.gW = [np.empty_like(w) for w in net.weights]
        self.gb = [np.empty_like(b) for b in net.biases]
        self._buffers: dict[int, tuple] = {}

    def _buffers_for(self, m: int):
        if m not in self._buffers:
            sizes = self.net.structure
            acts = [np.empty((m, s)) for s in sizes]
            deltas = [np.empty((m, s)) for s in sizes[1:]]
            tmp = [np.empty((m, s)) for s in sizes[1:]]
            tb = np.empty((m, sizes[-1]))
            self._buffers[m] = (acts, deltas, tmp, tb)
        return self._buffers[m]

    def epoch(self, X: np.ndarray, T: np.ndarray, order: np.ndarray) -> None:
        n = X.shape[0]
        bs = self.batch_size
        for start in range(0, n, bs):
            self.step(X, T, order[start : start + bs])

    def step(self, X: np.ndarray, T: np.ndarray, idx: np.ndarray) -> None:
        net = self.net
        W, b = net.weights, net.biases
        tr = net._transfer
        f, fprime = tr.inplace, tr.grad_from_a
        L = len(W)
        acts, deltas, tmp, tb = self._buffers_for(idx.shape[0])
        np.take(X, idx, axis=0, out=acts[0])
        np.take(T, idx, axis=0, out=tb)
        for layer in range(L):
            z = acts[layer + 1]
            np.matmul(acts[layer], W[layer], out=z)
            z += b[layer]
            f(z)
        # output error, already multiplied by the learning rate (linear in delta)
        d = deltas[L - 1]
        np.subtract(acts[L], tb, out=d)
        fprime(acts[L], tmp[L - 1])
        d *= tmp[L - 1]
        d *= self.lr
        for layer in range(L - 1, -1, -1):
            d = deltas[layer]
            gW = self.gW[layer]
            np.matmul(acts[layer].T, d, out=gW)
            if layer > 0:
                dp = deltas[layer - 1]
                np.matmul(d, W[layer].T, out=dp)
                fprime(acts[layer], tmp[layer - 1])
                dp *= tmp[layer - 1]
            fm = self.fmasks[layer]
            if fm is not None:
                gW *= fm
            W[layer] -= gW
            np.sum(d, axis=0, out=self.gb[layer])
            b[layer] -= self.gb[layer]
