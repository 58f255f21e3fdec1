"""``build/report/``: the page a reader opens after ``make figures``.

:func:`write_report` writes ``index.html`` and one page per executed notebook (``NN_name.html``,
:mod:`.report_pages`). The index shows:

- a banner when the run is not at full scale (on every page: its numbers are not the thesis's);
- the run (scale, date, commit, cores, total wall and CPU time);
- where the outputs are: ``figures/``, ``figures/thesis_vs_reproduction.md``, every recording
  with the command that opens it, and which notebooks MuJoCo warned in (each notebook's page
  says how often and links its log);
- the thesis-against-reproduction table that notebook 10 writes
  (``figures/thesis_vs_reproduction.csv``), each reason said once: a reason several numbers
  share is a numbered note under the table, referenced from each row;
- every notebook: what it reproduces (the README's notebook table), its status, wall and CPU
  time, and the warnings its outputs show that its text does not explain.

Every page is self-contained: nothing is loaded from the network, and every link points at a
file of the report, the executed notebooks, ``figures/`` or ``recordings/``. The inputs are
checked before anything is written: a ``timings.json`` of another shape, a table that is empty,
binary or lacks its columns, an executed notebook that is not one, and a report folder that is
a file each raise :class:`ReportError` naming the file and what is wrong.
"""

from __future__ import annotations

import html
import json
import os
from pathlib import Path

from ..config import ROOT, build_dir, figures_dir
from ..mujoco_log import job_mujoco_log, mujoco_log_lines
from .executed import output_warnings
from .readme import NOTE_MIN_CHARS
from .readme_tables import notebook_table
from .report_pages import (
    CSS,
    ReportError,
    banner,
    link,
    page_is_current,
    read_executed,
    source_key,
    write_page,
)
from .timings import TimingsError, read_timings

__all__ = ["report_dir", "write_report", "REPRO_TABLE", "ReportError", "unexplained_warnings"]

REPRO_TABLE = "thesis_vs_reproduction"
"""The table of notebook 10 the index shows (``figures/thesis_vs_reproduction.csv`` / ``.md``)."""
_REPRO_COLUMNS = ("thesis", "ours", "reason")


def report_dir(out: Path | None = None) -> Path:
    """``build/report`` (``$THESIS_BUILD_DIR/report``); beside ``out`` when the executed copies
    go to another folder (``--out``)."""
    return (Path(out).parent if out is not None else build_dir()) / "report"


def _md_inline(text: str, folder: Path) -> str:
    """A README table cell (markdown) as HTML: code spans and links (relative ones made
    relative to the report's ``folder``)."""
    import re

    out, pos = [], 0
    for m in re.finditer(r"`([^`]+)`|\[([^\]]+)\]\(([^)\s]+)\)", text):
        out.append(html.escape(text[pos : m.start()]))
        if m.group(1) is not None:
            out.append(f"<code>{html.escape(m.group(1))}</code>")
        else:
            target = m.group(3)
            label = _md_inline(m.group(2), folder)
            if re.match(r"^[a-z]+:", target):
                out.append(f'<a href="{html.escape(target)}">{label}</a>')
            else:
                href = os.path.relpath(_local_target(target), folder)
                out.append(f'<a href="{html.escape(href)}">{label}</a>')
        pos = m.end()
    out.append(html.escape(text[pos:]))
    return "".join(out)


def _local_target(target: str) -> Path:
    """Where a README link's relative ``target`` is for this run: ``figures/...`` and
    ``recordings/...`` in the run's folders (:func:`~thesislib.config.figures_dir`,
    ``$THESIS_FIGURES_DIR``: the run's outputs), anything else in the repository."""
    from ..config import recordings_dir

    head, _, rest = target.partition("/")
    folders = {"figures": figures_dir, "recordings": recordings_dir}
    return folders[head]() / rest if head in folders and rest else ROOT / target


def unexplained_warnings(nb) -> list:
    """The warnings ``nb``'s outputs show (:func:`.executed.output_warnings`) that its text does
    not explain: neither the markdown cell before the warning's cell nor the one after it names
    the warning's category (``ConvergenceWarning``)."""
    cells = nb.get("cells", [])

    def prose(k: int) -> str:
        ok = 0 <= k < len(cells) and cells[k].get("cell_type") == "markdown"
        return cells[k].get("source", "") if ok else ""

    return [w for w in output_warnings(nb)
            if w.category not in prose(w.cell - 1) + prose(w.cell + 1)]  # fmt: skip


def _outputs(stem: str, out: Path | None) -> list[Path]:
    """The files the notebook's last successful run wrote (its ``.run.json``), in order."""
    from .execute import record_path

    rec = record_path(Path(stem), out)
    try:
        doc = json.loads(rec.read_text())
    except (OSError, ValueError):
        return []
    outs = doc.get("outputs") if isinstance(doc, dict) else None
    return sorted(Path(p) for p in outs) if isinstance(outs, dict) else []


def _shown(path: Path) -> str:
    """``path`` relative to the repository when inside it (as a reader types it there)."""
    try:
        return str(Path(path).resolve().relative_to(ROOT))
    except ValueError:
        return str(Path(path).resolve())


def _open_command(path: Path) -> str:
    return f"rerun {_shown(path)}"


def _outputs_html(files: list[Path], folder: Path) -> str:
    files = [f for f in files if f.is_file()]
    if not files:
        return "no files recorded"
    items = []
    for f in files:
        if f.suffix == ".rrd":
            items.append(f"{link(f, folder)} (open with <code>{html.escape(_open_command(f))}"
                         "</code>)")  # fmt: skip
        else:
            items.append(link(f, folder))
    return ", ".join(items)


def _warnings_html(warnings) -> str:
    return "".join(
        f'<li class="thesis-warn">cell {w.cell}: <code>{html.escape(w.category)}</code>: '
        f"{html.escape(w.message[:200])}</li>"
        for w in warnings
    )


def _header(stem, described, files, warnings, scale, folder) -> str:
    what = described.get(stem)
    what = _md_inline(what, folder) if what else "(not in the README's notebook table)"
    parts = [banner(scale), '<div class="thesis-about">',
             f"<p><strong>Reproduces:</strong> {what}</p>",
             f"<p><strong>Files it wrote:</strong> {_outputs_html(files, folder)}</p>"]  # fmt: skip
    if warnings:
        parts.append(f"<p><strong>Warnings in its outputs that its text does not explain:"
                     f"</strong></p><ul>{_warnings_html(warnings)}</ul>")  # fmt: skip
    parts.append("</div>")
    return "".join(parts)


def _read_repro(figures: Path):
    """The thesis-vs-reproduction table, or ``None`` when notebook 10 has not written it."""
    import pandas as pd

    csv = figures / f"{REPRO_TABLE}.csv"
    if not csv.is_file():
        return None
    try:
        df = pd.read_csv(csv)
    except (ValueError, UnicodeDecodeError, pd.errors.ParserError) as err:
        raise ReportError(
            f"{csv} cannot be read as a table ({type(err).__name__}: {str(err)[:160]}); "
            "run notebook 10 again to write it"
        ) from None
    missing = [c for c in _REPRO_COLUMNS if c not in df.columns]
    if missing or df.empty:
        what = f"lacks the columns {missing}" if missing else "has no rows"
        raise ReportError(f"{csv} {what} (columns: {list(df.columns)}); run notebook 10 again")
    return df


def _repro_html(df, folder: Path, figures: Path) -> str:
    if df is None:
        return f"<p>Not produced yet: notebook 10 writes <code>figures/{REPRO_TABLE}.md</code>.</p>"
    reasons = df["reason"].fillna("").astype(str)
    counts = reasons.value_counts()
    shared = [r for r in dict.fromkeys(reasons) if len(r) >= NOTE_MIN_CHARS and counts[r] > 1]
    note = {r: k + 1 for k, r in enumerate(shared)}
    cols = list(df.columns)
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in cols)
    rows = []
    for _, r in df.iterrows():
        cells = []
        for c in cols:
            v = r[c]
            if c == "reason" and str(v) in note:
                k = note[str(v)]
                cells.append(f'<td><a href="#reason-{k}">note {k}</a></td>')
            elif isinstance(v, float):
                cells.append(f'<td class="num">{"" if v != v else f"{v:.3g}"}</td>')
            else:
                cells.append(f"<td>{html.escape('' if v is None else str(v))}</td>")
        rows.append("<tr>" + "".join(cells) + "</tr>")
    notes = "".join(f'<li id="reason-{k}">{html.escape(r)}</li>' for r, k in note.items())
    files = " &middot; ".join(
        link(figures / f"{REPRO_TABLE}.{s}", folder)
        for s in ("md", "csv")
        if (figures / f"{REPRO_TABLE}.{s}").is_file()
    )
    return (f"<p>{files}</p><table><tr>{head}</tr>{''.join(rows)}</table>"
            + (f"<p>Notes (a reason several rows share):</p><ol>{notes}</ol>" if notes else ""))  # fmt: skip


def _fmt(x) -> str:
    return f"{x:.1f}" if isinstance(x, int | float) else html.escape(str(x))


def _notebooks_html(doc, entries, order, folder) -> str:
    rows = []
    known = doc.get("notebooks", {})
    for name in order + [n for n in known if n not in order]:
        e = known.get(name, {"status": "not in this run"})
        ent = entries.get(name, {})
        page = ent.get("page")
        shown = link(page, folder, name) if page else html.escape(name)
        last = e.get("last_run") or {}
        wall = e.get("wall_s", 0.0) if e.get("status") != "up to date" else last.get("wall_s", "")
        cpu = e.get("cpu_s", 0.0) if e.get("status") != "up to date" else last.get("cpu_s", "")
        what = ent.get("what")
        warn = ent.get("warnings", [])
        left = (
            f'<br><span class="thesis-warn">{len(warn)} unexplained warning(s)</span>'
            if warn
            else ""
        )
        mj = len(mujoco_log_lines(ent["mujoco"])) if ent.get("mujoco") else 0
        left += f'<br><span class="thesis-warn">MuJoCo warned {mj} time(s)</span>' if mj else ""
        rows.append(
            f"<tr><td>{shown}</td><td>{_md_inline(what, folder) if what else ''}{left}</td>"
            f"<td>{html.escape(str(e.get('status', '')))}</td>"
            f'<td class="num">{_fmt(wall)}</td><td class="num">{_fmt(cpu)}</td></tr>'
        )
    for name, e in doc.get("stages", {}).items():
        rows.append(
            f"<tr><td>stage: {html.escape(name)}</td><td></td>"
            f"<td>{html.escape(str(e.get('status')))}</td>"
            f'<td class="num">{_fmt(e.get("wall_s", 0.0))}</td>'
            f'<td class="num">{_fmt(e.get("cpu_s", 0.0))}</td></tr>'
        )
    head = ("<tr><th>notebook</th><th>reproduces</th><th>this run</th><th>wall s</th>"
            "<th>CPU s</th></tr>")  # fmt: skip
    return f"<table>{head}{''.join(rows)}</table>"


def _mujoco_html(log: Path, folder: Path) -> str:
    """What MuJoCo said while the notebook ran (its job's log), or nothing."""
    lines = mujoco_log_lines(log)
    if not lines:
        return ""
    unstable = sum("unstable" in x for x in lines)
    return (f'<p class="thesis-warn"><strong>MuJoCo warned {len(lines)} time(s)</strong> '
            f"({unstable} unstable simulation(s)) while this notebook ran, e.g. "
            f"<code>{html.escape(lines[-1][:160])}</code>: such a run is no physics after that "
            "point; the simulation drops it (a sweep run) or ends the walk there and counts it "
            f"(a course, mission or long walk). Log: {link(log, folder)}</p>")  # fmt: skip


def _files_html(entries, folder) -> str:
    parts = []
    for stem, e in entries.items():
        files = [f for f in e.get("files", []) if f.is_file()]
        if files:
            parts.append(f"<details><summary>{html.escape(stem)}: {len(files)} files</summary>"
                         f"<p>{_outputs_html(files, folder)}</p></details>")  # fmt: skip
    return "".join(parts) or "<p>No files recorded yet.</p>"


def _where_html(entries, folder, figures) -> str:
    items = [f"<li>every figure and table in <code>{html.escape(_shown(figures))}/</code>, "
             "each linked below under the notebook that wrote it</li>"]  # fmt: skip
    repro = figures / f"{REPRO_TABLE}.md"
    if repro.is_file():
        items.append(f"<li>the thesis against this reproduction: {link(repro, folder)}</li>")
    rrds = [f for e in entries.values() for f in e.get("files", []) if f.suffix == ".rrd"]
    for f in dict.fromkeys(rrds):
        items.append(f"<li>recording {link(f, folder)}: <code>{html.escape(_open_command(f))}"
                     "</code></li>")  # fmt: skip
    warned = [(n, len(mujoco_log_lines(e["mujoco"]))) for n, e in entries.items()]
    warned = [f"{html.escape(n)} {k}" for n, k in warned if k]
    if warned:
        items.append(f"<li>MuJoCo's warnings, by notebook (each in its page): "
                     f"{', '.join(warned)}</li>")  # fmt: skip
    return f"<ul>{''.join(items)}</ul>"


def write_report(notebooks, out: Path | None = None) -> Path:
    """Write ``build/report/index.html`` and a page per executed notebook; returns the index.

    Parameters
    ----------
    notebooks : list of Path
        The notebooks of the run (in order); those without an executed copy are listed, unlinked.
    out : Path, optional
        The folder of the executed copies and ``timings.json`` (default ``build/notebooks``).

    Raises
    ------
    ReportError
        An input is not what it should be (module docstring), before anything is written.
    NotADirectoryError
        The report folder, or a folder above it, is a regular file.
    """
    from ..checks import ensure_folder
    from ..store import atomic_write_text

    executed_dir = Path(out) if out is not None else build_dir() / "notebooks"
    folder = report_dir(out)
    try:
        doc = read_timings(out)
    except TimingsError as err:
        raise ReportError(str(err)) from None
    scale = str(doc.get("scale", os.environ.get("SCALE", "quick")))
    figures = figures_dir()
    repro = _read_repro(figures)
    described = notebook_table()
    entries: dict[str, dict] = {}
    for nb in notebooks:  # every executed copy read before anything is written
        stem = Path(nb).stem
        executed = executed_dir / f"{stem}.ipynb"
        e = {"what": described.get(stem), "files": _outputs(stem, out),
             "mujoco": job_mujoco_log(executed_dir / "logs", stem)}  # fmt: skip
        if executed.is_file():
            e.update(nb=read_executed(executed), executed=executed, page=folder / f"{stem}.html")
            e["warnings"] = unexplained_warnings(e["nb"])
        entries[stem] = e
    ensure_folder(folder, "the report folder")
    for stem, e in entries.items():
        if "nb" not in e:
            continue
        header = _header(stem, described, e["files"], e["warnings"], scale, folder)
        header = header.replace("</div>", _mujoco_html(e["mujoco"], folder) + "</div>", 1)
        key = source_key(e["executed"], header)
        if not page_is_current(e["page"], key):
            write_page(e["nb"], e["executed"], e["page"], header, key)
    facts = [
        ("scale", scale),
        ("date (UTC)", doc.get("date", "")),
        ("commit", doc.get("commit", "")),
        ("cores", doc.get("cores", "")),
        ("jobs at a time", doc.get("jobs", "")),
        ("total wall time", f"{doc['total_s']:.1f} s" if "total_s" in doc else ""),
        ("CPU time of the jobs run", f"{doc['cpu_s']:.1f} s" if "cpu_s" in doc else ""),
    ]
    facts_html = "".join(
        f"<tr><th>{html.escape(k)}</th><td>{html.escape(str(v))}</td></tr>" for k, v in facts
    )
    index = folder / "index.html"
    atomic_write_text(
        index,
        f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>Terrain classification for a hexapod, reproduced: the report</title>
<style>{CSS}</style></head>
<body>
<h1>Terrain classification for a hexapod, reproduced</h1>
{banner(scale)}
<p>The report of one <code>make figures</code> run: every notebook executed, with its outputs
and the figures it wrote. The notebooks' sources are in <code>notebooks/</code>.</p>
<h2>The run</h2>
<table>{facts_html}</table>
<h2>Where the outputs are</h2>
{_where_html(entries, folder, figures)}
<h2>The thesis against this reproduction</h2>
{_repro_html(repro, folder, figures)}
<h2>Notebooks</h2>
{_notebooks_html(doc, entries, [Path(nb).stem for nb in notebooks], folder)}
<h2>Files by notebook</h2>
{_files_html(entries, folder)}
</body></html>
""",
    )
    return index
