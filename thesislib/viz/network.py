"""One drawing of a kitt_nn network, for matplotlib figures and rerun recordings.

Neurons sit in columns, one per layer (:func:`network_layout`); every live synapse is a line
between its two neurons (:func:`synapse_lines`), coloured by the weight's sign (red positive,
blue negative: :data:`POSITIVE_RGB`, :data:`NEGATIVE_RGB`) and scaled by its magnitude; dead
neurons are left out or drawn hollow (:func:`alive_neurons`). Two thin front-ends:
:func:`draw_network` (matplotlib, Figs 5.4, 5.6) and :func:`network_lines` (the arrays that
:mod:`thesislib.viz.recording` logs as ``rr.LineStrips2D`` and ``rr.Points2D``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = [
    "POSITIVE_RGB",
    "NEGATIVE_RGB",
    "POSITIVE_RGB8",
    "NEGATIVE_RGB8",
    "network_layout",
    "alive_neurons",
    "synapse_lines",
    "weight_colours",
    "draw_network",
    "network_lines",
]

POSITIVE_RGB = (0.8, 0.1, 0.1)
"""Colour of a synapse with a positive (or zero) weight: red."""
NEGATIVE_RGB = (0.1, 0.2, 0.8)
"""Colour of a synapse with a negative weight: blue."""
POSITIVE_RGB8 = np.round(np.array(POSITIVE_RGB) * 255).astype(np.uint8)
""":data:`POSITIVE_RGB` as uint8 (rerun)."""
NEGATIVE_RGB8 = np.round(np.array(NEGATIVE_RGB) * 255).astype(np.uint8)
""":data:`NEGATIVE_RGB` as uint8 (rerun)."""
_NEURON_RGB8 = np.array([40, 40, 40], dtype=np.uint8)


def network_layout(structure: Sequence[int], width: float = 10.0, height: float = 6.0):
    """2-D positions of every neuron: list per layer of arrays shape (n_l, 2).

    Layers left to right over ``[0, width]``; neurons of a layer spread evenly over
    ``[0, height]`` (a single neuron in the middle; a layer with many neurons, such as MNIST's
    784 inputs, is drawn as a dense column).
    """
    n_layers = len(structure)
    xs = np.linspace(0.0, width, n_layers)
    pos = []
    for x, n in zip(xs, structure, strict=True):
        ys = np.linspace(0.0, height, n) if n > 1 else np.array([height / 2])
        pos.append(np.column_stack([np.full(n, x), ys]))
    return pos


def alive_neurons(network) -> list[np.ndarray]:
    """Per layer, True for the neurons that are alive (``network.dead_neurons()`` are not)."""
    alive = [np.ones(n, dtype=bool) for n in network.structure]
    for a, dead in zip(alive, network.dead_neurons(), strict=True):
        a[np.asarray(dead, dtype=int)] = False
    return alive


def synapse_lines(network, positions) -> tuple[np.ndarray, np.ndarray]:
    """The live synapses as line segments, layer by layer in row-major order.

    Returns
    -------
    segments : ndarray, shape (n, 2, 2)
        From the presynaptic to the postsynaptic neuron's position in ``positions``.
    weights : ndarray, shape (n,)
    """
    segs, weights = [], []
    for layer, (w, m) in enumerate(zip(network.weights, network.masks, strict=True)):
        i, j = np.nonzero(np.asarray(m, dtype=bool))
        if len(i) == 0:
            continue
        segs.append(np.stack([positions[layer][i], positions[layer + 1][j]], axis=1))
        weights.append(np.asarray(w)[i, j])
    if not segs:
        return np.zeros((0, 2, 2)), np.zeros(0)
    return np.concatenate(segs), np.concatenate(weights)


def weight_colours(weights: np.ndarray) -> np.ndarray:
    """RGB in [0, 1] per weight, shape (n, 3): :data:`POSITIVE_RGB` for ``w >= 0``, else
    :data:`NEGATIVE_RGB`."""
    positive = (np.asarray(weights) >= 0)[:, None]
    return np.where(positive, np.array(POSITIVE_RGB), np.array(NEGATIVE_RGB))


def draw_network(network, ax=None, max_width: float = 2.0, show_dead: bool = True, title=None):
    """Draw a network with matplotlib: neurons as points per layer, live synapses as lines
    (Figs 5.4, 5.6).

    Line colour is the weight's sign (red positive, blue negative), width and opacity its
    magnitude. Dead neurons are drawn hollow (``show_dead``) or left out.

    Returns
    -------
    matplotlib.axes.Axes
    """
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    if ax is None:
        _, ax = plt.subplots(figsize=(6, 4))
    structure = list(network.structure)
    alive = alive_neurons(network)
    pos = network_layout(structure, width=len(structure) - 1, height=1.0)
    segs, weights = synapse_lines(network, pos)
    wmax = float(np.abs(weights).max()) if len(weights) else 1.0
    mag = np.abs(weights) / wmax if wmax > 0 else np.zeros_like(weights)
    colours = np.column_stack([weight_colours(weights), 0.15 + 0.85 * mag])
    widths = 0.2 + max_width * mag
    if len(segs) > 2000:  # thin lines for big nets
        widths = widths * 0.25
    ax.add_collection(LineCollection(segs, colors=colours, linewidths=widths, zorder=1))
    for i, n in enumerate(structure):
        size = 30 if n <= 50 else max(2, 600 / n)
        live, dead = pos[i][alive[i]], pos[i][~alive[i]]
        ax.scatter(live[:, 0], live[:, 1], s=size, c="k", zorder=2)
        if show_dead and len(dead):
            ax.scatter(
                dead[:, 0], dead[:, 1], s=size, facecolors="none", edgecolors="0.7", zorder=2
            )
    ax.set_xlim(-0.3, len(structure) - 0.7)
    ax.set_ylim(-0.05, 1.05)
    ax.set_xticks(range(len(structure)))
    n_live = [int(v) for v in network.live_structure()]
    ax.set_xticklabels([f"layer {i}\n{n_live[i]}/{n}" for i, n in enumerate(structure)])
    ax.set_yticks([])
    for side in ("top", "right", "left"):
        ax.spines[side].set_visible(False)
    ax.set_title(title or f"{n_live} live neurons, {int(network.n_synapses)} synapses")
    return ax


def network_lines(network, max_radius: float = 0.04, max_lines: int = 20000):
    """The drawing as arrays for rerun: ``(strips, colours, radii, points, point_colours)``.

    ``strips`` has shape (n, 2, 2) in :func:`network_layout`'s default 10 x 6 frame; colours are
    uint8 RGB by sign (red +, blue -), radius |w| relative to the largest live weight. Only live
    neurons are returned as points. With more than ``max_lines`` live synapses the largest ones
    are kept (drawing 10^4+ lines is unreadable).
    """
    pos = network_layout(network.structure)
    strips, weights = synapse_lines(network, pos)
    colours = np.where((weights >= 0)[:, None], POSITIVE_RGB8, NEGATIVE_RGB8).reshape(-1, 3)
    mag = np.abs(weights)
    if len(mag) > max_lines:
        keep = np.argsort(-mag, kind="stable")[:max_lines]
        strips, colours, mag = strips[keep], colours[keep], mag[keep]
    radii = max_radius * (0.1 + 0.9 * mag / mag.max()) if len(mag) else mag
    alive = alive_neurons(network)
    points = np.concatenate([p[a] for p, a in zip(pos, alive, strict=True)])
    return strips, colours, radii, points, np.tile(_NEURON_RGB8, (len(points), 1))
