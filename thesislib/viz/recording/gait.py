"""Rerun recording of one simulated gait session: :func:`record_gait`.

The robot's bodies moving over the terrain (3D, solid shapes, the camera following the trunk),
the 18 joint angles, 6 foot contacts and the 2 CPG outputs as time series on the ``sim_time``
timeline (views named with their units), the terrain name, its (noised) features and the run's
seed as static text.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .rrd import (
    blueprint,
    check_rrd_path,
    follow_view_3d,
    palette_overrides,
    recording,
    send_series,
    series_view,
    time_axis,
    view_height_px,
)

__all__ = ["record_gait"]

#: Table 4.1's grouping of the sensors, for entity paths and the blueprint.
_SENSOR_GROUP = {"T": "angles/thoraco_TC", "C": "angles/coxa_CTr", "F": "angles/femur_FTi"}
#: The views' titles and units (lpzrobots' units, :mod:`thesislib.robot.sensors`).
_GROUP_TITLE = {
    "angles/thoraco_TC": "TC joint angle",
    "angles/coxa_CTr": "CTr joint angle",
    "angles/femur_FTi": "FTi joint angle",
}
ANGLE_UNIT = "lpzrobots units, ±1 = joint limits"
CONTACT_UNIT = "0-1, scaled foot penetration"
CPG_UNIT = "tanh activation, -1..1"
OVERLAP_TOL = 0.06
"""Joint-angle curves closer than this everywhere (lpzrobots units; about 3 px on the plot)
are drawn as one curve whose legend entry names every leg on it (:func:`overlapping_legs`)."""


def overlapping_legs(curves, tol: float = OVERLAP_TOL) -> list[list[int]]:
    """Groups of curves that lie on one another (max. absolute difference below ``tol`` to
    the group's first curve), in order: in a tripod gait the three legs of a tripod move
    alike, so six joint-angle curves are two visible ones."""
    curves = [np.asarray(c, dtype=float) for c in curves]
    groups: list[list[int]] = []
    for j, c in enumerate(curves):
        for g in groups:
            if np.nanmax(np.abs(curves[g[0]] - c)) < tol:
                g.append(j)
                break
        else:
            groups.append([j])
    return groups


def _sensor_entity(name: str) -> str:
    if name.startswith("A"):
        return f"sensors/{_SENSOR_GROUP[name[1]]}/{name}"
    return f"sensors/foot_contact/{name}"


def _wxyz_to_xyzw(q: np.ndarray) -> np.ndarray:
    """MuJoCo quaternions are (w, x, y, z); rerun's are (x, y, z, w)."""
    q = np.asarray(q)
    return np.concatenate([q[..., 1:], q[..., :1]], axis=-1)


def _quat_rotate(q_wxyz: np.ndarray, v: np.ndarray) -> np.ndarray:
    import mujoco

    out = np.empty(3)
    mujoco.mju_rotVecQuat(out, np.asarray(v, dtype=float), np.asarray(q_wxyz, dtype=float))
    return out


def _terrain_colour(terrain: str) -> np.ndarray:
    import matplotlib

    from ...terrains import TERRAIN_NAMES

    rgb = matplotlib.colormaps["tab20"](TERRAIN_NAMES.index(terrain) / 14)[:3]
    return np.array(rgb)


def _hfield_mesh(model, geom: int, colour: np.ndarray):
    """Vertices (nrow*ncol, 3), triangles and height-shaded colours of a heightfield geom."""
    hf = int(model.geom_dataid[geom])
    nrow, ncol = int(model.hfield_nrow[hf]), int(model.hfield_ncol[hf])
    rx, ry, elev, _ = model.hfield_size[hf]
    z = np.asarray(model.hfield_data[model.hfield_adr[hf] : model.hfield_adr[hf] + nrow * ncol])
    z = z.reshape(nrow, ncol) * elev
    gx, gy = np.meshgrid(np.linspace(-rx, rx, ncol), np.linspace(-ry, ry, nrow))
    verts = np.column_stack([gx.ravel(), gy.ravel(), z.ravel()]) + model.geom_pos[geom]
    r, c = np.meshgrid(np.arange(nrow - 1), np.arange(ncol - 1), indexing="ij")
    a = (r * ncol + c).ravel()
    tris = np.concatenate(
        [np.column_stack([a, a + 1, a + ncol]), np.column_stack([a + 1, a + ncol + 1, a + ncol])]
    )
    span = max(float(z.max() - z.min()), 1e-9)
    shade = 0.55 + 0.45 * ((z.ravel() - z.min()) / span)
    colours = (np.clip(colour[None] * shade[:, None], 0, 1) * 255).astype(np.uint8)
    return verts, tris.astype(np.uint32), colours


def sim_time(t_ns):
    """A rerun ``sim_time`` column (a duration) of times in integer nanoseconds."""
    import rerun as rr

    return rr.TimeColumn("sim_time", duration=np.asarray(t_ns, "timedelta64[ns]"))


def _body_entities(model) -> dict[int, str]:
    """Entity path of every robot body: ``world/robot/<body name>``."""
    import mujoco

    return {
        b: f"world/robot/{mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) or b}"
        for b in range(1, model.nbody)
    }


def _body_poses(model, qpos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World positions (n, nbody, 3) and quaternions (n, nbody, 4, MuJoCo's w x y z) of every
    body for generalised positions ``qpos`` (n, nq) (forward kinematics)."""
    import mujoco

    data = mujoco.MjData(model)
    n = len(qpos)
    xpos = np.empty((n, model.nbody, 3))
    xquat = np.empty((n, model.nbody, 4))
    for k in range(n):
        data.qpos[:] = qpos[k]
        mujoco.mj_kinematics(model, data)
        xpos[k], xquat[k] = data.xpos, data.xquat
    return xpos, xquat


def _send_bodies(rec, body_entity: dict, t_ns: np.ndarray, xpos, xquat) -> None:
    """Each body's pose at every time of ``t_ns``, one ``send_columns`` per body."""
    import rerun as rr

    for b, entity in body_entity.items():
        rec.send_columns(
            entity,
            indexes=[sim_time(t_ns)],
            columns=rr.Transform3D.columns(
                translation=xpos[:, b], quaternion=_wxyz_to_xyzw(xquat[:, b])
            ),
        )


def _log_geoms(rec, model, body_entity) -> dict[int, list[str]]:
    """Each robot geom once, static, in its body's frame (visual shapes, filled).

    Returns each body's geom entities."""
    import mujoco
    import rerun as rr

    solid = rr.components.FillMode.Solid
    geoms: dict[int, list[str]] = {}
    for g in range(model.ngeom):
        body = int(model.geom_bodyid[g])
        if body == 0:
            continue
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}"
        gtype, size = int(model.geom_type[g]), model.geom_size[g]
        pos, quat = model.geom_pos[g], model.geom_quat[g]
        rgba = (np.asarray(model.geom_rgba[g]) * 255).astype(np.uint8)
        entity = f"{body_entity[body]}/{name}"
        if gtype == mujoco.mjtGeom.mjGEOM_BOX:
            shape = rr.Boxes3D(
                half_sizes=[size],
                centers=[pos],
                quaternions=[_wxyz_to_xyzw(quat)],
                colors=[rgba],
                fill_mode=solid,
            )
        elif gtype == mujoco.mjtGeom.mjGEOM_CAPSULE:
            base = pos + _quat_rotate(quat, [0.0, 0.0, -size[1]])  # rerun: from base along +z
            shape = rr.Capsules3D(
                lengths=[2 * size[1]],
                radii=[size[0]],
                translations=[base],
                quaternions=[_wxyz_to_xyzw(quat)],
                colors=[rgba],
                fill_mode=solid,
            )
        elif gtype == mujoco.mjtGeom.mjGEOM_SPHERE:
            shape = rr.Ellipsoids3D(
                half_sizes=[[size[0]] * 3], centers=[pos], colors=[rgba], fill_mode=solid
            )
        else:
            continue
        rec.log(entity, shape, static=True)
        geoms.setdefault(body, []).append(entity)
    return geoms


def _gait_blueprint(terrain: str, track: str, start, heading, values, cpg, t_end_ns: int):
    """The gait session's layout: the 3D view following the trunk, the run's text, and the
    sensor plots (joint angles in tabs per joint type, foot contacts, CPG outputs) on one time
    range, so their time axes line up."""
    import rerun.blueprint as rrb

    from ...sim import SENSOR_NAMES

    fwd = np.array([heading[0], heading[1], 0.0]) / max(float(np.hypot(*heading[:2])), 1e-9)
    left = np.array([-fwd[1], fwd[0], 0.0])
    view = follow_view_3d(
        track,
        origin="world",
        name=f"AMOS II on {terrain} (camera follows the trunk)",
        target=start,
        view_from=-1.0 * fwd + 0.6 * left + np.array([0.0, 0.0, 0.7]),
    )
    cols = {g: [] for g in (*_SENSOR_GROUP.values(), "foot_contact")}
    names = {g: [] for g in cols}
    for j, name in enumerate(SENSOR_NAMES):
        group = _sensor_entity(name).removeprefix("sensors/").rsplit("/", 1)[0]
        cols[group].append(values[:, j])
        names[group].append(name)
    shares = [3, 3, 2]
    height = [view_height_px((k, sum(shares))) for k in shares]
    axis_x = time_axis(t_end_ns)
    angles = []
    for g in _SENSOR_GROUP.values():
        groups = overlapping_legs(cols[g])
        shown = [names[g][grp[0]] for grp in groups]
        labels = [
            names[g][grp[0]]
            + (f" (≈ {', '.join(names[g][i] for i in grp[1:])})" if len(grp) > 1 else "")
            for grp in groups
        ]
        hidden = [names[g][i] for grp in groups for i in grp[1:]]
        angles.append(
            series_view(
                f"sensors/{g}",
                _GROUP_TITLE[g],
                ANGLE_UNIT,
                values=[cols[g][grp[0]] for grp in groups],
                height_px=height[0],  # the tab bar takes the place of the title bar
                axis_x=axis_x,
                contents=["+ $origin/**", *(f"- /sensors/{g}/{n}" for n in hidden)],
                overrides=palette_overrides([f"/sensors/{g}/{n}" for n in shown], labels),
            )
        )
    contact_entities = [f"/sensors/foot_contact/{n}" for n in names["foot_contact"]]
    contacts = series_view(
        "sensors/foot_contact",
        "foot contact",
        CONTACT_UNIT,
        values=cols["foot_contact"],
        height_px=height[1],
        axis_x=axis_x,
        overrides=palette_overrides(contact_entities, names["foot_contact"]),
    )
    cpg_view = series_view(
        "cpg",
        "CPG output",
        CPG_UNIT,
        values=[cpg[:, 0], cpg[:, 1]],
        height_px=height[2],
        axis_x=axis_x,
        overrides=palette_overrides(["/cpg/o1", "/cpg/o2"], ["o1", "o2"]),
    )
    return blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                view, rrb.TextDocumentView(origin="run/info", name="run"), row_shares=[4, 1]
            ),
            rrb.Vertical(rrb.Tabs(*angles), contacts, cpg_view, row_shares=shares),
            column_shares=[3, 2],
        ),
        timeline="sim_time",
    )


def record_gait(
    terrain: str,
    path: str | Path,
    seed: int = 0,
    terrain_noise: float = 0.0,
    run: int = 0,
    recording_id: str | None = None,
) -> np.ndarray:
    """Record one simulated run on ``terrain`` to a rerun file.

    The run is ``simulate(terrain, run + 1, terrain_noise, seed)``'s run ``run``: the same
    seeds, model and controls, so the logged sensor values are the stored ones.

    Logged: the heightfield (static mesh coloured by terrain), every robot geom (static, in
    its body's frame, filled) and each body's pose after every physics step (``sim_time``,
    int64 ns), the 24 sensors of Table 4.1 at 10 Hz grouped like the table
    (``sensors/angles/...``, ``sensors/foot_contact/...``), the CPG outputs (``cpg/o1``,
    ``cpg/o2``), and the terrain name, its noised features and the run's seed (``run/info``,
    static). The blueprint (:func:`~thesislib.viz.recording.rrd.blueprint`) opens a 3D view
    whose camera follows the trunk (:func:`~thesislib.viz.recording.rrd.follow_view_3d`) beside
    the sensor plots, each named with its unit and its legend kept off the curves.

    Returns
    -------
    ndarray, shape (100, 24), float32
        The run's sensor values, as :func:`thesislib.sim.simulate` returns them.

    Raises
    ------
    ValueError
        For an unknown terrain, a bad ``terrain_noise``, ``seed`` or ``run`` (a non-negative
        integer), or if the run failed (it would not be in the stored data).
    IsADirectoryError
        If ``path`` is a folder (nothing is simulated or written).

    Notes
    -----
    The file is written atomically (:func:`~thesislib.viz.recording.rrd.recording`): two calls
    writing the same ``path`` at once both succeed and leave one whole recording.
    """
    path = check_rrd_path(path)  # first: a folder that cannot be written fails at once

    import mujoco
    import rerun as rr

    from ...sim import DROP_REASONS, SENSOR_NAMES, simulate_run
    from ...terrains import FEATURE_NAMES

    traj = simulate_run(terrain, terrain_noise, seed=seed, run=run)
    res = traj.result
    if res.dropped:
        reason = DROP_REASONS[int(res.reasons[0]) - 1]
        raise ValueError(f"run {run} of {terrain} (seed {seed}) failed ({reason}); pick another")
    values = res.values[0]
    model = traj.model
    with recording("thesislib_gait", path, recording_id or f"gait-{terrain}-{seed}-{run}") as rec:
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        feats = ", ".join(
            f"{n} {v:.4g}" for n, v in zip(FEATURE_NAMES, res.features[0], strict=True)
        )
        info = (
            f"terrain: {terrain}\nterrain noise std_p: {terrain_noise}\nseed: {seed}, run {run} "
            f"(run seed {int(res.run_seed[0])})\nnoised raw features: {feats}"
        )
        rec.log("run/info", rr.TextDocument(info), static=True)

        floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
        verts, tris, colours = _hfield_mesh(model, floor, _terrain_colour(terrain))
        rec.log(
            "world/terrain",
            rr.Mesh3D(vertex_positions=verts, triangle_indices=tris, vertex_colors=colours),
            static=True,
        )
        body_entity = _body_entities(model)
        geoms = _log_geoms(rec, model, body_entity)
        xpos, xquat = _body_poses(model, traj.qpos)
        trunk = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "trunk")
        rec.send_blueprint(
            _gait_blueprint(
                terrain,
                geoms[trunk][0],  # the trunk's box: the tracked entity needs a shape of its own
                xpos[0, trunk],
                _quat_rotate(xquat[0, trunk], [1.0, 0.0, 0.0]),  # the trunk's long axis: forward
                values,
                traj.cpg,
                int(np.rint(traj.time[traj.sample_steps][-1] * 1e9)),
            )
        )
        t_ns = np.rint(traj.time * 1e9).astype(np.int64)
        _send_bodies(rec, body_entity, t_ns, xpos, xquat)
        t_samples = t_ns[traj.sample_steps]
        for j, name in enumerate(SENSOR_NAMES):
            send_series(rec, _sensor_entity(name), sim_time, t_samples, values[:, j])
        for j in range(2):
            send_series(rec, f"cpg/o{j + 1}", sim_time, t_samples, traj.cpg[:, j])
    return values
