"""Online terrain classification while walking (beyond the thesis; section 4.2's goal).

- :class:`OnlineClassifier`: kitt_nn on phase-folded window features
  (:mod:`thesislib.features.online`), standardised with the training split's statistics; it
  predicts the terrain of every window of a walk at once (:meth:`OnlineClassifier.predict_walk`)
  or tick by tick (:meth:`OnlineClassifier.stepper`, what a robot runs at 10 Hz).
- :func:`fit_online` trains one on realistic runs (:func:`~.data.realistic_runs`);
  :func:`prune_online` prunes its network (section 3.4's algorithm, cached) and compacts it.

Evaluating it on walks across terrain patches is :mod:`.evaluation`; the notebook's studies
(classifiers compared, channels, window length, the thesis's classifier under the realistic
protocol) are :mod:`.studies`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ...checks import check_count, check_number, check_type
from ...config import data_dir
from ...features.online import N_PHASE_BINS, OnlineFeatures, check_phase, sliding_features
from ...nn import TRANSFERS, FeedForwardNetwork
from ...pruning.protocols import PruningProtocol
from ...pruning.results import cached_prune
from ...sim.walk import CourseRun
from ...terrains import TERRAIN_NAMES
from .data import (
    OnlineBudget,
    RealisticRuns,
    channel_names,
    channels,
    check_walk_values,
    run_split,
    window_data,
)

__all__ = [
    "OnlineClassifier",
    "OnlineStepper",
    "ONLINE_PROTOCOL",
    "PRUNE_TOLERANCE",
    "fit_online",
    "prune_online",
]


#: Pruning of the online network: the terrain protocol's learning parameters and levels.
ONLINE_PROTOCOL = PruningProtocol(
    name="online",
    structure=(240, 20, 14),  # 24 sensors x (8 phase bins + mean + std), 14 terrains
    required_accuracy=1.0,  # requested; the requirement is min(1, dense) - PRUNE_TOLERANCE
    levels=(50, 35, 20, 10, 5, 0),
    learning_rate=0.1,
    thesis_learning_rate=0.1,
    batch_size=10,
    train_epochs=100,
    retrain_until="required",
    stability="accuracy",  # as TERRAIN_PROTOCOL: the measured results used this rule
    init="scaled",
)
#: The pruned network keeps the dense network's validation accuracy minus this.
PRUNE_TOLERANCE = 0.02


@dataclass
class OnlineClassifier:
    """A terrain classifier over phase-folded windows.

    Attributes
    ----------
    network : FeedForwardNetwork
        Input width = the features (or, compacted, the kept ones: ``network.input_indices``).
    mean, scale : ndarray, shape (n_features,)
        Standardisation of the full feature vector (fitted on the training split).
    window : int
        Ticks per window.
    channel_set : str
        A key of :data:`~.data.CHANNEL_SETS`.
    n_bins : int
    terrain_names : tuple of str
        Class ``i`` of the network is ``terrain_names[i]``.
    ensemble : tuple of FeedForwardNetwork
        Further networks of the same shape (trained from other seeds); the outputs are the
        average of every network's normalised outputs (default none: ``network`` alone).
    """

    network: FeedForwardNetwork
    mean: np.ndarray
    scale: np.ndarray
    window: int = 40
    channel_set: str = "thesis"
    n_bins: int = N_PHASE_BINS
    terrain_names: tuple = TERRAIN_NAMES
    info: dict = field(default_factory=dict)
    ensemble: tuple = ()

    def __post_init__(self):
        check_type(self.network, "network", FeedForwardNetwork)
        self.window = check_count(self.window, "window", hint="ticks per window")
        self.n_bins = check_count(self.n_bins, "n_bins", hint="phase bins per CPG period")
        n_ch = len(channel_names(self.channel_set))  # an unknown channel set raises
        n_f = n_ch * (self.n_bins + 2)
        for k in ("mean", "scale"):
            try:
                a = np.asarray(getattr(self, k), dtype=float)
            except (TypeError, ValueError):
                a = np.array([np.nan])
            if a.shape != (n_f,) or not np.isfinite(a).all():
                raise ValueError(
                    f"{k} must hold {n_f} finite values ({n_ch} channels of "
                    f"{self.channel_set!r} x (n_bins + 2)), got shape {a.shape}"
                )
            setattr(self, k, a)
        if (self.scale <= 0).any():
            raise ValueError("scale must be positive (a standard deviation per feature)")
        net = self.network
        if net.n_features_original != n_f or net.input_indices.max(initial=-1) >= n_f:
            raise ValueError(
                f"network takes {net.n_features_original} features, the classifier's channels "
                f"give {n_f} ({n_ch} channels of {self.channel_set!r} x (n_bins + 2))"
            )
        self.terrain_names = tuple(self.terrain_names)
        self.ensemble = tuple(self.ensemble)
        for i, other in enumerate(self.ensemble):
            check_type(other, f"ensemble[{i}]", FeedForwardNetwork)
            if (other.n_features_original != n_f or other.structure[-1] != net.structure[-1]
                    or not np.array_equal(other.input_indices, net.input_indices)):  # fmt: skip
                raise ValueError(
                    f"ensemble[{i}] must take the network's inputs and give its outputs, got "
                    f"{other.structure} for {net.structure}"
                )
        if net.structure[-1] != len(self.terrain_names):
            raise ValueError(
                f"network has {net.structure[-1]} outputs for {len(self.terrain_names)} "
                "terrain_names"
            )

    def _standardise(self, X: np.ndarray) -> np.ndarray:
        idx = self.network.input_indices
        return (X[:, idx] - self.mean[idx]) / self.scale[idx]

    def predict_proba_features(self, X) -> np.ndarray:
        """Outputs (n, n_classes), each row normalised to sum 1, of feature rows (n, n_features)."""
        try:
            X = np.asarray(X, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"features must be numbers (n, {len(self.mean)})") from None
        if X.ndim != 2 or X.shape[1] != len(self.mean):
            raise ValueError(f"features must be (n, {len(self.mean)}), got {X.shape}")
        A = self._standardise(X)
        out = _normalised(self.network.forward(A))
        if not self.ensemble:
            return out
        for other in self.ensemble:
            out += _normalised(other.forward(A))
        return out / (1 + len(self.ensemble))

    def predict_features(self, X) -> np.ndarray:
        """Class index of feature rows."""
        return self.predict_proba_features(X).argmax(axis=1)

    def predict_walk(self, values, extras, phase) -> np.ndarray:
        """Outputs (n_ticks, n_classes) for the window ending at every tick of one walk
        (``values`` (n_ticks, 24), ``extras`` dict of (n_ticks, k), ``phase`` (n_ticks,));
        NaN rows before the first full window."""
        values = check_walk_values(values)
        phase = check_phase(phase)
        if phase.shape != values.shape[:1]:
            raise ValueError(
                f"phase must hold one phase per tick, shape ({len(values)},), got {phase.shape}"
            )
        ch = channels(values, extras, self.channel_set)
        F = sliding_features(ch, phase, self.window, self.n_bins)
        out = np.full((len(F), len(self.terrain_names)), np.nan)
        ok = np.isfinite(F).all(axis=1)
        if ok.any():
            out[ok] = self.predict_proba_features(F[ok])
        return out

    def predict_run(self, run: CourseRun) -> np.ndarray:
        """:meth:`predict_walk` of a course run."""
        check_type(run, "run", CourseRun, "a CourseRun (thesislib.sim.simulate_course)")
        return self.predict_walk(run.values, run.extras, run.phase)

    def stepper(self) -> OnlineStepper:
        """A tick-by-tick predictor (its own running window)."""
        return OnlineStepper(self)

    @property
    def n_synapses(self) -> int:
        return int(self.network.n_synapses + sum(n.n_synapses for n in self.ensemble))


def _normalised(out: np.ndarray) -> np.ndarray:
    p = np.clip(out, 0.0, None)
    s = p.sum(axis=1, keepdims=True)
    s[s <= 0] = 1.0
    return p / s


class OnlineStepper:
    """Tick-by-tick prediction: :meth:`step` adds one tick, returns the outputs (or None)."""

    def __init__(self, clf: OnlineClassifier):
        self.clf = check_type(clf, "clf", OnlineClassifier)
        n_ch = len(clf.mean) // (clf.n_bins + 2)
        self.features = OnlineFeatures(n_ch, clf.window, clf.n_bins)
        net = clf.network
        idx = net.input_indices
        self._idx = idx
        self._mean = clf.mean[idx]
        self._inv = 1.0 / clf.scale[idx]
        self._nets = [list(zip(n.weights, n.biases, strict=True)) for n in (net, *clf.ensemble)]
        self._layers = self._nets[0]
        self._f = TRANSFERS[net.transfer].inplace
        self._shape = (len(clf.mean),)

    def step(self, channels_row, phase: float) -> np.ndarray | None:
        """One tick: ``channels_row`` (n_channels,) of the classifier's channel set, CPG
        ``phase`` in radians ([-pi, pi]); a bad tick raises ``ValueError`` and changes nothing."""
        f = self.features.update(channels_row, phase)
        if f is None:
            return None
        return self.forward(f)

    def forward(self, features: np.ndarray) -> np.ndarray:
        """Network outputs (n_classes,) for one full feature vector (n_features,) (its shape is
        checked; its values are not)."""
        if type(features) is not np.ndarray or features.shape != self._shape:
            features = np.asarray(features, dtype=float)
            if features.shape != self._shape:
                raise ValueError(
                    f"features must be one vector of {self._shape[0]} values, got shape "
                    f"{features.shape}"
                )
        a0 = (features[self._idx] - self._mean) * self._inv
        if len(self._nets) == 1:
            a = a0
            for W, b in self._layers:
                a = a @ W
                a += b
                self._f(a)
            return a
        out = 0.0
        for layers in self._nets:  # an ensemble: the mean of the normalised outputs
            a = a0
            for W, b in layers:
                a = a @ W
                a += b
                self._f(a)
            a = np.clip(a, 0.0, None)
            s = a.sum()
            out = out + (a / s if s > 0 else a)
        return out / len(self._nets)


def fit_online(
    runs: RealisticRuns,
    budget: OnlineBudget,
    window: int = 40,
    channel_set: str = "thesis",
    hidden: tuple[int, ...] = (20,),
    observation: int = 0,
    learning_rate: float = 0.1,
    *,
    members: int = 1,
    epochs: int | None = None,
) -> tuple[OnlineClassifier, dict]:
    """Train kitt_nn on the windows of ``runs``' training split of ``observation``.

    ``members`` > 1 trains an ensemble (the first network as with one member, the others from
    seeds ``observation + 1000 k``; :func:`~.legs.train_members`); ``epochs`` (default the
    budget's) is the most epochs of early stopping on the validation windows.

    Returns the classifier and ``{"val_accuracy", "test_accuracy", "data": (Xtr, ytr, Xva, yva,
    Xte, yte)}`` (the data standardised as the network sees it).
    """
    members = check_count(members, "members", hint="networks in the ensemble")
    epochs = budget.epochs if epochs is None else check_count(epochs, "epochs")
    check_type(runs, "runs", RealisticRuns)
    window = check_count(window, "window", hint="ticks per window")
    observation = check_count(observation, "observation", minimum=0)
    learning_rate = check_number(learning_rate, "learning_rate", above=0.0)
    if isinstance(hidden, int) or not hasattr(hidden, "__iter__"):
        raise ValueError(f"hidden must be a tuple of layer sizes, e.g. (20,), got {hidden!r}")
    hidden = tuple(check_count(h, "hidden layer size") for h in hidden)
    tr, va, te = run_split(runs, observation)
    Xtr, ytr, _ = window_data(runs, window, "phase", channel_set, tr)
    Xva, yva, _ = window_data(runs, window, "phase", channel_set, va)
    Xte, yte, _ = window_data(runs, window, "phase", channel_set, te)
    mean = Xtr.mean(axis=0)
    scale = Xtr.std(axis=0)
    scale[scale <= 1e-12] = 1.0
    from .legs import train_members

    S = [(X - mean) / scale for X in (Xtr, Xva, Xte)]
    seeds = [observation + 1000 * k for k in range(members)]
    nets = train_members(S[0], ytr, S[1], yva, hidden, seeds, epochs, budget.patience,
                         learning_rate)  # fmt: skip
    net = nets[0]
    clf = OnlineClassifier(net, mean, scale, window, channel_set, ensemble=tuple(nets[1:]))
    info = {
        "val_accuracy": float((clf.predict_proba_features(Xva).argmax(1) == yva).mean()),
        "test_accuracy": float((clf.predict_proba_features(Xte).argmax(1) == yte).mean()),
        "epochs": len(net.history) if members == 1 else [len(n.history) for n in nets],
        "data": (S[0], ytr, S[1], yva, S[2], yte),
    }
    clf.info = {k: v for k, v in info.items() if k != "data"}
    return clf, info


def prune_online(clf: OnlineClassifier, data: tuple, seed: int = 0, key: dict | None = None):
    """Prune ``clf``'s network on its (standardised) ``data`` from :func:`fit_online`, cached.

    The requirement is the dense validation accuracy minus :data:`PRUNE_TOLERANCE`. Returns the
    compacted :class:`OnlineClassifier` and the :class:`~thesislib.pruning.PruningResult`.
    """
    check_type(clf, "clf", OnlineClassifier)
    if not isinstance(data, tuple | list) or len(data) != 6:
        raise ValueError(
            "data must be fit_online's info['data']: (Xtr, ytr, Xva, yva, Xte, yte), got "
            f"{type(data).__name__}" + (f" of {len(data)}" if hasattr(data, "__len__") else "")
        )
    Xtr, ytr, Xva, yva, Xte, yte = data
    dense = float(clf.network.accuracy(Xva, yva))
    req = min(ONLINE_PROTOCOL.required_accuracy, dense) - PRUNE_TOLERANCE
    proto = replace(ONLINE_PROTOCOL, structure=tuple(clf.network.structure))
    result = cached_prune(
        data_dir() / "online" / "pruning",
        {"name": "online", "seed": seed, **(key or {})},
        clf.network, Xtr, ytr, Xva, yva, X_test=Xte, y_test=yte, seed=seed, progress=False,
        **proto.prune_kwargs(required_accuracy=req),
    )  # fmt: skip
    net = result.network.compact()
    pruned = OnlineClassifier(
        net, clf.mean, clf.scale, clf.window, clf.channel_set, clf.n_bins, clf.terrain_names
    )
    pruned.info = {
        "required_accuracy": req,
        "val_accuracy": float(result.validation_accuracy),
        "test_accuracy": float(result.test_accuracy),
        "synapses": int(net.n_synapses),
        "dense_synapses": int(clf.network.n_synapses),
        "live_structure": list(result.network.live_structure()),
    }
    return pruned, result
