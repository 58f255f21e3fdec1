"""The gait study on the physics profiles: the candidates on another profile, the ablation."""

from dataclasses import replace

import pytest

from thesislib.experiments.gait import budget as gb
from thesislib.experiments.gait import choice
from thesislib.experiments.gait import profiles as gp


@pytest.fixture(autouse=True)
def _own_data_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("THESIS_DATA_DIR", str(tmp_path / "data"))


def _tiny():
    return replace(gb.gait_budget("quick"), terrains=("concrete", "sand"), seeds=2,
                   duration=4.0, piece=4.0, search_duration=3.0, ablation_seeds=1)  # fmt: skip


def test_profile_options_keep_the_protocol_and_refuse_unknown_profiles():
    o = gp.profile_options("field")
    assert o.physics == "field" and o.random_phase and o.sensor_noise == 0.01
    from thesislib.sim import REALISTIC_OPTIONS

    assert gp.profile_options("lpzrobots") == REALISTIC_OPTIONS
    with pytest.raises(ValueError, match="unknown physics profile 'mars'"):
        gp.profile_options("mars")


def test_candidates_on_another_profile_and_the_ablation():
    b = _tiny()
    field = choice.gait_study(b, options=gp.profile_options("field"))
    assert field.physics == "field" and set(field.summary.terrain) == {"concrete", "sand"}
    lpz = gp.on_profile(field, b, "lpzrobots")
    assert lpz.physics == "lpzrobots" and list(lpz.gaits) == list(field.gaits)
    assert set(lpz.training) == set(field.gaits)  # pieces for its classifiers
    # the same gaits and seeds; the hard terrain's walks differ only by the servos
    w = lpz.walks.merge(field.walks, on=["terrain", "gait", "seed"], suffixes=("_l", "_f"))
    assert len(w) == len(field.walks)
    sand = w[w.terrain == "sand"]
    assert (sand.electrical_l != sand.electrical_f).all()
    parts = {p: gp.on_profile(field, b, p, seeds=1, pieces=False)
             for p in ("field_servos", "field_ground")}  # fmt: skip
    assert all(not s.training for s in parts.values())
    abl = gp.ablation({"lpzrobots": lpz, "field": field} | parts, 1)
    t = abl["table"]
    assert list(t.index) == list(gp.ABLATION)
    assert (t.walks == len(field.gaits) * len(b.terrains)).all()  # the first seed of each
    # the datasheet servos never run beyond their own line (up to the ground driving a joint)
    assert t.loc["field_servos", "beyond"] < t.loc["lpzrobots", "beyond"] + 1e-3
    with pytest.raises(ValueError, match="missing \\['field_ground'\\]"):
        gp.ablation({"lpzrobots": lpz, "field": field, "field_servos": parts["field_servos"]}, 1)


def test_a_mission_walk_stopped_early_has_the_whole_walks_outcome():
    from thesislib.experiments.gait import controllers, mission
    from thesislib.sim import REALISTIC_OPTIONS, simulate_course

    m = mission.mission(60_002, 2, ("concrete", "mud"))
    table = {"concrete": "tripod_fast", "mud": "tripod"}
    early = []
    for gait, make in (("tripod_fast", None), (None, lambda lay: controllers.Oracle(table, lay))):
        run, out, _ = mission._walk_to_end(m, REALISTIC_OPTIONS, gait=gait, make=make)
        full = simulate_course(m.layout, m.seed, REALISTIC_OPTIONS, gait=gait,
                               controller=None if make is None else make(m.layout),
                               keep_trajectory=False)  # fmt: skip
        assert out == mission.mission_outcome(full, m)
        early.append(len(run.truth) < len(full.truth))
    assert early[0]  # the fast gait's walk finished within the first try: stopped early
