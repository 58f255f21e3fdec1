"""The blueprints of the recordings (the viewer's layout, sent with each recording), built with
the helpers here so that every recording opens alike and reads at 1366 x 768 and 1920 x 1080.

:func:`blueprint` (side panels collapsed, :data:`COLLAPSE_PANELS`, the simplified time panel on
the recording's own timeline), :func:`follow_view_3d` (a 3D view whose camera follows one entity,
e.g. the robot's trunk), :func:`series_view` (a time series view named with its unit, its legend
in a corner kept free of data by :func:`legend_room`, sized in pixels for a 1366 x 768 screen
with :func:`view_height_px` and :func:`stack_shares`, its y range kept to short tick labels by
:func:`label_safe_range` so stacked plots' time axes line up), :func:`palette_overrides` (a
distinct tab10 colour and a name per series), :func:`time_axis` and :func:`sequence_axis` (one
range for stacked plots) and :func:`fixed_view_2d` (a 2D view that does not re-zoom).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "COLLAPSE_PANELS",
    "PALETTE_RGB8",
    "SCREEN_PX",
    "LARGE_SCREEN_PX",
    "PLOT_CHROME_PX",
    "MAX_PX_PER_UNIT",
    "LABEL_RANGE",
    "TIME_PAD",
    "blueprint",
    "follow_view_3d",
    "series_view",
    "legend_room",
    "label_safe_range",
    "large_screen_px",
    "stack_shares",
    "fixed_view_2d",
    "palette_overrides",
    "time_axis",
    "sequence_axis",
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
LARGE_SCREEN_PX = (1920, 1080)
"""The largest screen the layouts are checked on: there plots are tallest, so their y axes
label the finest steps (:func:`label_safe_range`)."""
_CHROME_PX = 110  # the viewer's top bar, the simplified time panel and the view's title
PLOT_CHROME_PX = 44
"""A time series view's own title bar (24 px; in tabs, the tab bar in its place) and time axis
labels (20 px): its plot area is its height less this."""
_LEGEND_LINE_PX = 18  # one legend entry's height
_LEGEND_MARGIN_PX = 24  # the legend box's padding and its gap to the frame
MAX_PX_PER_UNIT = 160.0
"""At most this many pixels per y unit on the largest screen: the viewer labels a y step of
0.1 from about 20 px apart, and a label of 3 characters or more ("0.5", "-0.3", "7000")
widens the y axis' gutter, which shifts that plot's time axis against the plots stacked with
it (rerun issue 11155). With whole-number labels of 1 or 2 characters (-9 .. 99) every gutter
has the viewer's minimum width, and stacked time axes line up to the pixel."""
LABEL_RANGE = (-9.5, 99.5)
"""The values a stacked plot's y range may span: their labels have at most 2 characters."""
TIME_PAD = 0.04
"""A shared time range ends this share after the last time, so the last label is not cut."""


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


def view_height_px(*shares: tuple[float, float], screen=SCREEN_PX) -> float:
    """The height (pixels) of a view on a ``screen`` (default :data:`SCREEN_PX`), from its
    place in the blueprint: ``shares`` are, from the outermost vertical container inwards, each
    container's (row share of the view's branch, sum of the container's row shares)."""
    h = float(screen[1] - _CHROME_PX)
    for share, total in shares:
        h *= share / total
    return h


def stack_shares(entries, legends=None, min_plot_px: float = 70.0) -> list[float]:
    """Row shares of stacked plots sized for their legends: each plot's share is the height it
    needs on :data:`SCREEN_PX` for a legend of ``entries[i]`` lines to take at most 60 % of its
    plot area (or ``min_plot_px`` of plot area without a legend, ``legends[i]`` False)."""
    legends = [True] * len(entries) if legends is None else list(legends)
    need = []
    for n, shown in zip(entries, legends, strict=True):
        plot = (_LEGEND_LINE_PX * max(int(n), 1) + _LEGEND_MARGIN_PX) / 0.6 if shown else 0.0
        need.append(PLOT_CHROME_PX + max(plot, min_plot_px))
    return [round(float(x), 1) for x in need]


def large_screen_px(height_px: float) -> float:
    """A view's height on :data:`LARGE_SCREEN_PX` given its height on :data:`SCREEN_PX`."""
    return height_px * (LARGE_SCREEN_PX[1] - _CHROME_PX) / (SCREEN_PX[1] - _CHROME_PX)


def label_safe_range(lo: float, hi: float, height_px: float, corner: str = "RightTop"):
    """``(lo, hi)`` widened so that the plot (a view ``height_px`` high on :data:`SCREEN_PX`)
    has at most :data:`MAX_PX_PER_UNIT` pixels per unit on :data:`LARGE_SCREEN_PX`, on the side
    of the legend's corner (top corners: upwards). A range beyond :data:`LABEL_RANGE` is kept
    (its labels then widen the gutter): the recordings' plots choose units that stay inside it,
    and the tests check that they do."""
    plot = max(large_screen_px(height_px) - PLOT_CHROME_PX, 1.0)
    need = plot / MAX_PX_PER_UNIT
    if hi - lo < need:
        pad = 0.04 * need  # the data's own side keeps a margin for markers at its edge
        if corner.lower().endswith("top"):
            lo, hi = lo - pad, lo - pad + need
        else:
            lo, hi = hi + pad - need, hi + pad
    return lo, hi


def legend_room(
    values, n_entries: int, corner: str = "RightTop", height_px: float | None = None
) -> tuple[float, float]:
    """A y range for ``values`` that leaves the legend's corner free of data.

    The data fill the lower part of the axis (for a ``...Top`` corner; the upper part for a
    ``...Bottom`` one); the rest is empty, so a legend of ``n_entries`` lines does not cover
    the curves. Without ``height_px`` that is about 6 % of the axis per legend entry plus a
    margin (at most half); with the view's height in pixels (:func:`view_height_px`) it is the
    legend's own height (18 px per entry and 24 px of margin, at most 70 %) in the plot area
    (the view less :data:`PLOT_CHROME_PX`).
    """
    if height_px is not None:
        height_px = max(float(height_px) - PLOT_CHROME_PX, 1.0)  # the plot area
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
    nanoseconds) plus :data:`TIME_PAD` of the span (so the last time's label is not cut at the
    edge): stacked plots given the same one share their time range, so their time cursors line
    up (a series that starts late does not stretch its plot)."""
    import rerun.blueprint as rrb

    end = int(t_end_ns) + int(round(TIME_PAD * (int(t_end_ns) - int(t_start_ns))))
    boundary = rrb.TimeRangeBoundary.absolute
    return rrb.TimeAxis(
        view_range=rrb.TimeRange(start=boundary(nanos=int(t_start_ns)), end=boundary(nanos=end)),
        zoom_lock=False,
    )


def sequence_axis(last: int, first: int = 0):
    """An ``rrb.TimeAxis`` showing a sequence timeline (``epoch``, ``pruning_step``) from
    ``first - 1`` to ``last + 1`` (markers at the first and last step are not cut at the edge):
    the stacked plots of a training or pruning view share it."""
    import rerun.blueprint as rrb

    boundary = rrb.TimeRangeBoundary.absolute
    return rrb.TimeAxis(
        view_range=rrb.TimeRange(
            start=boundary(seq=int(first) - 1), end=boundary(seq=int(last) + 1)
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
    legend: bool = True,
):
    """A time series view of the series under ``origin``, titled ``"{name} ({unit})"``.

    Its legend sits in ``corner`` (``"RightTop"``, ``"LeftBottom"``, ...). With ``values`` (the
    series' values, a list of 1-D arrays, one per series) the y range is :func:`legend_room`'s, so the legend
    (``n_entries`` lines, default one per array) covers no curve. ``overrides`` maps full entity
    paths (``"/pruning/accuracy/rejected"``) to visualizers (``rr.SeriesPoints(...).visualizer()``),
    for series names, markers and colours that stay out of the logged data; ``contents`` is
    the view's query (default ``"$origin/**"``; e.g. ``["+ $origin/**", "- /path/left/out"]``).
    ``height_px`` (the plot's height, :func:`view_height_px`) sizes the legend's room in pixels
    (:func:`legend_room`) and keeps its tick labels short (:func:`label_safe_range`: the plots
    stacked with it then line up); ``axis_x`` is the time axis (:func:`time_axis`: one shared
    range for stacked plots). ``legend=False`` hides the legend (a single series that the title
    names) and leaves no room for it.
    """
    import rerun.blueprint as rrb

    axis_y = None
    if values is not None:
        n = len(values) if n_entries is None else n_entries
        lo, hi = legend_room(values, n if legend else 0, corner, height_px if legend else None)
        if height_px is not None:
            lo, hi = label_safe_range(lo, hi, height_px, corner)
        axis_y = rrb.ScalarAxis(range=(lo, hi))
    return rrb.TimeSeriesView(
        origin=origin,
        name=f"{name} ({unit})",
        plot_legend=rrb.PlotLegend(corner=corner, visible=bool(legend)),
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
