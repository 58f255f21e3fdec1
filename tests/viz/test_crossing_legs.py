"""The crossing recording's per-leg beliefs: one series per leg, in a plot of their own."""

import numpy as np
import pytest

from thesislib.robot.sensors import LEGS
from thesislib.sim import REALISTIC_OPTIONS, CourseLayout, Patch, simulate_course
from thesislib.terrains import TERRAIN_NAMES
from thesislib.viz.recording import read_rrd, record_crossing


def test_the_legs_beliefs_are_logged_per_leg(tmp_path):
    layout = CourseLayout(
        (Patch("ice", 0.0, 0.55, -1.0, 1.0), Patch("rock", 0.55, 2.0, -1.0, 1.0)),
        start=(0.45, 0.0),
        heading=0.0,
        duration=4.0,
    )
    run = simulate_course(layout, 2, REALISTIC_OPTIONS)
    n = len(run.truth)
    rng = np.random.default_rng(0)
    legs = rng.dirichlet(np.ones(14), size=(n, 6))
    legs[:10] = np.nan  # no stride yet
    legs[:25, 3] = np.nan  # one leg later than the others
    belief = np.full((n, 14), 1 / 14)
    path = record_crossing(run, None, tmp_path / "legs.rrd", probs=belief, probs_label="belief",
                           leg_beliefs=legs)  # fmt: skip
    rec = read_rrd(path)
    for k, leg in enumerate(LEGS):
        got = np.array([v[0] for v in rec[f"/legs/{leg}"]["Scalars:scalars"]])
        want = legs[:, k][np.isfinite(legs[:, k]).all(axis=1)].argmax(axis=1)
        np.testing.assert_array_equal(got, want)
    # the legs' plot shows terrain indices: the course panel names every index it shows
    legend = rec["/terrain/legend"]["TextDocument:text"][0][0]
    named = {int(k) for k in legs[np.isfinite(legs).all(axis=2)].argmax(axis=1)}
    for k in named:
        assert f"**{k}** {TERRAIN_NAMES[k]}" in legend
    with pytest.raises(ValueError, match="leg_beliefs must be"):
        record_crossing(run, None, path, probs=belief, leg_beliefs=legs[:, :5])
