"""The runner's plan and schedule, on small notebooks: needs, side by side, outputs, times."""

import json
from pathlib import Path

import pytest

from thesislib.runner import main
from thesislib.runner.needs import STAGES, PlanError, plan, read_needs

HEADER = "# ---\n# jupyter:\n#   thesis:\n#     needs: [{needs}]\n# ---\n\n"

# a notebook that writes when it ran into its own output, logged as the figure writers do
# (thesislib.viz.style would cost a matplotlib import per kernel)
BODY = """# %%
import json, time
from thesislib.config import figures_dir
from thesislib.outputs import record_output
from thesislib.store import atomic_write_text
t0 = time.time()
{work}
for ext in ("csv", "md"):
    path = figures_dir() / "{name}_span.{{}}".format(ext)
    record_output(atomic_write_text(path, json.dumps([t0, time.time()])))
"""


def _nb(folder: Path, name: str, needs=(), work="time.sleep(1.5)") -> Path:
    path = folder / f"{name}.py"
    path.write_text(HEADER.format(needs=", ".join(needs)) + BODY.format(work=work, name=name))
    return path


@pytest.fixture
def env(tmp_path, monkeypatch):
    monkeypatch.setenv("THESIS_FIGURES_DIR", str(tmp_path / "figures"))
    monkeypatch.setenv("THESIS_RECORDINGS_DIR", str(tmp_path / "rec"))
    monkeypatch.setenv("THESIS_BUILD_DIR", str(tmp_path / "build"))
    monkeypatch.setenv("THESIS_CORES", "2")
    (tmp_path / "nb").mkdir()
    return tmp_path


def _span(folder: Path, name: str) -> tuple[float, float]:
    return tuple(json.loads((folder / "figures" / f"{name}_span.csv").read_text()))


def test_needs_are_read_from_the_jupytext_header(env):
    nb = _nb(env / "nb", "01_a", ["sweep", "00_b"])
    assert read_needs(nb) == ["sweep", "00_b"]
    plain = env / "nb" / "02_plain.py"
    plain.write_text("# %%\nx = 1\n")
    assert read_needs(plain) == []
    bad = env / "nb" / "03_bad.py"
    bad.write_text("# ---\n# jupyter:\n#   thesis:\n#     needs: 3\n# ---\n\n# %%\nx = 1\n")
    with pytest.raises(PlanError, match=r"03_bad.py: thesis.needs must be a list.*3"):
        read_needs(bad)


def test_plan_adds_the_stages_and_what_they_need(env):
    a = _nb(env / "nb", "01_a", ["datasets"])
    b = _nb(env / "nb", "02_b", ["01_a", "mnist"])
    jobs = plan([a, b])
    assert {n: j.kind for n, j in jobs.items()} == {
        "01_a": "notebook", "02_b": "notebook", "datasets": "stage", "sweep": "stage",
        "mnist": "stage",
    }  # fmt: skip
    assert jobs["datasets"].needs == ["sweep"] and jobs["02_b"].needs == ["01_a", "mnist"]
    assert set(STAGES) == {"sweep", "datasets", "mnist", "realistic_runs"}


def test_bad_needs_are_refused_before_anything_runs(env, capsys):
    out = ["--out", str(env / "build" / "notebooks")]
    a = _nb(env / "nb", "01_a", ["swep"])
    assert main([str(a), *out]) == 2
    err = capsys.readouterr().err
    assert "01_a.py: needs 'swep', which is neither a stage" in err and "sweep" in err
    b = _nb(env / "nb", "01_a", ["02_b"])
    c = _nb(env / "nb", "02_b", ["01_a"])
    assert main([str(b), str(c), *out]) == 2
    assert "cycle in the notebooks' needs: 01_a -> 02_b -> 01_a" in capsys.readouterr().err
    _nb(env / "nb", "01_a")
    d = _nb(env / "nb", "03_d", ["02_b"])  # 02_b exists but is neither given nor up to date
    assert main([str(d), *out]) == 2
    err = capsys.readouterr().err
    assert "needs notebook '02_b', which is not among the notebooks given" in err
    assert not (env / "figures").exists() and not (env / "build" / "notebooks").exists()


@pytest.mark.parametrize(
    "args, message",
    [
        (["--jobs", "0"], "--jobs must be a positive integer (notebooks at a time), got '0'"),
        (["--jobs", "-2"], "--jobs must be a positive integer"),
        (["--timeout", "0"], "--timeout must be a positive integer (seconds per cell; there is"),
        (["--timeout", "-5"], "--timeout must be a positive integer"),
    ],
)
def test_bad_jobs_and_timeout_are_refused(env, capsys, args, message):
    a = _nb(env / "nb", "01_a")
    with pytest.raises(SystemExit) as info:
        main([str(a), *args])
    assert info.value.code == 2
    assert message in capsys.readouterr().err
    assert not (env / "figures").exists()


def test_bad_cores_are_refused(env, capsys, monkeypatch):
    a = _nb(env / "nb", "01_a")
    monkeypatch.setenv("THESIS_CORES", "0")
    assert main([str(a)]) == 2
    assert (
        "THESIS_CORES must be a positive integer (cores to use), got '0'" in capsys.readouterr().err
    )


def test_independent_notebooks_run_side_by_side_and_needs_wait(env, capsys):
    a = _nb(env / "nb", "01_a")
    b = _nb(env / "nb", "02_b")
    c = _nb(env / "nb", "03_c", ["01_a", "02_b"], work="")
    built = env / "build" / "notebooks"
    assert main([str(a), str(b), str(c), "--jobs", "2", "--no-report"]) == 0
    printed = capsys.readouterr().out
    (a0, a1), (b0, b1), (c0, _) = (_span(env, n) for n in ("01_a", "02_b", "03_c"))
    assert a0 < b1 and b0 < a1, "01_a and 02_b did not overlap"
    assert c0 >= max(a1, b1), "03_c started before what it needs was done"
    # each notebook's record lists its own outputs only
    for name in ("01_a", "02_b", "03_c"):
        rec = json.loads((built / f"{name}.run.json").read_text())
        assert sorted(Path(p).name for p in rec["outputs"]) == [
            f"{name}_span.csv", f"{name}_span.md",
        ]  # fmt: skip
    # the times: printed as each ends, summarised, written
    assert "01_a: done in" in printed and "s CPU" in printed and "summary" in printed
    doc = json.loads((built / "timings.json").read_text())
    assert {"scale", "cores", "total_s", "notebooks"} <= set(doc)
    assert doc["cores"] == 2 and doc["jobs"] == 2
    assert set(doc["notebooks"]) == {"01_a", "02_b", "03_c"}
    for entry in doc["notebooks"].values():
        assert entry["wall_s"] > 0 and entry["cpu_s"] > 0 and entry["status"] == "ran"
    assert doc["total_s"] >= max(e["wall_s"] for e in doc["notebooks"].values())
    # nothing changed: all skipped; one changed: it and what needs it rerun
    assert main([str(a), str(b), str(c), "--no-report"]) == 0
    assert capsys.readouterr().out.count("up to date, skipped") == 3
    _nb(env / "nb", "01_a", work="time.sleep(0.1)")
    assert main([str(a), str(b), str(c), "--no-report"]) == 0
    printed = capsys.readouterr().out
    assert "02_b (SCALE=quick): up to date" in printed
    assert "01_a: done in" in printed and "03_c: done in" in printed


def test_a_failing_notebook_stops_new_jobs_and_is_reported(env, capsys):
    a = _nb(env / "nb", "01_a", work="raise RuntimeError('boom')")
    c = _nb(env / "nb", "02_c", ["01_a"], work="")
    assert main([str(a), str(c), "--jobs", "2", "--no-report"]) == 1
    err = capsys.readouterr().err
    assert "01_a: FAILED" in err and "cell 0 failed" in err and "boom" in err
    assert "not run: 02_c" in err
    doc = json.loads((env / "build" / "notebooks" / "timings.json").read_text())
    assert doc["notebooks"]["01_a"]["status"] == "failed"
    assert doc["notebooks"]["02_c"]["status"] == "not run"


def test_the_report_links_every_notebook(env, check_links):
    a = _nb(env / "nb", "01_a")
    b = _nb(env / "nb", "02_b", ["01_a"], work="")
    assert main([str(a), str(b)]) == 0
    index = env / "build" / "report" / "index.html"
    text = index.read_text()
    assert "thesis_vs_reproduction" in text  # says which notebook writes the missing table
    assert "quick" in text and "commit" in text
    pages = check_links(index)
    assert sorted(p.name for p in pages) == ["01_a.html", "02_b.html", "index.html"]


def test_header_metadata_reads_what_jupytext_reads(tmp_path):
    import jupytext

    from thesislib.runner.needs import PlanError, header_metadata

    for path in sorted(Path("notebooks").glob("*.py")):
        ours, theirs = header_metadata(path), jupytext.read(path, fmt="py:percent").metadata
        for key in ("thesis", "kernelspec"):  # jupytext adds its own text_representation
            assert ours.get(key) == theirs.get(key), (path, key)
    bad = tmp_path / "bad.py"
    bad.write_text("# ---\n# jupyter:\n#   thesis: [needs\n# ---\n")
    with pytest.raises(PlanError, match="bad.py.*YAML"):
        header_metadata(bad)
    plain = tmp_path / "plain.py"
    plain.write_text("x = 1\n")
    assert header_metadata(plain) == {}
