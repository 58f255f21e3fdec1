import pytest

from thesislib.config import SCALES, get_scale


def test_scales_share_fields_and_full_is_thesis_protocol():
    quick, full = SCALES["quick"], SCALES["full"]
    assert type(quick) is type(full)
    assert full.runs_per_terrain == 500  # section 4.6
    assert full.observations == 10
    assert (full.mnist_train, full.mnist_val, full.mnist_test) == (50_000, 10_000, 10_000)


def test_get_scale_reads_environment(monkeypatch):
    monkeypatch.setenv("SCALE", "full")
    assert get_scale().name == "full"
    monkeypatch.setenv("SCALE", "Quick ")
    assert get_scale().name == "quick"
    monkeypatch.delenv("SCALE")
    assert get_scale().name == "quick"


def test_bad_scale_names_the_problem(monkeypatch):
    monkeypatch.setenv("SCALE", "huge")
    with pytest.raises(ValueError, match="unknown scale 'huge'"):
        get_scale()
    with pytest.raises(ValueError, match="unknown scale field"):
        get_scale("quick", runs=3)
    assert get_scale("quick", runs_per_terrain=3).runs_per_terrain == 3
