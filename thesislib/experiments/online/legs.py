"""A terrain classifier per leg and per stride (beyond the thesis; notebook 11).

One kitt_nn network is shared by the six legs: its input is a stride's features
(:func:`thesislib.features.strides.stride_features`, standardised with the training split's
statistics) and the leg as a one-hot code; its output, normalised to sum 1, is that leg's
likelihood of the terrain under its foot during that stride. A few networks trained from
different seeds form an ensemble (their outputs averaged).

- :func:`stride_data`: the strides of realistic runs as a :class:`StrideData` table;
- :func:`train_members`: trains the ensemble's networks (the one place that trains them, so that
  another trainer can replace it);
- :func:`fit_legs`: a :class:`LegClassifier` on a run split's training strides, early-stopped on
  its validation strides;
- :meth:`LegClassifier.stride_outputs`: every stride of a walk with its likelihoods (the
  :class:`~.sensor.TerrainSensor` fuses them, tick by tick or for a whole walk);
- :func:`window_accuracy`: accuracy on the runs' windows, fusing the strides inside each window.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...checks import check_count, check_number, check_type
from ...features.strides import (
    N_LEGS,
    N_STRIDE_FEATURES,
    check_leg,
    walk_strides,
)
from ...nn import FeedForwardNetwork
from ...terrains import TERRAIN_NAMES
from .data import FIRST_TICK, RealisticRuns, check_walk_values, window_starts

__all__ = [
    "StrideData",
    "stride_data",
    "LegClassifier",
    "ensemble_outputs",
    "train_members",
    "fit_legs",
    "window_accuracy",
    "LIKELIHOOD_FLOOR",
]

#: A likelihood below this share counts as it (one overconfident stride must not veto a
#: terrain for good).
LIKELIHOOD_FLOOR = 1e-3


@dataclass(frozen=True)
class StrideData:
    """The strides of a set of runs.

    Attributes
    ----------
    X : ndarray, shape (k, N_STRIDE_FEATURES)
    leg : ndarray, shape (k,), int
    y : ndarray, shape (k,), int
        Terrain index.
    run : ndarray, shape (k,), int
        Index of the run each stride comes from.
    bounds : ndarray, shape (k, 2), int
        ``[start, end)`` ticks of each stride in its run.
    """

    X: np.ndarray
    leg: np.ndarray
    y: np.ndarray
    run: np.ndarray
    bounds: np.ndarray

    def __len__(self) -> int:
        return len(self.y)

    def subset(self, mask) -> StrideData:
        return StrideData(self.X[mask], self.leg[mask], self.y[mask], self.run[mask],
                          self.bounds[mask])  # fmt: skip

    def of_runs(self, run_index) -> StrideData:
        """The strides of the runs ``run_index``."""
        return self.subset(np.isin(self.run, np.asarray(run_index, dtype=int)))


def stride_data(runs: RealisticRuns, first_tick: int = FIRST_TICK) -> StrideData:
    """Every complete stride of every leg of ``runs`` that starts at or after ``first_tick`` (the
    start-up transient is left out, as in the windows of :func:`~.data.window_data`)."""
    check_type(runs, "runs", RealisticRuns)
    parts = [walk_strides(runs.values[i], runs.phase[i], first_tick) for i in range(len(runs))]
    n = [len(p[1]) for p in parts]
    return StrideData(
        X=np.concatenate([p[0] for p in parts]),
        leg=np.concatenate([p[1] for p in parts]),
        y=np.repeat(runs.y, n).astype(int),
        run=np.repeat(np.arange(len(runs)), n),
        bounds=np.concatenate([p[2] for p in parts]),
    )


def _one_hot(leg: np.ndarray) -> np.ndarray:
    return (leg[:, None] == np.arange(N_LEGS)).astype(float)


@dataclass
class LegClassifier:
    """Terrain likelihoods per leg and stride from an ensemble of kitt_nn networks.

    Attributes
    ----------
    networks : tuple of FeedForwardNetwork
        Each takes ``N_STRIDE_FEATURES + 6`` inputs (the standardised features, then the leg
        one-hot) and has one output per terrain.
    mean, scale : ndarray, shape (N_STRIDE_FEATURES,)
        Standardisation of the stride features (training split).
    terrain_names : tuple of str
    info : dict
    """

    networks: tuple
    mean: np.ndarray
    scale: np.ndarray
    terrain_names: tuple = TERRAIN_NAMES
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        if isinstance(self.networks, FeedForwardNetwork):
            self.networks = (self.networks,)
        self.networks = tuple(self.networks)
        if not self.networks:
            raise ValueError("networks must hold at least one FeedForwardNetwork")
        n_in = N_STRIDE_FEATURES + N_LEGS
        for i, net in enumerate(self.networks):
            check_type(net, f"networks[{i}]", FeedForwardNetwork)
            if net.n_features_original != n_in or net.structure[-1] != len(self.terrain_names):
                raise ValueError(
                    f"networks[{i}] must take {n_in} inputs ({N_STRIDE_FEATURES} stride "
                    f"features + {N_LEGS} leg one-hot) and give {len(self.terrain_names)} "
                    f"outputs, got {net.structure}"
                )
        for k in ("mean", "scale"):
            a = np.asarray(getattr(self, k), dtype=float)
            if a.shape != (N_STRIDE_FEATURES,) or not np.isfinite(a).all():
                raise ValueError(f"{k} must hold {N_STRIDE_FEATURES} finite values, got {a.shape}")
            setattr(self, k, a)
        if (self.scale <= 0).any():
            raise ValueError("scale must be positive (a standard deviation per feature)")
        self.terrain_names = tuple(self.terrain_names)

    @property
    def n_synapses(self) -> int:
        return int(sum(net.n_synapses for net in self.networks))

    def inputs(self, X, leg) -> np.ndarray:
        """The networks' inputs (k, N_STRIDE_FEATURES + 6) of stride features (k, F) and legs."""
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != N_STRIDE_FEATURES:
            raise ValueError(f"stride features must be (k, {N_STRIDE_FEATURES}), got {X.shape}")
        leg = check_leg(leg)
        if leg.shape != X.shape[:1]:
            raise ValueError(f"leg must be (k,) = ({len(X)},), got {leg.shape}")
        return np.concatenate([(X - self.mean) / self.scale, _one_hot(leg)], axis=1)

    def predict_proba_strides(self, X, leg) -> np.ndarray:
        """Likelihoods (k, n_terrains), rows summing to 1: the members' normalised outputs,
        averaged."""
        A = self.inputs(X, leg)
        out = np.zeros((len(A), len(self.terrain_names)))
        for net in self.networks:
            out += _normalised(net.forward(A))
        return out / len(self.networks)

    def stride_outputs(self, values, phase):
        """Every complete stride of one walk: ``(likelihoods (k, n), leg (k,), bounds (k, 2))``
        (:func:`~thesislib.features.strides.walk_strides`, ordered by the tick they end)."""
        values = check_walk_values(values)
        F, leg, bounds = walk_strides(values, phase)
        if not len(leg):
            return np.zeros((0, len(self.terrain_names))), leg, bounds
        return self.predict_proba_strides(F, leg), leg, bounds


def _normalised(out: np.ndarray) -> np.ndarray:
    p = np.maximum(out, 0.0)
    s = p.sum(axis=1, keepdims=True)
    if not (s > 0).all():
        s[s <= 0] = 1.0
    p /= s
    return p


def ensemble_outputs(a0: np.ndarray, layers: list, transfer) -> np.ndarray:
    """The mean of the members' normalised outputs (k, n_out) for inputs ``a0`` (k, n_in):
    ``layers`` holds each member's ``[(W, b), ...]``, ``transfer`` the in-place transfer
    function. A robot's tick and the batch path both use it (the same bytes)."""
    p = 0.0
    for member in layers:
        a = a0
        for W, b in member:
            a = a @ W
            a += b
            transfer(a)
        p = p + _normalised(a)
    return p / len(layers)


def train_members(
    X: np.ndarray,
    y: np.ndarray,
    X_val: np.ndarray,
    y_val: np.ndarray,
    hidden: tuple[int, ...],
    seeds,
    epochs: int,
    patience: int,
    learning_rate: float = 0.1,
    batch_size: int = 10,
) -> list[FeedForwardNetwork]:
    """Train one kitt_nn network per seed on the (standardised) inputs: sigmoid, scaled
    initialisation, mini-batch SGD, early stopping on the validation set after ``patience``
    epochs without a better validation accuracy (best weights kept).

    Returns the trained networks in the order of ``seeds``. This is the one function that
    trains the ensemble's members.
    """
    structure = [X.shape[1], *hidden, len(TERRAIN_NAMES)]
    nets = []
    for s in seeds:
        net = FeedForwardNetwork(structure, seed=int(s))
        net.fit(X, y, epochs=epochs, learning_rate=learning_rate, batch_size=batch_size,
                X_val=X_val, y_val=y_val, patience=patience, seed=int(s) + 1)  # fmt: skip
        nets.append(net)
    return nets


def fit_legs(
    runs: RealisticRuns,
    split: tuple,
    *,
    hidden: tuple[int, ...] = (64,),
    members: int = 3,
    epochs: int = 60,
    patience: int = 8,
    learning_rate: float = 0.1,
    seed: int = 0,
    strides: StrideData | None = None,
) -> tuple[LegClassifier, dict]:
    """A :class:`LegClassifier` trained on the strides of ``split``'s training runs
    (``split`` = (train, validation, test) run indices, :func:`~.data.run_split`).

    Returns the classifier and ``{"val_accuracy", "test_accuracy", "epochs"}`` (per stride,
    the ensemble's argmax).
    """
    check_type(runs, "runs", RealisticRuns)
    members = check_count(members, "members", hint="networks in the ensemble")
    check_number(learning_rate, "learning_rate", above=0.0)
    if isinstance(hidden, int) or not hasattr(hidden, "__iter__"):
        raise ValueError(f"hidden must be a tuple of layer sizes, e.g. (64,), got {hidden!r}")
    hidden = tuple(check_count(h, "hidden layer size") for h in hidden)
    sd = stride_data(runs) if strides is None else strides
    tr, va, te = (sd.of_runs(i) for i in split)
    mean = tr.X.mean(axis=0)
    scale = tr.X.std(axis=0)
    scale[scale <= 1e-12] = 1.0
    proto = LegClassifier((FeedForwardNetwork([N_STRIDE_FEATURES + N_LEGS, 14]),), mean, scale)
    A = [proto.inputs(d.X, d.leg) for d in (tr, va, te)]
    nets = train_members(A[0], tr.y, A[1], va.y, hidden, [seed + 101 * k for k in range(members)],
                         epochs, patience, learning_rate)  # fmt: skip
    clf = LegClassifier(tuple(nets), mean, scale)
    info = {
        "val_accuracy": float((clf.predict_proba_strides(va.X, va.leg).argmax(1) == va.y).mean()),
        "test_accuracy": float((clf.predict_proba_strides(te.X, te.leg).argmax(1) == te.y).mean()),
        "epochs": [len(n.history) for n in nets],
        "strides": [len(tr), len(va), len(te)],
    }
    clf.info = dict(info)
    return clf, info


def window_accuracy(
    likelihoods: np.ndarray,
    strides: StrideData,
    runs_y: np.ndarray,
    run_index,
    window: int = 40,
    n_ticks: int = 100,
    evidence: float = 1.0,
) -> float:
    """Accuracy on the windows of ``window`` ticks of the runs ``run_index`` (the windows of
    :func:`~.data.window_starts`): each window's terrain is the argmax of the summed log
    likelihoods (floored at :data:`LIKELIHOOD_FLOOR`, times ``evidence``) of the strides that
    lie wholly inside it. ``likelihoods`` (k, n) are those of ``strides``' rows."""
    window = check_count(window, "window", hint="ticks per window")
    L = np.log(np.maximum(np.asarray(likelihoods, dtype=float), LIKELIHOOD_FLOOR)) * evidence
    run_index = np.asarray(run_index, dtype=int)
    right, total = 0, 0
    for s in window_starts(window, n_ticks):
        inside = (strides.bounds[:, 0] >= s) & (strides.bounds[:, 1] <= s + window)
        for r in run_index:
            m = inside & (strides.run == r)
            if not m.any():
                continue
            right += int(L[m].sum(axis=0).argmax() == runs_y[r])
            total += 1
    return right / max(total, 1)
