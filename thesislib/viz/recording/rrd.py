"""Writing and reading rerun recordings (``.rrd``): one explicit stream per file, atomic.

Conventions (rerun 0.41): an explicit :class:`rerun.RecordingStream` per file (no global
state), geometry logged once as static, series sent whole with ``send_columns``
(:func:`send_series`), times as integer nanoseconds (``sim_time``) or sequences (``epoch``,
``pruning_step``) so rows join. :func:`recording` writes a file through
:func:`thesislib.store.atomic_path` (a unique temporary name in the target's folder, renamed
into place): two writers of one file both succeed and leave a whole recording, a failed one
leaves nothing, a killed one's temporary file is removed by the next write into the folder.
:func:`read_rrd` reads a file back into pandas (``rerun.chunk.RrdReader``) for tests and stills,
:func:`read_blueprint` the file's blueprint.

Blueprints (the viewer's layout, sent with each recording) are built with the helpers here so that
every recording opens alike: :func:`blueprint` (side panels collapsed, :data:`COLLAPSE_PANELS`,
the simplified time panel on the recording's own timeline), :func:`follow_view_3d` (a 3D view
whose camera follows one entity, e.g. the robot's trunk, instead of framing the whole ground),
:func:`series_view` (a time series view named with its unit, its legend in a corner kept free of
data by :func:`legend_room`, sized in pixels for a 1366 x 768 screen with
:func:`view_height_px`), :func:`palette_overrides` (a distinct tab10 colour and a name per
series), :func:`time_axis` (one time range for stacked plots) and :func:`fixed_view_2d` (a 2D
view that does not re-zoom when the drawing shrinks). :func:`send_series_with_gaps` sends a
series with NaN gaps as values plus an empty row at each gap's start, where the viewer's plot
breaks its line (an empty array in a range query; ``rr.Clear`` is resolved only for latest-at
queries).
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
]

COLLAPSE_PANELS = True
"""Every recording's blueprint collapses the blueprint and selection panels and shows the
simplified time panel (:func:`blueprint`), so that the views get the whole window."""

PALETTE_RGB8 = np.array(
    [
        [31, 119, 180],
        [255, 127, 14],
        [44, 160, 44],
        [214, 39, 40],
        [148, 103, 189],
        [140, 86, 75],
        [227, 119, 194],
        [127, 127, 127],
        [188, 189, 34],
        [23, 190, 207],
    ],
    dtype=np.uint8,
)
"""Matplotlib's ``tab10`` qualitative palette (RGB, uint8): series drawn in one plot take its
colours in order (:func:`palette_overrides`), so no two of them share a colour (rerun's own
colours come from a hash of the entity path and can coincide)."""

SCREEN_PX = (1366, 768)
"""The smallest screen the layouts are sized for (width, height in pixels)."""
_CHROME_PX = 110  # the viewer's top bar, the simplified time panel and the view's title
_LEGEND_LINE_PX = 18  # one legend entry's height
_LEGEND_MARGIN_PX = 24  # the legend box's padding and its gap to the frame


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


# --------------------------------------------------------------------------- blueprints
def blueprint(*parts, timeline: str | None = None):
    """The blueprint of a recording: ``rrb.Blueprint(*parts)`` with the panels every recording
    shares.

    The blueprint and selection panels are collapsed (:data:`COLLAPSE_PANELS`) and the time
    panel is the simplified one (play, scrub) on ``timeline`` (``"sim_time"``, ``"epoch"``,
    ``"pruning_step"``; default: the viewer's choice), so every recording opens with its views
    filling the window and its own timeline selected.

    Send it with ``rec.send_blueprint(blueprint(...))``.
    """
    import rerun.blueprint as rrb

    state = "collapsed" if COLLAPSE_PANELS else "expanded"
    return rrb.Blueprint(
        *parts,
        rrb.TimePanel(state=state, timeline=timeline),
        collapse_panels=COLLAPSE_PANELS,
    )


def follow_view_3d(
    track: str,
    *,
    origin: str = "/",
    name: str | None = None,
    target=(0.0, 0.0, 0.0),
    view_from=(-1.0, -1.0, 0.7),
):
    """A 3D view whose orbiting camera follows the entity ``track`` (an ``rrb.Spatial3DView``).

    Parameters
    ----------
    track : entity path
        An entity that has a shape of its own (the viewer follows the centre of that entity's
        bounding box, not its children's), e.g. the trunk's box
        ``"world/robot/trunk/trunk"``. The camera orbits at 1.5 x the entity's bounding-sphere
        radius (the viewer's framing of a double-clicked entity); scrolling zooms and dragging
        orbits without ending the tracking, panning ends it.
    origin : entity path of the view's space (e.g. ``"world"``)
    name : the view's title
    target : (3,) float
        Where the camera looks before it locks on ``track`` (world frame): e.g. the tracked
        body's first position.
    view_from : (3,) float
        Direction the camera looks from, relative to ``target`` (only the direction matters
        while tracking): the default is from behind-left, above.
    """
    import rerun.blueprint as rrb

    target = np.asarray(target, dtype=float)
    eye = rrb.EyeControls3D(
        kind=rrb.Eye3DKind.Orbital,
        tracking_entity=track,
        look_target=target,
        position=target + np.asarray(view_from, dtype=float),
    )
    return rrb.Spatial3DView(origin=origin, name=name, eye_controls=eye)


def view_height_px(*shares: tuple[float, float]) -> float:
    """The height (pixels) of a view on a :data:`SCREEN_PX` screen, from its place in the
    blueprint: ``shares`` are, from the outermost vertical container inwards, each container's
    (row share of the view's branch, sum of the container's row shares)."""
    h = float(SCREEN_PX[1] - _CHROME_PX)
    for share, total in shares:
        h *= share / total
    return h


def legend_room(
    values, n_entries: int, corner: str = "RightTop", height_px: float | None = None
) -> tuple[float, float]:
    """A y range for ``values`` that leaves the legend's corner free of data.

    The data fill the lower part of the axis (for a ``...Top`` corner; the upper part for a
    ``...Bottom`` one); the rest is empty, so a legend of ``n_entries`` lines does not cover
    the curves. Without ``height_px`` that is about 6 % of the axis per legend entry plus a
    margin (at most half); with the plot's height in pixels (:func:`view_height_px`) it is the
    legend's own height (18 px per entry and 24 px of margin, at most 70 %).
    """
    arrays = [values] if isinstance(values, np.ndarray) else list(values)
    v = np.concatenate([np.ravel(np.asarray(a, dtype=float)) for a in arrays] + [np.zeros(0)])
    v = v[np.isfinite(v)]
    lo, hi = (float(v.min()), float(v.max())) if len(v) else (0.0, 1.0)
    span = hi - lo if hi > lo else max(abs(hi), 1.0)
    pad = 0.05 * span
    room = min(0.5, 0.08 + 0.06 * max(int(n_entries), 1))
    if height_px is not None:
        need = (_LEGEND_LINE_PX * max(int(n_entries), 1) + _LEGEND_MARGIN_PX) / float(height_px)
        room = min(0.7, max(room, need))
    total = (span + 2 * pad) / (1 - room)
    if corner.lower().endswith("top"):
        return lo - pad, lo - pad + total
    return hi + pad - total, hi + pad


def palette_overrides(series, names=None, kind: str = "lines", offset: int = 0) -> dict:
    """Visualizer overrides giving each of ``series`` (full entity paths) its own colour of
    :data:`PALETTE_RGB8`, in order from ``offset``.

    ``names`` (one per series, optional) name them in the legend; ``kind`` is ``"lines"``
    (``rr.SeriesLines``) or ``"points"`` (``rr.SeriesPoints``, circles).
    """
    import rerun as rr

    series = list(series)
    names = [None] * len(series) if names is None else list(names)
    out = {}
    for k, (entity, name) in enumerate(zip(series, names, strict=True)):
        colour = PALETTE_RGB8[(offset + k) % len(PALETTE_RGB8)]
        if kind == "lines":
            vis = rr.SeriesLines(colors=[colour], names=name)
        else:
            vis = rr.SeriesPoints(colors=[colour], names=name, markers="circle", marker_sizes=3.0)
        out[entity] = vis.visualizer()
    return out


def time_axis(t_end_ns: int, t_start_ns: int = 0):
    """An ``rrb.TimeAxis`` showing ``sim_time`` from ``t_start_ns`` to ``t_end_ns`` (integer
    nanoseconds): stacked plots given the same one share their time range, so their time
    cursors line up (a series that starts late does not stretch its plot)."""
    import rerun.blueprint as rrb

    boundary = rrb.TimeRangeBoundary.absolute
    return rrb.TimeAxis(
        view_range=rrb.TimeRange(
            start=boundary(nanos=int(t_start_ns)), end=boundary(nanos=int(t_end_ns))
        ),
        zoom_lock=False,
    )


def series_view(
    origin: str,
    name: str,
    unit: str,
    *,
    values=None,
    n_entries: int | None = None,
    corner: str = "RightTop",
    overrides: dict | None = None,
    contents=None,
    height_px: float | None = None,
    axis_x=None,
):
    """A time series view of the series under ``origin``, titled ``"{name} ({unit})"``.

    Its legend sits in ``corner`` (``"RightTop"``, ``"LeftBottom"``, ...). With ``values`` (the
    series' values, a list of 1-D arrays, one per series) the y range is :func:`legend_room`'s, so the legend
    (``n_entries`` lines, default one per array) covers no curve. ``overrides`` maps full entity
    paths (``"/pruning/accuracy/rejected"``) to visualizers (``rr.SeriesPoints(...).visualizer()``),
    for series names, markers and colours that stay out of the logged data; ``contents`` is
    the view's query (default ``"$origin/**"``; e.g. ``["+ $origin/**", "- /path/left/out"]``).
    ``height_px`` (the plot's height, :func:`view_height_px`) sizes the legend's room in pixels
    (:func:`legend_room`); ``axis_x`` is the time axis (:func:`time_axis`: one shared range
    for stacked plots).
    """
    import rerun.blueprint as rrb

    axis_y = None
    if values is not None:
        n = len(values) if n_entries is None else n_entries
        axis_y = rrb.ScalarAxis(range=legend_room(values, n, corner, height_px))
    return rrb.TimeSeriesView(
        origin=origin,
        name=f"{name} ({unit})",
        plot_legend=rrb.PlotLegend(corner=corner, visible=True),
        axis_x=axis_x,
        axis_y=axis_y,
        overrides=overrides,
        contents=contents if contents is not None else "$origin/**",
    )


def fixed_view_2d(origin: str, name: str, x_range, y_range):
    """A 2D view showing the fixed region ``x_range`` x ``y_range`` (scene units): it does not
    re-zoom as the drawing changes (a network losing neurons while it is pruned)."""
    import rerun.blueprint as rrb

    return rrb.Spatial2DView(
        origin=origin,
        name=name,
        visual_bounds=rrb.VisualBounds2D(x_range=x_range, y_range=y_range),
    )
