"""Faults on the surfaces built last: each refused at its entry point, naming input and value.

One test per root cause, with values other than the issue's examples: bools, strings and NaN
where a number is meant (the shared ``thesislib.checks``), a string where a sequence of names
is meant, a belief that is no distribution, metadata JSON cannot hold, a recording folder that
cannot be written, the runner's inputs (no notebook, a broken notebook, an ``--out`` that is
no folder).
"""

from __future__ import annotations

import datetime
import json
import os
import subprocess
import sys
import textwrap
import time
import types
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from thesislib import store
from thesislib.experiments.gait.budget import GAIT_BUDGETS
from thesislib.experiments.gait.search import make_gait
from thesislib.experiments.gait.walks import walk_layout, walk_metrics
from thesislib.experiments.online.filtering import (
    TerrainFilter,
    debounce,
    evidence_weight,
    majority,
)
from thesislib.robot.gaits import GAITS
from thesislib.robot.servo import SERVO, ServoDatasheet, beyond_envelope, servo_power

# ---- numbers: no bools, no strings, no NaN; any numpy number -------------------------------


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"n_classes": "14"}, r"n_classes must be an integer >= 2, got '14'"),
        ({"n_classes": 3.0}, r"n_classes must be an integer >= 2, got 3.0"),
        ({"hazard": np.nan}, r"hazard must be a finite number in \(0, 1\), got nan"),
        ({"evidence": True}, r"evidence must be a finite number in \(0, 1\], got True \(a bool"),
        ({"floor": np.False_}, r"floor must be a finite number in \(0, 1\), got (np\.)?False"),
    ],
)
def test_the_filter_refuses_bad_parameters_by_name(kw, match):
    args = {"n_classes": 5, "hazard": 0.01, **kw}
    with pytest.raises(ValueError, match=match):
        TerrainFilter(**args)


def test_the_filter_takes_numpy_numbers():
    f = TerrainFilter(np.int64(4), np.float32(0.02), np.float32(0.5))
    assert f.n_classes == 4 and isinstance(f.hazard, float)


@pytest.mark.parametrize(
    "outputs, match",
    [
        (None, r"outputs must be an array of finite numbers of shape \(4,\); got NoneType"),
        (["x"] * 4, r"outputs must be an array .*got list of dtype <U1"),
        ([[0.1, 0.2], [0.3, 0.4]], r"outputs must have shape \(4,\), got \(2, 2\)|of shape \(4,\)"),
        ([0.1, np.inf, 0.2, 0.3], r"outputs must be an array of finite numbers.*index \(1,\)"),
        (np.array([0.1, np.nan, 0.2, 0.3]), r"outputs must be finite"),
        ([1e308, 1e308, 0.5, 0.1], r"outputs must be small enough to sum to a finite number"),
        ([0.5, -0.1, 0.3, 0.3], r"outputs must be >= 0"),
    ],
)
def test_the_filter_names_bad_outputs(outputs, match):
    f = TerrainFilter(4, 0.01)
    with pytest.raises(ValueError, match=match), np.errstate(over="ignore"):
        f.update(outputs)
    assert np.allclose(f.belief_, 0.25)  # nothing changed


@pytest.mark.parametrize(
    "belief, match",
    [
        (np.full(4, np.inf), r"belief_ must be an array of finite numbers .*infinite"),
        (np.ones(6) / 6, r"belief_ .*shape \(4,\).*got shape \(6,\)"),
        ([0.6, 0.6, -0.1, -0.1], r"belief_ .*each >= 0; got a minimum of -0.1"),
        ([0.5, 0.5, 0.5, 0.5], r"belief_ must sum to 1 .*got sum 2.0"),
        ("uniform", r"belief_ must be an array"),
    ],
)
def test_a_belief_set_from_outside_must_be_a_distribution(belief, match):
    f = TerrainFilter(4, 0.01)
    with pytest.raises(ValueError, match=match):
        f.belief_ = belief
    f.belief_ = [0.7, 0.1, 0.1, 0.1]  # a distribution is taken (as a copy)
    assert f.update([0.25] * 4).argmax() == 0


@pytest.mark.parametrize("bad", [np.nan, -1e-3])
def test_a_belief_changed_in_place_is_checked_on_update(bad):
    f = TerrainFilter(4, 0.01)
    f.update([0.4, 0.3, 0.2, 0.1])
    f.belief_[3] = bad
    with pytest.raises(ValueError, match=r"belief_ must be a probability per class.*reset\(\)"):
        f.update([0.4, 0.3, 0.2, 0.1])
    f.reset()
    assert np.isfinite(f.update([0.4, 0.3, 0.2, 0.1])).all()


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: evidence_weight(None), r"window_ticks must be a finite number >= 1, got None"),
        (lambda: debounce(np.array([1, 1, 2]), "3"), r"k must be a finite number >= 1, got '3'"),
        (lambda: majority(np.array([1, 1, 2]), 2.5), r"window must be a positive integer, got 2.5"),
        (lambda: make_gait(True, 0.3, 0.3, "tripod"),
         r"frequency must be a finite number in \[0.6, 2.5\], got True \(a bool"),
    ],
)  # fmt: skip
def test_the_decision_rules_and_the_gait_space_refuse_what_is_no_count_or_number(call, match):
    with pytest.raises(ValueError, match=match):
        call()


DATASHEET = {"name": "test servo", "source": "a datasheet", "voltage": 12.0, "stall_torque": 4.0,
             "stall_current": 2.0, "no_load_speed": 6.0, "standby_current": 0.05}  # fmt: skip


@pytest.mark.parametrize(
    "field, value, error, match",
    [
        ("stall_torque", np.True_, ValueError, r"stall_torque must be a finite number > 0, got "),
        ("no_load_speed", "6.0", ValueError, r"no_load_speed must be a finite number > 0, got '6"),
        ("standby_current", np.nan, ValueError, r"standby_current must be a finite number >= 0"),
        ("voltage", None, ValueError, r"voltage must be a finite number > 0, got None"),
        ("name", None, TypeError, r"a servo's name must be a string, got NoneType"),
        ("source", 3, TypeError, r"source must be a string"),
    ],
)
def test_a_servo_datasheet_refuses_what_is_no_number(field, value, error, match):
    with pytest.raises(error, match=match):
        ServoDatasheet(**{**DATASHEET, field: value})


def test_a_servo_datasheet_takes_numpy_numbers():
    s = ServoDatasheet(**{**DATASHEET, "voltage": np.float32(12.0), "stall_current": np.int32(2)})
    assert s.voltage == 12.0 and s.resistance == 6.0


@pytest.mark.parametrize("servo", ["Dynamixel EX-106+", 18.5, {"voltage": 18.5}])
def test_the_power_model_names_a_servo_that_is_no_datasheet(servo):
    for fn in (servo_power, beyond_envelope):
        with pytest.raises(TypeError, match=r"servo must be a ServoDatasheet"):
            fn(np.zeros((2, 18)), np.zeros((2, 18)), servo)


@pytest.mark.parametrize("where", ["torque", "velocity"])
@pytest.mark.parametrize("bad", [np.nan, -np.inf])
def test_a_non_finite_operating_point_is_refused_not_counted_inside(where, bad):
    tau, omega = np.ones((3, 18)), np.ones((3, 18))
    (tau if where == "torque" else omega)[1, 7] = bad
    with pytest.raises(ValueError, match=rf"{where} must be an array of finite numbers.*\(1, 7\)"):
        beyond_envelope(tau, omega, SERVO)
    with pytest.raises(ValueError, match=rf"{where} must be an array of finite numbers"):
        servo_power(tau, omega, SERVO)


@pytest.mark.parametrize("gait", ["wave", "tetrapod", "tripod_fast"])
@pytest.mark.parametrize("bad", [np.inf, np.nan])
def test_a_gait_refuses_non_finite_cpg_outputs(gait, bad):
    o = np.full((5, 2), 0.3)
    o[2, 1] = bad
    with pytest.raises(ValueError, match=r"outputs must be an array of finite numbers of shape"):
        GAITS[gait].commands(o)
    with pytest.raises(ValueError, match=r"outputs must be an array .*got str"):
        GAITS[gait].commands("o1 o2")


@pytest.mark.parametrize(
    "args, match",
    [
        (("mud", 0), r"duration must be a finite number in \(0, 3600\], got 0"),
        (("mud", "20"), r"duration must be a finite number in \(0, 3600\], got '20'"),
        (("mud", 7200.0), r"duration must be a finite number in \(0, 3600\], got 7200.0"),
        (("mud", np.inf), r"duration .*got inf"),
        (("mud", 20, 0.0, 0.0), r"speed must be a finite number > 0, got 0.0"),
        (("mud", 20, 0.0, np.nan), r"speed must be a finite number > 0, got nan"),
        (("mud", 20, "north"), r"heading must be a finite number, got 'north'"),
    ],
)
def test_a_walk_names_its_bad_duration_speed_or_heading(args, match):
    with pytest.raises(ValueError, match=match):
        walk_layout(*args)


@pytest.mark.parametrize("settle", [-0.5, np.inf, "2", None])
def test_walk_metrics_names_a_bad_settle(settle):
    run = types.SimpleNamespace(truth=np.zeros(100))
    with pytest.raises(ValueError, match=r"settle must be a finite number >= 0, got"):
        walk_metrics(run, settle)


@pytest.mark.parametrize(
    "kw, error, match",
    [
        ({"terrains": "grass"}, TypeError, r"terrains must be a sequence of terrain names, got "
                                           r"the string 'grass': a string is not read as its "
                                           r"letters; pass \('grass',\)"),
        ({"named_gaits": "wave"}, TypeError, r"named_gaits must be a sequence of gait names"),
        ({"dwells": 12}, ValueError, r"dwells must be a sequence of finite numbers in \[0, 600\], "
                                     r"got 12"),
        ({"dwells": np.float64(4.0)}, ValueError, r"dwells must be a sequence"),
        ({"dwells": (4.0, True)}, ValueError, r"dwells must be a sequence"),
    ],
)  # fmt: skip
def test_the_gait_budget_reads_no_string_as_letters_and_no_scalar_as_a_sequence(kw, error, match):
    with pytest.raises(error, match=match):
        replace(GAIT_BUDGETS["quick"], **kw)


def test_the_sweep_reads_no_string_as_letters(tmp_path, monkeypatch):
    from thesislib.sim import generate_sweep

    monkeypatch.setenv("THESIS_DATA_DIR", str(tmp_path / "data"))
    with pytest.raises(TypeError, match=r"terrains must be a sequence of terrain names, got the "
                                        r"string 'swamp'"):  # fmt: skip
        generate_sweep("quick", terrains="swamp")
    with pytest.raises(ValueError, match=r"noise_levels must be a sequence of finite numbers, got"):
        generate_sweep("quick", noise_levels=0.05)
    with pytest.raises(
        ValueError, match=r"noise_levels must be a sequence of finite numbers, got \['0.1'\]"
    ):
        generate_sweep("quick", noise_levels=["0.1"])
    assert not (tmp_path / "data").exists()


# ---- the store's metadata ---------------------------------------------------------------------


@pytest.mark.parametrize(
    "meta, match",
    [
        ({"kept": frozenset({1, 2})}, r"metadata meta\['kept'\] is frozenset"),
        ({"a": {"b": [1, {2, 3}]}}, r"metadata meta\['a'\]\['b'\]\[1\] is set"),
        (
            {"cells": np.array([1, "x"], dtype=object)},
            r"meta\['cells'\] is an array of dtype object",
        ),
        ({"when": datetime.date(2016, 6, 1)}, r"meta\['when'\] is date"),
        ({(1, 2): "pair"}, r"has the key \(1, 2\) \(tuple\)"),
    ],
)
def test_metadata_json_cannot_hold_is_named_before_anything_is_written(tmp_path, meta, match):
    path = tmp_path / "entry-0123.npz"
    with pytest.raises(TypeError, match=rf"cannot store entry-0123.npz: .*{match}"):
        store.save_entry(path, store.Entry({"v": np.zeros(2)}, meta), stage="s", key="k", version=1)
    assert not list(tmp_path.iterdir())


def test_numpy_numbers_in_metadata_are_stored_as_numbers(tmp_path):
    path = tmp_path / "entry-0123.npz"
    meta = {"n": np.int64(3), "x": np.float32(0.5), "v": np.arange(3), 7: "seven"}
    store.save_entry(path, store.Entry({"v": np.zeros(2)}, meta), stage="s", key="k", version=1)
    got = store.load_entry(path, stage="s", key="k", version=1).meta
    assert got == {"n": 3, "x": 0.5, "v": [0, 1, 2], "7": "seven"}


# ---- a recording folder that cannot be written ------------------------------------------------


@pytest.mark.parametrize("target", ["gait.rrd", "sub/deeper/gait.rrd"])
def test_a_recording_into_a_read_only_folder_fails_at_once_by_name(
    tmp_path, target, obey_file_modes
):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    code = f"""
        import time
        from thesislib.viz.recording import record_gait
        t0 = time.perf_counter()
        try:
            record_gait("snow", {str(ro / target)!r}, seed=3)
        except PermissionError as err:
            print(f"PermissionError after {{time.perf_counter() - t0:.2f}} s: {{err}}")
    """
    try:
        r = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                           text=True, timeout=120, preexec_fn=obey_file_modes)  # fmt: skip
    finally:
        ro.chmod(0o755)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "PermissionError after" in r.stdout and str(ro) in r.stdout, r.stdout + r.stderr
    seconds = float(r.stdout.split("after ")[1].split(" s")[0])
    assert seconds < 1.0, f"failed only after {seconds} s: it simulated first"
    assert list(ro.iterdir()) == []


# ---- the runner's inputs ----------------------------------------------------------------------


@pytest.fixture
def runner_env(tmp_path, monkeypatch):
    for var, sub in (("FIGURES", "figures"), ("RECORDINGS", "rec"), ("BUILD", "build")):
        monkeypatch.setenv(f"THESIS_{var}_DIR", str(tmp_path / sub))
    (tmp_path / "nb").mkdir()
    return tmp_path


def _nothing_written(root: Path) -> bool:
    return not any((root / d).exists() for d in ("figures", "build", "rec"))


@pytest.mark.parametrize(
    "name, content, match",
    [
        ("01_a.md", "# a notebook?\n", r"01_a.md is not a notebook: give a percent-format .py"),
        ("01_a.json", "{}", r"01_a.json is not a notebook"),
        ("01_a", "# %%\nx = 1\n", r"01_a is not a notebook"),
        ("01_a.ipynb", '{"cells": [', r"01_a.ipynb is not a readable notebook \(NotJSONError"),
        ("01_a.ipynb", '{"cells": 3, "metadata": {}}', r"01_a.ipynb is not a readable notebook"),
        ("01_a.ipynb", b"\x89PNG\r\n\x1a\n\x00\x00", r"cannot read the notebook .*01_a.ipynb"),
        ("01_a.py", b"# %%\nx = '\xff\xfe'\n", r"cannot read the notebook .*01_a.py"),
    ],
)
def test_the_runner_names_what_is_no_notebook_before_anything_runs(
    runner_env, capsys, name, content, match
):
    from thesislib.runner import main

    nb = runner_env / "nb" / name
    (nb.write_bytes if isinstance(content, bytes) else nb.write_text)(content)
    assert main([str(nb)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    import re

    assert re.search(match, err), err
    assert _nothing_written(runner_env)


def test_the_runner_names_a_folder_given_as_a_notebook(runner_env, capsys):
    from thesislib.runner import main

    (runner_env / "nb" / "02_b.py").mkdir()
    assert main([str(runner_env / "nb" / "02_b.py")]) == 2
    assert "02_b.py is a folder, not a notebook" in capsys.readouterr().err


@pytest.mark.parametrize("out", ["plain.txt", "plain.txt/executed", "plain.txt/a/b"])
def test_an_out_that_cannot_be_a_folder_is_named_before_anything_is_written(
    runner_env, capsys, out
):
    from thesislib.runner import main

    nb = runner_env / "nb" / "01_ok.py"
    nb.write_text("# %%\nx = 1\n")
    (runner_env / "plain.txt").write_text("not a folder")
    assert main([str(nb), "--out", str(runner_env / out)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and "--out" in err and "plain.txt is a regular file" in err
    assert _nothing_written(runner_env)


def test_the_runner_checks_every_input_from_the_command_line(runner_env):
    """The command line itself (a real process): one line per fault, nothing written."""
    good = runner_env / "nb" / "01_ok.py"
    good.write_text("# %%\nx = 1\n")
    bad = runner_env / "nb" / "02_bad.ipynb"
    bad.write_text(json.dumps({"nbformat": 4}))
    (runner_env / "f").write_text("x")
    t0 = time.monotonic()
    r = subprocess.run(
        [sys.executable, "-m", "thesislib.runner", str(good), str(bad), "--out", str(runner_env / "f")],
        capture_output=True, text=True, timeout=120, env=os.environ.copy(),
    )  # fmt: skip
    assert r.returncode == 2 and time.monotonic() - t0 < 60
    lines = [line for line in r.stderr.splitlines() if line.startswith("error:")]
    assert len(lines) == 2 and "02_bad.ipynb" in lines[0] and "--out" in lines[1], r.stderr
    assert _nothing_written(runner_env)
