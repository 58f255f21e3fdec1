"""Online terrain classification while walking (beyond the thesis; section 4.2's goal).

- :class:`OnlineClassifier`: kitt_nn on phase-folded window features
  (:mod:`thesislib.features.online`), standardised with the training split's statistics; it
  predicts the terrain of every window of a walk at once (:meth:`OnlineClassifier.predict_walk`)
  or tick by tick (:meth:`OnlineClassifier.stepper`, what a robot runs at 10 Hz).
- :func:`fit_online` trains one on realistic runs (:func:`~.online_data.realistic_runs`);
  :func:`prune_online` prunes its network (section 3.4's algorithm, cached) and compacts it.
- :func:`detection_times`: time to detect a new terrain after each boundary of a walk;
  :func:`evaluate_courses`: per-tick accuracy and detection times over seeded courses
  (:func:`thesislib.sim.course.strip_course`).
- :func:`tick_time`: per-tick inference time of a classifier (network alone, and with the
  feature update).
- :func:`compare_classifiers`: kitt_nn beside scikit-learn's classifiers on identical splits.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd

from ..config import data_dir
from ..features.online import N_PHASE_BINS, OnlineFeatures, sliding_features
from ..nn import TRANSFERS, FeedForwardNetwork
from ..pruning.protocols import PruningProtocol
from ..pruning.results import cached_prune
from ..sim import REALISTIC_OPTIONS, RunOptions
from ..sim.course import CourseRun, simulate_course, strip_course
from ..terrains import TERRAIN_NAMES
from .classifiers import make_classifier, preprocess
from .online_data import (
    CHANNEL_SETS,
    OnlineBudget,
    RealisticRuns,
    channels,
    run_split,
    window_data,
)

__all__ = [
    "OnlineClassifier",
    "ONLINE_PROTOCOL",
    "PRUNE_TOLERANCE",
    "DETECTION_HOLD",
    "COURSE_SEED",
    "fit_online",
    "prune_online",
    "detection_times",
    "CourseEvaluation",
    "evaluate_courses",
    "course_layouts",
    "simulate_courses",
    "tick_time",
    "compare_classifiers",
    "thesis_transfer",
    "cached_study",
]

_VERSION = 1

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
    init="scaled",
)
#: The pruned network keeps the dense network's validation accuracy minus this.
PRUNE_TOLERANCE = 0.02
#: A terrain counts as detected once the prediction has named it for this many ticks in a row
#: (1 s at 10 Hz), or until the walk or the patch ends.
DETECTION_HOLD = 10
#: Base seed of the evaluation courses (never used for training runs).
COURSE_SEED = 50_000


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
        A key of :data:`~.online_data.CHANNEL_SETS`.
    n_bins : int
    terrain_names : tuple of str
        Class ``i`` of the network is ``terrain_names[i]``.
    """

    network: FeedForwardNetwork
    mean: np.ndarray
    scale: np.ndarray
    window: int = 40
    channel_set: str = "thesis"
    n_bins: int = N_PHASE_BINS
    terrain_names: tuple = TERRAIN_NAMES
    info: dict = field(default_factory=dict)

    def _standardise(self, X: np.ndarray) -> np.ndarray:
        idx = self.network.input_indices
        return (X[:, idx] - self.mean[idx]) / self.scale[idx]

    def predict_proba_features(self, X) -> np.ndarray:
        """Outputs (n, n_classes), each row normalised to sum 1, of feature rows (n, n_features)."""
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != len(self.mean):
            raise ValueError(f"features must be (n, {len(self.mean)}), got {X.shape}")
        out = self.network.forward(self._standardise(X))
        return _normalised(out)

    def predict_features(self, X) -> np.ndarray:
        """Class index of feature rows."""
        return self.predict_proba_features(X).argmax(axis=1)

    def predict_walk(self, values, extras, phase) -> np.ndarray:
        """Outputs (n_ticks, n_classes) for the window ending at every tick of one walk
        (``values`` (n_ticks, 24), ``extras`` dict of (n_ticks, k), ``phase`` (n_ticks,));
        NaN rows before the first full window."""
        ch = channels(values, extras, self.channel_set)
        F = sliding_features(ch, phase, self.window, self.n_bins)
        out = np.full((len(F), len(self.terrain_names)), np.nan)
        ok = np.isfinite(F).all(axis=1)
        if ok.any():
            out[ok] = self.predict_proba_features(F[ok])
        return out

    def predict_run(self, run: CourseRun) -> np.ndarray:
        """:meth:`predict_walk` of a course run."""
        return self.predict_walk(run.values, run.extras, run.phase)

    def stepper(self) -> OnlineStepper:
        """A tick-by-tick predictor (its own running window)."""
        return OnlineStepper(self)

    @property
    def n_synapses(self) -> int:
        return int(self.network.n_synapses)


def _normalised(out: np.ndarray) -> np.ndarray:
    p = np.clip(out, 0.0, None)
    s = p.sum(axis=1, keepdims=True)
    s[s <= 0] = 1.0
    return p / s


class OnlineStepper:
    """Tick-by-tick prediction: :meth:`step` adds one tick, returns the outputs (or None)."""

    def __init__(self, clf: OnlineClassifier):
        self.clf = clf
        n_ch = len(clf.mean) // (clf.n_bins + 2)
        self.features = OnlineFeatures(n_ch, clf.window, clf.n_bins)
        net = clf.network
        idx = net.input_indices
        self._idx = idx
        self._mean = clf.mean[idx]
        self._inv = 1.0 / clf.scale[idx]
        self._layers = list(zip(net.weights, net.biases, strict=True))
        self._f = TRANSFERS[net.transfer].inplace

    def step(self, channels_row, phase: float) -> np.ndarray | None:
        """One tick: ``channels_row`` (n_channels,) of the classifier's channel set."""
        f = self.features.update(channels_row, phase)
        if f is None:
            return None
        return self.forward(f)

    def forward(self, features: np.ndarray) -> np.ndarray:
        """Network outputs (n_classes,) for one full feature vector (no validation)."""
        a = (features[self._idx] - self._mean) * self._inv
        for W, b in self._layers:
            a = a @ W
            a += b
            self._f(a)
        return a


def fit_online(
    runs: RealisticRuns,
    budget: OnlineBudget,
    window: int = 40,
    channel_set: str = "thesis",
    hidden: tuple[int, ...] = (20,),
    observation: int = 0,
    learning_rate: float = 0.1,
) -> tuple[OnlineClassifier, dict]:
    """Train kitt_nn on the windows of ``runs``' training split of ``observation``.

    Returns the classifier and ``{"val_accuracy", "test_accuracy", "data": (Xtr, ytr, Xva, yva,
    Xte, yte)}`` (the data standardised as the network sees it).
    """
    tr, va, te = run_split(runs, observation)
    Xtr, ytr, _ = window_data(runs, window, "phase", channel_set, tr)
    Xva, yva, _ = window_data(runs, window, "phase", channel_set, va)
    Xte, yte, _ = window_data(runs, window, "phase", channel_set, te)
    mean = Xtr.mean(axis=0)
    scale = Xtr.std(axis=0)
    scale[scale <= 1e-12] = 1.0
    net = FeedForwardNetwork([Xtr.shape[1], *hidden, len(TERRAIN_NAMES)], seed=observation)
    S = [(X - mean) / scale for X in (Xtr, Xva, Xte)]
    net.fit(
        S[0], ytr, epochs=budget.epochs, learning_rate=learning_rate, batch_size=10,
        X_val=S[1], y_val=yva, patience=budget.patience, seed=observation + 1,
    )  # fmt: skip
    clf = OnlineClassifier(net, mean, scale, window, channel_set)
    info = {
        "val_accuracy": float(net.accuracy(S[1], yva)),
        "test_accuracy": float(net.accuracy(S[2], yte)),
        "epochs": len(net.history),
        "data": (S[0], ytr, S[1], yva, S[2], yte),
    }
    clf.info = {k: v for k, v in info.items() if k != "data"}
    return clf, info


def prune_online(clf: OnlineClassifier, data: tuple, seed: int = 0, key: dict | None = None):
    """Prune ``clf``'s network on its (standardised) ``data`` from :func:`fit_online`, cached.

    The requirement is the dense validation accuracy minus :data:`PRUNE_TOLERANCE`. Returns the
    compacted :class:`OnlineClassifier` and the :class:`~thesislib.pruning.PruningResult`.
    """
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


def detection_times(
    pred: np.ndarray, truth: np.ndarray, tick: float = 0.1, hold: int = DETECTION_HOLD
) -> pd.DataFrame:
    """Time to detect each terrain change of a walk.

    Parameters
    ----------
    pred : ndarray, shape (n_ticks,), int
        Predicted terrain per tick (-1 where there is no prediction yet).
    truth : ndarray, shape (n_ticks,), int
        True terrain per tick (under the trunk; -1 off the ground).
    tick : float
        Seconds per tick.
    hold : int
        Ticks the prediction must name the new terrain in a row (fewer when the patch or walk
        ends first).

    Returns
    -------
    DataFrame
        One row per boundary: ``tick`` (first tick on the new terrain), ``from``, ``to``,
        ``detect_s`` (seconds from the boundary to the first tick of the run of correct
        predictions; inf if never detected before the next boundary or the end).
    """
    pred = np.asarray(pred)
    truth = np.asarray(truth)
    if pred.shape != truth.shape or pred.ndim != 1:
        raise ValueError(
            f"pred and truth must be equal 1-D shapes, got {pred.shape}, {truth.shape}"
        )
    change = np.flatnonzero((truth[1:] != truth[:-1]) & (truth[1:] >= 0) & (truth[:-1] >= 0)) + 1
    ends = np.append(change[1:], len(truth))
    rows = []
    for b, end in zip(change, ends, strict=True):
        new = truth[b]
        ok = pred[b:end] == new
        found = np.inf
        for i in np.flatnonzero(ok):
            need = min(hold, end - (b + i))
            if ok[i : i + need].all():
                found = i * tick
                break
        rows.append({"tick": int(b), "from": int(truth[b - 1]), "to": int(new), "detect_s": found})
    return pd.DataFrame(rows, columns=["tick", "from", "to", "detect_s"])


@dataclass(frozen=True)
class CourseEvaluation:
    """Per-tick predictions over courses (:func:`evaluate_courses`).

    Attributes
    ----------
    ticks : DataFrame
        One row per tick with a prediction: ``course``, ``tick``, ``time``, ``truth``, ``pred``,
        ``confidence`` (the winning output's share), ``since`` (seconds since the last boundary,
        or since the start on the first patch).
    detections : DataFrame
        :func:`detection_times` of every course, with a ``course`` column.
    runs : list of CourseRun
    """

    ticks: pd.DataFrame
    detections: pd.DataFrame
    runs: list = field(repr=False)

    @property
    def accuracy(self) -> float:
        t = self.ticks
        return float((t.truth == t.pred).mean())

    def settled_accuracy(self, after: float = 4.0) -> float:
        """Per-tick accuracy over ticks at least ``after`` seconds past the last boundary (a
        40-step window lies wholly on the trunk's terrain after 4 s)."""
        t = self.ticks[self.ticks.since >= after]
        return float((t.truth == t.pred).mean())

    @property
    def median_detect(self) -> float:
        return float(np.quantile(self.detections.detect_s, 0.5, method="inverted_cdf"))

    @property
    def p90_detect(self) -> float:
        return float(np.quantile(self.detections.detect_s, 0.9, method="inverted_cdf"))


def course_layouts(n: int, n_patches: int, seed: int = COURSE_SEED) -> list:
    """The seeded evaluation layouts (:func:`~thesislib.sim.course.strip_course`)."""
    return [strip_course(seed + i, n_patches) for i in range(int(n))]


def simulate_courses(
    n: int, n_patches: int, seed: int = COURSE_SEED, options: RunOptions = REALISTIC_OPTIONS
) -> list[CourseRun]:
    """Walks across :func:`course_layouts`, course ``i`` simulated with seed ``seed + i``;
    walks that flipped or left the ground are left out."""
    out = []
    for i, layout in enumerate(course_layouts(n, n_patches, seed)):
        run = simulate_course(layout, seed + i, options, keep_trajectory=False)
        if run.reason == 0:
            out.append(run)
    return out


def evaluate_courses(clfs: dict, runs: list[CourseRun]) -> dict[str, CourseEvaluation]:
    """Per-tick predictions and detection times of every classifier in ``clfs`` (name ->
    :class:`OnlineClassifier`) over the course runs."""
    out = {}
    for name, clf in clfs.items():
        ticks, dets = [], []
        for c, run in enumerate(runs):
            p = clf.predict_run(run)
            ok = np.isfinite(p).all(axis=1)
            pred = np.where(ok, np.nan_to_num(p).argmax(axis=1), -1)
            conf = np.where(ok, np.nan_to_num(p).max(axis=1), np.nan)
            sel = ok & (run.truth >= 0)
            bnd = np.r_[0, run.boundaries]
            idx = np.arange(len(run.truth))
            since = (idx - bnd[np.searchsorted(bnd, idx, side="right") - 1]) * 0.1
            ticks.append(
                pd.DataFrame(
                    {
                        "course": c,
                        "tick": np.flatnonzero(sel),
                        "time": run.time[sel],
                        "truth": run.truth[sel],
                        "pred": pred[sel],
                        "confidence": conf[sel],
                        "since": since[sel],
                    }
                )
            )
            d = detection_times(pred, run.truth)
            d.insert(0, "course", c)
            dets.append(d)
        out[name] = CourseEvaluation(pd.concat(ticks, ignore_index=True), pd.concat(dets), runs)
    return out


def tick_time(clf: OnlineClassifier, run: CourseRun, repeat: int = 3) -> dict[str, float]:
    """Per-tick inference time (microseconds, best of ``repeat`` passes over the walk): the
    network alone on a ready feature vector (``network_us``) and the whole tick, feature update
    included (``tick_us``)."""
    ch = channels(run.values, run.extras, clf.channel_set)
    phase = run.phase
    F = sliding_features(ch, phase, clf.window, clf.n_bins)
    F = F[np.isfinite(F).all(axis=1)]
    best_net, best_tick = np.inf, np.inf
    for _ in range(repeat):
        st = clf.stepper()
        t0 = time.perf_counter()
        for f in F:
            st.forward(f)
        best_net = min(best_net, (time.perf_counter() - t0) / len(F))
        st = clf.stepper()
        t0 = time.perf_counter()
        for row, ph in zip(ch, phase, strict=True):
            st.step(row, ph)
        best_tick = min(best_tick, (time.perf_counter() - t0) / len(ch))
    return {"network_us": best_net * 1e6, "tick_us": best_tick * 1e6}


def compare_classifiers(
    runs: RealisticRuns,
    budget: OnlineBudget,
    settings: list[dict],
    classifiers=("kitt", "mlp", "random_forest", "knn"),
    observations: int | None = None,
    progress: bool = False,
    cache: dict | None = None,
) -> pd.DataFrame:
    """Test accuracy of every classifier on every setting, on identical run splits.

    ``settings``: dicts with ``kind`` ("phase"/"raw"), ``window`` and ``channel_set``. Returns
    one row per (setting, classifier, observation): ``kind, window, channel_set, classifier,
    observation, accuracy``. With ``cache`` (a dict naming what the runs and budget are, e.g.
    ``{"runs": runs.config, "budget": asdict(budget)}``) every (setting, observation) is stored
    in the store as soon as it is done: an interrupted study resumes where it stopped.
    """
    n_obs = budget.observations if observations is None else int(observations)
    for s in settings:
        if s.get("channel_set", "thesis") not in CHANNEL_SETS:
            raise ValueError(f"unknown channel set in {s}")
    jobs = [(s, o) for s in settings for o in range(n_obs)]
    if progress:
        from tqdm.auto import tqdm

        jobs = tqdm(jobs, desc="online comparison", unit="split")
    frames = []
    for s, obs in jobs:
        setting = {
            "kind": s.get("kind", "phase"),
            "window": int(s.get("window", 40)),
            "channel_set": s.get("channel_set", "thesis"),
        }
        job = lambda s=setting, o=obs: _compare_job(runs, budget, s, o, tuple(classifiers))  # noqa: E731
        if cache is None:
            frames.append(job())
        else:
            frames.append(
                cached_study(
                    "compare_job",
                    {
                        **cache,
                        "setting": setting,
                        "observation": obs,
                        "classifiers": list(classifiers),
                    },
                    job,
                )
            )
    return pd.concat(frames, ignore_index=True)


def _compare_job(runs, budget, setting, obs, classifiers) -> pd.DataFrame:
    kind, window, cs = setting["kind"], setting["window"], setting["channel_set"]
    tr, va, te = run_split(runs, obs)
    Xtr, ytr, _ = window_data(runs, window, kind, cs, tr)
    Xva, yva, _ = window_data(runs, window, kind, cs, va)
    Xte, yte, _ = window_data(runs, window, kind, cs, te)
    Xtr, Xva, Xte = preprocess("standardise", Xtr, Xva, Xte)
    rows = []
    for name in classifiers:
        params = {}
        if name == "kitt":
            params = dict(epochs=budget.epochs, patience=budget.patience)
        elif name == "mlp":
            params = dict(epochs=budget.mlp_epochs)
        elif name == "random_forest":
            params = dict(n_estimators=budget.forest_trees)
        clf = make_classifier(name, obs, **params)
        if name == "kitt":
            clf.fit(Xtr, ytr, Xva, yva)
        else:
            clf.fit(Xtr, ytr)
        acc = float((clf.predict(Xte) == yte).mean())
        rows.append({**setting, "classifier": name, "observation": obs, "accuracy": acc})
    return pd.DataFrame(rows)


def thesis_transfer(runs: RealisticRuns, budget: OnlineBudget, scale=None, seed: int = 0) -> dict:
    """The thesis's classifier under the realistic protocol ("measure first").

    kitt_nn [960, 20, 14] (the ``"kitt"`` classifier of Table 5.3, standardised) trained on ds_01
    (thesis protocol: fixed CPG start, no noise) and tested on ds_01's test split and on the
    thesis's raw vectors of ``runs`` (the same 40-step format). Returns both accuracies.
    """
    from ..features.dataset_store import build_dataset

    ds = build_dataset("ds_01", scale)
    if tuple(ds.terrain_names) != tuple(TERRAIN_NAMES):
        raise ValueError("ds_01's terrains differ from the realistic runs' (all 14 in order)")
    Xr, yr, _ = window_data(runs, 40, "raw")
    Xtr, Xva, Xte, Xr = preprocess("standardise", ds.X_train, ds.X_val, ds.X_test, Xr)
    clf = make_classifier("kitt", seed, epochs=budget.epochs, patience=budget.patience)
    clf.fit(Xtr, ds.y_train, Xva, ds.y_val)
    return {
        "thesis_test_accuracy": float((clf.predict(Xte) == ds.y_test).mean()),
        "realistic_accuracy": float((clf.predict(Xr) == yr).mean()),
        "realistic_windows": int(len(yr)),
    }


def cached_study(name: str, config: dict, compute, *, refresh: bool = False) -> pd.DataFrame:
    """A DataFrame-valued study of notebook 11, cached in the store under ``data/online``.

    ``config`` must hold everything the result depends on (the runs' ``config``, the budget,
    the settings); the study code's version is part of the key.
    """
    from .. import store

    return store.cached(
        data_dir() / "online",
        name,
        stage="online_study",
        version=_VERSION,
        config={"name": name, **config},
        compute=compute,
        encode=lambda df: store.Entry(arrays={}, meta={"records": df.to_dict(orient="records")}),
        decode=lambda e: pd.DataFrame.from_records(e.meta["records"]),
        refresh=refresh,
    )
