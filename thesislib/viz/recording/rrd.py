"""Writing and reading rerun recordings (``.rrd``): one explicit stream per file, atomic.

Conventions (rerun 0.41): an explicit :class:`rerun.RecordingStream` per file (no global
state), geometry logged once as static, series sent whole with ``send_columns``
(:func:`send_series`), times as integer nanoseconds (``sim_time``) or sequences (``epoch``,
``pruning_step``) so rows join. :func:`recording` writes a file through
:func:`thesislib.store.atomic_path` (a unique temporary name in the target's folder, renamed
into place): two writers of one file both succeed and leave a whole recording, a failed one
leaves nothing, a killed one's temporary file is removed by the next write into the folder.
:func:`read_rrd` reads a file back into pandas (``rerun.chunk.RrdReader``) for tests and stills.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from ...store import atomic_path

__all__ = ["check_rrd_path", "recording", "send_series", "read_rrd", "logged"]


def check_rrd_path(path: str | Path) -> Path:
    """``path`` as a ``Path`` to write a recording to; an existing folder raises
    ``IsADirectoryError`` (before anything is computed or written)."""
    path = Path(path)
    if path.is_dir():
        raise IsADirectoryError(
            f"cannot write the recording {path}: it is a folder; give a file name such as "
            f"{path / 'recording.rrd'}"
        )
    return path


@contextlib.contextmanager
def recording(app: str, path: str | Path, recording_id: str) -> Iterator:
    """A recording stream saving to ``path``, atomically.

    Yields a :class:`rerun.RecordingStream` that saves to a unique temporary file beside
    ``path``; when the block ends it is flushed and closed and the file renamed to ``path``
    (an error inside the block removes it and leaves an existing ``path`` as it was).
    """
    import rerun as rr

    path = check_rrd_path(path)
    with atomic_path(path) as tmp:
        rec = rr.RecordingStream(app, recording_id=recording_id)
        rec.save(str(tmp))
        try:
            yield rec
        finally:
            rec.flush()
            rec.disconnect()


def send_series(rec, entity: str, timeline, times, values) -> None:
    """One scalar series, sent whole on ``timeline(times)``."""
    import rerun as rr

    rec.send_columns(
        entity,
        indexes=[timeline(times)],
        columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=float)),
    )


def read_rrd(path: str | Path) -> dict:
    """Read a recording back: ``{entity_path: pandas.DataFrame}``.

    Each frame has one row per logged row; timeline columns (``sim_time`` as int64 ns,
    ``epoch``, ``pruning_step``) and one column per component (``"Scalars:scalars"``, ...)
    holding the logged lists. Static rows have no timeline value.
    """
    import pandas as pd
    from rerun.chunk import RrdReader

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"recording not found: {path}")
    frames: dict[str, list] = {}
    for chunk in RrdReader(str(path)).store().stream():
        batch = chunk.to_record_batch()
        df = batch.to_pandas()
        df = df.drop(columns=[c for c in df.columns if c.startswith("rerun.controls")])
        for c in df.columns:
            if str(batch.schema.field(c).type).startswith("duration"):
                df[c] = df[c].astype("int64")
        frames.setdefault(chunk.entity_path, []).append(df)
    out = {}
    for entity, dfs in frames.items():
        df = pd.concat(dfs, ignore_index=True)
        sort = [c for c in ("sim_time", "epoch", "pruning_step") if c in df.columns]
        out[entity] = df.sort_values(sort, kind="stable").reset_index(drop=True) if sort else df
    return out


def logged(df, component: str, row: int | None = None) -> np.ndarray:
    """A component of a :func:`read_rrd` frame as a numpy array.

    With ``row``: that row's batch, stacked (e.g. the vertex positions of a mesh, shape (n, 3)).
    Without: one value per row, for components logged one value at a time (``Scalars:scalars``
    series), shape (n_rows,) or (n_rows, k).
    """
    col = df[component]
    if row is not None:
        cell = col.iloc[row]
        return np.stack([np.asarray(v) for v in cell]) if len(cell) else np.zeros((0,))
    return np.stack([np.asarray(cell[0]) for cell in col])
