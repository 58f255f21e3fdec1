"""The whole pipeline at quick scale, as ``make figures`` runs it: every notebook side by side
(``--jobs 2``), then again one at a time (``--jobs 1``): the same outputs, byte for byte.

The second run takes :data:`AGAIN`, a few notebooks that between them write figures, tables and
a recording, on the caches the first run left: a second run of all twelve would recompute
nothing the first did not (its stages come from the store) and cost half the suite's time. Where
the number of cores could change bytes, in the stages, test_parallel_stages.py computes each on 1
and 2 cores.

Both runs write their figures, recordings, executed notebooks and report into folders of their
own and share the caches under ``data/`` (as two ``make figures`` runs would), so the second
run reads what the first computed; what ``--jobs`` may change is the order, the concurrency and
who wrote which file, and that is what is compared. The outputs that show times measured while
a notebook runs are declared in its header (``thesis: timed:``) and left out of the byte
comparison (each must be an output of its notebook); recordings are compared by content (rerun
files hold random ids, the recording's start time and each row's wall-clock log time). The stages' own byte identity on 1 or 2 cores: test_parallel_stages.py.
"""

import json
from pathlib import Path

import nbformat
import pytest

from thesislib.config import ROOT
from thesislib.runner import main
from thesislib.runner.report import unexplained_warnings

NOTEBOOKS = sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.py"))
#: Notebooks whose outputs may still show a warning their text does not explain (none: every
#: notebook must show none).
WARNINGS_LEFT: set[str] = set()
#: The notebooks run again one at a time (figures, tables and recordings; none needs another).
AGAIN = ("01_terrains", "03_feature_vectors", "06_recordings")


def _timed(path: Path) -> list[str]:
    import jupytext

    meta = jupytext.read(path, fmt="py:percent").metadata
    return list((meta.get("thesis") or {}).get("timed", []))


def _run(root: Path, jobs: int, monkeypatch, *extra, notebooks=NOTEBOOKS) -> Path:
    monkeypatch.setenv("SCALE", "quick")
    monkeypatch.setenv("THESIS_CORES", "2")
    monkeypatch.setenv("THESIS_FIGURES_DIR", str(root / "figures"))
    monkeypatch.setenv("THESIS_RECORDINGS_DIR", str(root / "recordings"))
    monkeypatch.setenv("THESIS_BUILD_DIR", str(root / "build"))
    monkeypatch.delenv("THESIS_SIM_THREADS", raising=False)  # the runner's share
    assert main([*map(str, notebooks), "--jobs", str(jobs), "--timeout", "900", *extra]) == 0
    return root


def _outputs(root: Path, notebooks=NOTEBOOKS) -> dict[str, dict[str, str]]:
    """Each notebook's outputs, by file name: {notebook: {name: sha256}}."""
    out = {}
    for nb in notebooks:
        rec = json.loads((root / "build" / "notebooks" / f"{nb.stem}.run.json").read_text())
        out[nb.stem] = {Path(f).name: sha for f, sha in rec["outputs"].items()}
    return out


def _same_recording(a: Path, b: Path) -> None:
    from thesislib.viz.recording import read_rrd

    ta, tb = read_rrd(a), read_rrd(b)
    assert sorted(ta) == sorted(tb), a.name
    for entity in ta:
        if entity.startswith("/__properties"):  # the recording's start time (wall clock)
            continue
        # rerun stamps every row with the wall clock (log_time): not part of what was logged
        x, y = (t[entity].drop(columns=["log_time"], errors="ignore") for t in (ta, tb))
        cols = sorted(x.columns)  # the order of components is the reader's, not logged
        assert cols == sorted(y.columns), (a.name, entity)
        assert x[cols].astype(str).equals(y[cols].astype(str)), (a.name, entity)


@pytest.mark.slow
def test_every_notebook_side_by_side_and_one_at_a_time_gives_the_same_bytes(
    tmp_path, monkeypatch, check_links
):
    side = _run(tmp_path / "jobs2", 2, monkeypatch)
    # every notebook ran, wrote what it writes, and shows no stale-widget warning
    doc = json.loads((side / "build" / "notebooks" / "timings.json").read_text())
    assert doc["scale"] == "quick" and doc["cores"] == 2 and doc["jobs"] == 2
    assert set(doc["notebooks"]) == {nb.stem for nb in NOTEBOOKS}
    assert {"sweep", "datasets", "mnist", "realistic_runs"} <= set(doc["stages"])
    outputs = _outputs(side)
    for nb in NOTEBOOKS:
        entry = doc["notebooks"][nb.stem]
        assert entry["status"] == "ran" and entry["wall_s"] > 0 and entry["cpu_s"] > 0, nb.stem
        assert outputs[nb.stem], f"{nb.stem} wrote no figure or table"
        executed = nbformat.read(side / "build" / "notebooks" / f"{nb.stem}.ipynb", 4)
        text = json.dumps([c.get("outputs", []) for c in executed.cells])
        assert "IProgress not found" not in text, nb.stem
        # progress bars are their final text (no widget a reader's viewer must fetch), and no
        # warning is left in an output that the notebook's text does not explain
        assert "widget-view" not in text and "widgets" not in executed.metadata, nb.stem
        if nb.stem not in WARNINGS_LEFT:
            left = unexplained_warnings(executed)
            assert not left, f"{nb.stem}: {[(w.cell, w.category, w.message) for w in left]}"
        assert not (nb.parent / "MUJOCO_LOG.TXT").exists(), "MuJoCo's log beside the notebooks"
        assert set(_timed(nb)) <= set(outputs[nb.stem]), f"{nb.stem}: timed is not its output"
    names = [n for o in outputs.values() for n in o]
    assert len(names) == len(set(names)), "two notebooks claim one output"
    on_disk = {p.name for d in ("figures", "recordings") for p in (side / d).glob("*")}
    assert on_disk == set(names), on_disk ^ set(names)
    # the report: every notebook linked, every link resolves, the comparison table in it
    index = side / "build" / "report" / "index.html"
    pages = check_links(index)
    assert {p.stem for p in pages} == {nb.stem for nb in NOTEBOOKS} | {"index"}
    assert "ds_01 accuracy" in index.read_text()
    # the README's generated tables read the tables these notebooks write (names, columns):
    # a renamed table or column fails here, not at the end of a full-scale run
    from thesislib.runner.readme import README, check, update

    run = json.loads((side / "build" / "notebooks" / "timings.json").read_text())
    written = update(README.read_text(), side / "figures", run)
    assert check(written, side / "figures", run) == []

    again = [nb for nb in NOTEBOOKS if nb.stem in AGAIN]
    assert len(again) == len(AGAIN), "a notebook of AGAIN is gone"
    one = _run(tmp_path / "jobs1", 1, monkeypatch, "--no-report", notebooks=again)
    got = _outputs(one, again)
    assert sorted(got) == sorted(AGAIN)
    assert any(n.endswith(".rrd") for o in got.values() for n in o), "AGAIN writes no recording"
    for nb in again:
        a, b = outputs[nb.stem], got[nb.stem]
        assert sorted(a) == sorted(b), nb.stem
        skip = set(_timed(nb))
        for name in sorted(a):
            if name.endswith(".rrd"):
                _same_recording(side / "recordings" / name, one / "recordings" / name)
            elif name not in skip:
                assert a[name] == b[name], f"{nb.stem}: {name} differs between --jobs 2 and 1"
