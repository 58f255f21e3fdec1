"""The XOR experiment of section 5.2.1 as two recordings: :func:`record_xor_views`.

The training of a [2, 100, 1] net (:func:`~thesislib.viz.recording.training_views.record_training`)
and then its pruning run (:func:`~thesislib.viz.recording.pruning_views.record_pruning`).
"""

from __future__ import annotations

from pathlib import Path

from .pruning_views import record_pruning
from .training_views import record_training

__all__ = ["record_xor_views"]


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
