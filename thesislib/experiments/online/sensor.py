"""Terrain sensing a robot can act on: per-leg strides and a window classifier, fused with the
robot's geometry (notebook 11, ``bench/online.py``).

:class:`TerrainSensor` runs, at every *tripod event* (the tick after the three legs of a tripod
finish a stride: twice per gait period):

- the :class:`~.legs.LegClassifier` on the three strides just finished (each leg's likelihood of
  the terrain under its foot);
- optionally the phase-folded window classifier (:class:`~.classifier.OnlineClassifier`,
  Table 4.1's 24 sensors) on the window ending at that tick, all legs pooled;

and feeds both to one :class:`~.fusion.LegFusionFilter` (the strides with their legs' places,
the window at its centre, weighted by the ticks since the last event over the window). Evidence
from the walk's first :data:`~.data.FIRST_TICK` ticks (the start-up transient; the training
windows leave it out too) is not used. :meth:`TerrainSensor.predict_walk` gives the belief at
every tick of a walk; :meth:`TerrainSensor.stepper` the same tick by tick, as a robot runs it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ...checks import check_count, check_number, check_type
from ...features.online import fold_window
from ...features.strides import StrideTracker, walk_strides
from ...nn import TRANSFERS
from ...sim.walk import CourseRun
from .classifier import OnlineClassifier
from .data import FIRST_TICK, check_walk_values
from .fusion import LegFusionFilter
from .legs import LegClassifier, ensemble_outputs

__all__ = ["TerrainSensor", "SensorStepper", "WINDOW_EVIDENCE", "SWITCH_AT", "Decision"]

#: Default exponent on the window classifier's outputs per window's worth of ticks (chosen among
#: 0.5, 1 and 2 on 8 tuning courses of outdoor strips, seeds 70,000-70,007, and 14 walks, seeds
#: 71,000+, that no table or bench walks: 0.34 false switches per minute against 0.56 at 1, the
#: same median time to detect).
WINDOW_EVIDENCE = 0.5
#: Default belief a terrain needs to become the decision (the first one, or a switch).
SWITCH_AT = 0.5


class Decision:
    """The decision a robot acts on: the belief's most probable terrain once its belief reaches
    ``switch_at``; it is held until another terrain is the most probable with at least that
    belief (hysteresis). -1 before the first decision."""

    def __init__(self, switch_at: float = SWITCH_AT):
        self.switch_at = check_number(switch_at, "switch_at", 0.0, 1.0, hint="a belief, 0-1")
        self.current = -1
        self._seen = None  # the last belief looked at (the filter returns the same object
        # until it changes)

    def update(self, belief) -> int:
        if belief is not None and belief is not self._seen:
            self._seen = belief
            j = int(belief.argmax())
            if j != self.current and belief[j] >= self.switch_at:
                self.current = j
        return self.current

    def run(self, beliefs) -> np.ndarray:
        """Decisions (n_ticks,) of a walk's beliefs (n_ticks, n_classes), NaN rows: none."""
        B = np.asarray(beliefs, dtype=float)
        self.current, self._seen = -1, None
        ok = np.isfinite(B).all(axis=1)
        return np.array([self.update(b if k else None) for b, k in zip(B, ok, strict=True)],
                        dtype=int)  # fmt: skip


@dataclass
class TerrainSensor:
    """Per-leg stride evidence and a window classifier, fused (module docstring).

    Attributes
    ----------
    legs : LegClassifier
    window : OnlineClassifier or None
        Phase-folded window classifier on Table 4.1's 24 sensors (channel set ``"thesis"``);
        None: strides only.
    fusion : dict
        Keywords of :class:`~.fusion.LegFusionFilter`.
    window_evidence : float
        Exponent on the window classifier's outputs per ``window`` ticks.
    first_tick : int
        Evidence from earlier ticks (strides or windows that start before it) is not used.
    switch_at : float
        The :class:`Decision`'s hysteresis.
    """

    legs: LegClassifier
    window: OnlineClassifier | None = None
    fusion: dict = field(default_factory=dict)
    window_evidence: float = WINDOW_EVIDENCE
    first_tick: int = FIRST_TICK
    switch_at: float = SWITCH_AT

    def __post_init__(self):
        check_type(self.legs, "legs", LegClassifier)
        if self.window is not None:
            check_type(self.window, "window", OnlineClassifier)
            if self.window.channel_set != "thesis":
                raise ValueError(
                    "the window classifier must use the 24 sensors (channel set 'thesis'), got "
                    f"{self.window.channel_set!r}"
                )
        self.fusion = dict(self.fusion)
        LegFusionFilter(len(self.legs.terrain_names), **self.fusion)  # bad keywords raise here
        self.window_evidence = check_number(self.window_evidence, "window_evidence", 0.0)
        self.first_tick = check_count(self.first_tick, "first_tick", minimum=0)
        Decision(self.switch_at)  # a bad threshold raises here

    def decisions(self, beliefs) -> np.ndarray:
        """The :class:`Decision` per tick (n_ticks,) of :meth:`predict_walk`'s beliefs."""
        return Decision(self.switch_at).run(beliefs)

    @property
    def n_classes(self) -> int:
        return len(self.legs.terrain_names)

    def new_filter(self) -> LegFusionFilter:
        return LegFusionFilter(self.n_classes, **self.fusion)

    def predict_walk(self, values, phase) -> np.ndarray:
        """Beliefs (n_ticks, n_classes) of one walk (``values`` (n_ticks, 24), ``phase``
        (n_ticks,)); NaN rows before the first evidence."""
        values = check_walk_values(values)
        F, leg, bounds = walk_strides(values, phase)
        events = np.unique(bounds[:, 1])  # every tripod event, also those of dropped strides
        keep = bounds[:, 0] >= self.first_tick
        F, leg, bounds = F[keep], leg[keep], bounds[keep]
        stepper = SensorStepper(self)  # its networks, event by event (the same bytes as a robot)
        W = self._window_outputs(values, np.asarray(phase, dtype=float), events, stepper)
        filt = self.new_filter()
        out = np.full((len(values), self.n_classes), np.nan)
        ends = bounds[:, 1]
        j, prev = 0, None
        for t in range(len(values)):
            if j < len(events) and events[j] == t:
                m = ends == t
                if m.any():
                    filt.add_checked_strides(
                        t, stepper.likelihoods(F[m], leg[m]), leg[m], bounds[m, 0]
                    )
                if W is not None and W[j] is not None:
                    gap = t - prev if prev is not None else self.window.window
                    filt.add_checked_window(t, W[j], self.window.window,
                                    self.window_evidence * min(gap, self.window.window)
                                    / self.window.window)  # fmt: skip
                prev = t
                j += 1
            b = filt.belief(t)
            if b is not None:
                out[t] = b
        return out

    def _window_outputs(self, values, phase, events, stepper) -> list | None:
        if self.window is None:
            return None
        w = self.window.window
        out = []
        for t in events:
            if t - w + 1 < self.first_tick:
                out.append(None)
                continue
            f = fold_window(values[t - w + 1 : t + 1], phase[t - w + 1 : t + 1], self.window.n_bins)
            out.append(stepper.window_outputs(f))
        return out

    def leg_beliefs(self, run: CourseRun) -> np.ndarray:
        """Each leg's likelihoods of its latest stride at every tick (n_ticks, 6, n_classes), NaN
        before the leg's first stride (strides from :attr:`first_tick` on)."""
        check_type(run, "run", CourseRun, "a CourseRun (thesislib.sim.simulate_course)")
        F, leg, bounds = walk_strides(run.values, run.phase)
        keep = bounds[:, 0] >= self.first_tick
        F, leg, bounds = F[keep], leg[keep], bounds[keep]
        stepper = SensorStepper(self)
        out = np.full((len(run.truth), 6, self.n_classes), np.nan)
        for t in np.unique(bounds[:, 1]):
            m = bounds[:, 1] == t
            for lg, p in zip(leg[m], stepper.likelihoods(F[m], leg[m]), strict=True):
                out[t:, lg] = p
        return out

    def predict_run(self, run: CourseRun) -> np.ndarray:
        """:meth:`predict_walk` of a course run."""
        check_type(run, "run", CourseRun, "a CourseRun (thesislib.sim.simulate_course)")
        return self.predict_walk(run.values, run.phase)

    def stepper(self) -> SensorStepper:
        """Tick by tick: stride tracking, the networks, the fusion."""
        return SensorStepper(self)


class SensorStepper:
    """:meth:`TerrainSensor.predict_walk` one tick at a time (:meth:`step`)."""

    def __init__(self, sensor: TerrainSensor):
        self.sensor = check_type(sensor, "sensor", TerrainSensor)
        w = sensor.window.window if sensor.window is not None else 0
        cap = max(4 * int(math.ceil(27)), w + 2)
        self.tracker = StrideTracker(cap)
        self.filter = sensor.new_filter()
        lc = sensor.legs
        self._mean, self._scale = lc.mean, lc.scale
        self._nets = [list(zip(n.weights, n.biases, strict=True)) for n in lc.networks]
        self._f = TRANSFERS[lc.networks[0].transfer].inplace
        self._hot = np.eye(6)
        self._prev = None
        win = sensor.window
        if win is not None:
            idx = win.network.input_indices
            self._widx, self._wmean, self._wscale = idx, win.mean[idx], win.scale[idx]
            self._wnets = [list(zip(n.weights, n.biases, strict=True))
                           for n in (win.network, *win.ensemble)]  # fmt: skip
            self._wf = TRANSFERS[win.network.transfer].inplace
        self.decision = Decision(sensor.switch_at)

    def likelihoods(self, F: np.ndarray, legs: np.ndarray) -> np.ndarray:
        """The ensemble's likelihoods (k, n_classes) of stride features (k, F) of ``legs``."""
        a0 = np.concatenate([(F - self._mean) / self._scale, self._hot[legs]], axis=1)
        return ensemble_outputs(a0, self._nets, self._f)

    def window_outputs(self, features: np.ndarray) -> np.ndarray:
        """The window ensemble's outputs (n_classes,) (normalised, averaged) of one window's
        features (n_features,)."""
        a0 = ((features[self._widx] - self._wmean) / self._wscale)[None]
        return ensemble_outputs(a0, self._wnets, self._wf)[0]

    def step(self, values, phase: float) -> np.ndarray | None:
        """One tick: Table 4.1's 24 sensors and the CPG phase (rad); the belief (n_classes,)
        about the terrain under the middle legs, or None before the first evidence (the
        decision is ``self.decision.current``). A bad tick raises ``ValueError`` and changes
        nothing."""
        s = self.sensor
        t = self.tracker.tick
        events = self.tracker.update(values, phase)
        if events:
            legs, F, starts = [], [], []
            for lg, f, start in events:
                if start >= s.first_tick:
                    legs.append(lg)
                    F.append(f)
                    starts.append(np.full(len(lg), start))
            if legs:
                legs, F = np.concatenate(legs), np.concatenate(F)
                self.filter.add_checked_strides(t, self.likelihoods(F, legs), legs,
                                                np.concatenate(starts))  # fmt: skip
            if s.window is not None:
                w = s.window.window
                if t - w + 1 >= s.first_tick:
                    v, ph = self.tracker.recent(w)
                    f = fold_window(v, ph, s.window.n_bins)
                    gap = t - self._prev if self._prev is not None else w
                    self.filter.add_checked_window(t, self.window_outputs(f), w,
                                           s.window_evidence * min(gap, w) / w)  # fmt: skip
            self._prev = t
        b = self.filter.belief(t)
        self.decision.update(b)
        return b
