"""The crossing and switching views' plots and texts (:func:`~.crossing.record_crossing`).

- :func:`terrain_rows`: the terrain plot as one named series per terrain (the true terrain a
  translucent band, the prediction dots, both in the terrain's own colour, distinct row by row),
  so the legend names every row; a tick off the course is never drawn as a terrain (the
  recording stops at the edge, :func:`walk_end`);
- :func:`gait_rows`: the gait plot the same way, one named series per gait walked;
- :func:`event_lines` and :func:`latest_events`: the events (boundaries, changes of the
  prediction, gait switches, the end) as log lines, and as a text panel that shows the latest
  first, so the newest line is never below the panel's edge;
- :func:`walk_end`: where the recording stops: the walk's end, the first tick off the course,
  or the first tick the simulation was no longer sound, with the sentence that says so.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "OFF_COURSE",
    "OTHER_TERRAINS",
    "MAX_TERRAIN_ROWS",
    "terrain_name",
    "walk_end",
    "terrain_rows",
    "gait_rows",
    "event_lines",
    "latest_events",
    "LATEST_EVENTS",
]

OFF_COURSE = "off the course"
"""What a tick whose trunk is over no patch (truth -1) is called, wherever a terrain is named."""
BAND_ALPHA = 110  # the true terrain's band: translucent, the dots (opaque) sit inside it
BAND_WIDTH = 9.0  # UI points: the predicted dots (6 points across) sit inside it when right
DOT_SIZE = 3.0
LATEST_EVENTS = 12
"""The event panel shows the latest this many events, newest first."""


def terrain_name(k: int) -> str:
    """The terrain of index ``k``, or :data:`OFF_COURSE` for a negative index (never the last
    name, as ``TERRAIN_NAMES[-1]`` would give)."""
    from ...terrains import TERRAIN_NAMES

    return TERRAIN_NAMES[k] if 0 <= k < len(TERRAIN_NAMES) else OFF_COURSE


def walk_end(run) -> tuple[int, str | None]:
    """``(ticks shown, why the recording stops early or None)``: the ticks before the robot's
    trunk first leaves the course (truth -1) and before the simulation broke down
    (``run.sound_ticks``)."""
    n = len(run.truth)
    off = np.flatnonzero(np.asarray(run.truth) < 0)
    k_off = int(off[0]) if len(off) else n
    sound = getattr(run, "sound_ticks", -1)
    k_sound = n if sound is None or sound < 0 else min(int(sound), n)
    t = np.asarray(run.time, dtype=float)
    if k_sound < k_off:
        at = t[k_sound - 1] if k_sound else 0.0
        return k_sound, (f"the simulation broke down after t = {at:.1f} s (a non-finite or reset "
                         "state): the recording stops at its last sound tick")  # fmt: skip
    if k_off < n:
        return k_off, (f"the robot left the course at t = {t[k_off]:.1f} s (its trunk over no "
                       "patch): the recording stops at the edge")  # fmt: skip
    return n, None


MAX_TERRAIN_ROWS = 8
"""At most this many terrains get a legend line of their own (readable at 1366 x 768); the
terrains that were only ever predicted, beyond those, share one series, :data:`OTHER_TERRAINS`."""
OTHER_TERRAINS = "other_terrains"  # the series' entity name; its legend line: "other terrains"
OTHER_RGB8 = np.array([90, 90, 90], dtype=np.uint8)


def terrain_rows(truth, pred) -> list[tuple[int, str, np.ndarray, np.ndarray]]:
    """The terrains the plot shows, in index order: ``(index, name, true mask, predicted
    mask)`` for every terrain the robot was on, and for the terrains it was predicted on, the
    most often predicted first, up to :data:`MAX_TERRAIN_ROWS` rows; the rest are one last row
    ``(-1, OTHER_TERRAINS, nothing, their ticks)`` (each dot drawn at its terrain's index)."""
    truth, pred = np.asarray(truth), np.asarray(pred)
    true = sorted({int(k) for k in truth if k >= 0})
    said = [int(k) for k in pred if k >= 0 and k not in true]
    counts = {k: said.count(k) for k in set(said)}
    ranked = sorted(counts, key=lambda k: (-counts[k], k))
    room = max(
        MAX_TERRAIN_ROWS - len(true) - (1 if len(ranked) > MAX_TERRAIN_ROWS - len(true) else 0), 0
    )
    own, rest = ranked[:room], ranked[room:]
    rows = [(k, terrain_name(k), truth == k, pred == k) for k in sorted(true + own)]
    if rest:
        rows.append((-1, OTHER_TERRAINS, np.zeros(len(truth), bool), np.isin(pred, rest)))
    return rows


def terrain_overrides(rows, label: str) -> dict:
    """Visualizers of the terrain plot: per terrain a band (true) and dots (``label``) in one
    colour of the tab10 palette (distinct hues row by row: the 3D patches' tab20 colours give two
    terrains one hue), sharing its name so the legend lists it once."""
    import rerun as rr

    from .blueprints import PALETTE_RGB8

    out = {}
    for row, (k, name, _, _) in enumerate(rows):
        if k < 0:  # the terrains only ever predicted, beyond the legend's room: grey dots
            out[f"/terrain/{label}/{name}"] = rr.SeriesPoints(
                names="other terrains (named in the now panel)", colors=[OTHER_RGB8], markers="cross",
                marker_sizes=DOT_SIZE,
            ).visualizer()  # fmt: skip
            continue
        rgb = PALETTE_RGB8[row % len(PALETTE_RGB8)].astype(float)  # distinct hues, row by row
        band = np.array([*rgb, BAND_ALPHA], dtype=np.uint8)
        out[f"/terrain/true/{name}"] = rr.SeriesLines(
            names=name, colors=[band], widths=BAND_WIDTH
        ).visualizer()
        out[f"/terrain/{label}/{name}"] = rr.SeriesPoints(
            names=name, colors=[(rgb * 0.7).astype(np.uint8)], markers="circle",
            marker_sizes=DOT_SIZE,
        ).visualizer()  # fmt: skip
    return out


def gait_rows(gait_index, gaits) -> list[tuple[int, str, np.ndarray]]:
    """``(index, gait name, mask of the ticks it was walked)`` of every gait walked."""
    gi = np.asarray(gait_index)
    return [(k, str(gaits[k]), gi == k) for k in sorted({int(v) for v in gi})]


def event_lines(truth, pred, conf, gi, gaits, label: str, stop: str | None):
    """``[(tick, text, level)]``: a boundary (terrain names, "off the course" for -1), every
    change of the prediction, every gait switch, and the reason the recording stops early."""
    out = []
    n = len(truth)
    for k in range(n):
        if k and truth[k] != truth[k - 1]:
            out.append((k, f"boundary: {terrain_name(truth[k - 1])} -> "
                           f"{terrain_name(truth[k])}", "WARN"))  # fmt: skip
        if pred[k] >= 0 and (k == 0 or pred[k] != pred[k - 1]):
            right = "right" if pred[k] == truth[k] else "wrong"
            out.append((k, f"{label}: {terrain_name(pred[k])} ({conf[k]:.2f}, {right})", "INFO"))
        elif pred[k] < 0 and k and pred[k - 1] >= 0:
            out.append((k, f"{label}: none (no prediction)", "INFO"))
        if k and gi[k] != gi[k - 1]:
            out.append((k, f"gait switch: {gaits[gi[k - 1]]} -> {gaits[gi[k]]}", "WARN"))
    if stop is not None and n:
        out.append((n - 1, stop, "ERROR"))
    return out


def latest_events(events, t_s) -> tuple[list[int], list[str]]:
    """The event panel's documents: at every event's tick, the latest :data:`LATEST_EVENTS`
    events up to it, newest first (markdown), each with its time. Returns (ticks, texts)."""
    ticks, texts = [], []
    lines: list[str] = []
    for k, text, level in events:
        mark = {"WARN": "**", "ERROR": "**"}.get(level, "")
        lines.insert(0, f"- {t_s[k]:5.1f} s: {mark}{text}{mark}")
        shown = lines[:LATEST_EVENTS]
        more = len(lines) - len(shown)
        doc = "\n".join(shown) + (f"\n- ... {more} earlier" if more else "")
        if ticks and ticks[-1] == k:
            texts[-1] = doc
        else:
            ticks.append(k)
            texts.append(doc)
    return ticks, texts
