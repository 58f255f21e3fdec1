"""Transfer functions of kitt_nn (Eq 3.1-3.2 and tanh, Fig 3.2) and their registry.

Each :class:`Transfer` carries the forms the network needs: ``f`` and ``f'`` for plots and
reference computations, an in-place ``f`` for the forward pass and ``f'`` written through the
activation ``a = f(z)`` for backpropagation.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.special import expit

__all__ = [
    "Transfer",
    "TRANSFERS",
    "get_transfer",
    "sigmoid",
    "sigmoid_derivative",
    "tanh",
    "tanh_derivative",
]


def sigmoid(z: np.ndarray) -> np.ndarray:
    """Logistic sigmoid ``f(z) = 1 / (1 + exp(-z))`` (Eq 3.1)."""
    return expit(z)


def sigmoid_derivative(z: np.ndarray) -> np.ndarray:
    """``f'(z) = f(z) (1 - f(z))`` (Eq 3.2)."""
    a = expit(z)
    return a * (1.0 - a)


def tanh(z: np.ndarray) -> np.ndarray:
    """Hyperbolic tangent, the thesis's second transfer function (section 3.1)."""
    return np.tanh(z)


def tanh_derivative(z: np.ndarray) -> np.ndarray:
    """``tanh'(z) = 1 - tanh(z)^2``."""
    return 1.0 - np.tanh(z) ** 2


def _sigmoid_inplace(z: np.ndarray) -> None:
    expit(z, out=z)


def _tanh_inplace(z: np.ndarray) -> None:
    np.tanh(z, out=z)


def _sigmoid_grad_from_a(a: np.ndarray, out: np.ndarray) -> None:
    # f' = a - a^2, written into ``out`` without temporaries
    np.multiply(a, a, out=out)
    np.subtract(a, out, out=out)


def _tanh_grad_from_a(a: np.ndarray, out: np.ndarray) -> None:
    np.multiply(a, a, out=out)
    np.subtract(1.0, out, out=out)


@dataclass(frozen=True)
class Transfer:
    """A transfer function with its derivative, in the forms the network needs.

    Attributes
    ----------
    name : str
    f, df : callable
        ``f(z)`` and ``f'(z)`` on arrays (used for plots and reference computations).
    inplace : callable
        ``inplace(z)`` overwrites ``z`` with ``f(z)``.
    grad_from_a : callable
        ``grad_from_a(a, out)`` writes ``f'(z)`` expressed through ``a = f(z)`` into ``out``.
    low, high : float
        Range of ``f`` (used to map outputs to pseudo-probabilities).
    """

    name: str
    f: Callable[[np.ndarray], np.ndarray]
    df: Callable[[np.ndarray], np.ndarray]
    inplace: Callable[[np.ndarray], None]
    grad_from_a: Callable[[np.ndarray, np.ndarray], None]
    low: float
    high: float


TRANSFERS: dict[str, Transfer] = {
    "sigmoid": Transfer(
        "sigmoid", sigmoid, sigmoid_derivative, _sigmoid_inplace, _sigmoid_grad_from_a, 0.0, 1.0
    ),
    "tanh": Transfer("tanh", tanh, tanh_derivative, _tanh_inplace, _tanh_grad_from_a, -1.0, 1.0),
}
"""Registry of transfer functions (thesis section 3.1, Fig 3.2)."""


def get_transfer(name: str) -> Transfer:
    """The registered :class:`Transfer` called ``name``; ValueError for an unknown name."""
    if not isinstance(name, str) or name not in TRANSFERS:
        raise ValueError(f"unknown transfer function {name!r}: choose one of {sorted(TRANSFERS)}")
    return TRANSFERS[name]
