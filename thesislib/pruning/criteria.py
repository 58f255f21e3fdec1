"""Removal criteria of the pruning loop (Eq 3.13 and controls) and the percentile selection.

A criterion maps ``(network, rng)`` to one score array per weight matrix; the live synapses with
the lowest scores go first. :data:`CRITERIA` holds the thesis's weight change, the weight
magnitude of Han et al. (2015) and a random control; :func:`select_synapses` picks the synapses
below one percentile level (Fig 3.9).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

__all__ = ["CRITERIA", "select_synapses"]


def _weight_change(network, rng: np.random.Generator) -> list[np.ndarray]:
    """Eq 3.13: ``|w_init - w_current|`` against the network's true initial weights."""
    return [
        np.abs(np.asarray(w) - np.asarray(w0))
        for w, w0 in zip(network.weights, network.initial_weights, strict=True)
    ]


def _magnitude(network, rng: np.random.Generator) -> list[np.ndarray]:
    """``|w_current|`` (Han et al. 2015)."""
    return [np.abs(np.asarray(w)) for w in network.weights]


def _random(network, rng: np.random.Generator) -> list[np.ndarray]:
    """Uniform random scores: the control, same loop."""
    return [rng.random(np.shape(w)) for w in network.weights]


CRITERIA: dict[str, Callable[[object, np.random.Generator], list[np.ndarray]]] = {
    "weight_change": _weight_change,
    "magnitude": _magnitude,
    "random": _random,
}
"""Removal criteria: ``f(network, rng) -> scores`` (one array per weight matrix, its shape);
the live synapses with the lowest scores are removed first."""


def select_synapses(
    scores: Sequence[np.ndarray], masks: Sequence[np.ndarray], level: float
) -> list[np.ndarray]:
    """Choose the live synapses to remove at one percentile level (Fig 3.9).

    Parameters
    ----------
    scores : sequence of float arrays, shapes (n_l, n_{l+1})
        Criterion scores; lower is removed first.
    masks : sequence of bool arrays, same shapes
        Live synapses (True).
    level : float
        Percentile in [0, 100). Every live synapse scoring strictly below the ``level``-th
        percentile of the live scores (all layers together) is chosen; at level 0, or when the
        percentile chooses nothing (ties), only the single lowest-scoring synapse (the first in
        layer, row, column order among ties).

    Returns
    -------
    list of bool arrays, the masks' shapes
        True = remove. All False when nothing is live.
    """
    masks = [np.asarray(m, dtype=bool) for m in masks]
    scores = [np.asarray(s, dtype=float) for s in scores]
    for s, m in zip(scores, masks, strict=True):
        if s.shape != m.shape:
            raise ValueError(f"score shape {s.shape} does not match mask shape {m.shape}")
    remove = [np.zeros_like(m) for m in masks]
    live = np.concatenate([s[m] for s, m in zip(scores, masks, strict=True)])
    if live.size == 0:
        return remove
    if not np.all(np.isfinite(live)):
        raise ValueError("criterion returned non-finite scores for live synapses")
    n_chosen = 0
    if level > 0:
        threshold = np.percentile(live, level)
        for i, (s, m) in enumerate(zip(scores, masks, strict=True)):
            remove[i] = m & (s < threshold)
            n_chosen += int(remove[i].sum())
    if n_chosen == 0:
        lowest = live.min()
        for i, (s, m) in enumerate(zip(scores, masks, strict=True)):
            hits = np.flatnonzero(m & (s == lowest))
            if hits.size:
                remove[i].flat[hits[0]] = True
                break
    return remove
