"""Rerun recordings (``.rrd``): gait sessions per terrain, and a network's training and pruning.

The thesis had a GUI that drew the network and its training live (section 3.3). Here the same
views are rerun recordings, replayed with ``rerun path.rrd``:

- :func:`record_gait` one simulated run: the robot's bodies moving over the terrain (3D), the
  18 joint angles, 6 foot contacts and the 2 CPG outputs as time series on the ``sim_time``
  timeline, the terrain name, its (noised) features and the run's seed as static text.
- :func:`record_training` a network drawn as nodes and lines (``rr.LineStrips2D``, colour =
  weight sign, width = magnitude) per ``epoch``, beside accuracy and error curves; for 2-D
  inputs (XOR) also the data and the decision regions per epoch.
- :func:`record_pruning` a pruning run on the ``pruning_step`` timeline: lines vanish as
  synapses are removed, dead neurons disappear, Table 5.2's values as series.

Conventions (rerun 0.41): an explicit :class:`rerun.RecordingStream` per file (no global
state), geometry logged once as static, series sent whole with ``send_columns``, times as
integer nanoseconds (``sim_time``) or sequences (``epoch``, ``pruning_step``) so rows join.
:func:`read_rrd` reads a file back into pandas (``rerun.chunk.RrdReader``) for tests and stills.

Command line (``make recordings``)::

    python -m thesislib.recording [--out recordings] [--terrains carpet ice ...]
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .config import ROOT

__all__ = [
    "RECORDINGS_DIR",
    "read_rrd",
    "logged",
    "network_layout",
    "network_lines",
    "record_training",
    "record_pruning",
]

RECORDINGS_DIR = Path(os.environ.get("THESIS_RECORDINGS_DIR", ROOT / "recordings"))
"""Default output folder of ``make recordings`` (git-ignored; env ``THESIS_RECORDINGS_DIR``)."""

# the colour convention of :func:`thesislib.pruning.draw_network`
_POS = np.array([205, 25, 25], dtype=np.uint8)  # positive weight: red
_NEG = np.array([25, 50, 205], dtype=np.uint8)  # negative weight: blue
_NEURON = np.array([40, 40, 40], dtype=np.uint8)


def _stream(app: str, path: Path, recording_id: str):
    import rerun as rr

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream(app, recording_id=recording_id)
    rec.save(str(path.with_name(path.name + ".tmp")))
    return rec


def _finish(rec, path: Path) -> Path:
    rec.flush()
    rec.disconnect()
    path = Path(path)
    os.replace(path.with_name(path.name + ".tmp"), path)  # atomic: no half-written recording
    return path


# ----------------------------------------------------------------------------- reading back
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


# ----------------------------------------------------------------------------- network view
def network_layout(structure: Sequence[int], width: float = 10.0, height: float = 6.0):
    """2-D positions of every neuron: list per layer of arrays shape (n_l, 2).

    Layers left to right; neurons of a layer spread evenly top to bottom (a layer with many
    neurons, such as MNIST's 784 inputs, is drawn as a dense column).
    """
    n_layers = len(structure)
    xs = np.linspace(0.0, width, n_layers)
    pos = []
    for x, n in zip(xs, structure, strict=True):
        ys = np.linspace(0.0, height, n) if n > 1 else np.array([height / 2])
        pos.append(np.column_stack([np.full(n, x), ys]))
    return pos


def network_lines(network, max_radius: float = 0.04, max_lines: int = 20000):
    """Line segments of the live synapses: ``(strips, colours, radii, points, point_colours)``.

    ``strips`` has shape (n, 2, 2); colour encodes sign (red +, blue -), radius |w| relative to
    the largest live weight. Only live neurons are returned as points. With more than
    ``max_lines`` live synapses the largest ones are kept (drawing 10^4+ lines is unreadable).
    """
    pos = network_layout(network.structure)
    live_neurons = [np.ones(n, dtype=bool) for n in network.structure]
    for layer, dead in enumerate(network.dead_neurons()):
        live_neurons[layer][dead] = False
    segs, cols, w_abs = [], [], []
    for layer, (w, m) in enumerate(zip(network.weights, network.masks, strict=True)):
        i, j = np.nonzero(m)
        if len(i) == 0:
            continue
        wv = np.asarray(w)[i, j]
        segs.append(np.stack([pos[layer][i], pos[layer + 1][j]], axis=1))
        cols.append(np.where((wv >= 0)[:, None], _POS, _NEG))
        w_abs.append(np.abs(wv))
    if segs:
        strips = np.concatenate(segs)
        colours = np.concatenate(cols)
        mag = np.concatenate(w_abs)
    else:
        strips = np.zeros((0, 2, 2))
        colours = np.zeros((0, 3), dtype=np.uint8)
        mag = np.zeros(0)
    if len(mag) > max_lines:
        keep = np.argsort(-mag, kind="stable")[:max_lines]
        strips, colours, mag = strips[keep], colours[keep], mag[keep]
    radii = max_radius * (0.1 + 0.9 * mag / mag.max()) if len(mag) else mag
    points = np.concatenate([p[a] for p, a in zip(pos, live_neurons, strict=True)])
    return strips, colours, radii, points, np.tile(_NEURON, (len(points), 1))


def _log_network(rec, entity: str, network) -> None:
    import rerun as rr

    strips, colours, radii, points, pcol = network_lines(network)
    rec.log(f"{entity}/synapses", rr.LineStrips2D(strips, colors=colours, radii=radii))
    rec.log(f"{entity}/neurons", rr.Points2D(points, colors=pcol, radii=0.08))


def _decision_image(network, lo=(0.0, 0.0), hi=(1.0, 1.0), n=64) -> np.ndarray:
    """RGB image (n, n, 3) of the predicted class over the unit square (XOR's input space)."""
    gx, gy = np.meshgrid(np.linspace(lo[0], hi[0], n), np.linspace(hi[1], lo[1], n))
    out = network.forward(np.column_stack([gx.ravel(), gy.ravel()]))
    p = out[:, 0] if out.shape[1] == 1 else out.argmax(axis=1) / max(out.shape[1] - 1, 1)
    p = np.clip(p, 0, 1).reshape(n, n, 1)
    # class 0 light blue, class 1 light red (the data points: blue / red)
    img = (1 - p) * np.array([190, 205, 250]) + p * np.array([250, 195, 185])
    return img.astype(np.uint8)


def _send_series(rec, entity: str, timeline, times, values) -> None:
    import rerun as rr

    rec.send_columns(
        entity,
        indexes=[timeline(times)],
        columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=float)),
    )


def record_training(
    network,
    X,
    y,
    path: str | Path,
    epochs: int = 10,
    learning_rate: float = 0.1,
    batch_size: int = 10,
    X_val=None,
    y_val=None,
    seed: int = 0,
    recording_id: str = "training",
):
    """Train ``network`` epoch by epoch and record the live view to ``path``.

    Parameters
    ----------
    network : FeedForwardNetwork
        Trained in place (``fit`` one epoch at a time, shuffle seed ``seed + epoch``).
    X, y : arrays, shapes (n, n_in) and (n,)
    path : path of the ``.rrd`` file
    epochs, learning_rate, batch_size : training parameters
    X_val, y_val : validation data for the curves (default: the training data)

    Returns
    -------
    pandas.DataFrame
        Per epoch (0 = before training): accuracy and error on training and validation data,
        exactly the values logged.
    """
    import pandas as pd
    import rerun as rr
    import rerun.blueprint as rrb

    X = np.asarray(X, dtype=float)
    X_val = X if X_val is None else np.asarray(X_val, dtype=float)
    y_val = y if y_val is None else y_val
    path = Path(path)
    rec = _stream("thesislib_training", path, recording_id)
    two_d = X.shape[1] == 2
    views = [rrb.Spatial2DView(origin="network", name="network")]
    if two_d:
        views.append(rrb.Spatial2DView(origin="xor", name="data and decision regions"))
    plots = rrb.Vertical(
        rrb.TimeSeriesView(origin="metrics/accuracy", name="accuracy"),
        rrb.TimeSeriesView(origin="metrics/error", name="error (SSE)"),
    )
    rec.send_blueprint(rrb.Blueprint(rrb.Horizontal(rrb.Vertical(*views), plots)))
    rec.log("network/info", rr.TextDocument(network.summary()), static=True)
    if two_d:
        # scale the unit square onto the 64 x 64 decision image's pixels
        pts = np.column_stack([X[:, 0] * 63, (1 - X[:, 1]) * 63])
        cls = np.asarray(y).astype(int).ravel()
        colours = np.where((cls == 1)[:, None], _POS, _NEG)
        rec.log("xor/data", rr.Points2D(pts, colors=colours, radii=0.4), static=True)
    rows = []
    for epoch in range(epochs + 1):
        if epoch > 0:
            network.fit(
                X,
                y,
                epochs=1,
                learning_rate=learning_rate,
                batch_size=batch_size,
                seed=seed + epoch,
            )
        rec.set_time("epoch", sequence=epoch)
        _log_network(rec, "network", network)
        if two_d:
            rec.log("xor/regions", rr.Image(_decision_image(network)))
        rows.append(
            {
                "epoch": epoch,
                "train_accuracy": network.accuracy(X, y),
                "val_accuracy": network.accuracy(X_val, y_val),
                "train_error": network.error(X, y),
                "val_error": network.error(X_val, y_val),
            }
        )
    df = pd.DataFrame(rows).set_index("epoch")
    ep = lambda t: rr.TimeColumn("epoch", sequence=t)  # noqa: E731
    for col in df.columns:
        group = "accuracy" if col.endswith("accuracy") else "error"
        _send_series(rec, f"metrics/{group}/{col}", ep, df.index.to_numpy(), df[col].to_numpy())
    _finish(rec, path)
    return df


def record_pruning(steps: Sequence, history, path: str | Path, recording_id: str = "pruning"):
    """Record a pruning run: one network drawing per step on the ``pruning_step`` timeline.

    Parameters
    ----------
    steps : sequence of FeedForwardNetwork
        The network after each history row (step 0 = the trained dense net).
    history : pandas.DataFrame
        :func:`thesislib.pruning.prune`'s history; its numeric columns become series.
    path : path of the ``.rrd`` file

    Returns
    -------
    pandas.DataFrame : the logged series (one row per step).
    """
    import rerun as rr
    import rerun.blueprint as rrb

    if len(steps) != len(history):
        raise ValueError(f"{len(steps)} networks for {len(history)} history rows")
    path = Path(path)
    rec = _stream("thesislib_pruning", path, recording_id)
    rec.send_blueprint(
        rrb.Blueprint(
            rrb.Horizontal(
                rrb.Spatial2DView(origin="network", name="network"),
                rrb.Vertical(
                    rrb.TimeSeriesView(origin="pruning/synapses", name="synapses left"),
                    rrb.TimeSeriesView(origin="pruning/accuracy", name="accuracy"),
                ),
            )
        )
    )
    for k, net in enumerate(steps):
        rec.set_time("pruning_step", sequence=k)
        _log_network(rec, "network", net)
        rec.log("network/structure", rr.TextDocument(str(net.live_structure())))
    # Table 5.2's rows describe each step's candidate (accepted or not); the drawing is the
    # network accepted after the step, whose size is logged beside them.
    accepted_net = np.array([net.n_synapses for net in steps], dtype=float)
    _send_series(
        rec,
        "pruning/synapses/accepted_net",
        lambda t: rr.TimeColumn("pruning_step", sequence=t),
        np.arange(len(steps)),
        accepted_net,
    )
    series = {
        "synapses/synapses_left": "synapses left",
        "synapses/input_neurons_left": "input neurons left",
        "accuracy/after_pruning": "accuracy after pruning",
        "accuracy/validation": "validation accuracy",
        "accuracy/test": "test accuracy",
        "accepted": "retrained",
    }
    logged = {"accepted net synapses": accepted_net}
    steps_idx = np.arange(len(history))
    ps = lambda t: rr.TimeColumn("pruning_step", sequence=t)  # noqa: E731
    for entity, col in series.items():
        if col not in history.columns:
            continue
        vals = history[col].astype("Float64").to_numpy(dtype=float, na_value=np.nan)
        ok = np.isfinite(vals)
        if ok.any():
            _send_series(rec, f"pruning/{entity}", ps, steps_idx[ok], vals[ok])
            logged[col] = vals
    _finish(rec, path)
    import pandas as pd

    return pd.DataFrame(logged, index=pd.Index(steps_idx, name="pruning_step"))


# ----------------------------------------------------------------------------- gait sessions
#: Table 4.1's grouping of the sensors, for entity paths and the blueprint.
_SENSOR_GROUP = {"T": "angles/thoraco_TC", "C": "angles/coxa_CTr", "F": "angles/femur_FTi"}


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

    from .terrains import TERRAIN_NAMES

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


def _log_geoms(rec, model, body_entity) -> None:
    """Each robot geom once, static, in its body's frame (visual shapes)."""
    import mujoco
    import rerun as rr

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
                half_sizes=[size], centers=[pos], quaternions=[_wxyz_to_xyzw(quat)], colors=[rgba]
            )
        elif gtype == mujoco.mjtGeom.mjGEOM_CAPSULE:
            base = pos + _quat_rotate(quat, [0.0, 0.0, -size[1]])  # rerun: from base along +z
            shape = rr.Capsules3D(
                lengths=[2 * size[1]],
                radii=[size[0]],
                translations=[base],
                quaternions=[_wxyz_to_xyzw(quat)],
                colors=[rgba],
            )
        elif gtype == mujoco.mjtGeom.mjGEOM_SPHERE:
            shape = rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], centers=[pos], colors=[rgba])
        else:
            continue
        rec.log(entity, shape, static=True)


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
    its body's frame) and each body's pose after every physics step (``sim_time``, int64 ns),
    the 24 sensors of Table 4.1 at 10 Hz grouped like the table (``sensors/angles/...``,
    ``sensors/foot_contact/...``), the CPG outputs (``cpg/o1``, ``cpg/o2``), and the terrain
    name, its noised features and the run's seed (``run/info``, static).

    Returns
    -------
    ndarray, shape (100, 24), float32
        The run's sensor values, as :func:`thesislib.simulation.simulate` returns them.

    Raises
    ------
    ValueError
        For an unknown terrain, or if the run failed (it would not be in the stored data).
    """
    import mujoco
    import rerun as rr
    import rerun.blueprint as rrb

    from .simulation import DROP_REASONS, SENSOR_NAMES, simulate_run
    from .terrains import FEATURE_NAMES

    traj = simulate_run(terrain, terrain_noise, seed=seed, run=run)
    res = traj.result
    if res.dropped:
        reason = DROP_REASONS[int(res.reasons[0]) - 1]
        raise ValueError(f"run {run} of {terrain} (seed {seed}) failed ({reason}); pick another")
    values = res.values[0]
    model = traj.model
    path = Path(path)
    rec = _stream("thesislib_gait", path, recording_id or f"gait-{terrain}-{seed}-{run}")

    groups = [rrb.TimeSeriesView(origin=f"sensors/{g}", name=g) for g in _SENSOR_GROUP.values()]
    groups.append(rrb.TimeSeriesView(origin="sensors/foot_contact", name="foot contacts"))
    groups.append(rrb.TimeSeriesView(origin="cpg", name="CPG outputs"))
    rec.send_blueprint(
        rrb.Blueprint(
            rrb.Horizontal(
                rrb.Vertical(
                    rrb.Spatial3DView(origin="world", name=f"AMOS II on {terrain}"),
                    rrb.TextDocumentView(origin="run/info", name="run"),
                    row_shares=[4, 1],
                ),
                rrb.Vertical(*groups),
                column_shares=[3, 2],
            ),
            collapse_panels=True,
        )
    )
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    feats = ", ".join(f"{n} {v:.4g}" for n, v in zip(FEATURE_NAMES, res.features[0], strict=True))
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
    body_entity = {
        b: f"world/robot/{mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) or b}"
        for b in range(1, model.nbody)
    }
    _log_geoms(rec, model, body_entity)

    # body poses after every physics step, from the stored trajectory (forward kinematics)
    data = mujoco.MjData(model)
    n = len(traj.qpos)
    xpos = np.empty((n, model.nbody, 3))
    xquat = np.empty((n, model.nbody, 4))
    for k in range(n):
        data.qpos[:] = traj.qpos[k]
        mujoco.mj_kinematics(model, data)
        xpos[k], xquat[k] = data.xpos, data.xquat
    t_ns = np.rint(traj.time * 1e9).astype(np.int64)
    sim_time = lambda t: rr.TimeColumn("sim_time", duration=np.asarray(t, "timedelta64[ns]"))  # noqa: E731
    for b, entity in body_entity.items():
        rec.send_columns(
            entity,
            indexes=[sim_time(t_ns)],
            columns=rr.Transform3D.columns(
                translation=xpos[:, b], quaternion=_wxyz_to_xyzw(xquat[:, b])
            ),
        )
    t_samples = t_ns[traj.sample_steps]
    for j, name in enumerate(SENSOR_NAMES):
        _send_series(rec, _sensor_entity(name), sim_time, t_samples, values[:, j])
    for j in range(2):
        _send_series(rec, f"cpg/o{j + 1}", sim_time, t_samples, traj.cpg[:, j])
    _finish(rec, path)
    return values


def main(argv: list[str] | None = None) -> int:
    """``make recordings``: one gait ``.rrd`` per terrain, plus XOR training and pruning."""
    import argparse

    from tqdm.auto import tqdm

    from .terrains import TERRAIN_NAMES

    parser = argparse.ArgumentParser(description="Write rerun recordings (.rrd).")
    parser.add_argument("--out", type=Path, default=RECORDINGS_DIR)
    parser.add_argument("--terrains", nargs="*", default=list(TERRAIN_NAMES))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-network", action="store_true", help="gait sessions only")
    args = parser.parse_args(argv)
    for terrain in tqdm(args.terrains, desc="gait recordings"):
        record_gait(terrain, args.out / f"gait_{terrain}.rrd", seed=args.seed)
    if not args.no_network:
        paths = record_xor_views(args.out, seed=args.seed)
        for p in paths:
            print(p)
    print(f"recordings in {args.out}: open one with `rerun {args.out}/gait_concrete.rrd`")
    return 0


def record_xor_views(out: str | Path = RECORDINGS_DIR, seed: int = 0) -> list[Path]:
    """XOR (section 5.2.1): the training of a [2, 100, 1] net, then its pruning run.

    Writes ``xor_training.rrd`` (network, data, decision regions and curves per epoch) and
    ``xor_pruning.rrd`` (one drawing per pruning step, Table 5.2's values as series).
    """
    from .data import make_xor, train_val_test_split
    from .pruning import XOR_PROTOCOL, prune

    out = Path(out)
    X, y = make_xor(seed)
    X_tr, y_tr, X_va, y_va, X_te, y_te = train_val_test_split(X, y, seed=seed)
    proto = XOR_PROTOCOL
    net = proto.network(seed=seed)
    record_training(
        net,
        X_tr,
        y_tr,
        out / "xor_training.rrd",
        epochs=proto.train_epochs,
        learning_rate=proto.learning_rate,
        batch_size=proto.batch_size,
        X_val=X_va,
        y_val=y_va,
        seed=seed,
    )
    steps: list = []
    result = prune(
        net,
        X_tr,
        y_tr,
        X_va,
        y_va,
        X_test=X_te,
        y_test=y_te,
        seed=seed,
        callback=lambda step, network, row: steps.append(network.copy()),
        **proto.prune_kwargs(),
    )
    record_pruning(steps, result.history, out / "xor_pruning.rrd")
    return [out / "xor_training.rrd", out / "xor_pruning.rrd"]


if __name__ == "__main__":
    import sys

    sys.exit(main())
