"""Closed-loop gait controllers (:class:`~thesislib.sim.walk.GaitController`): switching on the
filtered online classifier, and the oracle that knows the terrain.

:class:`FilteredSwitching` runs, tick by tick, the online classifier of the gait it walks
(:meth:`~thesislib.experiments.online.classifier.OnlineClassifier.stepper`: a gait changes every
signal the classifier sees, so each gait has its own), feeds its outputs to a
:class:`~thesislib.experiments.online.filtering.TerrainFilter` (HMM forward filter: a hazard from
the expected terrain changes per minute, an evidence weight of one window's ticks) and walks the
gait of the terrain the belief names. After a switch the new gait's classifier starts with an
empty window.

**Minimum dwell** (the parameter :data:`DWELL`, 4 s): after a switch the controller switches
again only once the new gait's classifier has given outputs for ``dwell`` seconds. The filter
counts each tick's data once (evidence weight ``1 / window``), so the belief holds one window's
worth of evidence about the new gait after one window of its outputs: 40 ticks = 4 s. Before
that, the belief is still mostly what the old gait's classifier said, and a classifier at its
first windows after a gait change is at its least reliable (its window straddles the switch
transient), so acting on it would let two classifiers that disagree toss the robot between
their gaits. The first switch of a walk may come with the first output (that output already
rests on a full window). Notebook 12 reports the costs with other dwell times beside.

:class:`Oracle` walks the gait of the true terrain under the trunk at once (the bound of what
classifying could give); it refuses a layout other than the one it was built for.
"""

from __future__ import annotations

import numpy as np

from ...checks import check_type
from ...robot.gaits import get_gait
from ...sim.course import CourseLayout
from ...sim.walk import GaitController
from ...terrains import TERRAIN_NAMES, check_terrain
from ..online.data import channels
from ..online.filtering import HAZARD_PER_MIN, TerrainFilter, evidence_weight, hazard_per_tick
from .budget import DEFAULT_GAIT

__all__ = ["DWELL", "FilteredSwitching", "Oracle", "gait_table"]

DWELL = 4.0  # s of the new gait's classifier outputs before another switch (module docstring)
_TICK = 0.1


def gait_table(table: dict, default=DEFAULT_GAIT) -> tuple[tuple, dict]:
    """``(gaits, {terrain index: gait index})`` of a terrain -> gait table: the default gait
    first, then the table's other gaits by name (ValueError naming an unknown terrain or gait)."""
    if not isinstance(table, dict) or not table:
        raise ValueError(f"table must be a non-empty dict terrain -> gait, got {table!r}")
    resolved = {}
    for terrain, g in table.items():
        check_terrain(terrain)
        resolved[terrain] = get_gait(g)
    d = get_gait(default)
    others = sorted({g for g in resolved.values() if g != d}, key=lambda g: g.name)
    gaits = (d, *others)
    names = [g.name for g in gaits]
    if len(set(names)) != len(names):
        raise ValueError(f"two different gaits share a name in the table: {names}")
    index = {TERRAIN_NAMES.index(t): gaits.index(g) for t, g in resolved.items()}
    return gaits, index


class FilteredSwitching(GaitController):
    """Switch to the gait of the terrain the filtered online classifier believes in.

    Parameters
    ----------
    table : dict
        Terrain name -> gait (a :class:`~thesislib.robot.gaits.Gait` or a name of
        :data:`~thesislib.robot.gaits.GAITS`). Terrains missing from it keep the current gait.
    classifiers : dict
        Gait name -> :class:`~thesislib.experiments.online.classifier.OnlineClassifier` trained
        on walks of that gait; every gait of the table and the default need one.
    dwell : float
        Seconds of the new gait's classifier outputs before the next switch, >= 0 (module
        docstring).
    hazard_per_min : float
        Expected terrain changes per minute of the filter
        (:data:`~thesislib.experiments.online.filtering.HAZARD_PER_MIN`).
    default : Gait or str
        The gait a walk starts with (before the first decision; notebook 12 gives the best
        single fixed gait: what a robot that does not know its terrain yet should walk).

    Attributes
    ----------
    beliefs : list of ndarray
        The filter's belief (14,) after every tick of the last walk (NaN before any output).
    log : list of (int, str, str)
        The last walk's switches: tick, believed terrain, new gait.
    """

    def __init__(self, table: dict, classifiers: dict, *, dwell: float = DWELL,
                 hazard_per_min: float = HAZARD_PER_MIN, default=DEFAULT_GAIT):  # fmt: skip
        if isinstance(dwell, bool) or not isinstance(dwell, int | float | np.number):
            raise ValueError(f"dwell must be a number of seconds >= 0, got {dwell!r}")
        if not (np.isfinite(dwell) and dwell >= 0):
            raise ValueError(f"dwell must be a finite number of seconds >= 0, got {dwell!r}")
        self.gaits, self.table = gait_table(table, default)
        if not isinstance(classifiers, dict):
            raise TypeError(f"classifiers must be a dict gait name -> OnlineClassifier, got "
                            f"{type(classifiers).__name__}")  # fmt: skip
        missing = [g.name for g in self.gaits if g.name not in classifiers]
        if missing:
            raise ValueError(f"no classifier for gait(s) {missing}; given {sorted(classifiers)}")
        from ..online.classifier import OnlineClassifier

        for g in self.gaits:
            check_type(classifiers[g.name], f"classifiers[{g.name!r}]", OnlineClassifier)
        self.classifiers = [classifiers[g.name] for g in self.gaits]
        self.initial = 0
        self.dwell = float(dwell)
        self.hazard = hazard_per_tick(hazard_per_min, _TICK)
        self.log: list[tuple[int, str, str]] = []
        self.beliefs: list[np.ndarray] = []

    def reset(self) -> None:
        self.current = self.initial
        self._new_stepper()
        self.filter = TerrainFilter(len(TERRAIN_NAMES), self.hazard,
                                    evidence_weight(self.classifiers[0].window))  # fmt: skip
        self.switched = False
        self.log = []
        self.beliefs = []

    def _new_stepper(self) -> None:
        clf = self.classifiers[self.current]
        self.stepper = clf.stepper()
        self.outputs_since = 0  # ticks with outputs of the current gait's classifier

    def choose(self, tick, values, extras, phase) -> int:
        clf = self.classifiers[self.current]
        out = self.stepper.step(channels(values, extras, clf.channel_set), phase)
        if out is None:
            self.beliefs.append(np.full(len(TERRAIN_NAMES), np.nan))
            return self.current
        p = np.clip(np.asarray(out, dtype=float), 0.0, None)
        p = p / p.sum() if p.sum() > 0 else np.full(len(p), 1.0 / len(p))
        self.filter.evidence = evidence_weight(clf.window)
        belief = self.filter.update(p).copy()
        self.beliefs.append(belief)
        self.outputs_since += 1
        terrain = int(np.argmax(belief))
        want = self.table.get(terrain, self.current)
        ready = not self.switched or self.outputs_since * _TICK >= self.dwell
        if want != self.current and ready:
            self.log.append((int(tick), TERRAIN_NAMES[terrain], self.gaits[want].name))
            self.current = want
            self.switched = True
            self._new_stepper()
        return self.current


class Oracle(GaitController):
    """The gait of the true terrain under the trunk, switched at once (the bound).

    Parameters
    ----------
    table : dict
        Terrain name -> gait (as :class:`FilteredSwitching`'s).
    layout : CourseLayout
        The course it knows; walking it on another layout raises ``ValueError``.
    default : Gait or str
        Off the table's terrains. The walk starts with the gait of the start's terrain.
    """

    def __init__(self, table: dict, layout: CourseLayout, default=DEFAULT_GAIT):
        if not isinstance(layout, CourseLayout):
            raise TypeError(f"layout must be a CourseLayout, got {type(layout).__name__}")
        self.gaits, self.table = gait_table(table, default)
        self.layout = layout
        start = int(layout.terrain_at(np.asarray(layout.start, float)[None])[0])
        self.initial = self.table.get(start, 0)  # it knows the terrain it starts on

    def check_layout(self, layout: CourseLayout) -> None:
        if layout != self.layout:
            raise ValueError(
                f"this oracle knows the course {' -> '.join(self.layout.terrains)} (start "
                f"{self.layout.start}), not the one walked: {' -> '.join(layout.terrains)} "
                f"(start {layout.start}); build an Oracle for the walked layout"
            )

    def reset(self) -> None:
        pass

    def choose(self, tick, values, extras, phase) -> int:
        t = int(self.layout.terrain_at(np.asarray(extras["trunk_pos"], float)[None, :2])[0])
        return self.table.get(t, 0)
