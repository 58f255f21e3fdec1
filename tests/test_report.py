"""The HTML report: offline, says its scale, says what each notebook reproduces, reasons once,
warnings found, pages compared by content, and every bad input named before anything is written."""

import json
import os
from pathlib import Path

import nbformat
import pytest

from thesislib.runner.executed import finish_progress_bars, output_warnings
from thesislib.runner.report import ReportError, unexplained_warnings, write_report


def _executed(path: Path, cells) -> Path:
    nb = nbformat.v4.new_notebook()
    nb.cells = cells
    path.parent.mkdir(parents=True, exist_ok=True)
    nbformat.write(nb, path)
    return path


def _code(source: str, outputs=()):
    cell = nbformat.v4.new_code_cell(source)
    cell.outputs = [nbformat.from_dict(o) for o in outputs]
    return cell


@pytest.fixture
def env(tmp_path, monkeypatch):
    for k, v in (("FIGURES_DIR", "figures"), ("BUILD_DIR", "build"), ("RECORDINGS_DIR", "rec")):
        monkeypatch.setenv(f"THESIS_{k}", str(tmp_path / v))
    (tmp_path / "figures").mkdir()
    nbs = tmp_path / "build" / "notebooks"
    _executed(nbs / "01_terrains.ipynb", [nbformat.v4.new_markdown_cell("# one"), _code("1")])
    warn = {"output_type": "stream", "name": "stderr",
            "text": "/x/y.py:3: ConvergenceWarning: Stochastic Optimizer: Maximum iterations\n"}  # fmt: skip
    _executed(nbs / "02_sensor_data.ipynb", [_code("fit()", [warn])])
    timings = {"scale": "quick", "cores": 2, "jobs": 2, "total_s": 3.0, "cpu_s": 2.0,
               "date": "2026-01-01T00:00:00+00:00", "commit": "abc", "stages": {}, "failed": [],
               "notebooks": {"01_terrains": {"wall_s": 1.0, "cpu_s": 1.0, "status": "ran"},
                             "02_sensor_data": {"wall_s": 1.0, "cpu_s": 1.0, "status": "ran"}}}  # fmt: skip
    (nbs / "timings.json").write_text(json.dumps(timings))
    rrd = tmp_path / "rec" / "gait_ice.rrd"
    rrd.parent.mkdir()
    rrd.write_bytes(b"rrd")
    (nbs / "02_sensor_data.run.json").write_text(
        json.dumps({"key": "k", "outputs": {str(rrd): "0"}})
    )
    return tmp_path


def _notebooks(env):
    return [env / "nb" / "01_terrains.py", env / "nb" / "02_sensor_data.py"]


def test_every_page_says_its_scale_what_it_reproduces_and_loads_nothing(env, check_links):
    index = write_report(_notebooks(env))
    pages = check_links(index)
    assert sorted(p.name for p in pages) == [
        "01_terrains.html",
        "02_sensor_data.html",
        "index.html",
    ]
    for page in pages:
        text = page.read_text()
        assert "Quick scale" in text and "not comparable with the thesis" in text, page.name
        assert "<script src=" not in text and 'href="http' not in text.replace('href="https://', "")
    index_text = index.read_text()
    assert "Tables 4.3, 4.4" in index_text  # 01's row of the README's notebook table
    page2 = (index.parent / "02_sensor_data.html").read_text()
    assert "rerun rec/gait_ice.rrd" in page2 or "gait_ice.rrd</code>" in page2
    assert "ConvergenceWarning" in page2 and "does not explain" in page2
    assert "1 unexplained warning" in index_text
    # at full scale: no banner
    doc = json.loads((env / "build" / "notebooks" / "timings.json").read_text())
    doc["scale"] = "full"
    (env / "build" / "notebooks" / "timings.json").write_text(json.dumps(doc))
    write_report(_notebooks(env))
    assert "Quick scale" not in index.read_text()
    assert "Full scale" not in (index.parent / "01_terrains.html").read_text()


def test_a_reason_several_rows_share_is_said_once(env):
    long = "the thesis code tests the last of 500 epochs, whose accuracy moves by 0.05"
    (env / "figures" / "thesis_vs_reproduction.csv").write_text(
        "quantity,source,thesis,ours,ours std,ratio,reason\n"
        + "".join(f'ds_0{k},Table 5.3,0.9,0.8,0.01,0.89,"{long}"\n' for k in range(1, 8))
        + "xor,5.2,0.99,0.98,,0.99,within 5 %\n"
    )
    text = write_report(_notebooks(env)).read_text()
    assert text.count(long) == 1 and text.count('href="#reason-1"') == 7
    assert 'id="reason-1"' in text and "within 5 %" in text


def test_a_page_is_compared_by_content(env):
    index = write_report(_notebooks(env))
    page = index.parent / "01_terrains.html"
    first = page.read_text()
    stamp = page.stat().st_mtime_ns
    os.utime(env / "build" / "notebooks" / "01_terrains.ipynb")  # newer, same bytes: kept
    write_report(_notebooks(env))
    assert page.stat().st_mtime_ns == stamp
    page.write_text(first.replace("report index", "EDITED BY HAND"))  # edited: written anew
    os.utime(page, ns=(stamp, stamp))
    write_report(_notebooks(env))
    assert page.read_text() == first
    _executed(env / "build" / "notebooks" / "01_terrains.ipynb", [_code("2")])  # new source
    os.utime(env / "build" / "notebooks" / "01_terrains.ipynb", ns=(stamp - 10**9,) * 2)
    write_report(_notebooks(env))
    assert page.read_text() != first


@pytest.mark.parametrize(
    "content, message",
    [
        ("[1, 2]", "the document must be an object"),
        ('{"notebooks": []}', "notebooks must be an object"),
        (
            '{"notebooks": {"01_terrains": {"wall_s": "fast"}}}',
            r"notebooks\['01_terrains'\].wall_s",
        ),
        ('{"cores": true}', "cores must be a positive integer"),
        ('{"stages": {"sweep": 3}}', r"stages\['sweep'\] must be an object"),
        ("", "is not JSON"),
        ("\x00\xff\x01", "is not JSON"),
    ],
)
def test_a_timings_file_of_another_shape_is_named(env, content, message):
    path = env / "build" / "notebooks" / "timings.json"
    path.write_bytes(content.encode("latin-1"))
    with pytest.raises(ReportError, match=message) as err:
        write_report(_notebooks(env))
    assert str(path) in str(err.value)
    assert not (env / "build" / "report").exists()  # nothing written


@pytest.mark.parametrize(
    "content, message",
    [(b"", "cannot be read as a table"), (b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe", "cannot be read"),
     (b"a,b\n1,2\n", "lacks the columns"), (b"thesis,ours,reason\n", "has no rows")],
)  # fmt: skip
def test_a_bad_comparison_table_is_named(env, content, message):
    csv = env / "figures" / "thesis_vs_reproduction.csv"
    csv.write_bytes(content)
    with pytest.raises(ReportError, match=message) as err:
        write_report(_notebooks(env))
    assert str(csv) in str(err.value)


@pytest.mark.parametrize("content", [b"", b"{not json", b'{"cells": 3}', b"\x00\x01\x02"])
def test_a_corrupt_executed_notebook_is_named(env, content):
    bad = env / "build" / "notebooks" / "02_sensor_data.ipynb"
    bad.write_bytes(content)
    with pytest.raises(ReportError, match="is not a readable notebook") as err:
        write_report(_notebooks(env))
    assert str(bad) in str(err.value) and "--force notebooks/02_sensor_data.py" in str(err.value)


def test_a_report_folder_that_is_a_file_is_named(env):
    (env / "build" / "report").write_text("not a folder")
    with pytest.raises(NotADirectoryError, match="report"):
        write_report(_notebooks(env))


def test_the_runner_names_a_bad_report_input_without_a_traceback(env, capsys):
    from thesislib.runner import main

    nb = env / "nb" / "03_x.py"
    nb.parent.mkdir()
    nb.write_text("# %%\nx = 1\n")
    (env / "figures" / "thesis_vs_reproduction.csv").write_bytes(b"")
    assert main([str(nb)]) == 1
    err = capsys.readouterr().err
    assert "error: the report was not written" in err and "thesis_vs_reproduction.csv" in err
    assert "Traceback" not in err


# ---------------------------------------------------------------- executed notebooks' outputs
def _bar_state(desc="work: 100%", right=" 3/3 [00:01<00:00,  2.9it/s]", value=3.0, hidden=False):
    def model(name, **state):
        return {"model_name": name, "model_module": "@jupyter-widgets/controls",
                "model_module_version": "2.0.0", "state": state}  # fmt: skip

    return {
        "box": model(
            "HBoxModel",
            children=["IPY_MODEL_l", "IPY_MODEL_p", "IPY_MODEL_r"],
            layout="IPY_MODEL_lay",
        ),  # fmt: skip
        "l": model("HTMLModel", value=desc.replace(" ", "\u2007")),
        "p": model("FloatProgressModel", value=value, min=0.0, max=3.0, bar_style="success"),
        "r": model("HTMLModel", value=right.replace(" ", "\u2007").replace("<", "&lt;")),
        "lay": model("LayoutModel", visibility="hidden" if hidden else None),
    }


def _bar_notebook(**kw):
    nb = nbformat.v4.new_notebook()
    view = {"output_type": "display_data", "metadata": {},
            "data": {"application/vnd.jupyter.widget-view+json": {"model_id": "box"},
                     "text/plain": "work:   0%|          | 0/3 [00:00<?, ?it/s]"}}  # fmt: skip
    nb.cells = [_code("for i in tqdm(range(3)): pass", [view])]
    nb.metadata["widgets"] = {
        "application/vnd.jupyter.widget-state+json": {"state": _bar_state(**kw)}
    }
    return nb


def test_progress_bars_become_their_final_text():
    nb = _bar_notebook()
    assert finish_progress_bars(nb) == 1
    (out,) = nb.cells[0].outputs
    assert out["data"] == {"text/plain": "work: 100%|██████████| 3/3 [00:01<00:00,  2.9it/s]"}
    assert "widgets" not in nb.metadata  # nothing left for a widget manager to fetch
    nbformat.validate(nb)
    half = _bar_notebook(desc="work:  33%", right=" 1/3 [00:01<00:02]", value=1.0)
    finish_progress_bars(half)
    assert half.cells[0].outputs[0]["data"]["text/plain"].startswith("work:  33%|███       |")
    gone = _bar_notebook(hidden=True)  # leave=False: the bar hid itself
    finish_progress_bars(gone)
    assert gone.cells[0].outputs == []


def test_an_executed_notebook_carries_finished_bars(tmp_path):
    from thesislib.runner.execute import run_notebook

    src = tmp_path / "bars.py"
    src.write_text("# %%\nfrom tqdm.auto import tqdm\nfor i in tqdm(range(4), desc='work'):\n"
                   "    pass\n")  # fmt: skip
    nb = nbformat.read(run_notebook(src, out_dir=tmp_path / "out").executed, as_version=4)
    (out,) = nb.cells[0].outputs
    assert out["data"]["text/plain"].startswith("work: 100%|██████████| 4/4")
    assert "widgets" not in nb.metadata


def test_warnings_in_outputs_are_found_unless_the_text_names_them():
    warn = {"output_type": "stream", "name": "stderr",
            "text": "a.py:1: RuntimeWarning: All-NaN slice encountered\n  x = f()\n"}  # fmt: skip
    nb = nbformat.v4.new_notebook()
    nb.cells = [_code("x = f()", [warn])]
    (w,) = output_warnings(nb)
    assert (w.cell, w.category, w.message) == (0, "RuntimeWarning", "All-NaN slice encountered")
    assert unexplained_warnings(nb) == [w]
    nb.cells.append(
        nbformat.v4.new_markdown_cell("The RuntimeWarning above: a terrain with no run.")
    )
    assert unexplained_warnings(nb) == []


def test_mujoco_warnings_go_to_the_notebooks_log_and_its_page(env):
    from thesislib.runner import main

    nb = env / "nb" / "03_unstable.py"
    nb.parent.mkdir()
    nb.write_text(
        "# %%\nimport mujoco\nimport thesislib.sim\n"
        "m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><body><freejoint/>"
        '<geom size="0.1"/></body></worldbody></mujoco>\')\n'
        "d = mujoco.MjData(m)\nd.qvel[:] = 1e30\nmujoco.mj_step(m, d)\n"
    )
    assert main([str(nb)]) == 0
    assert not (nb.parent / "MUJOCO_LOG.TXT").exists()  # nothing beside the notebooks
    log = env / "build" / "notebooks" / "logs" / "03_unstable.mujoco.log"
    from thesislib.mujoco_log import mujoco_log_lines

    assert len(mujoco_log_lines(log)) == 1 and "unstable" in mujoco_log_lines(log)[0]
    page = (env / "build" / "report" / "03_unstable.html").read_text()
    assert "MuJoCo warned 1 time(s)" in page and "1 unstable simulation" in page
    assert main([str(nb), "--force"]) == 0  # a rerun starts the job's log afresh
    assert len(mujoco_log_lines(log)) == 1


def test_readme_links_to_outputs_point_into_the_runs_folders(env):
    """A README cell's link to ``figures/...`` or ``recordings/...`` leads to this run's output
    folders (``$THESIS_FIGURES_DIR``), a link to any other file to the repository's copy."""
    from thesislib.config import ROOT
    from thesislib.runner.report import _md_inline

    folder = env / "build" / "report"
    html = _md_inline("see [`figures/t.md`](figures/t.md), [it](recordings/a.rrd), [r](README.md)",
                      folder)  # fmt: skip
    hrefs = [h.split('"')[0] for h in html.split('href="')[1:]]
    assert [(folder / h).resolve() for h in hrefs] == [
        (env / "figures" / "t.md").resolve(),
        (env / "rec" / "a.rrd").resolve(),
        (ROOT / "README.md").resolve(),
    ]
