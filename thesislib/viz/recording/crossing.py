"""Rerun recording of a walk across terrain patches with the online classifier: :func:`record_crossing`.

The patches (static meshes, each in its terrain's colour, named by terrain), the robot (solid
shapes, a camera following the trunk) after every physics step, and on the same ``sim_time``
timeline the true terrain under the trunk (a band) and the predicted terrain (dots), one named
series per terrain in its patch's colour, the prediction's confidence, both terrains by name per
tick (a text panel and a label above the robot), and the events (every boundary, change of the
prediction and gait switch) latest first. Stacked plots share one time range; a gap without a
prediction breaks the confidence line. The recording stops at the edge when the robot leaves
the course, and says so (:mod:`~thesislib.viz.recording.crossing_views`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .crossing_legs import leg_belief_view, leg_series, send_leg_beliefs
from .crossing_views import (
    event_lines,
    gait_rows,
    latest_events,
    terrain_name,
    terrain_overrides,
    terrain_rows,
    walk_end,
)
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
    stack_shares,
    time_axis,
    view_height_px,
)

__all__ = ["record_crossing", "leg_belief_view", "send_leg_beliefs", "PREDICTED_RGB8"]

PREDICTED_RGB8 = np.array([255, 127, 14], dtype=np.uint8)
"""The prediction's colour (dots, confidence line, 3D label): bright orange."""
LABEL_HEIGHT = 0.25  # m above the trunk's centre


def _power_note(run) -> str:
    """Why the servo power can spike above what its datasheet servo could draw."""
    from ...robot.servo import N_SERVOS, SERVO

    bound = N_SERVOS * SERVO.voltage * SERVO.stall_current
    limit = float(np.abs(run.model.actuator_forcerange).max())
    head = (
        f"power: the {SERVO.name} model ({SERVO.stall_torque:g} N m at {SERVO.stall_current:g} A "
        f"stall: {N_SERVOS} servos at stall draw {bound / 1e3:.2f} kW); "
    )
    if limit <= SERVO.stall_torque * (1.0 + 1e-9):  # the field profile's datasheet servos
        return head + (
            f"the simulated servos are that datasheet's (at most {limit:g} N m, on its "
            "torque-speed line), so the power stays within it (tab: beyond the servo's envelope)"
        )
    return head + (
        f"the simulated servos push up to {limit:g} N m, so where they strain (a stumble, the "
        f"course's edge) the model extrapolates beyond any {SERVO.name} (tab: beyond the "
        "servo's envelope)"
    )


def _course_text(
    run,
    classifier,
    stop: str | None,
    power: bool = False,
    about: str | None = None,
    indices=(),
) -> str:
    """The course panel (markdown): the patches by name, the gaits, the classifier, what the
    power plot can show, and why the recording stops early."""
    about = about or (
        f"classifier: {classifier.network.live_structure()} ({classifier.n_synapses} "
        f"synapses), window {classifier.window} ticks, channels {classifier.channel_set}"
        if classifier is not None
        else "predictions: given (one classifier per gait)"
    )
    text = (
        f"patches: {' → '.join(run.layout.terrains)} (course seed {run.seed})\n\n"
        f"physics profile: {getattr(run, 'physics', 'lpzrobots')}\n\n"
        f"gaits: {' · '.join(run.gaits)}\n\n{about}"
    )
    if len(indices):  # the legs' plot shows terrain indices: their names
        text += "\n\nterrain index (per-leg plot): " + " · ".join(
            f"**{k}** {terrain_name(k)}" for k in indices
        )
    if power:
        text += f"\n\n{_power_note(run)}"
    return (f"**{stop}**\n\n" if stop else "") + text  # first: seen without scrolling


def _now_lines(truth, pred, conf, gait_index, gaits, probs_label: str) -> list[str]:
    """Per tick (markdown): the true terrain, the prediction with its confidence, the gait."""
    out = []
    for k, (t, p) in enumerate(zip(truth, pred, strict=True)):
        if p >= 0:
            right = "right" if p == t else "wrong"
            guess = f"{terrain_name(p)} ({conf[k]:.2f}, {right})"
        else:
            guess = "none yet" if not (pred[:k] >= 0).any() else "none (gap)"
        line = f"**true:** {terrain_name(t)}  \n**{probs_label}:** {guess}"
        if len(gaits) > 1:
            line += f"  \n**gait:** {gaits[gait_index[k]]}"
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
        power and their total), plotted in kW as ``power/<name>`` in one plot.
    leg_beliefs : ndarray, shape (n_ticks, 6, n_classes), optional
        Each leg's belief (e.g. its latest stride's likelihoods,
        :meth:`~thesislib.experiments.online.sensor.TerrainSensor.leg_beliefs`), NaN where it
        has none: logged as one series per leg (``legs/<leg>``) in a plot of its own.
    about : str, optional
        What made the predictions, for the course panel (default: the classifier's network).
    title : str, optional
        The 3D view's title; default ``"walk across patches: online classifier"``, or with
        ``probs_label`` other than ``"predicted"`` ``"gait switching mission: <label> and gait"``
        (with ``" (no gait switch in this walk)"`` when the gait never changed: a recording
        says when what its title promises does not happen, and its event log says so too).

    The recording shows the walk up to its end, or up to the edge: when the robot's trunk
    leaves the course (truth -1) or the simulation breaks down (``run.sound_ticks``), it stops
    at the last tick before, says so in the event panel, the text log and the course panel,
    and shows nothing after (no tick off the course is drawn as a terrain).

    Logged: ``world/patches/<i>_<terrain>`` (static meshes, labelled), ``world/robot/...``
    (bodies per physics step), ``world/label`` (per tick, above the trunk: the terrain under it
    and the prediction), ``terrain/true/<terrain>`` and ``terrain/predicted/<terrain>`` (the
    terrain index, 10 Hz, one series per terrain named by it, each in a colour of its own: a
    band where the robot is on it, dots where it is predicted), ``terrain/now`` (per tick: true and
    predicted terrain by name), ``terrain/confidence`` (0-1; an empty row at the start of every
    gap without a prediction, so the line breaks there), ``terrain/log`` (text per event:
    boundaries, changes of the prediction, gait switches, the early stop),
    ``terrain/events`` (the latest events, newest first), when the walk switched gaits
    ``gait/<gait>`` (index into ``run.gaits``, one series per gait walked), and
    ``power/<name>`` (kW) with ``servo/beyond_envelope`` (the share of joint-steps beyond the
    datasheet servo's torque-speed line), with ``leg_beliefs`` ``legs/<leg>`` (the terrain
    index each leg's belief names). All stacked plots show the same time range (0 to the last
    tick shown).

    Returns
    -------
    Path
    """
    import mujoco
    import rerun as rr

    from ...sim.model import CONTROL_INTERVAL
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
    n, stop = walk_end(run)
    if n == 0:
        raise ValueError(f"nothing to record: {stop}")
    truth = np.asarray(run.truth[:n])
    ok = np.isfinite(probs[:n]).all(axis=1)
    pred = np.where(ok, np.nan_to_num(probs[:n]).argmax(axis=1), -1)
    conf = np.where(ok, np.nan_to_num(probs[:n]).max(axis=1), np.nan)
    gi = run.gait_index[:n] if run.gait_index is not None else np.zeros(n, int)
    power = {k: v[:n] / 1e3 for k, v in power.items()}  # W -> kW: short tick labels
    model = run.model
    layout = run.layout
    md = "text/markdown"
    t_ticks = np.rint(run.time[:n] * 1e9).astype(np.int64)
    legs = leg_series(leg_beliefs, len(run.truth)) if leg_beliefs is not None else {}
    legs = {leg: v[:n] for leg, v in legs.items()}
    named = np.concatenate([np.zeros(0), *legs.values()])
    leg_indices = sorted({int(k) for k in named[np.isfinite(named)]})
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
        switched = len(run.gaits) > 1
        rec.log(
            "terrain/legend",
            rr.TextDocument(
                _course_text(run, classifier, stop, bool(power), about, leg_indices), media_type=md
            ),
            static=True,
        )

        body_entity = _body_entities(model)
        geoms = _log_geoms(rec, model, body_entity)
        n_steps = min(len(run.qpos), n * CONTROL_INTERVAL)
        xpos, xquat = _body_poses(model, run.qpos[:n_steps])
        trunk = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "trunk")
        n_switches = int(np.count_nonzero(np.diff(gi)))
        if title is None:
            title = (
                "walk across patches: online classifier"
                if probs_label == "predicted"
                else f"gait switching mission: {probs_label} and gait"
                + ("" if n_switches else " (no gait switch in this walk)")
            )
        rows = terrain_rows(truth, pred)
        grows = gait_rows(gi, run.gaits) if switched else []
        rec.send_blueprint(
            _blueprint(
                run,
                geoms[trunk][0],
                xpos[0, trunk],
                xquat[0, trunk],
                title,
                rows,
                grows,
                (truth, pred),
                power,
                probs_label,
                int(t_ticks[-1]),
                legs,
            )  # fmt: skip
        )
        t_ns = np.rint(np.arange(1, n_steps + 1) * float(model.opt.timestep) * 1e9)
        _send_bodies(rec, body_entity, t_ns.astype(np.int64), xpos, xquat)
        for k, name, on, said in rows:
            if on.any():
                send_series_with_gaps(rec, f"terrain/true/{name}", sim_time, t_ticks,
                                      np.where(on, float(k), np.nan))  # fmt: skip
            if said.any():  # each dot at its terrain's index (the other terrains' too)
                send_series(rec, f"terrain/predicted/{name}", sim_time, t_ticks[said],
                            pred[said].astype(float))  # fmt: skip
        send_series_with_gaps(rec, "terrain/confidence", sim_time, t_ticks, conf)
        for k, name, on in grows:
            send_series_with_gaps(rec, f"gait/{name}", sim_time, t_ticks,
                                  np.where(on, float(k), np.nan))  # fmt: skip
        for k, v in power.items():
            send_series(rec, f"power/{k}", sim_time, t_ticks, v)
        if power and run.beyond_envelope is not None:
            send_series(rec, "servo/beyond_envelope", sim_time, t_ticks, run.beyond_envelope[:n])
        send_leg_beliefs(rec, sim_time, t_ticks, legs)
        now = _now_lines(truth, pred, conf, gi, run.gaits, probs_label)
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
                labels=[x.replace("**", "").replace("  \n", " | ") for x in now],
                radii=np.full(n, 0.004),
                colors=np.tile(PREDICTED_RGB8, (n, 1)),
                show_labels=np.ones(n, dtype=bool),
            ),
        )
        events = event_lines(truth, pred, conf, gi, run.gaits, probs_label, stop)
        if switched and not n_switches:  # a switching walk that never switched says so
            events.append((n - 1, f"no gait switch in this walk: {run.gaits[gi[0]]} throughout",
                           "WARN"))  # fmt: skip
        for k, text, level in events:
            rec.set_time("sim_time", duration=np.timedelta64(int(t_ticks[k]), "ns"))
            rec.log("terrain/log", rr.TextLog(text, level=level))
        ticks, docs = latest_events(events, run.time[:n])
        if ticks:
            rec.send_columns(
                "terrain/events",
                indexes=[sim_time(t_ticks[ticks])],
                columns=rr.TextDocument.columns(text=docs, media_type=[md] * len(docs)),
            )
    return path


def _blueprint(run, track, start, quat, title, rows, grows, ticks, power, label, t_end, legs):
    """The layout: the 3D view following the trunk over the latest events, the now and course
    panels; beside it the stacked plots on one time range (terrain, gait, the legs' beliefs,
    confidence, power)."""
    import rerun.blueprint as rrb

    fwd = _quat_rotate(quat, [1.0, 0.0, 0.0])
    fwd = np.array([fwd[0], fwd[1], 0.0]) / max(float(np.hypot(fwd[0], fwd[1])), 1e-9)
    left = np.array([-fwd[1], fwd[0], 0.0])
    view = follow_view_3d(
        track,
        origin="world",
        name=title,
        target=start,
        view_from=-1.0 * fwd + 0.6 * left + np.array([0.0, 0.0, 0.7]),
    )
    truth, pred = ticks
    axis_x = time_axis(t_end)  # every stacked plot: t = 0 to the last tick shown
    drawn = {k: v for k, v in power.items() if np.ptp(v) > 0}  # a constant (idle) is named
    steady = {k: float(v[0]) for k, v in power.items() if k not in drawn}
    conf_name = "confidence" if label == "predicted" else f"{label} of the winner"
    entries = [len(rows), *([len(grows)] if grows else []), *([len(legs)] if legs else []),
               *([len(drawn)] if power else [])]  # fmt: skip
    shares = stack_shares([*entries, 0], [True] * len(entries) + [False], min_plot_px=60.0)
    tabbed = bool(power)  # the switching view: power and the winner's share share a tab
    if tabbed:
        shares = [*shares[:-2], max(shares[-2], shares[-1])]
    height = [view_height_px((k, sum(shares))) for k in shares]
    shown = [int(k) for k in truth if k >= 0] + [int(k) for k in pred if k >= 0]
    idx = [float(min(shown)), float(max(shown))] if shown else [0.0, 0.0]
    plots = [
        series_view(
            "terrain",
            f"terrain: band true, dots {label}",
            "terrain index",
            values=[np.array([idx[0] - 0.6, idx[1] + 0.6])],
            n_entries=len(rows),
            height_px=height[0],
            axis_x=axis_x,
            contents=["+ /terrain/true/**", "+ /terrain/predicted/**"],
            overrides=terrain_overrides(rows, "predicted"),
        )
    ]
    if grows:
        plots.append(
            series_view(
                "gait",
                "gait walked",
                "gait index",
                values=[np.array([grows[0][0] - 0.6, grows[-1][0] + 0.6])],
                n_entries=len(grows),
                height_px=height[1],
                axis_x=axis_x,
                overrides=palette_overrides(
                    [f"/gait/{g}" for _, g, _ in grows], [g for _, g, _ in grows], offset=2
                ),  # fmt: skip
            )
        )
    if legs:
        plots.append(leg_belief_view(legs, height[len(plots)], axis_x, idx))
    last = height[-1]  # in tabs, the tab bar takes the place of the view's title bar
    conf_view = series_view(
        "terrain/confidence",
        conf_name,
        "winning share, 0-1",
        values=[np.array([0.0, 1.0])],
        height_px=last,
        axis_x=axis_x,
        legend=False,
        overrides=palette_overrides(["/terrain/confidence"], [conf_name], offset=1),
    )
    if tabbed:
        extra = ", ".join(f"{k} {v * 1e3:.0f} W" for k, v in steady.items())
        names = [f"{k} (with {extra})" if k == "total" and extra else k for k in drawn]
        power_view = series_view(
            "power",
            "servo power",
            "kW",
            values=[np.concatenate([[0.0], *drawn.values()])],
            n_entries=len(drawn),
            contents=[f"+ /power/{k}" for k in drawn],
            height_px=last,
            axis_x=axis_x,
            overrides=palette_overrides([f"/power/{k}" for k in drawn], names),
        )
        beyond = series_view(
            "servo",
            "beyond the servo's envelope",
            "share of joint-steps, 0-1",
            values=[np.array([0.0, 1.0])],
            height_px=last,
            axis_x=axis_x,
            legend=False,
            overrides=palette_overrides(["/servo/beyond_envelope"], ["beyond"], offset=3),
        )
        tabs = [power_view, beyond, conf_view] if run.beyond_envelope is not None else [
            power_view, conf_view]  # fmt: skip
        plots.append(rrb.Tabs(*tabs))
    else:
        plots.append(conf_view)
    return blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                view,
                rrb.Horizontal(
                    rrb.TextDocumentView(origin="terrain/events", name="events, latest first"),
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
