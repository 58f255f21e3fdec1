"""The README's results, written from the last full-scale run's tables: ``python -m thesislib.runner.readme``.

Numbers typed into a README go stale: a table rerun after a recalibration changes, the README
does not. So the README's results tables stand between markers::

    <!-- generated: NAME (python -m thesislib.runner.readme) -->
    ...
    <!-- end generated: NAME -->

and this module writes what lies between them from ``figures/`` (:data:`BLOCKS`: which table
of which notebook, which rows and columns, read by name), headed by the run they come from
(scale, date, commit of ``build/notebooks/timings.json``). ``make figures`` at full scale
calls it after the runner. ``--check`` writes nothing and says which README number differs
from the tables (block, row, column, both values), exiting 1 when one does.

A table or column that is missing, and a block whose markers the README lacks, fail with a
message naming it (:class:`ReadmeError`), so a renamed table is noticed, not skipped. Writing
refuses a run that was not at full scale (``--scale-ok`` overrides, for previews and tests).

Command line::

    python -m thesislib.runner.readme [--check] [--readme README.md] [--figures DIR]
                                      [--timings build/notebooks/timings.json] [--scale-ok]
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from .readme_tables import README, markdown_tables

__all__ = ["Block", "BLOCKS", "ReadmeError", "render", "update", "check", "main"]


NOTE_MIN_CHARS = 40
"""A text several rows share becomes a numbered note from this length on (a short one, such as
"within 5 %", is clearer in its row)."""


class ReadmeError(ValueError):
    """A table, column or marker is missing, or a table cannot be read: the message names it."""


@dataclass(frozen=True)
class Block:
    """One generated table of the README.

    Attributes
    ----------
    name : str
        The block's marker name (``<!-- generated: NAME ... -->``).
    table : str
        The ``figures/`` table it is read from (file stem of a ``.csv`` that
        :func:`thesislib.viz.style.save_table` wrote).
    notebook : str
        The notebook that writes ``table`` (said in the block's first line).
    columns : tuple of (str, str)
        ``(column of the table, heading in the README)``, in order; the first is the row's
        name. The table's index (its first CSV column) is a column like the others.
    rows : callable, optional
        ``DataFrame -> DataFrame``: the rows shown (default: all).
    notes : str, optional
        A column of long text (a reason) said once: a text of at least
        :data:`NOTE_MIN_CHARS` characters that several rows share becomes a numbered note
        under the table, referenced from each row.
    caption : str
        What the table shows (one line, under its heading).
    """

    name: str
    table: str
    notebook: str
    columns: tuple[tuple[str, str], ...]
    rows: Callable | None = field(default=None, compare=False)
    notes: str | None = None
    caption: str = ""


_MISSION_COLUMNS = (
    ("controller", "controller"),
    ("cost", "kJ per delivered metre"),
    ("cost_lo", "95 % low"),
    ("cost_hi", "95 % high"),
    ("missions", "missions"),
    ("finished", "finished"),
    ("falls", "falls"),
)
"""Notebook 12's ``gait_missions`` columns the README shows (one block per physics profile)."""

BLOCKS: tuple[Block, ...] = (
    Block(
        "thesis_vs_reproduction",
        "thesis_vs_reproduction",
        "10_thesis_vs_reproduction",
        (
            ("quantity", "quantity"),
            ("source", "thesis source"),
            ("thesis", "thesis"),
            ("ours", "ours"),
            ("ours std", "ours std"),
            ("ratio", "ours / thesis"),
            ("reason", "why they differ"),
        ),  # fmt: skip
        notes="reason",
        caption="Every chapter-5 number of the thesis beside ours.",
    ),
    Block(
        "table5.3_classification",
        "table5.3_classification",
        "07_terrain_classification",
        (
            ("dataset", "dataset"),
            ("accuracy", "kitt_nn accuracy (mean ± std)"),
            ("thesis accuracy", "thesis"),
            ("observations", "observations"),
        ),  # fmt: skip
        caption="Table 5.3: kitt_nn [n, 20, 14] on every dataset of Table 4.5.",
    ),
    Block(
        "table5.1_f1_mnist",
        "table5.1_f1_mnist",
        "04_network_verification",
        (("net", "network"), ("avg", "mean F1"), ("avg std", "std")),
        caption="Table 5.1: MNIST F1 on the test set.",
    ),
    Block(
        "online_protocols",
        "online_protocols",
        "11_online_classification",
        (
            ("protocol", "protocol"),
            ("kitt_nn", "kitt_nn"),
            ("random forest", "random forest"),
            ("test windows", "test windows"),
        ),  # fmt: skip
        caption="Beyond the thesis: the classifiers under the thesis's and the realistic protocol.",
    ),
    Block(
        "online_detection",
        "online_detection",
        "11_online_classification",
        (
            ("decision", "decision"),
            ("per-tick accuracy", "per tick"),
            ("settled (1 stride after 6 feet on the patch)", "settled"),
            ("median detect (s)", "median detect (s)"),
            ("p90 detect (s)", "p90 detect (s)"),
            ("undetected", "undetected"),
            ("boundaries", "boundaries"),
            ("false switches per min", "false switches / min"),
        ),  # fmt: skip
        caption="Beyond the thesis: terrain sensing on courses of outdoor patches (2-6 m strips).",
    ),
    Block(
        "gait_missions",
        "gait_missions",
        "12_gait_choice",
        _MISSION_COLUMNS,
        rows=lambda df: df[df["profile"] == "field"],
        caption="Beyond the thesis: missions on the field profile (datasheet servos, ground "
        "that yields), the gait chosen by terrain against fixed gaits.",
    ),
    Block(
        "gait_missions_lpzrobots",
        "gait_missions",
        "12_gait_choice",
        _MISSION_COLUMNS,
        rows=lambda df: df[df["profile"] == "lpzrobots"],
        caption="Beyond the thesis: the same missions on lpzrobots' physics.",
    ),
)
"""The README's generated tables, in the order they appear."""


def _begin(name: str) -> str:
    return f"<!-- generated: {name} (python -m thesislib.runner.readme) -->"


def _end(name: str) -> str:
    return f"<!-- end generated: {name} -->"


def _num(v) -> str:
    """A table value as the README shows it: integers whole, fractions to 3 decimals, larger
    numbers to 3 significant digits (at least the integer part)."""
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return ""
        if v.is_integer() and abs(v) < 1e6:
            return str(int(v))
        if abs(v) >= 100:
            return f"{v:.0f}"
        if abs(v) >= 10:
            return f"{v:.1f}"
        if abs(v) >= 1:
            return f"{v:.2f}"
        return f"{v:.3f}"
    return str(v)


def _cell(v) -> str:
    return _num(v).replace("|", "\\|").replace("\n", " ")


def read_table(figures: Path, block: Block):
    """The block's table from ``figures/<table>.csv``, its index a column.

    Raises
    ------
    ReadmeError
        The table is missing, not a table, or lacks one of the block's columns.
    """
    import pandas as pd

    csv = Path(figures) / f"{block.table}.csv"
    if not csv.is_file():
        raise ReadmeError(
            f"README block {block.name!r}: {csv} is missing; notebook {block.notebook} writes it"
            " (run it at full scale, or change BLOCKS in thesislib/runner/readme.py if the "
            "table was renamed)"
        )
    try:
        df = pd.read_csv(csv)
    except (ValueError, UnicodeDecodeError, pd.errors.ParserError) as err:
        raise ReadmeError(f"README block {block.name!r}: {csv} is not a table ({err})") from None
    missing = [c for c, _ in block.columns if c not in df.columns]
    if missing:
        raise ReadmeError(
            f"README block {block.name!r}: {csv} lacks the column(s) {missing} (it has "
            f"{list(df.columns)}); change BLOCKS in thesislib/runner/readme.py"
        )
    if block.rows is not None:
        df = block.rows(df)
    if df.empty:
        raise ReadmeError(f"README block {block.name!r}: {csv} has no rows to show")
    return df


def _run_line(run: dict) -> str:
    bits = [f"scale {run.get('scale', '?')}"]
    if run.get("date"):
        bits.append(f"run of {run['date']}")
    if run.get("commit"):
        bits.append(f"commit {str(run['commit'])[:12]}")
    return ", ".join(bits)


def render(block: Block, figures: Path, run: dict) -> str:
    """The block's markdown (between its markers): a line naming its table and run, the table,
    and its notes."""
    df = read_table(figures, block)
    heads = [h for _, h in block.columns]
    notes: dict[str, int] = {}
    if block.notes:
        texts = df[block.notes].fillna("").astype(str)
        counts = texts.value_counts()
        for t in dict.fromkeys(texts):
            if len(t) >= NOTE_MIN_CHARS and counts[t] > 1:
                notes[t] = len(notes) + 1
    lines = [
        f"{block.caption} From `figures/{block.table}.csv` (notebook `{block.notebook}`; "
        f"{_run_line(run)}).".strip(),
        "",
        "| " + " | ".join(heads) + " |",
        "|" + "|".join("---" for _ in heads) + "|",
    ]
    for _, r in df.iterrows():
        cells = []
        for col, _ in block.columns:
            v = r[col]
            if col == block.notes and str(v) in notes:
                cells.append(f"note {notes[str(v)]}")
            else:
                cells.append(_cell(None if v is None else v))
        lines.append("| " + " | ".join(cells) + " |")
    if notes:
        lines.append("")
        lines += [f"{k}. {t}" for t, k in notes.items()]
    return "\n".join(lines)


def _span(text: str, block: Block) -> tuple[int, int]:
    begin, end = _begin(block.name), _end(block.name)
    i = text.find(begin)
    j = text.find(end)
    if i < 0 or j < i:
        raise ReadmeError(
            f"the README lacks the markers of block {block.name!r}: a line {begin!r} and, "
            f"below it, a line {end!r}"
        )
    return i + len(begin), j


def _read(readme: Path) -> str:
    try:
        return Path(readme).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise ReadmeError(f"cannot read the README {readme}: {err}") from None


def update(text: str, figures: Path, run: dict, blocks=None) -> str:
    """``text`` (the README) with every block's content written anew (``blocks``: default
    :data:`BLOCKS`)."""
    for block in BLOCKS if blocks is None else blocks:
        i, j = _span(text, block)
        text = text[:i] + "\n" + render(block, figures, run) + "\n" + text[j:]
    return text


def _table_cells(md: str) -> dict[str, dict[str, str]]:
    tables = markdown_tables(md)
    if not tables:
        return {}
    _, header, rows = tables[0]
    return {r[0]: dict(zip(header[1:], r[1:], strict=False)) for r in rows if r}


def check(text: str, figures: Path, run: dict, blocks=None) -> list[str]:
    """Every difference between the README's generated blocks and the tables, one line each
    (block, row, column, the README's value and the table's); empty when they agree."""
    diffs = []
    for block in BLOCKS if blocks is None else blocks:
        i, j = _span(text, block)
        ours = _table_cells(text[i:j])
        theirs = _table_cells(render(block, figures, run))
        where = f"README block {block.name!r} (figures/{block.table}.csv)"
        for row in theirs:
            if row not in ours:
                diffs.append(f"{where}: row {row!r} is missing from the README")
                continue
            for col, v in theirs[row].items():
                if ours[row].get(col) != v:
                    diffs.append(f"{where}: row {row!r}, column {col!r}: the README says "
                                 f"{ours[row].get(col)!r}, the table {v!r}")  # fmt: skip
        for row in ours:
            if row not in theirs:
                diffs.append(f"{where}: row {row!r} is in the README but not in the table")
    return diffs


def _run(timings: Path | None) -> dict:
    from .timings import TimingsError, read_timings

    try:
        return read_timings(path=timings) if timings is not None else read_timings()
    except TimingsError as err:
        raise ReadmeError(str(err)) from None


def main(argv: list[str] | None = None) -> int:
    from ..config import figures_dir

    p = argparse.ArgumentParser(prog="python -m thesislib.runner.readme",
                                description="Write the README's results tables from figures/.")  # fmt: skip
    p.add_argument("--check", action="store_true", help="write nothing; list the differences")
    p.add_argument("--readme", type=Path, default=README)
    p.add_argument("--figures", type=Path, default=None, help="default: $THESIS_FIGURES_DIR")
    p.add_argument("--timings", type=Path, default=None, help="the run's timings.json")
    p.add_argument("--scale-ok", action="store_true", help="write from a run not at full scale")
    args = p.parse_args(argv)
    figures = args.figures if args.figures is not None else figures_dir()
    try:
        run = _run(args.timings)
        text = _read(args.readme)
        if args.check:
            diffs = check(text, figures, run)
            for d in diffs:
                print(d)
            print(f"{args.readme}: {len(diffs)} number(s) differ from {figures}"
                  if diffs else f"{args.readme}: every generated number matches {figures}")  # fmt: skip
            return 1 if diffs else 0
        if run.get("scale") != "full" and not args.scale_ok:
            raise ReadmeError(
                f"the last run's tables are at scale {run.get('scale', 'unknown')!r}, not full: "
                "the README quotes the full-scale run (run `make figures`, or pass --scale-ok "
                "to write them anyway)"
            )
        new = update(text, figures, run)
    except ReadmeError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    if new != text:
        from ..store import atomic_write_text

        atomic_write_text(args.readme, new)
        print(f"{args.readme}: generated tables written from {figures}")
    else:
        print(f"{args.readme}: generated tables already match {figures}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
