"""Training the terrain sensor, cached in the store (notebook 11, ``bench/online.py``).

:data:`SENSOR` fixes, in one place, the networks of the :class:`~.sensor.TerrainSensor` and its
fusion; :func:`fit_sensor` trains its window ensemble (:func:`~.classifier.fit_online`) and its
leg ensemble (:func:`~.legs.fit_legs`) on one run split and stores both, so that the notebook's
tables and the bench reuse the same trained networks.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np

from ... import store
from ...checks import check_count, check_number, check_type
from ...config import data_dir
from ...nn import FeedForwardNetwork
from .classifier import OnlineClassifier, fit_online
from .data import OnlineBudget, RealisticRuns, run_split
from .fusion import FUSION_EVIDENCE, FUSION_STEP
from .legs import LegClassifier, fit_legs, stride_data
from .sensor import SWITCH_AT, WINDOW_EVIDENCE, TerrainSensor

__all__ = ["SensorConfig", "SENSOR", "fit_sensor", "fit_window", "fit_leg_ensemble", "with_fusion"]

_VERSION = 1


@dataclass(frozen=True)
class SensorConfig:
    """Networks and fusion of the terrain sensor.

    Attributes
    ----------
    window : int
        Ticks of the window classifier's windows.
    window_hidden, leg_hidden : tuple of int
        Hidden layers of the window and leg networks.
    window_members, leg_members : int
        Networks per ensemble (each from its own seed).
    epochs : int or None
        Most epochs of early stopping (None: the budget's).
    leg_epochs : int
        Most epochs of the leg networks.
    patience : int
        Epochs without a better validation accuracy before stopping (best weights kept).
    learning_rate : float
    evidence : float
        Exponent on each stride's likelihoods (:class:`~.fusion.LegFusionFilter`).
    window_evidence : float
        Exponent on the window classifier's outputs per window's worth of ticks.
    per_minute : float
        The fusion's expected terrain changes per minute.
    step_ticks : int
        The fusion's step.
    geometry : bool
        Whether the fusion uses the legs' places.
    use_window : bool
        Whether the sensor uses the window classifier beside the strides.
    switch_at : float
        The decision's hysteresis (:class:`~.sensor.Decision`).
    """

    window: int = 40
    window_hidden: tuple[int, ...] = (64,)
    window_members: int = 3
    leg_hidden: tuple[int, ...] = (64,)
    leg_members: int = 3
    epochs: int | None = None
    leg_epochs: int = 60
    patience: int = 10
    learning_rate: float = 0.1
    evidence: float = FUSION_EVIDENCE
    window_evidence: float = WINDOW_EVIDENCE
    per_minute: float = 2.0
    step_ticks: int = FUSION_STEP
    geometry: bool = True
    use_window: bool = True
    switch_at: float = SWITCH_AT

    def __post_init__(self):
        check_count(self.window, "SensorConfig.window", hint="ticks per window")
        for f in ("window_members", "leg_members", "leg_epochs", "patience", "step_ticks"):
            check_count(getattr(self, f), f"SensorConfig.{f}")
        check_count(self.epochs, "SensorConfig.epochs", optional=True)
        for f in ("window_hidden", "leg_hidden"):
            v = getattr(self, f)
            if isinstance(v, int) or not hasattr(v, "__iter__"):
                raise ValueError(f"SensorConfig.{f} must be a tuple of layer sizes, got {v!r}")
            for h in v:
                check_count(h, f"SensorConfig.{f} entry")
        check_number(self.learning_rate, "SensorConfig.learning_rate", above=0.0)
        check_number(self.evidence, "SensorConfig.evidence", maximum=1.0, above=0.0)
        check_number(self.window_evidence, "SensorConfig.window_evidence", 0.0)
        check_number(self.per_minute, "SensorConfig.per_minute", above=0.0)

    @property
    def fusion(self) -> dict:
        """Keywords of :class:`~.fusion.LegFusionFilter`."""
        return {"evidence": self.evidence, "per_minute": self.per_minute,
                "step_ticks": self.step_ticks, "geometry": self.geometry}  # fmt: skip

    def training_key(self) -> dict:
        """What the trained networks depend on (not the fusion)."""
        d = asdict(self)
        for k in ("evidence", "window_evidence", "per_minute", "step_ticks", "geometry",
                  "use_window", "switch_at"):  # fmt: skip
            d.pop(k)
        return d


#: The terrain sensor of notebook 11 and the bench.
SENSOR = SensorConfig()


def _encode_window(parts: tuple) -> store.Entry:
    win, info = parts
    arrays = {"mean": win.mean, "scale": win.scale}
    for k, net in enumerate((win.network, *win.ensemble)):
        arrays.update(net.to_arrays(f"net{k}_"))
    meta = {"info": info, "members": 1 + len(win.ensemble), "window": win.window,
            "n_bins": win.n_bins}  # fmt: skip
    return store.Entry(arrays=arrays, meta=meta)


def _decode_window(entry: store.Entry) -> tuple:
    a, m = entry.arrays, entry.meta
    nets = [FeedForwardNetwork.from_arrays(a, f"net{k}_") for k in range(m["members"])]
    win = OnlineClassifier(nets[0], a["mean"], a["scale"], int(m["window"]), "thesis",
                           int(m["n_bins"]), ensemble=tuple(nets[1:]))  # fmt: skip
    win.info = dict(m["info"])
    return win, m["info"]


def _encode_legs(parts: tuple) -> store.Entry:
    legs, info = parts
    arrays = {"mean": legs.mean, "scale": legs.scale}
    for k, net in enumerate(legs.networks):
        arrays.update(net.to_arrays(f"net{k}_"))
    return store.Entry(arrays=arrays, meta={"info": info, "members": len(legs.networks)})


def _decode_legs(entry: store.Entry) -> tuple:
    a, m = entry.arrays, entry.meta
    nets = [FeedForwardNetwork.from_arrays(a, f"net{k}_") for k in range(m["members"])]
    legs = LegClassifier(tuple(nets), a["mean"], a["scale"])
    legs.info = dict(m["info"])
    return legs, m["info"]


def fit_window(
    runs: RealisticRuns,
    budget: OnlineBudget,
    config: SensorConfig = SENSOR,
    observation: int = 0,
    *,
    cache: bool = True,
) -> tuple[OnlineClassifier, dict]:
    """The sensor's window ensemble (:func:`~.classifier.fit_online`), cached in the store."""
    check_type(runs, "runs", RealisticRuns)
    check_type(config, "config", SensorConfig)
    observation = check_count(observation, "observation", minimum=0)

    def compute():
        win, info = fit_online(runs, budget, window=config.window, hidden=config.window_hidden,
                               observation=observation, learning_rate=config.learning_rate,
                               members=config.window_members, epochs=config.epochs)  # fmt: skip
        return win, _plain({k: v for k, v in info.items() if k != "data"})

    key = {"runs": runs.config, "budget": {"epochs": budget.epochs, "patience": budget.patience},
           "config": {k: v for k, v in config.training_key().items() if not k.startswith("leg")},
           "observation": observation}  # fmt: skip
    if not (cache and runs.config):
        return compute()
    return store.cached(data_dir() / "online", "sensor_window", stage="online_sensor",
                        version=_VERSION, config=key, compute=compute, encode=_encode_window,
                        decode=_decode_window)  # fmt: skip


def fit_leg_ensemble(
    runs: RealisticRuns, config: SensorConfig = SENSOR, observation: int = 0, *, cache: bool = True
) -> tuple[LegClassifier, dict]:
    """The sensor's leg ensemble (:func:`~.legs.fit_legs`), cached in the store."""
    check_type(runs, "runs", RealisticRuns)
    check_type(config, "config", SensorConfig)
    observation = check_count(observation, "observation", minimum=0)

    def compute():
        legs, info = fit_legs(runs, run_split(runs, observation), hidden=config.leg_hidden,
                              members=config.leg_members, epochs=config.leg_epochs,
                              patience=config.patience, learning_rate=config.learning_rate,
                              seed=observation, strides=stride_data(runs))  # fmt: skip
        return legs, _plain(info)

    key = {"runs": runs.config, "observation": observation,
           "config": {k: v for k, v in config.training_key().items()
                      if k.startswith("leg") or k in ("patience", "learning_rate")}}  # fmt: skip
    if not (cache and runs.config):
        return compute()
    return store.cached(data_dir() / "online", "sensor_legs", stage="online_sensor",
                        version=_VERSION, config=key, compute=compute, encode=_encode_legs,
                        decode=_decode_legs)  # fmt: skip


def fit_sensor(
    runs: RealisticRuns,
    budget: OnlineBudget,
    config: SensorConfig = SENSOR,
    observation: int = 0,
    *,
    cache: bool = True,
) -> tuple[TerrainSensor, dict]:
    """The :class:`~.sensor.TerrainSensor` of ``config`` trained on observation
    ``observation``'s split of ``runs``: :func:`fit_window` and :func:`fit_leg_ensemble`, each
    cached in the store under ``data/online``.

    Returns the sensor and ``{"window": {...}, "legs": {...}}``: each ensemble's validation and
    test accuracy (window accuracy on the test runs' windows; per stride for the legs) and
    epochs.
    """
    win, winfo = fit_window(runs, budget, config, observation, cache=cache)
    legs, linfo = fit_leg_ensemble(runs, config, observation, cache=cache)
    sensor = TerrainSensor(legs, win if config.use_window else None, config.fusion,
                           config.window_evidence, switch_at=config.switch_at)  # fmt: skip
    return sensor, {"window": winfo, "legs": linfo}


def _plain(d: dict) -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, np.generic):
            v = v.item()
        elif isinstance(v, list | tuple):
            v = [x.item() if isinstance(x, np.generic) else x for x in v]
        out[k] = v
    return out


def with_fusion(sensor: TerrainSensor, **changes) -> TerrainSensor:
    """The same networks with other fusion keywords (``evidence``, ``per_minute``,
    ``step_ticks``, ``geometry``, ``speed``) or ``window_evidence`` / ``window=None``."""
    fusion = dict(sensor.fusion)
    kw = {}
    for k, v in changes.items():
        if k in ("window_evidence", "window", "first_tick", "switch_at"):
            kw[k] = v
        else:
            fusion[k] = v
    return replace(sensor, fusion=fusion, **kw)
