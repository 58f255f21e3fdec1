"""Reading the README's tables: what each notebook reproduces, and markdown tables in general.

The README holds the one description of every notebook (its ``| notebook | reproduces |``
table); the report (:mod:`.report`) shows it beside each notebook instead of saying it a
second time. :func:`markdown_tables` reads GitHub-style pipe tables out of a markdown text
(the README, or a ``figures/*.md`` table), :func:`notebook_table` the notebook table by its
header.
"""

from __future__ import annotations

import re
from pathlib import Path

__all__ = ["README", "markdown_tables", "split_row", "notebook_table"]


def _readme() -> Path:
    from ..config import ROOT

    return ROOT / "README.md"


README = _readme()
"""The project's README (the repository's root)."""

_SEPARATOR = re.compile(r"^\|?\s*:?-{3,}:?\s*(\|\s*:?-{3,}:?\s*)*\|?\s*$")


def split_row(line: str) -> list[str]:
    """The cells of one pipe-table line (``| a | b |`` -> ``["a", "b"]``); a ``\\|`` stays in
    its cell, and a ``|`` inside backticks does not split one."""
    body = line.strip()
    body = body[1:] if body.startswith("|") else body
    body = body[:-1] if body.endswith("|") and not body.endswith("\\|") else body
    cells, cur, code = [], [], False
    i = 0
    while i < len(body):
        ch = body[i]
        if ch == "\\" and i + 1 < len(body) and body[i + 1] == "|":
            cur.append("|")
            i += 2
            continue
        if ch == "`":
            code = not code
        if ch == "|" and not code:
            cells.append("".join(cur).strip())
            cur = []
        else:
            cur.append(ch)
        i += 1
    cells.append("".join(cur).strip())
    return cells


def markdown_tables(text: str) -> list[tuple[int, list[str], list[list[str]]]]:
    """Every pipe table of a markdown ``text``: ``(line number of its header, header cells,
    rows of cells)``, in order."""
    lines = text.splitlines()
    out = []
    k = 0
    while k < len(lines) - 1:
        if lines[k].lstrip().startswith("|") and _SEPARATOR.match(lines[k + 1].strip()):
            header = split_row(lines[k])
            rows = []
            j = k + 2
            while j < len(lines) and lines[j].lstrip().startswith("|"):
                rows.append(split_row(lines[j]))
                j += 1
            out.append((k, header, rows))
            k = j
        else:
            k += 1
    return out


def notebook_table(readme: str | Path | None = None) -> dict[str, str]:
    """``{notebook stem: what it reproduces}`` from the README's ``| notebook | reproduces |``
    table (markdown text, as written there); ``{}`` when the README or the table is missing."""
    path = Path(readme) if readme is not None else README
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return {}
    for _, header, rows in markdown_tables(text):
        if [h.lower() for h in header[:2]] == ["notebook", "reproduces"]:
            return {r[0].strip("` "): r[1] for r in rows if len(r) >= 2 and r[0]}
    return {}
