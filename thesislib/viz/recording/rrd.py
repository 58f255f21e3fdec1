"""Writing and reading rerun recordings (``.rrd``): one explicit stream per file, atomic.

Conventions (rerun 0.41): an explicit :class:`rerun.RecordingStream` per file (no global
state), geometry logged once as static, series sent whole with ``send_columns``
(:func:`send_series`), times as integer nanoseconds (``sim_time``) or sequences (``epoch``,
``pruning_step``) so rows join. :func:`recording` writes a file through
:func:`thesislib.store.atomic_path` (a unique temporary name in the target's folder, renamed
into place): two writers of one file both succeed and leave a whole recording, a failed one
leaves nothing, a killed one's temporary file is removed by the next write into the folder.
:func:`read_rrd` reads a file back into pandas (``rerun.chunk.RrdReader``) for tests and stills,
:func:`read_blueprint` the file's blueprint. :func:`send_series_with_gaps` sends a series with
NaN gaps as values plus an empty row at each gap's start, where the viewer's plot breaks its
line (an empty array in a range query; ``rr.Clear`` is resolved only for latest-at queries).

The blueprint helpers every recording shares are :mod:`~thesislib.viz.recording.blueprints`
(re-exported here).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from ...checks import check_writable_folder
from ...outputs import record_output
from ...store import atomic_path
from .blueprints import (  # noqa: F401  (the blueprint helpers, re-exported)
    COLLAPSE_PANELS,
    LABEL_RANGE,
    LARGE_SCREEN_PX,
    MAX_PX_PER_UNIT,
    PALETTE_RGB8,
    PLOT_CHROME_PX,
    SCREEN_PX,
    TIME_PAD,
    blueprint,
    fixed_view_2d,
    follow_view_3d,
    label_safe_range,
    large_screen_px,
    legend_room,
    palette_overrides,
    sequence_axis,
    series_view,
    stack_shares,
    time_axis,
    view_height_px,
)

__all__ = [
    "COLLAPSE_PANELS",
    "check_rrd_path",
    "recording",
    "send_series",
    "read_rrd",
    "read_blueprint",
    "logged",
    "blueprint",
    "follow_view_3d",
    "series_view",
    "legend_room",
    "fixed_view_2d",
    "PALETTE_RGB8",
    "palette_overrides",
    "time_axis",
    "send_series_with_gaps",
    "view_height_px",
    "large_screen_px",
    "label_safe_range",
    "sequence_axis",
    "stack_shares",
    "SCREEN_PX",
    "LARGE_SCREEN_PX",
    "PLOT_CHROME_PX",
]


def check_rrd_path(path: str | Path) -> Path:
    """``path`` as a ``Path`` to write a recording to; an existing folder raises
    ``IsADirectoryError``, a folder of it (or above) that is a regular file
    ``NotADirectoryError``, a folder this process cannot write to ``PermissionError`` (before
    anything is computed or written)."""
    if not isinstance(path, str | os.PathLike):
        raise TypeError(f"path must be a file path, got {type(path).__name__} {path!r:.80}")
    path = Path(path)
    if path.is_dir():
        raise IsADirectoryError(
            f"cannot write the recording {path}: it is a folder; give a file name such as "
            f"{path / 'recording.rrd'}"
        )
    # tried with a file now: a read-only folder fails before the run is simulated, by name
    check_writable_folder(path.parent, f"the folder of the recording {path.name}")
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
    record_output(path)


def send_series(rec, entity: str, timeline, times, values) -> None:
    """One scalar series, sent whole on ``timeline(times)``."""
    import rerun as rr

    rec.send_columns(
        entity,
        indexes=[timeline(times)],
        columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=float)),
    )


def send_series_with_gaps(rec, entity: str, timeline, times, values) -> np.ndarray:
    """A scalar series with gaps: NaN values are not sent, and the first time of every run of
    NaNs after a value gets an empty row (a clear), so the viewer breaks the line there
    instead of drawing a straight line across the gap.

    Returns the times of the empty rows (the gaps' starts).
    """
    import rerun as rr

    times = np.asarray(times)
    values = np.asarray(values, dtype=float)
    ok = np.isfinite(values)
    starts = ~ok & np.concatenate([[False], ok[:-1]])  # a NaN right after a value
    keep = ok | starts
    rec.send_columns(
        entity,
        indexes=[timeline(times[keep])],
        columns=rr.Scalars.columns(scalars=values[ok]).partition(ok[keep].astype(int)),
    )
    return times[starts]


def _to_pandas(batch):
    """A record batch as a DataFrame; columns pandas cannot convert (union types, such as a
    time axis' range boundaries) become Python objects (``to_pylist``)."""
    import pandas as pd

    unions = [f.name for f in batch.schema if "union" in str(f.type)]
    if not unions:
        return batch.to_pandas()
    keep = batch.drop_columns(unions)
    df = keep.to_pandas()
    for name in unions:
        df[name] = pd.Series(batch.column(name).to_pylist(), index=df.index, dtype=object)
    return df[[f.name for f in batch.schema]]


def _frames(reader, store=None) -> dict:
    import pandas as pd

    frames: dict[str, list] = {}
    for chunk in reader.stream(store=store):
        batch = chunk.to_record_batch()
        df = _to_pandas(batch)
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


def _reader(path: str | Path):
    from rerun.chunk import RrdReader

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"recording not found: {path}")
    return RrdReader(str(path))


def read_rrd(path: str | Path) -> dict:
    """Read a recording back: ``{entity_path: pandas.DataFrame}``.

    Each frame has one row per logged row; timeline columns (``sim_time`` as int64 ns,
    ``epoch``, ``pruning_step``) and one column per component (``"Scalars:scalars"``, ...)
    holding the logged lists. Static rows have no timeline value.
    """
    return _frames(_reader(path))


def read_blueprint(path: str | Path) -> dict:
    """The blueprint sent with a recording, read like :func:`read_rrd`: ``{path: DataFrame}``.

    Paths are the viewer's (``/viewport``, ``/blueprint_panel``, ``/time_panel``,
    ``/view/<id>`` with ``ViewBlueprint:display_name`` and ``ViewBlueprint:space_origin``,
    ``/view/<id>/EyeControls3D``, ``/view/<id>/PlotLegend``, ``/view/<id>/ScalarAxis``, ...).
    Empty if the file holds no blueprint.
    """
    reader = _reader(path)
    stores = reader.blueprints()
    return _frames(reader, stores[0]) if stores else {}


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
