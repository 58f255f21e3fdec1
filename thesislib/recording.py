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

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .config import ROOT

__all__ = [
    "RECORDINGS_DIR",
    "read_rrd",
    "network_layout",
    "network_lines",
    "record_training",
    "record_pruning",
]

RECORDINGS_DIR = ROOT / "recordings"
"""Default output folder of ``make recordings`` (git-ignored)."""

_POS = np.array([40, 110, 220], dtype=np.uint8)  # positive weight: blue
_NEG = np.array([215, 50, 40], dtype=np.uint8)  # negative weight: red
_NEURON = np.array([40, 40, 40], dtype=np.uint8)


def _stream(app: str, path: Path, recording_id: str):
    import rerun as rr

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream(app, recording_id=recording_id)
    rec.save(str(path.with_name(path.name + ".tmp")))
    return rec


def _finish(rec, path: Path) -> Path:
    import os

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

    ``strips`` has shape (n, 2, 2); colour encodes sign (blue +, red -), radius |w| relative to
    the largest live weight. Only live neurons are returned as points. With more than
    ``max_lines`` live synapses the largest ones are kept (drawing 10^4+ lines is unreadable).
    """
    pos = network_layout(network.structure)
    alive = getattr(network, "_alive", None)
    live_neurons = (
        alive() if callable(alive) else [np.ones(n, dtype=bool) for n in network.structure]
    )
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
    img = (1 - p) * np.array([250, 220, 180]) + p * np.array([170, 200, 250])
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
    series = {
        "synapses/synapses_left": "synapses left",
        "synapses/input_neurons_left": "input neurons left",
        "accuracy/after_pruning": "accuracy after pruning",
        "accuracy/validation": "validation accuracy",
        "accuracy/test": "test accuracy",
    }
    logged = {}
    steps_idx = np.arange(len(history))
    ps = lambda t: rr.TimeColumn("pruning_step", sequence=t)  # noqa: E731
    for entity, col in series.items():
        if col not in history.columns:
            continue
        vals = history[col].to_numpy(dtype=float)
        ok = np.isfinite(vals)
        if ok.any():
            _send_series(rec, f"pruning/{entity}", ps, steps_idx[ok], vals[ok])
            logged[col] = vals
    _finish(rec, path)
    import pandas as pd

    return pd.DataFrame(logged, index=pd.Index(steps_idx, name="pruning_step"))
