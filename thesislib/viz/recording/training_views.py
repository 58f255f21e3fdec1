"""Rerun views of a network's training and pruning (the thesis's live GUI, section 3.3).

- :func:`record_training` a network drawn as nodes and lines (``rr.LineStrips2D``, colour =
  weight sign, width = magnitude; :func:`thesislib.viz.network.network_lines`) per ``epoch``,
  beside accuracy and error curves; for 2-D inputs (XOR) also the data and the decision regions.
- :func:`record_pruning` (:mod:`~thesislib.viz.recording.pruning_views`, re-exported here) a
  pruning run on the ``pruning_step`` timeline: lines vanish as synapses are removed, dead
  neurons disappear, Table 5.2's values as series, every step marked accepted or rejected and
  written to a text log with the live structure.
- :func:`record_xor_views` both, for the XOR experiment of section 5.2.1.

The drawing keeps neurons apart however many a layer has (radii scaled to the spacing, each
layer labelled with its live and total count) and the 2D views show a fixed region
(:data:`NETWORK_BOUNDS`), so they do not re-zoom as neurons die.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..network import NEGATIVE_RGB8, POSITIVE_RGB8, alive_neurons, network_layout, network_lines
from .rrd import (
    blueprint,
    check_rrd_path,
    fixed_view_2d,
    palette_overrides,
    recording,
    send_series,
    series_view,
    view_height_px,
)

__all__ = ["record_training", "record_xor_views", "NETWORK_BOUNDS"]

_HEIGHT = 6.0  # network_layout's default frame: 10 wide, 6 high
_LABEL_Y = _HEIGHT + 0.55  # layer labels under the columns (rerun's 2D y axis points down)
NETWORK_BOUNDS = ((-0.8, 10.8), (-0.5, _HEIGHT + 1.0))
"""The region (x range, y range) the network views show, in :func:`network_layout`'s frame."""
_XOR_BOUNDS = ((-1.0, 65.0), (-1.0, 65.0))  # the 64 x 64 decision image
ACCURACY_UNIT = "fraction correct"
ERROR_UNIT = "mean SSE per sample, Eq 3.7"
COUNT_UNIT = "count"
LOG_COUNT_UNIT = "log10 of the count"
NEURON_UI_RADIUS = 5.0
"""Radius (UI points, 10 px across whatever the zoom) of the neurons of a layer with at most
:data:`MAX_UI_NEURONS` live neurons at least :data:`MIN_UI_GAP` apart."""
MAX_UI_NEURONS = 20
MIN_UI_GAP = 0.3  # scene units: about 15 px in the network view on a 1366 x 768 screen
_ACCEPTED_RGB8 = np.array([30, 150, 60], dtype=np.uint8)
_REJECTED_RGB8 = np.array([210, 40, 40], dtype=np.uint8)
_GREY_RGB8 = np.array([120, 120, 120], dtype=np.uint8)


def _spacing(n: int) -> float:
    return _HEIGHT / (n - 1) if n > 1 else np.inf


def neuron_radii(network) -> np.ndarray:
    """Radius of each live neuron (in :func:`network_lines`'s order), per layer.

    A layer of at most :data:`MAX_UI_NEURONS` live neurons whose nearest live neighbours are
    at least :data:`MIN_UI_GAP` apart gets :data:`NEURON_UI_RADIUS` UI points (rerun's
    negative radii: a fixed size on screen, not a speck when zoomed out); a denser one 0.3 x
    the smallest gap between its live neurons (scene units, at most 0.08), so that neighbours
    never touch (100 hidden neurons stay 100 dots).
    """
    import rerun as rr

    alive = alive_neurons(network)
    out = []
    for n, a in zip(network.structure, alive, strict=True):
        live = np.flatnonzero(a)
        gap = float(np.diff(live).min()) * _spacing(n) if len(live) > 1 else np.inf
        if len(live) <= MAX_UI_NEURONS and gap >= MIN_UI_GAP:
            r = float(np.asarray(rr.Radius.ui_points(NEURON_UI_RADIUS)))
        else:
            r = min(0.08, 0.3 * gap)
        out.append(np.full(len(live), r))
    return np.concatenate(out)


def _layer_labels(network) -> list[str]:
    structure = [int(n) for n in network.structure]
    live = [int(v) for v in network.live_structure()]
    last = len(structure) - 1
    out = []
    for i, (lv, n) in enumerate(zip(live, structure, strict=True)):
        role = "inputs" if i == 0 else "outputs" if i == last else f"hidden {i}"
        out.append(f"{role}: {lv}/{n}" if lv != n else f"{role}: {n}")
    return out


def _log_network(rec, entity: str, network) -> None:
    import rerun as rr

    spacing = min((_spacing(n) for n in network.structure), default=np.inf)
    max_radius = min(0.04, 0.2 * spacing)  # lines thinner than the gap between two neurons
    strips, colours, radii, points, pcol = network_lines(network, max_radius=max_radius)
    rec.log(f"{entity}/synapses", rr.LineStrips2D(strips, colors=colours, radii=radii))
    rec.log(f"{entity}/neurons", rr.Points2D(points, colors=pcol, radii=neuron_radii(network)))
    xs = network_layout(network.structure)
    rec.log(
        f"{entity}/layers",
        rr.Points2D(
            [[float(p[0, 0]), _LABEL_Y] for p in xs],
            radii=0.02,
            colors=[_GREY_RGB8],
            labels=_layer_labels(network),
            show_labels=True,
        ),
    )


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
                overrides=palette_overrides(
                    [f"/metrics/error/{k}_error" for k in ("train", "val")], names
                ),
            ),
        )
        rec.send_blueprint(blueprint(rrb.Horizontal(rrb.Vertical(*views), plots), timeline="epoch"))
    return df


def record_xor_views(out: str | Path | None = None, seed: int = 0) -> list[Path]:
    """XOR (section 5.2.1): the training of a [2, 100, 1] net, then its pruning run.

    Writes ``xor_training.rrd`` (network, data, decision regions and curves per epoch) and
    ``xor_pruning.rrd`` (one drawing per pruning step, Table 5.2's values as series) into
    ``out`` (default: ``$THESIS_RECORDINGS_DIR`` or ``recordings/``).
    """
    from ...checks import check_folder_path
    from ...config import recordings_dir
    from ...pruning import XOR_PROTOCOL, prune
    from ...xor_mnist import make_xor, train_val_test_split
    from .pruning_views import record_pruning

    out = check_folder_path(out if out is not None else recordings_dir(), "out")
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


def __getattr__(name: str):
    # record_pruning lives in pruning_views (which draws with this module's helpers)
    if name == "record_pruning":
        from .pruning_views import record_pruning

        return record_pruning
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
