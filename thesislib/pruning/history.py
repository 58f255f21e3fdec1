"""The record of one pruning run: :class:`PruningResult` and its history (Table 5.2's rows)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

__all__ = ["HISTORY_COLUMNS", "PruningResult", "history_frame", "history_row"]

HISTORY_COLUMNS: tuple[str, ...] = (
    "step",
    "level",
    "synapses removed",
    "input neurons left",
    "synapses left",
    "structure",
    "accuracy after pruning",
    "retrained",
    "epochs to retrain",
    "validation accuracy",
    "test accuracy",
    "seconds",
)
"""Columns of :attr:`PruningResult.history`: Table 5.2's rows, plus the step's wall time.

``retrained`` follows the thesis's "retrained?" row: True when the requirement held after the
step (with ``epochs to retrain`` = 0 when no retraining was needed), False when the step was
rejected. For a rejected step the counts describe the rejected candidate, as in Table 5.2.
Step 0 is the trained, fully connected network."""


@dataclass
class PruningResult:
    """The outcome of :func:`prune`.

    Attributes
    ----------
    network : FeedForwardNetwork
        The minimal network (the last accepted one).
    history : pandas.DataFrame
        One row per pruning step (:data:`HISTORY_COLUMNS`), step 0 = the trained dense net.
    structure : list of int
        Live neurons per layer of the minimal network.
    initial_network : FeedForwardNetwork
        The trained, fully connected network the loop started from.
    required_accuracy : float
    criterion : str
    levels : tuple of float
    stop_reason : str
        Why the loop ended.
    seconds : float
        Wall time of the whole call (initial training included).
    params : dict
        The other parameters of the call (learning rate, epochs, patience, seed, ...).
    validation_accuracy, test_accuracy : float
        Of the minimal network (after the optional final retraining; test NaN without test
        data).
    final_epochs_run : int
        Epochs of the final retraining of the minimal structure (0 without ``final_epochs``).
    """

    network: object
    history: pd.DataFrame
    structure: list[int]
    initial_network: object
    required_accuracy: float
    criterion: str
    levels: tuple[float, ...]
    stop_reason: str
    seconds: float
    params: dict = field(default_factory=dict)
    validation_accuracy: float = float("nan")
    test_accuracy: float = float("nan")
    final_epochs_run: int = 0

    @property
    def n_synapses(self) -> int:
        """Live synapses of the minimal network."""
        return int(self.network.n_synapses)

    @property
    def dead_neurons(self):
        """The minimal network's dead neurons (``network.dead_neurons()``)."""
        return self.network.dead_neurons()

    @property
    def accepted(self) -> pd.DataFrame:
        """The accepted steps (step 0 included)."""
        h = self.history
        return h[(h["step"] == 0) | (h["retrained"] == True)]  # noqa: E712 (nullable bool)


def history_row(
    step, level, removed, net, acc_after, retrained, epochs, val_acc, test_acc, seconds
) -> dict:
    """One row of :data:`HISTORY_COLUMNS` describing ``net`` after a step."""
    structure = [int(v) for v in net.live_structure()]
    return {
        "step": int(step),
        "level": float(level),
        "synapses removed": int(removed) if removed is not None else None,
        "input neurons left": structure[0],
        "synapses left": int(net.n_synapses),
        "structure": str(structure),
        "accuracy after pruning": acc_after,
        "retrained": retrained,
        "epochs to retrain": epochs,
        "validation accuracy": float(val_acc),
        "test accuracy": float(test_acc),
        "seconds": float(seconds),
    }


def history_frame(rows: list[dict]) -> pd.DataFrame:
    """History rows (dicts of :data:`HISTORY_COLUMNS`) as the typed frame of a result."""
    df = pd.DataFrame(rows, columns=list(HISTORY_COLUMNS))
    df["synapses removed"] = df["synapses removed"].astype("Int64")
    df["epochs to retrain"] = df["epochs to retrain"].astype("Int64")
    df["retrained"] = df["retrained"].astype("boolean")
    df["accuracy after pruning"] = df["accuracy after pruning"].astype(float)
    for col in ("step", "input neurons left", "synapses left"):
        df[col] = df[col].astype(np.int64)
    return df
