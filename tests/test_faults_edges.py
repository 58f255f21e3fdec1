"""Issue 25, root causes 5 and 6: parameters are not bent, and the newer objects check their edges.

Every bad argument gives a ``ValueError`` or ``TypeError`` naming the parameter and what was
expected, before any work: through the shared helpers of ``thesislib.checks`` (counts are never
truncated, numbers are finite, indices are integers), ``features.online.check_phase`` (radians
in [-pi, pi]) and ``features.datasets.split_minimum`` (the fewest samples a split needs). The
examples are others than the issue's: one or more per public entry point.
"""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np
import pytest

from thesislib.experiments.gait.budget import gait_budget
from thesislib.experiments.gait.controllers import FilteredSwitching, Oracle
from thesislib.experiments.gait.mission import run_missions
from thesislib.experiments.gait.search import search
from thesislib.experiments.gait.stats import best_per_terrain, summarise
from thesislib.experiments.gait.walks import walk_batch, walk_layout
from thesislib.experiments.online import evaluation as ev
from thesislib.experiments.online.classifier import OnlineClassifier, fit_online, prune_online
from thesislib.experiments.online.data import (
    OnlineBudget,
    RealisticRuns,
    channels,
    noised_extras,
    online_budget,
    realistic_runs,
    window_data,
    window_starts,
)
from thesislib.experiments.online.studies import compare_classifiers
from thesislib.experiments.terrain.classifiers import check_splittable
from thesislib.features import DatasetConfig, feature_vectors, make_dataset
from thesislib.features.datasets import split_indices, split_minimum
from thesislib.features.online import (
    OnlineFeatures,
    feature_labels,
    phase_bins,
    sliding_features,
    window_features,
)
from thesislib.features.vectors import SignalClippingWarning, add_signal_noise
from thesislib.nn import FeedForwardNetwork
from thesislib.pruning import prune
from thesislib.robot.gaits import Gait, get_gait
from thesislib.sim import REALISTIC_OPTIONS
from thesislib.sim.course import CourseLayout, Patch, strip_course
from thesislib.sim.course_build import course_model
from thesislib.sim.walk import GaitController, simulate_course
from thesislib.xor_mnist import make_xor

BAD = (ValueError, TypeError)


def _clf(window=8):
    net = FeedForwardNetwork([240, 4, 14], seed=0)
    return OnlineClassifier(net, np.zeros(240), np.ones(240), window=window)


def _runs(per_terrain, ticks=100):
    rng = np.random.default_rng(0)
    n = 14 * per_terrain
    return RealisticRuns(
        values=rng.random((n, ticks, 24)).astype(np.float32),
        extras={},
        phase=rng.uniform(-3.0, 3.0, (n, ticks)),
        y=np.repeat(np.arange(14), per_terrain),
        run_seed=np.arange(n, dtype=np.uint64),
        options=REALISTIC_OPTIONS,
    )


# ---- 5: parameters the code bent ---------------------------------------------------------------

X_XOR, Y_XOR = make_xor(1, n_per_class=15)
PRUNE = dict(required_accuracy=0.5, levels=[50, 0], train_epochs=1, retrain_epochs=1, max_steps=1)


@pytest.mark.parametrize(
    "k, v",
    [
        ("batch_size", -5),
        ("batch_size", 4.0),  # an int-valued float is not truncated either
        ("batch_size", np.float32(8)),
        ("batch_size", "5"),
        ("levels", (0.6, 0.3, 0.0)),  # fractions, not percentiles
        ("levels", [1, 0.5]),
        ("levels", ["40", "0"]),
        ("learning_rate", "0.5"),
        ("retrain_learning_rate", -0.1),
        ("compact_below", 2.0),
        ("max_steps", 1.5),
        ("improve_patience", 0),
        ("final_epochs", True),
    ],
    ids=repr,
)
def test_prune_refuses_what_it_would_bend(k, v):
    net = FeedForwardNetwork([2, 5, 1], seed=0)
    with pytest.raises(BAD, match=k):
        prune(net, X_XOR, Y_XOR, X_XOR, Y_XOR, **{**PRUNE, k: v})


def test_split_minimum_is_the_count_that_leaves_no_split_empty():
    for ratio in [(0.8, 0.1, 0.1), (0.7, 0.2, 0.1), (0.6, 0.2, 0.2), (0.9, 0.1, 0.0)]:
        m = split_minimum(ratio)
        for n in range(m, 60):  # every count from the minimum on
            parts = split_indices(np.zeros(n, int), ratio)
            assert all(len(p) for p, r in zip(parts, ratio, strict=True) if r > 0), (ratio, n)
        parts = split_indices(np.zeros(m - 1, int), ratio)
        assert not all(len(p) for p, r in zip(parts, ratio, strict=True) if r > 0), ratio
    assert split_minimum() == 8


@pytest.mark.parametrize("samples", [3, 6, 7])
def test_a_dataset_below_the_split_minimum_is_refused(samples):
    with pytest.raises(ValueError, match="samples.*8"):
        DatasetConfig("x", samples=samples)
    DatasetConfig("x", samples=8)


def test_fitting_errors_name_the_true_minimum():
    v = np.zeros((14, 100, 24))
    with pytest.raises(ValueError, match="at least 8 needed"):
        make_dataset(v, np.repeat([0, 1], 7), DatasetConfig("x", terrains=("carpet", "rock")))
    with pytest.raises(ValueError, match="8 needed"):
        check_splittable(np.repeat([3, 4, 5], 6))
    with pytest.raises(ValueError, match="8 needed"):
        fit_online(_runs(5), online_budget("quick"))


def test_signal_noise_that_mostly_clips_warns():
    v = np.random.default_rng(3).uniform(-0.25, 0.25, (6, 60, 24))
    with pytest.warns(SignalClippingWarning, match="signal noise std 0.7"):
        feature_vectors(v, signal_noise=0.7)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        feature_vectors(v, signal_noise=0.1)  # the thesis's largest level: no warning
        add_signal_noise(np.zeros((50, 50)), 0.2)  # values at a bound do not count
    with pytest.raises(ValueError, match="signal"):
        add_signal_noise(np.zeros(3), "0.1")


COUNTS = [
    ("window_starts", lambda: window_starts(25.0), "window"),
    ("window_data", lambda: window_data(_runs(1), window=np.float64(10)), "window"),
    ("sliding_features", lambda: sliding_features(np.zeros((30, 2)), np.zeros(30), 4.5), "window"),
    ("OnlineFeatures", lambda: OnlineFeatures(24, window=False), "window"),
    ("phase_bins", lambda: phase_bins(np.zeros(3), 8.0), "n_bins"),
    ("realistic_runs", lambda: realistic_runs(1.5, cache=False), "runs_per_terrain"),
    ("noised_extras", lambda: noised_extras({}, 0, -0.5), "sensor_noise"),
    ("course_layouts", lambda: ev.course_layouts(2.5, 2), "n"),
    (
        "detection_times",
        lambda: ev.detection_times(np.zeros(4, int), np.zeros(4, int), hold=0.5),
        "hold",
    ),
    (
        "detection_times",
        lambda: ev.detection_times(np.zeros(4, int), np.zeros(4, int), tick=0),
        "tick",
    ),
    ("run_missions", lambda: run_missions({"ice": "wave"}, "tripod", {}, 2.5, 2, 0), "n_courses"),
    (
        "compare_classifiers",
        lambda: compare_classifiers(
            _runs(8), online_budget("quick"), [{"window": 20}, {"window": 7.5}]
        ),
        "window",
    ),
    ("fit_online", lambda: fit_online(_runs(8), online_budget("quick"), window=30.0), "window"),
    ("fit_online", lambda: fit_online(_runs(8), online_budget("quick"), hidden=16), "hidden"),
    ("strip_course", lambda: strip_course(1, n_patches=3.0), "n_patches"),
    ("run_missions", lambda: run_missions({"ice": "wave"}, "tripod", {}, 0, 2, 0), "n_courses"),
]


@pytest.mark.parametrize("call, match", [c[1:] for c in COUNTS], ids=[c[0] for c in COUNTS])
def test_counts_and_sizes_are_never_truncated(call, match):
    with pytest.raises(BAD, match=match):
        call()


# ---- 6: the newer objects' edges ---------------------------------------------------------------

EDGES = [
    ("Patch", lambda: Patch("rock", 0, "1", 0, 1), "x1"),
    ("Patch", lambda: Patch("rock", 0, 1, float("-inf"), 1), "y0"),
    ("Patch", lambda: Patch("rock", 0, 1, 0, np.array([1.0, 2.0])), "y1"),
    ("Patch", lambda: Patch(None, 0, 1, 0, 1), "terrain"),
    ("Patch", lambda: Patch("mud", -5000, 5000, -5, 5), "too large"),  # 10 km, before allocating
    ("CourseLayout", lambda: CourseLayout(Patch("ice", -3, 3, -3, 3), (0, 0), 0.0, 2.0), "patches"),
    (
        "CourseLayout",
        lambda: CourseLayout([Patch("ice", -3, 3, -3, 3), "x"], (0, 0), 0.0, 2.0),
        "Patch",
    ),
    ("CourseLayout", lambda: CourseLayout((Patch("ice", -3, 3, -3, 3),), "00", 0.0, 2.0), "start"),
    (
        "CourseLayout",
        lambda: CourseLayout((Patch("ice", -3, 3, -3, 3),), (0, 0), "east", 2.0),
        "heading",
    ),
    (
        "CourseLayout",
        lambda: CourseLayout((Patch("ice", -3, 3, -3, 3),), (0, 0), 0.0, None),
        "duration",
    ),
    (
        "CourseLayout",
        lambda: CourseLayout((Patch("ice", -3, 3, -3, 3),), (0, 0), 0.0, 86400.0),
        "duration",
    ),
    ("strip_course", lambda: strip_course(2, width="3"), "width"),
    ("strip_course", lambda: strip_course(2, length=0.7), "length"),
    ("strip_course", lambda: strip_course(2, terrains="snow"), "2 terrains"),
    ("strip_course", lambda: strip_course(2, heading_spread=4.0), "heading_spread"),
    ("course_model", lambda: course_model(None), "layout"),
    ("Gait", lambda: Gait("g", frequency=None), "frequency"),
    ("Gait", lambda: Gait("g", p2=[0.3]), "p2"),
    ("Gait", lambda: Gait("g", offsets=(0, 0.5, 0, 0.5, 0)), "offsets"),
    ("Gait", lambda: Gait("g", offsets="010101"), "offsets"),
    ("Gait", lambda: Gait("g", offsets=[(0, 0.5)] * 6), "offsets"),
    ("Gait", lambda: Gait(["tripod"]), "name"),
    ("Gait.commands", lambda: get_gait("wave").commands([["a", "b"]]), "outputs"),
    ("OnlineClassifier", lambda: OnlineClassifier("net", np.zeros(240), np.ones(240)), "network"),
    (
        "OnlineClassifier",
        lambda: OnlineClassifier(FeedForwardNetwork([240, 3, 14]), np.zeros(230), np.ones(230)),
        "mean",
    ),
    (
        "OnlineClassifier",
        lambda: OnlineClassifier(FeedForwardNetwork([240, 3, 14]), np.zeros(240), -np.ones(240)),
        "scale",
    ),
    (
        "OnlineClassifier",
        lambda: OnlineClassifier(
            FeedForwardNetwork([240, 3, 14]), np.zeros(240), np.ones(240), channel_set="eyes"
        ),
        "eyes",
    ),
    (
        "OnlineClassifier",
        lambda: OnlineClassifier(FeedForwardNetwork([240, 3, 9]), np.zeros(240), np.ones(240)),
        "terrain_names",
    ),
    ("predict_walk", lambda: _clf().predict_walk(np.zeros((30, 18)), {}, np.zeros(30)), "values"),
    (
        "predict_walk",
        lambda: _clf().predict_walk(np.zeros((30, 24)), {}, np.full(30, 90.0)),
        "phase",
    ),
    ("predict_walk", lambda: _clf().predict_walk(np.zeros((30, 24)), {}, np.zeros(31)), "phase"),
    ("predict_run", lambda: _clf().predict_run("walk"), "run"),
    ("predict_features", lambda: _clf().predict_features(np.zeros((2, 24))), "240"),
    ("stepper.step", lambda: _clf().stepper().step(np.zeros(24), -3.5), "phase"),
    ("stepper.step", lambda: _clf().stepper().step(np.zeros(24), 45), "phase"),
    ("stepper.step", lambda: _clf().stepper().step(np.zeros(24), np.float64("nan")), "phase"),
    ("stepper.step", lambda: _clf().stepper().step(np.zeros(24), "0.1"), "phase"),
    ("stepper.step", lambda: _clf().stepper().step(np.zeros(24), [0.1, 0.2]), "phase"),
    ("stepper.step", lambda: _clf().stepper().step(np.zeros(25), 0.1), "24 finite values"),
    ("stepper.step", lambda: _clf().stepper().step([None] * 24, 0.1), "24 finite values"),
    ("stepper.forward", lambda: _clf().stepper().forward(np.zeros(120)), "240"),
    ("stepper.forward", lambda: _clf().stepper().forward(np.zeros((1, 240))), "240"),
    ("OnlineStepper", lambda: type(_clf().stepper())(None), "clf"),
    ("OnlineFeatures.update", lambda: OnlineFeatures(2, 3).update([0.0, 0.0], 2 * np.pi), "phase"),
    ("phase_bins", lambda: phase_bins(np.array([0.0, 180.0])), "phase"),
    ("window_features", lambda: window_features(np.zeros((6, 2)), np.full(6, -7.0)), "phase"),
    (
        "sliding_features",
        lambda: sliding_features(np.zeros((9, 2)), np.full(9, np.inf), 3),
        "phase",
    ),
    ("feature_labels", lambda: feature_labels("ATRf"), "channels"),
    ("channels", lambda: channels(np.zeros((5, 20)), {}, "foot"), "values"),
    ("channels", lambda: channels(np.zeros((5, 24)), None, "thesis+imu"), "imu"),
    ("window_data", lambda: window_data("runs"), "runs"),
    (
        "RealisticRuns",
        lambda: RealisticRuns(
            np.zeros((2, 100, 24)),
            {},
            np.zeros((2, 99)),
            np.zeros(2),
            np.zeros(2),
            REALISTIC_OPTIONS,
        ),
        "phase",
    ),
    ("OnlineBudget", lambda: OnlineBudget("x", 2, 1, 5, 2, 5, 5, (10, 0), 1, 2), "window_lengths"),
    ("GaitBudget", lambda: replace(gait_budget("quick"), duration=0.5), "duration"),
    ("gait_budget", lambda: gait_budget(2), "scale"),
    ("search", lambda: search({"terrains": ("ice",)}), "budget"),
    ("walk_batch", lambda: walk_batch("tripod", "lava", [0], 2.0), "lava"),
    ("walk_batch", lambda: walk_batch("tripod", "ice", [0], float("nan")), "duration"),
    ("summarise", lambda: summarise(np.zeros((3, 4)), 5.0), "metrics"),
    ("best_per_terrain", lambda: best_per_terrain(np.zeros((3, 4)), "tripod"), "summary"),
    ("evaluate_courses", lambda: ev.evaluate_courses({"k": _clf()}, ()), "runs"),
    ("evaluate_courses", lambda: ev.evaluate_courses({"k": None}, ["x"]), "clfs"),
    ("detection_times", lambda: ev.detection_times(np.array([0.5, 1.0]), np.array([0, 1])), "pred"),
    ("tick_time", lambda: ev.tick_time(_clf(), None), "run"),
    ("prune_online", lambda: prune_online(_clf(), (np.zeros(3),)), "data"),
    ("FilteredSwitching", lambda: FilteredSwitching([("ice", "wave")], {}), "table"),
    ("FilteredSwitching", lambda: FilteredSwitching({"ice": "gallop"}, {}), "gallop"),
    ("FilteredSwitching", lambda: FilteredSwitching({"basalt": "wave"}, {}), "basalt"),
    (
        "FilteredSwitching",
        lambda: FilteredSwitching({"ice": "wave"}, {"tripod": _clf(), "wave": 7}),
        "wave",
    ),
    ("FilteredSwitching", lambda: FilteredSwitching({"ice": "wave"}, ["tripod"]), "classifiers"),
    ("FilteredSwitching", lambda: FilteredSwitching({}, {"tripod": _clf()}), "table"),
    (
        "FilteredSwitching",
        lambda: FilteredSwitching({"ice": "wave"}, {"tripod": _clf()}, dwell=-2),
        "dwell",
    ),
    ("Oracle", lambda: Oracle({"ice": "wave"}, None), "layout"),
    ("Oracle", lambda: Oracle({"ice": 3}, walk_layout("ice", 2.0)), "gait 3"),
]


@pytest.mark.parametrize("call, match", [e[1:] for e in EDGES], ids=[e[0] for e in EDGES])
def test_the_newer_objects_refuse_bad_input_at_their_edges(call, match):
    with pytest.raises(BAD, match=match):
        call()


def test_valid_input_of_other_types_still_works():
    Patch("ice", np.float32(0), np.int64(2), 0, 2.0)
    CourseLayout([Patch("ice", -3, 3, -3, 3)], np.array([0.5, 0.0]), np.float64(0.1), 2.0)
    Gait("g", offsets=np.array([0, 0.5, 0, 0.5, 0, 0.5]), p1=np.float32(0.4))
    st = _clf().stepper()
    for k in range(10):
        out = st.step(list(np.zeros(24)), np.float32(np.pi) if k % 2 else -np.pi)
    assert out is not None and st.forward(list(np.zeros(240))).shape == (14,)
    FilteredSwitching({"ice": "wave"}, {"tripod": _clf(), "wave": _clf()}, dwell=np.float32(2))


# ---- courses: the ground under the path, checked exactly ---------------------------------------


@pytest.mark.parametrize(
    "patches, start, heading",
    [
        # a 5 mm gap across the path (sampling every 5 cm stepped over such gaps)
        ([("ice", -1, 1.2, -2, 2), ("rock", 1.205, 6, -2, 2)], (0.0, 0.0), 0.0),
        # walking along y over a 1 cm gap
        ([("mud", -2, 2, -1, 0.8), ("snow", -2, 2, 0.81, 6)], (0.0, 0.0), np.pi / 2),
        # a missing corner crossed diagonally
        (
            [("ice", -1, 1, -1, 1), ("rock", 1, 6, -1, 1), ("foam", -1, 1, 1, 6)],
            (0.0, 0.0),
            np.pi / 4,
        ),
        # a hole in a checkerboard of patches
        (
            [
                ("ice", x, x + 1, y, y + 1)
                for x in range(-1, 5)
                for y in range(-2, 2)
                if (x, y) != (2, -1)
            ],
            (0.0, -0.2),
            0.0,
        ),
    ],
    ids=["gap across", "gap along y", "missing corner", "hole"],
)
def test_a_layout_with_a_gap_under_the_path_is_refused(patches, start, heading):
    with pytest.raises(ValueError, match="off the ground.*no ground at"):
        CourseLayout(tuple(Patch(*p) for p in patches), start, heading, 20.0)


def test_touching_patches_and_strip_courses_are_accepted():
    CourseLayout(
        (Patch("ice", -1, 1.2, -2, 2), Patch("rock", 1.2, 6, -2, 2)), (0.0, 0.0), 0.0, 20.0
    )
    for seed in range(20):
        strip_course(seed, n_patches=5)


# ---- controllers --------------------------------------------------------------------------------


class _Returns(GaitController):
    gaits = ("tripod", "tetrapod")

    def __init__(self, value, initial=0):
        self.value, self.initial = value, initial

    def reset(self):
        pass

    def choose(self, tick, values, extras, phase):
        return self.value


@pytest.fixture(scope="module")
def layout():
    return walk_layout("carpet", 1.0)


@pytest.mark.parametrize(
    "value, error",
    [
        (1.0, TypeError),
        (np.float32(0), TypeError),
        ("tetrapod", TypeError),
        (False, TypeError),
        (np.array([1]), TypeError),
        (2, ValueError),
        (-2, ValueError),
    ],
    ids=repr,
)
def test_a_controller_must_return_an_integer_index(layout, value, error):
    with pytest.raises(error, match="controller chose gait .* at tick 0.*controller.gaits"):
        simulate_course(layout, 0, controller=_Returns(value))


@pytest.mark.parametrize("initial", [0.0, "tripod", None, 5], ids=repr)
def test_a_controller_initial_gait_is_an_index(layout, initial):
    with pytest.raises(BAD, match="controller.initial"):
        simulate_course(layout, 0, controller=_Returns(0, initial))


def test_simulate_course_checks_controller_options_and_layout(layout):
    with pytest.raises(TypeError, match="controller must be a GaitController"):
        simulate_course(layout, 0, controller="oracle")
    with pytest.raises(TypeError, match="options"):
        simulate_course(layout, 0, options={"random_phase": True})
    with pytest.raises(TypeError, match="keep_trajectory"):
        simulate_course(layout, 0, keep_trajectory=None)
    other = walk_layout("carpet", 1.0, heading=0.3)  # the same ground, another heading
    with pytest.raises(ValueError, match="knows the course"):
        simulate_course(other, 0, controller=Oracle({"carpet": "wave"}, layout))
    run = simulate_course(layout, 0, controller=_Returns(np.int64(1)), keep_trajectory=False)
    assert run.gaits == ("tripod", "tetrapod") and (run.gait_index[1:] == 1).all()
