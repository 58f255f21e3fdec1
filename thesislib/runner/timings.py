"""``build/notebooks/timings.json``: the record of the last run's times, and reading it back.

The command line (:mod:`.cli`) writes it after every run; the report (:mod:`.report`) reads it.
Both import this module, which owns the file's name and shape, and not each other:

``scale`` (str), ``cores``, ``jobs`` (int), ``total_s``, ``cpu_s`` (seconds), ``date``,
``commit`` (str), ``notebooks`` (``{name: {"wall_s", "cpu_s", "status", "last_run"?}}``),
``stages`` (``{name: {"wall_s", "cpu_s", "status"}}``), ``failed`` (list of names).
:func:`read_timings` checks that shape and names the key, the value and what was expected
when a file is not it.
"""

from __future__ import annotations

import json
import numbers
from pathlib import Path

__all__ = ["timings_path", "read_timings", "TimingsError"]


class TimingsError(ValueError):
    """``timings.json`` is not the runner's record: the message names the file, the key and
    the value."""


def timings_path(out: Path | None = None) -> Path:
    """``build/notebooks/timings.json`` (or in ``--out``): the times of the last run."""
    from ..config import build_dir

    return (Path(out) if out is not None else build_dir() / "notebooks") / "timings.json"


def _bad(path: Path, key: str, value, expected: str) -> TimingsError:
    shown = repr(value)
    shown = shown if len(shown) <= 80 else shown[:77] + "..."
    return TimingsError(
        f"{path}: {key} must be {expected}, got {shown}; it is the runner's record of the "
        "last run: delete it, or rerun `python -m thesislib.runner` to write it anew"
    )


def _seconds(path, key, value):
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or value != value:
        raise _bad(path, key, value, "a number of seconds")


def _entries(path: Path, doc: dict, key: str) -> None:
    table = doc.get(key, {})
    if not isinstance(table, dict):
        raise _bad(path, key, table, "an object {name: {wall_s, cpu_s, status}}")
    for name, e in table.items():
        if not isinstance(e, dict):
            raise _bad(path, f"{key}[{name!r}]", e, "an object {wall_s, cpu_s, status}")
        for k in ("wall_s", "cpu_s"):
            if k in e:
                _seconds(path, f"{key}[{name!r}].{k}", e[k])
        if "status" in e and not isinstance(e["status"], str):
            raise _bad(path, f"{key}[{name!r}].status", e["status"], "a string")
        last = e.get("last_run")
        if last is not None:
            if not isinstance(last, dict):
                raise _bad(path, f"{key}[{name!r}].last_run", last, "an object {wall_s, cpu_s}")
            for k in ("wall_s", "cpu_s"):
                if k in last:
                    _seconds(path, f"{key}[{name!r}].last_run.{k}", last[k])


def read_timings(out: Path | None = None, *, path: Path | None = None) -> dict:
    """The last run's ``timings.json`` as a dict, checked; ``{}`` when there is none.

    Raises
    ------
    TimingsError
        The file is not JSON (empty, binary, cut off) or not of the runner's shape (module
        docstring): the message names the file, the key, the value and what was expected.
    """
    path = Path(path) if path is not None else timings_path(out)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        return {}
    except IsADirectoryError:
        raise TimingsError(f"{path} is a folder, not the runner's timings.json") from None
    try:
        doc = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as err:
        head = raw[:40]
        raise TimingsError(
            f"{path} is not JSON ({type(err).__name__}: {err}; {len(raw)} bytes, starting "
            f"{head!r}); delete it, or rerun `python -m thesislib.runner` to write it anew"
        ) from None
    if not isinstance(doc, dict):
        raise _bad(path, "the document", doc, "an object with scale, notebooks, stages, ...")
    for k in ("scale", "date", "commit"):
        if k in doc and not isinstance(doc[k], str):
            raise _bad(path, k, doc[k], "a string")
    for k in ("cores", "jobs"):
        if k in doc and (isinstance(doc[k], bool) or not isinstance(doc[k], int) or doc[k] < 1):
            raise _bad(path, k, doc[k], "a positive integer")
    for k in ("total_s", "cpu_s"):
        if k in doc:
            _seconds(path, k, doc[k])
    _entries(path, doc, "notebooks")
    _entries(path, doc, "stages")
    failed = doc.get("failed", [])
    if not isinstance(failed, list) or not all(isinstance(n, str) for n in failed):
        raise _bad(path, "failed", failed, "a list of job names")
    return doc
