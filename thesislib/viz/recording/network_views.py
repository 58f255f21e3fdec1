"""The network drawn in rerun views: shared by the training and pruning views.

:func:`log_network` logs a network as nodes and lines (``rr.LineStrips2D``, colour = weight
sign, width = magnitude; :func:`thesislib.viz.network.network_lines`) with each layer labelled
by its live and total count; :func:`neuron_radii` keeps neurons apart however many a layer has;
:data:`NETWORK_BOUNDS` is the fixed region the 2D views show, so they do not re-zoom as neurons
die. The units and colours of the training and pruning plots are here too, so that
:mod:`~thesislib.viz.recording.training_views` and :mod:`~thesislib.viz.recording.pruning_views`
each import this module and not each other.
"""

from __future__ import annotations

import numpy as np

from ..network import alive_neurons, network_layout, network_lines

__all__ = ["NETWORK_BOUNDS", "log_network", "neuron_radii"]

_HEIGHT = 6.0  # network_layout's default frame: 10 wide, 6 high
_LABEL_Y = _HEIGHT + 0.55  # layer labels under the columns (rerun's 2D y axis points down)
NETWORK_BOUNDS = ((-0.8, 10.8), (-0.5, _HEIGHT + 1.0))
"""The region (x range, y range) the network views show, in :func:`network_layout`'s frame."""
ACCURACY_UNIT = "fraction correct"
ERROR_UNIT = "mean SSE per sample, Eq 3.7"
COUNT_UNIT = "count"
LOG_COUNT_UNIT = "log10 of the count"
NEURON_UI_RADIUS = 5.0
"""Radius (UI points, 10 px across whatever the zoom) of the neurons of a layer with at most
:data:`MAX_UI_NEURONS` live neurons at least :data:`MIN_UI_GAP` apart."""
MAX_UI_NEURONS = 20
MIN_UI_GAP = 0.3  # scene units: about 15 px in the network view on a 1366 x 768 screen
ACCEPTED_RGB8 = np.array([30, 150, 60], dtype=np.uint8)
REJECTED_RGB8 = np.array([210, 40, 40], dtype=np.uint8)
GREY_RGB8 = np.array([120, 120, 120], dtype=np.uint8)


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


def log_network(rec, entity: str, network) -> None:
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
            colors=[GREY_RGB8],
            labels=_layer_labels(network),
            show_labels=True,
        ),
    )
