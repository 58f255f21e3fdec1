"""Minimal-structure analysis (section 3.4.4, Fig 3.14, Eq 5.1, Fig 5.7) and step trajectories.

:func:`reachability` (which input reaches which output through live synapses),
:func:`path_counts`, :func:`input_connections` (live connections of each input, Eq 5.1's
``n_con``), :func:`connection_intensity` (Eq 5.1), :func:`inputs_connected_to` and
:func:`connectivity_table`. They are generic over the number of inputs and take optional input
and output names (pixels for MNIST, sensor-timestep pairs for the terrain data).
:func:`trajectory` and :func:`trajectory_matrix` follow the current network through a run's
history (Figs 5.3, 5.5).
"""

from __future__ import annotations

import json
from collections.abc import Sequence

import numpy as np
import pandas as pd

__all__ = [
    "reachability",
    "path_counts",
    "input_connections",
    "connection_intensity",
    "inputs_connected_to",
    "connectivity_table",
    "trajectory",
    "trajectory_matrix",
]


def _masks(network) -> list[np.ndarray]:
    return [np.asarray(m, dtype=bool) for m in network.masks]


def path_counts(network) -> np.ndarray:
    """Number of distinct input -> output paths through live synapses (Fig 3.14).

    Parameters
    ----------
    network : FeedForwardNetwork (or anything with ``masks``)

    Returns
    -------
    ndarray of int64, shape (n_inputs, n_outputs)
    """
    masks = _masks(network)
    counts = masks[0].astype(np.int64)
    for m in masks[1:]:
        counts = counts @ m.astype(np.int64)
    return counts


def reachability(network) -> np.ndarray:
    """Which input reaches which output through live synapses.

    Returns
    -------
    ndarray of bool, shape (n_inputs, n_outputs)
    """
    masks = _masks(network)
    reach = masks[0]
    for m in masks[1:]:
        reach = (reach.astype(np.int64) @ m.astype(np.int64)) > 0
    return reach


def input_connections(network, effective: bool = True) -> np.ndarray:
    """Live connections of each input to the first hidden layer (Eq 5.1's ``n_con``).

    Parameters
    ----------
    network : FeedForwardNetwork
    effective : bool
        Count only synapses into neurons that reach some output (default); False counts every
        live synapse.

    Returns
    -------
    ndarray of int64, shape (n_inputs,)
    """
    masks = _masks(network)
    m0 = masks[0]
    if effective and len(masks) > 1:
        downstream = np.ones(masks[-1].shape[1], dtype=bool)
        for m in reversed(masks[1:]):
            downstream = (m & downstream[None, :]).any(axis=1)
        m0 = m0 & downstream[None, :]
    return m0.sum(axis=1).astype(np.int64)


def connection_intensity(network, effective: bool = True) -> np.ndarray:
    """Eq 5.1: ``255 * n_con / n_first_hidden`` per input, a grey level in [0, 255].

    Returns
    -------
    ndarray of float, shape (n_inputs,)
    """
    n_con = input_connections(network, effective=effective)
    return 255.0 * n_con / float(network.structure[1])


def _resolve_output(output, output_names, n_outputs: int) -> int:
    if output_names is not None and not isinstance(output, int | np.integer):
        names = list(output_names)
        if output not in names:
            raise ValueError(f"unknown output {output!r}: choose one of {names}")
        return names.index(output)
    if not isinstance(output, int | np.integer) or not (0 <= output < n_outputs):
        raise ValueError(f"output must be an index in 0..{n_outputs - 1}, got {output!r}")
    return int(output)


def _check_names(names, n: int, what: str) -> list | None:
    if names is None:
        return None
    names = list(names)
    if len(names) != n:
        raise ValueError(f"{what} has {len(names)} names but the network has {n}")
    return names


def inputs_connected_to(network, output, input_names=None, output_names=None) -> np.ndarray:
    """Inputs with at least one live path to one output (Fig 5.7b: class 7).

    Parameters
    ----------
    network : FeedForwardNetwork
    output : int or name
        Output index, or a name in ``output_names``.
    input_names, output_names : sequence, optional

    Returns
    -------
    ndarray
        Input indices (ints), or their names when ``input_names`` is given.
    """
    reach = reachability(network)
    input_names = _check_names(input_names, reach.shape[0], "input_names")
    output_names = _check_names(output_names, reach.shape[1], "output_names")
    j = _resolve_output(output, output_names, reach.shape[1])
    idx = np.flatnonzero(reach[:, j])
    if input_names is None:
        return idx
    return np.asarray([input_names[i] for i in idx], dtype=object)


def connectivity_table(network, input_names=None, output_names=None) -> pd.DataFrame:
    """Per input: live connections (Eq 5.1), grey level, and which outputs it reaches.

    Parameters
    ----------
    network : FeedForwardNetwork
    input_names, output_names : sequence, optional
        Row and column labels (defaults: indices).

    Returns
    -------
    pandas.DataFrame
        Index: inputs; columns ``connections``, ``intensity``, ``outputs reached`` and one bool
        column per output.
    """
    reach = reachability(network)
    input_names = _check_names(input_names, reach.shape[0], "input_names")
    output_names = _check_names(output_names, reach.shape[1], "output_names")
    df = pd.DataFrame(
        {
            "connections": input_connections(network),
            "intensity": connection_intensity(network),
            "outputs reached": reach.sum(axis=1),
        },
        index=pd.Index(
            input_names if input_names is not None else range(reach.shape[0]), name="input"
        ),
    )
    labels = output_names if output_names is not None else list(range(reach.shape[1]))
    for j, name in enumerate(labels):
        df[name] = reach[:, j]
    return df


def trajectory(history: pd.DataFrame) -> pd.DataFrame:
    """The *current* network after every step (a rejected step leaves it unchanged).

    Parameters
    ----------
    history : pandas.DataFrame
        :attr:`PruningResult.history`.

    Returns
    -------
    pandas.DataFrame
        Index ``step``; columns ``synapses left``, ``input neurons left``, ``structure`` (list),
        ``hidden neurons left`` (sum over hidden layers), ``validation accuracy``,
        ``test accuracy``, ``level``.
    """
    out, current = [], None
    for _, row in history.iterrows():
        ok = row["retrained"]
        if current is None or (ok is not pd.NA and bool(ok)):
            current = row
        structure = json.loads(current["structure"])
        out.append(
            {
                "step": int(row["step"]),
                "level": float(row["level"]),
                "synapses left": int(current["synapses left"]),
                "input neurons left": int(current["input neurons left"]),
                "hidden neurons left": int(sum(structure[1:-1])),
                "structure": structure,
                "validation accuracy": float(current["validation accuracy"]),
                "test accuracy": float(current["test accuracy"]),
            }
        )
    return pd.DataFrame(out).set_index("step")


def trajectory_matrix(histories: Sequence[pd.DataFrame], column: str) -> np.ndarray:
    """One :func:`trajectory` column per run, padded with each run's final value.

    Returns
    -------
    ndarray, shape (n_runs, max_steps + 1)
    """
    rows = [trajectory(h)[column].to_numpy(dtype=float) for h in histories]
    n = max(len(r) for r in rows)
    return np.vstack([np.concatenate([r, np.full(n - len(r), r[-1])]) for r in rows])
