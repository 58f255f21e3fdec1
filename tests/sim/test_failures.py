"""thesislib.sim.failures: failure detection on doctored rollouts."""

import numpy as np

from thesislib import sim
from thesislib.sim.batch import _draw
from thesislib.sim.model import _base


def test_failure_detection_on_doctored_rollouts():
    """The detector flags NaN, MuJoCo's instability reset, a flip and sunk feet."""
    base = _base()
    opts = sim.RunOptions()
    seeds = sim.run_seeds("concrete", 0.0, 5, 0)
    draws = [_draw("concrete", 0.0, int(s), opts, base) for s in seeds]
    phys = sim.terrain_physics(np.stack([d["features"] for d in draws]))
    runner = sim.Runner(5, 1, base=base)
    seen = {}
    orig = runner._postprocess

    def grab(draws_, phys_, state, sens):
        seen["state"], seen["sens"] = state.copy(), sens.copy()
        return orig(draws_, phys_, state, sens)

    runner._postprocess = grab
    _, _, reasons = runner.run(draws, phys, opts)
    assert (reasons == 0).all()
    state, sens = seen["state"], seen["sens"]
    state[0, 500, 3] = np.nan
    state[1, 600:, 0] -= 6.0  # time jumps back: mj_step reset the data after a warning
    sens[2, 300:, base.extra_cols["trunk_zaxis"][2]] = -0.9  # upside down
    sens[3, 100:, base.foot_cols[1, 2]] = -0.2  # a foot 20 cm below the floor
    sens[4, 995:, base.foot_cols[1, 2]] = -0.2  # only the last sample: still >= 95 valid
    _, _, reasons = orig(draws, phys, state, sens)
    assert reasons.tolist() == [1, 2, 3, 4, 0]
    assert [sim.DROP_REASONS[r - 1] for r in reasons[:4]] == list(sim.DROP_REASONS)
