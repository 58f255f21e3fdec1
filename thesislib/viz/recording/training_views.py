"""Rerun view of a network's training (the thesis's live GUI, section 3.3): :func:`record_training`.

A network drawn as nodes and lines per ``epoch``
(:func:`~thesislib.viz.recording.network_views.log_network`: colour = weight sign, width =
magnitude, neurons kept apart, a fixed region so the view does not re-zoom), beside accuracy and
error curves; for 2-D inputs (XOR) also the data and the decision regions. The pruning view is
:mod:`~thesislib.viz.recording.pruning_views`, both for XOR :mod:`~thesislib.viz.recording.xor_views`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..network import NEGATIVE_RGB8, POSITIVE_RGB8
from .network_views import ACCURACY_UNIT, ERROR_UNIT, NETWORK_BOUNDS, log_network
from .rrd import (
    blueprint,
    check_rrd_path,
    fixed_view_2d,
    palette_overrides,
    recording,
    send_series,
    sequence_axis,
    series_view,
    view_height_px,
)

__all__ = ["record_training"]

_XOR_BOUNDS = ((-1.0, 65.0), (-1.0, 65.0))  # the 64 x 64 decision image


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
            log_network(rec, "network", network)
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

        views = [fixed_view_2d("network", "network (red +, blue - weights)", *NETWORK_BOUNDS)]
        if two_d:
            views.append(fixed_view_2d("xor", "data and decision regions", *_XOR_BOUNDS))
        acc = [df["train_accuracy"].to_numpy(), df["val_accuracy"].to_numpy()]
        err = [df["train_error"].to_numpy(), df["val_error"].to_numpy()]
        names = ["training", "validation"]
        plots = rrb.Vertical(
            # accuracy rises to the top: its legend goes below the curves, the error's above
            series_view(
                "metrics/accuracy",
                "accuracy",
                ACCURACY_UNIT,
                values=acc,
                corner="RightBottom",
                height_px=view_height_px((1, 2)),
                axis_x=sequence_axis(epochs),
                overrides=palette_overrides(
                    [f"/metrics/accuracy/{k}_accuracy" for k in ("train", "val")], names
                ),
            ),
            series_view(
                "metrics/error",
                "error",
                ERROR_UNIT,
                values=err,
                corner="RightTop",
                height_px=view_height_px((1, 2)),
                axis_x=sequence_axis(epochs),
                overrides=palette_overrides(
                    [f"/metrics/error/{k}_error" for k in ("train", "val")], names
                ),
            ),
        )
        rec.send_blueprint(blueprint(rrb.Horizontal(rrb.Vertical(*views), plots), timeline="epoch"))
    return df
