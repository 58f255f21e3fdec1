"""Rerun recording of a walk across terrain patches with the online classifier: :func:`record_crossing`.

The patches (static meshes, each in its terrain's colour, named by terrain), the robot (solid
shapes, a camera following the trunk) after every physics step, and on the same ``sim_time``
timeline the true terrain under the trunk (a grey band), the predicted terrain (orange dots) and
the prediction's confidence, both terrains by name per tick (a text panel and a label above the
robot), plus a text log line at every boundary and every change of the prediction. Stacked
plots share one time range; a gap without a prediction breaks the confidence line.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .gait import (
    _body_entities,
    _body_poses,
    _hfield_mesh,
    _log_geoms,
    _quat_rotate,
    _send_bodies,
    _terrain_colour,
    sim_time,
)
from .rrd import (
    blueprint,
    check_rrd_path,
    follow_view_3d,
    palette_overrides,
    recording,
    send_series,
    send_series_with_gaps,
    series_view,
    time_axis,
    view_height_px,
)

__all__ = ["record_crossing", "leg_belief_view", "send_leg_beliefs", "TRUE_RGBA8", "PREDICTED_RGB8"]

TRUE_RGBA8 = np.array([40, 40, 40, 150], dtype=np.uint8)
"""The true terrain's colour: a thick, half-transparent dark grey band."""
TRUE_WIDTH = 9.0  # UI points: the predicted dots (6 points across) sit inside it when right
PREDICTED_RGB8 = np.array([255, 127, 14], dtype=np.uint8)
"""The prediction's colour (dots, confidence line, 3D label): bright orange."""
LABEL_HEIGHT = 0.25  # m above the trunk's centre


def _course_text(run, classifier, about: str | None = None) -> str:
    """The course panel (markdown): the terrain index legend first, compact, then the course."""
    from ...terrains import TERRAIN_NAMES

    index = " · ".join(f"**{k}** {t}" for k, t in enumerate(TERRAIN_NAMES))
    if about is None:
        about = (
            f"classifier: {classifier.network.live_structure()} ({classifier.n_synapses} "
            f"synapses), window {classifier.window} ticks, channels {classifier.channel_set}"
            if classifier is not None
            else "predictions: given (one classifier per gait)"
        )
    gaits = " · ".join(f"**{k}** {g}" for k, g in enumerate(run.gaits))
    return (
        f"terrain index: {index}\n\n"
        f"patches: {' → '.join(run.layout.terrains)} (course seed {run.seed})\n\n"
        f"gait index: {gaits}\n\n{about}"
    )


def _now_lines(run, pred, conf, gait_index, probs_label: str) -> list[str]:
    """Per tick (markdown): the true terrain, the prediction with its confidence, the gait."""
    from ...terrains import TERRAIN_NAMES

    out = []
    for k, (t, p) in enumerate(zip(run.truth, pred, strict=True)):
        true = TERRAIN_NAMES[t] if t >= 0 else "none"
        if p >= 0:
            right = "right" if p == t else "wrong"
            guess = f"{TERRAIN_NAMES[p]} ({conf[k]:.2f}, {right})"
        else:
            guess = "none yet" if not (pred[:k] >= 0).any() else "none (gap)"
        line = f"**true:** {true}  \n**{probs_label}:** {guess}"
        if len(run.gaits) > 1:
            line += f"  \n**gait:** {run.gaits[gait_index[k]]}"
        out.append(line)
    return out


def record_crossing(
    run,
    classifier,
    path: str | Path,
    recording_id: str | None = None,
    *,
    probs=None,
    probs_label: str = "predicted",
    power: dict | None = None,
    title: str | None = None,
    leg_beliefs=None,
    about: str | None = None,
):
    """Record a :class:`~thesislib.sim.walk.CourseRun` and a classifier's predictions.

    Parameters
    ----------
    run : CourseRun
        A walk simulated with ``keep_trajectory=True``
        (:func:`thesislib.sim.walk.simulate_course`).
    classifier : OnlineClassifier
        Predicts at every tick from the most recent window
        (:class:`thesislib.experiments.online.classifier.OnlineClassifier`).
    path : path
        The ``.rrd`` file (written atomically).
    probs : ndarray, shape (n_ticks, n_classes), optional
        The predictions to show instead of ``classifier``'s (e.g. a switching controller's
        filtered belief, whose classifier changes with its gait); NaN rows for ticks without one.
    probs_label : str
        What ``probs`` are, in the plot names (``"predicted"``, or e.g. ``"belief"``).
    power : dict of str -> ndarray (n_ticks,), optional
        Power drawn per tick (W) by name (e.g. the servos' copper loss, mechanical power, idle
        power and their total), logged as ``power/<name>`` in one plot.
    leg_beliefs : ndarray, shape (n_ticks, 6, n_classes), optional
        Each leg's belief (e.g. its latest stride's likelihoods,
        :meth:`~thesislib.experiments.online.sensor.TerrainSensor.leg_beliefs`), NaN where it
        has none: logged as one series per leg (:func:`send_leg_beliefs`) in a plot of its own.
    about : str, optional
        What made the predictions, for the course panel (default: the classifier's network).
    title : str, optional
        The 3D view's title; default ``"walk across patches: online classifier"``, or with
        ``probs_label`` other than ``"predicted"`` ``"gait switching mission: <label> and gait"``.

    Logged: ``world/patches/<i>_<terrain>`` (static meshes, labelled), ``world/robot/...``
    (bodies per physics step), ``world/label`` (per tick, above the trunk: the terrain under it
    and the prediction), ``terrain/true`` and ``terrain/predicted`` (terrain index, 10 Hz,
    names in ``terrain/legend``; drawn as a grey band and orange dots), ``terrain/now`` (per
    tick: true and predicted terrain by name), ``terrain/confidence`` (0-1; an empty row at
    the start of every gap without a prediction, so the line breaks there), ``terrain/log``
    (text per event: boundaries, changes of the prediction, gait switches), when the walk
    switched gaits, ``gait/index`` (index into ``run.gaits``, named in the legend), and
    ``power/<name>``. All stacked plots show the same time range (0 to the walk's end).

    Returns
    -------
    Path
    """
    import mujoco
    import rerun as rr
    import rerun.blueprint as rrb

    from ...terrains import TERRAIN_NAMES

    path = check_rrd_path(path)
    if run.qpos is None or run.model is None:
        raise ValueError("the course run has no trajectory: simulate it with keep_trajectory=True")
    probs = classifier.predict_run(run) if probs is None else np.asarray(probs, dtype=float)
    if probs.shape != (len(run.truth), len(TERRAIN_NAMES)):
        raise ValueError(f"probs must have shape ({len(run.truth)}, 14), got {probs.shape}")
    power = {} if power is None else {str(k): np.asarray(v, dtype=float) for k, v in power.items()}
    for k, v in power.items():
        if v.shape != (len(run.truth),):
            raise ValueError(f"power[{k!r}] must have shape ({len(run.truth)},), got {v.shape}")
    ok = np.isfinite(probs).all(axis=1)
    pred = np.where(ok, np.nan_to_num(probs).argmax(axis=1), -1)
    conf = np.where(ok, np.nan_to_num(probs).max(axis=1), np.nan)
    model = run.model
    layout = run.layout
    md = "text/markdown"
    with recording("thesislib_crossing", path, recording_id or f"crossing-{run.seed}") as rec:
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for i, patch in enumerate(layout.patches):
            gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"patch{i}_{patch.terrain}")
            verts, tris, colours = _hfield_mesh(model, gid, _terrain_colour(patch.terrain))
            rec.log(
                f"world/patches/{i}_{patch.terrain}",
                rr.Mesh3D(vertex_positions=verts, triangle_indices=tris, vertex_colors=colours),
                static=True,
            )
            centre = [(patch.x0 + patch.x1) / 2, patch.y1 - 0.1, 0.05]
            rec.log(
                f"world/patches/{i}_{patch.terrain}/label",
                rr.Points3D([centre], labels=[patch.terrain], radii=0.005),
                static=True,
            )
        gi = run.gait_index if run.gait_index is not None else np.zeros(len(run.truth), int)
        switched = len(run.gaits) > 1
        rec.log("terrain/legend", rr.TextDocument(_course_text(run, classifier, about), media_type=md),
                static=True)  # fmt: skip
        body_entity = _body_entities(model)
        geoms = _log_geoms(rec, model, body_entity)
        xpos, xquat = _body_poses(model, run.qpos)
        trunk = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "trunk")
        fwd = _quat_rotate(xquat[0, trunk], [1.0, 0.0, 0.0])
        fwd = np.array([fwd[0], fwd[1], 0.0]) / max(float(np.hypot(fwd[0], fwd[1])), 1e-9)
        left = np.array([-fwd[1], fwd[0], 0.0])
        if title is None:
            title = (
                "walk across patches: online classifier"
                if probs_label == "predicted"
                else f"gait switching mission: {probs_label} and gait"
            )
        view = follow_view_3d(
            geoms[trunk][0],
            origin="world",
            name=title,
            target=xpos[0, trunk],
            view_from=-1.0 * fwd + 0.6 * left + np.array([0.0, 0.0, 0.7]),
        )
        truth_v = run.truth.astype(float)
        pred_v = pred.astype(float)
        pred_v[pred < 0] = np.nan
        t_ticks = np.rint(run.time * 1e9).astype(np.int64)
        axis_x = time_axis(int(t_ticks[-1]))  # every stacked plot: t = 0 to the walk's end
        legs_given = leg_beliefs is not None
        shares = [3, 2, *([2] * (int(switched) + int(bool(power)) + int(legs_given)))]
        height = [view_height_px((k, sum(shares))) for k in shares]
        terrain_view = series_view(
            "terrain",
            f"terrain: true vs {probs_label}",
            "index, names in the course panel",
            values=[truth_v, np.nan_to_num(pred_v, nan=0.0)],
            contents=["+ /terrain/true", "+ /terrain/predicted"],
            height_px=height[0],
            axis_x=axis_x,
            overrides={
                "/terrain/true": rr.SeriesLines(
                    names="true (band)", colors=[TRUE_RGBA8], widths=TRUE_WIDTH
                ).visualizer(),
                "/terrain/predicted": rr.SeriesPoints(
                    names=f"{probs_label} (dots)",
                    colors=[PREDICTED_RGB8],
                    markers="circle",
                    marker_sizes=3.0,
                ).visualizer(),
            },
        )
        conf_name = "confidence" if probs_label == "predicted" else f"{probs_label} of the winner"
        conf_view = series_view(
            "terrain/confidence",
            conf_name,
            "winning share, 0-1",
            values=[np.nan_to_num(conf, nan=0.0)],
            height_px=height[1],
            axis_x=axis_x,
            overrides={
                "/terrain/confidence": rr.SeriesLines(
                    names=conf_name, colors=[PREDICTED_RGB8]
                ).visualizer()
            },
        )
        plots = [terrain_view, conf_view]
        if switched:
            plots.append(
                series_view(
                    "gait",
                    "gait",
                    "index into the course's gaits",
                    values=[gi.astype(float)],
                    height_px=height[2],
                    axis_x=axis_x,
                    overrides=palette_overrides(["/gait/index"], ["gait index"], offset=2),
                )
            )
        if power:
            plots.append(
                series_view(
                    "power",
                    "power drawn by the servos",
                    "W",
                    values=list(power.values()),
                    contents=[f"+ /power/{k}" for k in power],
                    height_px=height[-1],
                    axis_x=axis_x,
                    overrides=palette_overrides([f"/power/{k}" for k in power], list(power)),
                )
            )
        if legs_given:
            leg_view, leg_series = leg_belief_view(leg_beliefs, len(run.truth), height[-1], axis_x)
            plots.append(leg_view)
        rec.send_blueprint(
            blueprint(
                rrb.Horizontal(
                    rrb.Vertical(
                        view,
                        rrb.Horizontal(
                            rrb.TextLogView(origin="terrain/log", name="events"),
                            rrb.Vertical(
                                rrb.TextDocumentView(origin="terrain/now", name="now"),
                                rrb.TextDocumentView(origin="terrain/legend", name="course"),
                                row_shares=[1, 2],
                            ),
                            column_shares=[3, 2],
                        ),
                        row_shares=[3, 2],
                    ),
                    rrb.Vertical(*plots, row_shares=shares),
                    column_shares=[3, 2],
                ),
                timeline="sim_time",
            )
        )
        t_ns = np.rint(np.arange(1, len(run.qpos) + 1) * float(model.opt.timestep) * 1e9)
        t_ns = t_ns.astype(np.int64)
        _send_bodies(rec, body_entity, t_ns, xpos, xquat)
        send_series(rec, "terrain/true", sim_time, t_ticks, truth_v)
        has = np.isfinite(pred_v)
        send_series(rec, "terrain/predicted", sim_time, t_ticks[has], pred_v[has])
        send_series_with_gaps(rec, "terrain/confidence", sim_time, t_ticks, conf)
        if switched:
            send_series(rec, "gait/index", sim_time, t_ticks, gi.astype(float))
        for k, v in power.items():
            send_series(rec, f"power/{k}", sim_time, t_ticks, v)
        if legs_given:
            send_leg_beliefs(rec, t_ticks, leg_series)
        now = _now_lines(run, pred, conf, gi, probs_label)
        rec.send_columns(
            "terrain/now",
            indexes=[sim_time(t_ticks)],
            columns=rr.TextDocument.columns(text=now, media_type=[md] * len(now)),
        )
        # the label above the robot: the terrain under the trunk and the prediction
        step = np.clip(np.searchsorted(t_ns, t_ticks), 0, len(t_ns) - 1)
        above = xpos[step, trunk] + np.array([0.0, 0.0, LABEL_HEIGHT])
        rec.send_columns(
            "world/label",
            indexes=[sim_time(t_ticks)],
            columns=rr.Points3D.columns(
                positions=above,
                labels=[n.replace("**", "").replace("  \n", " | ") for n in now],
                radii=np.full(len(t_ticks), 0.004),
                colors=np.tile(PREDICTED_RGB8, (len(t_ticks), 1)),
                show_labels=np.ones(len(t_ticks), dtype=bool),
            ),
        )
        for k in range(len(run.truth)):
            events = []
            if k and run.truth[k] != run.truth[k - 1] and run.truth[k] >= 0:
                events.append(
                    (f"boundary: {TERRAIN_NAMES[run.truth[k - 1]]} -> "
                     f"{TERRAIN_NAMES[run.truth[k]]}", "WARN")
                )  # fmt: skip
            if pred[k] >= 0 and (k == 0 or pred[k] != pred[k - 1]):
                right = "right" if pred[k] == run.truth[k] else "wrong"
                events.append(
                    (f"{probs_label}: {TERRAIN_NAMES[pred[k]]} ({conf[k]:.2f}, {right})", "INFO")
                )
            elif pred[k] < 0 and k and pred[k - 1] >= 0:
                events.append((f"{probs_label}: none (no prediction)", "INFO"))
            if k and gi[k] != gi[k - 1]:
                events.append(
                    (f"gait switch: {run.gaits[gi[k - 1]]} -> {run.gaits[gi[k]]}", "WARN")
                )
            for text, level in events:
                rec.set_time("sim_time", duration=np.timedelta64(int(t_ticks[k]), "ns"))
                rec.log("terrain/log", rr.TextLog(text, level=level))
    return path


def leg_belief_view(leg_beliefs, n_ticks: int, height_px: int, axis_x):
    """The plot of the per-leg beliefs (one series per leg: the terrain index its belief names,
    ``legs/<leg>``) and those series, (n_ticks,) each with NaN where a leg has no belief."""
    from ...robot.sensors import LEGS

    B = np.asarray(leg_beliefs, dtype=float)
    if B.ndim != 3 or B.shape[:2] != (n_ticks, len(LEGS)):
        raise ValueError(f"leg_beliefs must be ({n_ticks}, {len(LEGS)}, n_classes), got {B.shape}")
    ok = np.isfinite(B).all(axis=2)
    idx = np.where(ok, np.nan_to_num(B).argmax(axis=2), -1).astype(float)
    idx[~ok] = np.nan
    series = {leg: idx[:, k] for k, leg in enumerate(LEGS)}
    names = [f"/legs/{leg}" for leg in LEGS]
    view = series_view(
        "legs",
        "per leg: the terrain its last stride names",
        "index, names in the course panel",
        values=[np.nan_to_num(v, nan=0.0) for v in series.values()],
        contents=[f"+ {n}" for n in names],
        height_px=height_px,
        axis_x=axis_x,
        overrides=palette_overrides(names, [f"leg {leg}" for leg in LEGS], kind="points", offset=3),
    )
    return view, series


def send_leg_beliefs(rec, t_ticks: np.ndarray, series: dict) -> None:
    """Log :func:`leg_belief_view`'s series on ``sim_time`` (ticks without a belief left out)."""
    for leg, v in series.items():
        has = np.isfinite(v)
        send_series(rec, f"legs/{leg}", sim_time, t_ticks[has], v[has])
