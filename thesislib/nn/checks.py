"""Input validation of kitt_nn: structures, feature matrices and targets, with clear errors."""

from __future__ import annotations

import numpy as np

from ..checks import check_seed

__all__ = [
    "check_structure",
    "check_X",
    "check_seed",
    "targets",
    "labels_from_targets",
    "mean_sse",
]


def check_structure(structure) -> list[int]:
    """``structure`` as a list of positive ints ``[n_in, h1, ..., n_out]`` (at least two)."""
    try:
        sizes = [int(s) for s in structure]
    except (TypeError, ValueError):
        raise ValueError(
            f"structure must be a sequence of positive ints [n_in, h1, ..., n_out], got {structure!r}"
        ) from None
    if len(sizes) < 2:
        raise ValueError(f"structure needs at least an input and an output layer, got {sizes}")
    if any(s < 1 for s in sizes) or any(int(s) != s for s in structure):
        raise ValueError(f"structure entries must be positive integers, got {list(structure)}")
    return sizes


def check_X(X, n_in: int, what: str = "X") -> np.ndarray:
    """A finite, real, 2-D float64 C-contiguous array with ``n_in`` columns and at least one
    row (an empty ``X`` would give NaN accuracies and errors)."""
    X = np.asarray(X)
    if X.dtype == object or not (
        np.issubdtype(X.dtype, np.number) or np.issubdtype(X.dtype, np.bool_)
    ):
        raise ValueError(f"{what} must be numeric, got dtype {X.dtype}")
    if np.iscomplexobj(X):
        raise ValueError(f"{what} must be real, got complex values")
    if X.size == 0:
        raise ValueError(f"{what} is empty (shape {X.shape}); pass at least one sample")
    if X.ndim != 2:
        raise ValueError(f"{what} must be 2-D (n_samples, n_features), got shape {X.shape}")
    if X.shape[1] != n_in:
        raise ValueError(
            f"{what} has {X.shape[1]} features but the network's input layer has {n_in} neurons"
        )
    X = np.ascontiguousarray(X, dtype=np.float64)
    # a sum reads X once without a temporary; only a non-finite sum needs the element check
    if not np.isfinite(np.sum(X)) and not np.isfinite(X).all():
        raise ValueError(f"{what} contains NaN or infinite values")
    return X


def targets(y, n: int, n_out: int, what: str = "y") -> np.ndarray:
    """Targets ``T`` of shape (n, n_out) from class indices or one-hot rows."""
    y = np.asarray(y)
    if y.dtype == object or not (
        np.issubdtype(y.dtype, np.number) or np.issubdtype(y.dtype, np.bool_)
    ):
        raise ValueError(f"{what} must be numeric class indices or one-hot rows, got {y.dtype}")
    if y.ndim == 2 and y.shape[1] == 1 and n_out == 1:
        y = y[:, 0]
    if y.shape[0] != n:
        raise ValueError(f"{what} has {y.shape[0]} rows but X has {n}")
    if y.ndim == 2:
        if y.shape[1] != n_out:
            raise ValueError(
                f"{what} is 2-D with {y.shape[1]} columns but the output layer has {n_out} neurons"
            )
        T = np.ascontiguousarray(y, dtype=np.float64)
        if not np.isfinite(T).all():
            raise ValueError(f"{what} contains NaN or infinite values")
        return T
    if y.ndim != 1:
        raise ValueError(f"{what} must be 1-D class indices or 2-D one-hot, got shape {y.shape}")
    yf = y.astype(np.float64)
    if not np.isfinite(yf).all():
        raise ValueError(f"{what} contains NaN or infinite values")
    idx = yf.astype(np.int64)
    if not np.array_equal(idx, yf):
        raise ValueError(f"{what} must hold integer class indices, got non-integer values")
    n_classes = 2 if n_out == 1 else n_out
    bad = (idx < 0) | (idx >= n_classes)
    if bad.any():
        raise ValueError(
            f"{what} has labels outside the classes 0..{n_classes - 1} of a network with "
            f"{n_out} output neuron(s): {np.unique(idx[bad])[:10].tolist()}"
        )
    if n_out == 1:
        return yf.reshape(-1, 1).copy()
    T = np.zeros((n, n_out))
    T[np.arange(n), idx] = 1.0
    return T


def labels_from_targets(T: np.ndarray) -> np.ndarray:
    """Class indices of targets: ``T > 0.5`` for one output, else the argmax."""
    if T.shape[1] == 1:
        return (T[:, 0] > 0.5).astype(np.int64)
    return np.argmax(T, axis=1)


def mean_sse(out: np.ndarray, T: np.ndarray) -> float:
    """SSE cost (Eq 3.7) divided by the number of samples."""
    d = out - T
    return 0.5 * float(np.einsum("ij,ij->", d, d)) / max(out.shape[0], 1)
