"""One page of ``build/report/`` per executed notebook, and what every page shares.

:func:`write_page` turns ``build/notebooks/NN_name.ipynb`` into ``NN_name.html`` (nbconvert's
``lab`` template: the cells, their tables and figures embedded as data), with nothing loaded
from the network (scripts and style sheets from a CDN are dropped; progress bars are already
text, :mod:`.executed`), and above the notebook: the navigation, the scale's banner, what the
notebook reproduces (the README's notebook table), the files it wrote (figures, tables,
recordings with the command that opens each) and any warning its outputs show that its text
does not explain.

A page is rewritten when what it is made of changed, compared by content, never by time: it
carries, in a ``<meta name="thesis-report">``, the sha256 of its sources (the executed
notebook's bytes, the scale, the header) and of its own text, so a page whose notebook was
executed again with the same outputs is kept, and a page edited by hand (or cut off) is
written anew.
"""

from __future__ import annotations

import hashlib
import html
import os
import re
from pathlib import Path
from urllib.parse import quote

__all__ = ["CSS", "ReportError", "banner", "link", "read_executed", "page_is_current", "write_page"]

PAGE_FORMAT = 2
"""Bumped when the page template changes, so that every page is written anew."""

CSS = """
body { font-family: system-ui, sans-serif; max-width: 80rem; margin: 2rem auto; padding: 0 1rem;
       color: #222; }
table { border-collapse: collapse; margin: 1rem 0; font-size: 0.9rem; }
th, td { border: 1px solid #ccc; padding: 0.25rem 0.5rem; text-align: left; vertical-align: top; }
th { background: #f3f3f3; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
nav.thesis { background: #f6f6f6; padding: 0.5rem 1rem; border-bottom: 1px solid #ddd;
      font-family: system-ui, sans-serif; }
.thesis-banner { background: #fff4d6; border: 1px solid #e0b44a; padding: 0.6rem 1rem;
      margin: 0.5rem 0; font-family: system-ui, sans-serif; }
.thesis-about { font-family: system-ui, sans-serif; padding: 0.5rem 1rem; margin: 0.5rem 0;
      border: 1px solid #ddd; background: #fbfbfb; }
.thesis-warn { color: #8a4b00; }
code { font-size: 0.95em; }
nav.thesis a, .thesis-about a, .thesis-banner a { color: #0645ad; text-decoration: underline; }
"""

_EXTERNAL_SCRIPT = re.compile(r"<script[^>]*\bsrc=\"(?:https?:)?//[^\"]*\"[^>]*>\s*</script>", re.S)
_EXTERNAL_LINK = re.compile(r"<link[^>]*\bhref=\"(?:https?:)?//[^\"]*\"[^>]*/?>", re.S)
_META = re.compile(r'<meta name="thesis-report" content="([0-9a-f]{64}) ([0-9a-f]{64})">\n?')


class ReportError(ValueError):
    """An input of the report is not what it should be: the message names the file and what
    is wrong with it."""


def link(target: Path, folder: Path, text: str | None = None) -> str:
    """An ``<a>`` from a page in ``folder`` to ``target`` (a relative, URL-quoted href)."""
    href = quote(os.path.relpath(Path(target).resolve(), Path(folder).resolve()))
    return f'<a href="{href}">{html.escape(text if text is not None else Path(target).name)}</a>'


def banner(scale: str) -> str:
    """The banner every page of a run not at full scale carries (empty at full scale)."""
    if scale == "full":
        return ""
    return (
        f'<div class="thesis-banner"><strong>{html.escape(scale.capitalize())} scale</strong> '
        f"(<code>SCALE={html.escape(scale)}</code>): small counts for tests and previews. These "
        "numbers are not comparable with the thesis's, and the reasons given for differences "
        "were written for the full-scale run. <code>make figures</code> (full scale) "
        "reproduces the thesis's counts.</div>"
    )


def read_executed(path: Path):
    """An executed notebook, read and validated (nbformat 4).

    Raises
    ------
    ReportError
        The file is not a notebook (empty, binary, cut off, foreign JSON): the message names
        it and says how to write it anew.
    """
    import nbformat

    try:
        nb = nbformat.read(path, as_version=4)
        nbformat.validate(nb)
    except Exception as err:  # nbformat raises json, unicode, validation and key errors
        raise ReportError(
            f"the executed notebook {path} is not a readable notebook ({type(err).__name__}: "
            f"{str(err).splitlines()[0][:160] if str(err) else 'no detail'}); run it again with "
            f"`python -m thesislib.runner --force notebooks/{path.stem}.py`"
        ) from None
    return nb


def _page_hash(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def page_is_current(page: Path, source_key: str) -> bool:
    """True when ``page`` was written from ``source_key`` and is unchanged since."""
    try:
        text = page.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return False
    m = _META.search(text)
    if m is None or m.group(1) != source_key:
        return False
    return _page_hash(text[: m.start()] + text[m.end() :]) == m.group(2)


def _nav(stem: str, executed: Path, folder: Path) -> str:
    return (
        f'<nav class="thesis"><a href="index.html">report index</a> &middot; '
        f"{html.escape(stem)} &middot; {link(executed, folder, 'executed notebook (.ipynb)')}"
        "</nav>"
    )


def source_key(executed: Path, header: str) -> str:
    """The sha256 of what a page is made of: the executed notebook's bytes, its header and
    :data:`PAGE_FORMAT`."""
    h = hashlib.sha256()
    h.update(f"format {PAGE_FORMAT}\n".encode())
    h.update(header.encode("utf-8") + b"\0")
    h.update(executed.read_bytes())
    return h.hexdigest()


def write_page(nb, executed: Path, page: Path, header: str, key: str) -> None:
    """Write ``page`` from the executed notebook ``nb`` (read from ``executed``) with the
    ``header`` HTML above the cells, stamped with ``key`` (:func:`source_key`)."""
    from nbconvert import HTMLExporter

    from ..store import atomic_write_text

    stem = executed.stem
    exporter = HTMLExporter(template_name="lab")
    body, _ = exporter.from_notebook_node(nb, resources={"metadata": {"name": stem}})
    body = _EXTERNAL_SCRIPT.sub("", body)  # offline: no require.js / MathJax from a CDN
    body = _EXTERNAL_LINK.sub("", body)
    style = f"<style>{CSS}</style>"
    body = re.sub(r"(</head>)", lambda m: style + m.group(1), body, count=1)
    top = _nav(stem, executed, page.parent) + header
    body = re.sub(r"(<body[^>]*>)", lambda m: m.group(1) + top, body, count=1)
    stamp = f'<meta name="thesis-report" content="{key} {_page_hash(body)}">\n'
    body = re.sub(r"(<head[^>]*>\n?)", lambda m: m.group(1) + stamp, body, count=1)
    atomic_write_text(page, body)
