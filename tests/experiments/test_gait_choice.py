"""Gait choice: the cost rules, the intervals, the search's pieces, the controllers, the missions."""

from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from thesislib.experiments.gait import budget as gb
from thesislib.experiments.gait import controllers as gc
from thesislib.experiments.gait import mission as gm
from thesislib.experiments.gait import search as gs
from thesislib.experiments.gait import stats as st
from thesislib.experiments.gait import walks as gw
from thesislib.experiments.online.classifier import OnlineClassifier
from thesislib.nn import FeedForwardNetwork
from thesislib.robot.gaits import GAITS
from thesislib.sim import REALISTIC_OPTIONS
from thesislib.sim.course import MAX_SPEED, NOMINAL_SPEED, CourseLayout, Patch
from thesislib.sim.walk import simulate_course
from thesislib.terrains import TERRAIN_NAMES


@pytest.fixture(autouse=True)
def _own_data_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("THESIS_DATA_DIR", str(tmp_path / "data"))


# ---------------------------------------------------------------------------------------------
# statistics
# ---------------------------------------------------------------------------------------------


def test_a_failed_walk_pays_its_energy_and_delivers_nothing():
    est, lo, hi = st.ratio_interval([100.0, 100.0, 50.0], [1.0, 1.0, 0.0], key=("x",))
    assert est == pytest.approx(250.0 / 2.0)
    assert lo <= est <= hi
    assert st.ratio_interval([100.0, 100.0, 50.0], [1.0, 1.0, 0.0], key=("x",)) == (est, lo, hi)
    assert st.ratio_interval([5.0, 5.0], [0.0, 0.0])[0] == np.inf
    with pytest.raises(ValueError, match="den finite and >= 0"):
        st.ratio_interval([1.0], [-1.0])


def test_poisson_interval_is_garwoods():
    r, lo, hi = st.poisson_interval(0, 2.0)
    assert r == 0 and lo == 0 and hi == pytest.approx(3.6889 / 2, rel=1e-4)
    r, lo, hi = st.poisson_interval(10, 1.0)
    assert (lo, hi) == pytest.approx((4.7954, 18.3904), rel=1e-4)
    assert np.isnan(st.poisson_interval(1, 0.0)[0])


def _summary(rows):
    return pd.DataFrame(rows, columns=["terrain", "gait", "cost", "cost_lo", "cost_hi"])


def test_distinct_best_counts_gaits_clearly_best_on_two_terrains():
    rows = []
    for t, winner in zip("abcdefg", "AABBCCA", strict=True):
        for g in "ABC":
            c = 1.0 if g == winner else 2.0
            rows.append((t, g, c, c - 0.1, c + 0.1))
    k, wins = st.distinct_best(_summary(rows))
    assert k == 3 and wins == {"A": ["a", "b", "g"], "B": ["c", "d"], "C": ["e", "f"]}
    # C's two wins overlap B there: C drops out, and then B still holds its own two
    rows = [r if not (r[0] in "ef" and r[1] == "B") else (r[0], "B", 1.1, 0.95, 1.2) for r in rows]
    k, wins = st.distinct_best(_summary(rows))
    assert k == 2 and set(wins) == {"A", "B"}


# ---------------------------------------------------------------------------------------------
# the fall rule and the mission rule on a made-up walk
# ---------------------------------------------------------------------------------------------


def _fake_run(n=60, fall=None, speed=0.05, off=None, heading=0.0):
    z = np.ones((n, 3))
    if fall is not None:
        z[fall:, 2] = 0.3  # tilted beyond 60 degrees
    pos = np.zeros((n, 3))
    pos[:, 0] = 0.4 + speed * 0.1 * np.arange(n)
    truth = np.zeros(n, int)
    if off is not None:
        truth[off:] = -1
    parts = np.tile([2.0, 1.0, 0.5], (n, 1))
    return SimpleNamespace(
        layout=SimpleNamespace(heading=heading),
        truth=truth,
        reason=3 if fall is not None else 0,
        sound_ticks=n,
        extras={
            "trunk_zaxis": z,
            "trunk_pos": pos,
            "foot_pos": np.zeros((n, 18)),
            "foot_depth": np.ones((n, 6)),
            "actuator_force": np.ones((n, 18)),
        },
        electrical_parts=parts,
        electrical=parts.sum(axis=1),
        energy=np.full(n, 0.7),
        beyond_envelope=np.zeros(n),
        gait_index=np.zeros(n, np.int16),
    )


def test_walk_metrics_stop_at_a_fall():
    ok = gw.walk_metrics(_fake_run())
    assert not ok["failed"] and ok["end_tick"] == 60
    assert ok["electrical"] == pytest.approx(3.5 * 40) and ok["copper"] == pytest.approx(80)
    assert ok["distance"] == pytest.approx(0.05 * 0.1 * 39)
    assert ok["walked"] == pytest.approx(ok["distance"])
    # progress counts along the start heading only: across it nothing, backwards nothing
    assert gw.walk_metrics(_fake_run(heading=np.pi / 2))["distance"] == pytest.approx(0, abs=1e-12)
    back = gw.walk_metrics(_fake_run(heading=np.pi))
    assert back["distance"] == 0 and back["walked"] == pytest.approx(ok["walked"])
    fell = gw.walk_metrics(_fake_run(fall=45))
    assert fell["fell"] and fell["failed"] and fell["end_tick"] == 45
    assert fell["electrical"] == pytest.approx(3.5 * 25)
    off = gw.walk_metrics(_fake_run(off=30))
    assert off["off"] and off["failed"] and not off["fell"]


def _mission():
    layout = CourseLayout(
        (Patch("concrete", 0.0, 1.0, -2, 2), Patch("ice", 1.0, 30.0, -2, 2)), (0.4, 0.0), 0.0, 6.0
    )
    return gm.Mission(layout, finish=1.0, distance=0.6, seed=1)


def test_mission_outcome():
    m = _mission()
    # 0.05 m/s from x 0.4: the finish line at x 1.0 after 120 ticks; the budget is 60 ticks
    assert gm.mission_outcome(_fake_run(60), m)["outcome"] == "timeout"
    fast = gm.mission_outcome(_fake_run(60, speed=1.0), m)  # 0.1 m a tick: finish at tick 6
    assert fast["finished"] and fast["end_tick"] == 7 and fast["delivered"] == 0.6
    assert fast["electrical"] == pytest.approx(3.5 * 7)
    fell = gm.mission_outcome(_fake_run(60, speed=1.0, fall=3), m)
    assert fell["outcome"] == "fell" and fell["delivered"] == 0 and fell["end_tick"] == 3
    tie = gm.mission_outcome(_fake_run(60, speed=1.0, fall=6), m)
    assert tie["outcome"] == "fell"  # at one tick, a failure beats the finish line


def test_missions_have_a_finish_line_and_a_time_budget():
    m = gm.mission(5, 4)
    assert len(m.layout.patches) == 5  # four counted strips and a run-out
    assert m.finish == m.layout.patches[3].x1
    assert m.distance == pytest.approx(m.finish - m.layout.start[0])
    assert m.budget >= gm.TIME_FACTOR * m.distance / NOMINAL_SPEED - 1e-9
    assert m.layout.patches[4].x1 >= m.layout.start[0] + max(MAX_SPEED, gw.SPEED_BOUND) * m.budget
    assert gm.mission(5, 4) == m


# ---------------------------------------------------------------------------------------------
# the search
# ---------------------------------------------------------------------------------------------


def test_gaits_of_the_search_space_and_bad_parameters():
    g = gs.make_gait(1.234, 0.5, 0.3, "wave")
    assert g.name == "wave-f1.23-a0.50-l0.30" and g.frequency == 1.23
    assert gs.pattern_of(g) == "wave" and gs.pattern_of(GAITS["tetrapod"]) == "tetrapod"
    with pytest.raises(ValueError, match=r"frequency must be a finite number in \[0.6, 2.5\]"):
        gs.make_gait(0.5, 0.5, 0.3, "tripod")  # below the CPG's oscillating range
    with pytest.raises(ValueError, match="p2 must be"):
        gs.make_gait(1.0, 0.5, 1.5, "tripod")
    with pytest.raises(ValueError, match="unknown pattern 'gallop'"):
        gs.make_gait(1.0, 0.5, 0.3, "gallop")


def test_initial_population_is_seeded_and_holds_the_named_gaits():
    b = gb.gait_budget("full")
    a, c = gs.initial_population(b), gs.initial_population(b)
    assert [g.name for g in a] == [g.name for g in c]
    assert [g.name for g in a[: len(GAITS)]] == list(GAITS)
    assert len(a) == len(GAITS) + b.initial
    f = np.array([g.frequency for g in a[len(GAITS) :]])
    # a Latin hypercube: one sample in every stratum of the frequency range
    strata = np.floor((f - 0.6) / (2.5 - 0.6) * b.initial).clip(0, b.initial - 1)
    assert len(set(strata)) >= b.initial - 1  # rounding to 0.01 may move one across a border


def test_candidates_add_the_screened_gait_that_saves_most():
    gaits = {n: GAITS[n] for n in ("tripod", "wave", "tetrapod", "tripod_long")}
    cost = {"tripod": (5, 5, 5), "tripod_long": (3, 3, 3), "wave": (1, 4, 9), "tetrapod": (4, 4, 1)}
    terrains = ("ice", "mud", "rock")
    rows = [{"terrain": t, "gait": g, "electrical": 10.0 * c[i], "delivered": 10.0}
            for g, c in cost.items() for i, t in enumerate(terrains)]  # fmt: skip
    # a second walk of wave on ice that fell: its energy counts, its metres do not
    rows.append({"terrain": "ice", "gait": "wave", "electrical": 10.0, "delivered": 0.0})
    screened = ("tripod_long", "wave", "tetrapod")
    res = gs.SearchResult(pd.DataFrame(rows), gaits, {gs.ALL: "tripod_long"}, terrains, screened)
    assert res.costs().loc["wave", "ice"] == pytest.approx(2.0)
    b = gb.GaitBudget(**{**gb.gait_budget("quick").__dict__, "candidates": 4})
    # after tripod and tripod_long (3 everywhere): tetrapod saves 2 on rock, wave 1 on ice
    assert gs.candidates(res, b) == ["tripod", "tripod_long", "tetrapod", "wave"]
    only = gs.SearchResult(res.walks, gaits, res.winners, terrains, ("tripod_long",))
    assert gs.candidates(only, b) == ["tripod", "tripod_long"]  # unscreened gaits are not picked


def test_budget_refuses_bad_counts():
    q = gb.gait_budget("quick").__dict__
    with pytest.raises(ValueError, match="unknown terrain"):
        gb.GaitBudget(**{**q, "terrains": ("concrete", "lava")})
    with pytest.raises(ValueError, match="unknown gait 'gallop'"):
        gb.GaitBudget(**{**q, "named_gaits": ("tripod", "gallop")})
    with pytest.raises(ValueError, match="dwells"):
        gb.GaitBudget(**{**q, "dwells": (-1.0,)})


# ---------------------------------------------------------------------------------------------
# controllers
# ---------------------------------------------------------------------------------------------


def _always(terrain: str, window: int = 5) -> OnlineClassifier:
    """A classifier that predicts ``terrain`` whatever it sees."""
    net = FeedForwardNetwork([240, 2, 14], seed=0)
    net.weights[0][:] = 0
    net.weights[1][:] = 0
    net.biases[1][:] = -5.0
    net.biases[1][TERRAIN_NAMES.index(terrain)] = 5.0
    return OnlineClassifier(net, np.zeros(240), np.ones(240), window=window)


def _ticks(ctl, n):
    ctl.reset()
    rng = np.random.default_rng(0)
    extras = {k: np.zeros(c) for k, c in (("actuator_force", 18), ("imu_accel", 3))}
    phase = (0.1 * np.arange(n) + np.pi) % (2 * np.pi) - np.pi  # radians in [-pi, pi)
    return [ctl.choose(k, rng.random(24), extras, phase[k]) for k in range(n)]


def test_switching_follows_the_filtered_belief_and_holds_the_dwell():
    table = {"ice": "wave", "rock": "tripod"}
    clfs = {"tripod": _always("ice"), "wave": _always("rock")}
    ctl = gc.FilteredSwitching(table, clfs, dwell=1.0)
    assert [g.name for g in ctl.gaits] == ["tripod", "wave"]
    picks = _ticks(ctl, 40)
    # tripod's window (5 ticks) fills at tick 4: its first output already moves the belief
    assert picks[:4] == [0] * 4 and picks[4] == 1
    # wave's classifier says rock: its window refills (first output at tick 9); its outputs pull
    # the belief over within a few ticks, but the dwell asks for 10 ticks of them: tick 18
    assert picks.index(0, 5) == 9 + 10 - 1
    assert ctl.log[0][1:] == ("ice", "wave") and ctl.log[1][1:] == ("rock", "tripod")
    assert np.isnan(ctl.beliefs[0]).all() and np.isclose(ctl.beliefs[4].sum(), 1.0)
    long = gc.FilteredSwitching(table, clfs, dwell=3.0)
    assert _ticks(long, 60).index(0, 5) == 9 + 30 - 1
    free = gc.FilteredSwitching(table, clfs, dwell=0.0)  # the belief alone decides
    assert 9 <= _ticks(free, 40).index(0, 5) < 9 + 10 - 1


def test_switching_controller_bad_input():
    clfs = {"tripod": _always("ice"), "wave": _always("rock")}
    with pytest.raises(ValueError, match="dwell must be a finite number of seconds >= 0"):
        gc.FilteredSwitching({"ice": "wave"}, clfs, dwell=-1.0)
    with pytest.raises(ValueError, match="no classifier"):
        gc.FilteredSwitching({"ice": "tetrapod"}, clfs)
    with pytest.raises(ValueError, match="unknown terrain"):
        gc.FilteredSwitching({"lava": "wave"}, clfs)
    with pytest.raises(ValueError, match="unknown gait 'gallop'"):
        gc.FilteredSwitching({"ice": "gallop"}, clfs)


def test_the_oracle_knows_its_course_only():
    strips = (Patch("concrete", 0.0, 0.8, -2, 2), Patch("ice", 0.8, 4.0, -2, 2))
    layout = CourseLayout(strips, (0.4, 0.0), 0.0, 2.0)
    other = CourseLayout(strips, (0.45, 0.0), 0.0, 2.0)
    table = {"concrete": "wave", "ice": "tripod"}
    oracle = gc.Oracle(table, layout)
    assert oracle.gaits[oracle.initial].name == "wave"  # it starts with its terrain's gait
    run = simulate_course(layout, 3, REALISTIC_OPTIONS, controller=oracle, keep_trajectory=False)
    assert set(run.gait_index) == {oracle.initial}
    with pytest.raises(ValueError, match="this oracle knows the course"):
        simulate_course(other, 3, REALISTIC_OPTIONS, controller=oracle)


def test_choice_gain_of_a_table_against_a_fixed_gait():
    rows = []
    for t, costs in (("ice", {"A": 1.0, "B": 2.0}), ("mud", {"A": 3.0, "B": 1.0})):
        for g, c in costs.items():
            for s in range(5):
                e = c * 1e3 * (1 + 0.01 * s)
                rows.append({"terrain": t, "gait": g, "electrical": e, "distance": 1.0,
                             "failed": False})  # fmt: skip
    m = pd.DataFrame(rows)
    g = st.choice_gain(m, {"ice": "A", "mud": "B"}, "A")
    # table: (1 + 1) / 2 against A everywhere: (1 + 3) / 2, both x 1.02 (the seeds' mean)
    assert g["table_cost"] == pytest.approx(1.02) and g["fixed_cost"] == pytest.approx(2.04)
    assert g["gain"] == pytest.approx(0.5) and g["gain_lo"] <= 0.5 <= g["gain_hi"]
    same = st.choice_gain(m, {"ice": "A", "mud": "A"}, "A")
    assert same["gain"] == 0 and same["gain_lo"] == same["gain_hi"] == 0
    with pytest.raises(ValueError, match="no walks of gait 'C'"):
        st.choice_gain(m, {"ice": "C"}, "A")
