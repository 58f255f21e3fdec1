"""The thesis's numbers beside this project's: one table (``figures/thesis_vs_reproduction``).

:data:`THESIS_NUMBERS` lists every number the thesis reports in chapter 5 (Table 5.1's average
F1, the XOR and MNIST pruning outcomes of section 5.2, Table 5.3's filled rows), each with where
it comes from and how to read our counterpart from the tables the notebooks write into
``figures/``. :func:`thesis_vs_reproduction` reads those tables and returns, per number, ours
with its spread, the ratio ours / thesis and a one-line reason for the difference. A table that
is missing (its notebook has not run) gives a row with no value of ours and says which notebook
writes it; nothing is guessed.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..terrain.tables import THESIS_TABLE_5_3

__all__ = ["ThesisNumber", "THESIS_NUMBERS", "thesis_vs_reproduction"]

#: Table 5.3's columns as the thesis (and notebook 07's table) names them.
_T53_COLUMNS = ("accuracy", "precision", "recall", "f1-score", "c. error", "avg. ep. time [s]")


@dataclass(frozen=True)
class ThesisNumber:
    """One number of the thesis and how to find ours.

    Attributes
    ----------
    quantity : str
        What it is.
    thesis : float
        The thesis's value.
    source : str
        Where the thesis gives it.
    table : str
        The ``figures/`` table (file stem) that holds ours.
    notebook : str
        The notebook that writes ``table``.
    read : callable
        ``DataFrame -> (value, std or nan)`` reading ours from ``table``.
    reason : str
        Why ours differs, when it does (one line).
    """

    quantity: str
    thesis: float
    source: str
    table: str
    notebook: str
    read: Callable[[pd.DataFrame], tuple[float, float]]
    reason: str


def _row_col(row_match: str, col: str, std_col: str | None = None):
    def read(df: pd.DataFrame) -> tuple[float, float]:
        first = df.columns[0]
        rows = df[df[first].astype(str).str.contains(row_match, regex=False)]
        if rows.empty:
            raise KeyError(f"no row matching {row_match!r}")
        r = rows.iloc[0]
        std = float(r[std_col]) if std_col and std_col in r else float("nan")
        return float(r[col]), std

    return read


def _column_stats(col: str, where: Callable[[pd.DataFrame], pd.Series] | None = None):
    def read(df: pd.DataFrame) -> tuple[float, float]:
        d = df if where is None else df[where(df)]
        v = pd.to_numeric(d[col], errors="coerce").dropna()
        if v.empty:
            raise KeyError(f"no values in column {col!r}")
        return float(v.mean()), float(v.std(ddof=0))

    return read


def _fraction(col: str, value: str):
    def read(df: pd.DataFrame) -> tuple[float, float]:
        return float((df[col].astype(str) == value).mean()), float("nan")

    return read


def _input_neurons(df: pd.DataFrame) -> tuple[float, float]:
    first = df["structure"].astype(str).map(lambda s: int(re.findall(r"\d+", s)[0]))
    return float(first.mean()), float(first.std(ddof=0))


def _mean_pm(cell) -> tuple[float, float]:
    """``"0.923 +- 0.004"`` (or a bare number) -> (0.923, 0.004)."""
    if isinstance(cell, (int, float, np.floating)):
        return float(cell), float("nan")
    nums = re.findall(r"-?\d+(?:\.\d+)?(?:e-?\d+)?", str(cell))
    if not nums:
        raise KeyError(f"no number in {cell!r}")
    return float(nums[0]), float(nums[1]) if len(nums) > 1 else float("nan")


def _t53(dataset: str, column: str):
    def read(df: pd.DataFrame) -> tuple[float, float]:
        first = df.columns[0]
        rows = df[df[first].astype(str) == dataset]
        if rows.empty:
            raise KeyError(f"no row {dataset!r}")
        r = rows.iloc[0]
        if f"{column} mean" in r:
            return float(r[f"{column} mean"]), float(r.get(f"{column} std", float("nan")))
        return _mean_pm(r[column])

    return read


_KITT_THESIS = "kitt_nn, N(0, 1) (thesis)"
_KITT_DEFAULT = "kitt_nn, N(0, 1/n_in) (default)"

_T53_REASONS = {
    "accuracy": "the thesis's weak rows come from its code's protocol (angles scaled from "
    "[-1.5, 1.5], lr 0.5 on the averaged gradient, 500 epochs, the last one tested, a 70/10/20 "
    "file-order split, foot datasets reading the TC angles), not from its signals: that protocol "
    "on the thesis's own recordings gives them back, ours scores higher there too (notebook 10, "
    "table5.3_thesis_data); the simulators differ within 20 % in the signal statistics (notebook 09)",
    "precision": "follows the accuracy",
    "recall": "follows the accuracy",
    "f1-score": "follows the accuracy",
    "c. error": "the thesis leaves it undefined; ours is the outputs' mean squared error "
    "(thesislib.experiments.terrain.classifiers.classification_error)",
    "avg. ep. time [s]": "other machine and network code; one BLAS thread here",
}

#: Every number the thesis reports in chapter 5, with how to read ours.
THESIS_NUMBERS: tuple[ThesisNumber, ...] = (
    ThesisNumber(
        "MNIST mean F1, kitt_nn, thesis protocol (N(0, 1) init)",
        0.92,
        "Table 5.1",
        "table5.1_f1_mnist",
        "04",
        _row_col(_KITT_THESIS, "avg", "avg std"),
        "N(0, 1) weights saturate the sigmoid for some seeds (notebook 04 explains)",
    ),
    ThesisNumber(
        "MNIST mean F1, kitt_nn, default (N(0, 1/n_in) init)",
        0.92,
        "Table 5.1 (kitt row)",
        "table5.1_f1_mnist",
        "04",
        _row_col(_KITT_DEFAULT, "avg", "avg std"),
        "the fan-in scaled initialisation trains every seed",
    ),
    ThesisNumber(
        "MNIST mean F1, reference framework (sknn there, MLPClassifier here)",
        0.93,
        "Table 5.1 (sknn row)",
        "table5.1_f1_mnist",
        "04",
        _row_col("sklearn", "avg", "avg std"),
        "sknn is dead; scikit-learn's MLPClassifier, configured as close to kitt_nn as it allows",
    ),
    ThesisNumber(
        "XOR pruning: observations ending at [2, 2, 1]",
        1.0,
        "section 5.2.1 (final structure [2, 2, 1])",
        "pruning_xor_minimal_structures",
        "05",
        _fraction("structure", "[2, 2, 1]"),
        "the thesis reports one outcome; we report the fraction of 10 observations",
    ),
    ThesisNumber(
        "XOR pruning: synapses left",
        6,
        "section 5.2.1 (300 -> 6)",
        "pruning_xor_minimal_structures",
        "05",
        _column_stats("synapses"),
        "an observation that keeps a third hidden neuron ends with more (see the table)",
    ),
    ThesisNumber(
        "XOR pruning: pruning steps",
        10,
        "section 5.2.1",
        "pruning_xor_minimal_structures",
        "05",
        _column_stats("steps"),
        "the step count follows when each level stops working (same levels as the thesis)",
    ),
    ThesisNumber(
        "XOR pruning: test accuracy",
        0.99,
        "section 5.2.1",
        "pruning_xor_minimal_structures",
        "05",
        _column_stats("test accuracy"),
        "retraining keeps the best net the structure reaches",
    ),
    ThesisNumber(
        "MNIST pruning: synapses left",
        835,
        "section 5.2.2 (11910 -> 835)",
        "pruning_mnist_minimal_structures",
        "05",
        _column_stats("synapses"),
        "retraining after a step continues while validation improves (thesis code), so "
        "pruning goes further",
    ),
    ThesisNumber(
        "MNIST pruning: synapses removed (%)",
        92.9,
        "section 5.2.2",
        "pruning_mnist_minimal_structures",
        "05",
        _column_stats("removed %"),
        "as for the synapses left",
    ),
    ThesisNumber(
        "MNIST pruning: input neurons left",
        495,
        "section 5.2.2 (final structure [495, 15, 10])",
        "pruning_mnist_minimal_structures",
        "05",
        _input_neurons,
        "as for the synapses left",
    ),
    ThesisNumber(
        "MNIST pruning: pruning steps",
        76,
        "section 5.2.2",
        "pruning_mnist_minimal_structures",
        "05",
        _column_stats("steps"),
        "the step count follows the retraining rule and the levels (50, 35, 20, 10, 5, 0)",
    ),
    ThesisNumber(
        "MNIST pruning: test accuracy",
        0.88776,
        "section 5.2.2",
        "pruning_mnist_minimal_structures",
        "05",
        _column_stats("test accuracy"),
        "same required validation accuracy (0.89)",
    ),
) + tuple(
    ThesisNumber(
        f"{ds} {col}",
        vals[i],
        "Table 5.3",
        "table5.3_classification",
        "07",
        _t53(ds, col),
        _T53_REASONS[col],
    )
    for ds, vals in THESIS_TABLE_5_3.items()
    for i, col in enumerate(_T53_COLUMNS)
)


def _read_table(folder: Path, stem: str) -> pd.DataFrame | None:
    path = folder / f"{stem}.csv"
    if not path.is_file():
        return None
    return pd.read_csv(path)


def thesis_vs_reproduction(
    figures: str | Path | None = None, numbers: tuple[ThesisNumber, ...] = THESIS_NUMBERS
) -> pd.DataFrame:
    """Every thesis number beside ours.

    Parameters
    ----------
    figures : path, optional
        Folder of the notebooks' tables (default :func:`thesislib.config.figures_dir`).
    numbers : tuple of ThesisNumber
        What to compare (default :data:`THESIS_NUMBERS`).

    Returns
    -------
    DataFrame
        One row per number: ``quantity``, ``source``, ``thesis``, ``ours``, ``ours std``,
        ``ratio`` (ours / thesis), ``reason`` (``"within 5 %"`` when the ratio is within
        0.95-1.05, else the number's reason; or which notebook to run when ours is missing).
    """
    from ...config import figures_dir

    folder = Path(figures) if figures is not None else figures_dir()
    tables: dict[str, pd.DataFrame | None] = {}
    rows = []
    for n in numbers:
        if n.table not in tables:
            tables[n.table] = _read_table(folder, n.table)
        df = tables[n.table]
        ours = std = float("nan")
        if df is None:
            reason = f"not produced yet: run notebook {n.notebook} ({n.table}.csv)"
        else:
            try:
                ours, std = n.read(df)
            except (KeyError, ValueError, IndexError) as err:
                reason = f"{n.table}.csv lacks it ({err})"
            else:
                ratio = ours / n.thesis if n.thesis else float("nan")
                reason = "within 5 %" if 0.95 <= ratio <= 1.05 else n.reason
        rows.append(
            {
                "quantity": n.quantity,
                "source": n.source,
                "thesis": n.thesis,
                "ours": ours,
                "ours std": std,
                "ratio": ours / n.thesis if n.thesis and np.isfinite(ours) else float("nan"),
                "reason": reason,
            }
        )
    return pd.DataFrame(rows).set_index("quantity")
