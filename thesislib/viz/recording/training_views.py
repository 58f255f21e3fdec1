"""Rerun views of a network's training and pruning (the thesis's live GUI, section 3.3).

- :func:`record_training` a network drawn as nodes and lines (``rr.LineStrips2D``, colour =
  weight sign, width = magnitude; :func:`thesislib.viz.network.network_lines`) per ``epoch``,
  beside accuracy and error curves; for 2-D inputs (XOR) also the data and the decision regions.
- :func:`record_pruning` a pruning run on the ``pruning_step`` timeline: lines vanish as
  synapses are removed, dead neurons disappear, Table 5.2's values as series.
- :func:`record_xor_views` both, for the XOR experiment of section 5.2.1.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..network import NEGATIVE_RGB8, POSITIVE_RGB8, network_lines
from .rrd import check_rrd_path, recording, send_series

__all__ = ["record_training", "record_pruning", "record_xor_views"]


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
    path = check_rrd_path(path)
    with recording("thesislib_training", path, recording_id) as rec:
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
            colours = np.where((cls == 1)[:, None], POSITIVE_RGB8, NEGATIVE_RGB8)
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
            send_series(rec, f"metrics/{group}/{col}", ep, df.index.to_numpy(), df[col].to_numpy())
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
    path = check_rrd_path(path)
    with recording("thesislib_pruning", path, recording_id) as rec:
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
        send_series(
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
                send_series(rec, f"pruning/{entity}", ps, steps_idx[ok], vals[ok])
                logged[col] = vals
    import pandas as pd

    return pd.DataFrame(logged, index=pd.Index(steps_idx, name="pruning_step"))


def record_xor_views(out: str | Path | None = None, seed: int = 0) -> list[Path]:
    """XOR (section 5.2.1): the training of a [2, 100, 1] net, then its pruning run.

    Writes ``xor_training.rrd`` (network, data, decision regions and curves per epoch) and
    ``xor_pruning.rrd`` (one drawing per pruning step, Table 5.2's values as series) into
    ``out`` (default: ``$THESIS_RECORDINGS_DIR`` or ``recordings/``).
    """
    from ...config import recordings_dir
    from ...pruning import XOR_PROTOCOL, prune
    from ...xor_mnist import make_xor, train_val_test_split

    out = Path(out) if out is not None else recordings_dir()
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
