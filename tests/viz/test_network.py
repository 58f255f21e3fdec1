"""One network drawing for matplotlib and rerun (thesislib.viz.network)."""

from __future__ import annotations

import numpy as np

from thesislib.nn import FeedForwardNetwork
from thesislib.viz.network import (
    NEGATIVE_RGB,
    POSITIVE_RGB,
    draw_network,
    network_layout,
    network_lines,
    synapse_lines,
)


def _net():
    net = FeedForwardNetwork([3, 4, 2], seed=0)
    cut = np.zeros((3, 4), bool)
    cut[0, :] = True  # input 0 is dead
    cut[1, 3] = True
    return net.remove_synapses(0, cut)


def test_both_front_ends_draw_the_same_lines():
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.collections import LineCollection

    net = _net()
    ax = draw_network(net)
    (lines,) = [c for c in ax.collections if isinstance(c, LineCollection)]
    segs = np.array([np.asarray(s) for s in lines.get_segments()])
    # the figure's frame is 1 unit per layer and 1 high; rerun's 10 x 6
    strips, colours, _, points, _ = network_lines(net)
    assert len(segs) == len(strips) == net.n_synapses
    np.testing.assert_allclose(segs * [5.0, 6.0], strips, atol=1e-12)
    w = np.concatenate([w[m] for w, m in zip(net.weights, net.masks, strict=True)])
    rgba = lines.get_colors()
    np.testing.assert_allclose(
        rgba[:, :3], np.where((w >= 0)[:, None], POSITIVE_RGB, NEGATIVE_RGB), atol=1e-12
    )
    np.testing.assert_array_equal(colours, np.round(rgba[:, :3] * 255).astype(np.uint8))
    assert len(points) == 2 + 4 + 2
    import matplotlib.pyplot as plt

    plt.close("all")


def test_layout_and_empty_network():
    pos = network_layout([2, 1, 3])
    assert [p.shape for p in pos] == [(2, 2), (1, 2), (3, 2)]
    assert pos[1].tolist() == [[5.0, 3.0]]
    net = FeedForwardNetwork([2, 2, 1])
    net.remove_synapses(0, np.ones((2, 2), bool))
    segs, weights = synapse_lines(net, network_layout(net.structure))
    assert segs.shape == (2, 2, 2) and weights.shape == (2,)  # only layer 1 is left
