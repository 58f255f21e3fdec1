"""Structure methods the pruning loop relies on: connected neurons, subnetworks, snapshots."""

from __future__ import annotations

import numpy as np

from thesislib.nn import FeedForwardNetwork


def _sparse(seed=0):
    rng = np.random.default_rng(seed)
    net = FeedForwardNetwork([6, 8, 5, 2], seed=seed)
    for layer, w in enumerate(net.weights):
        net.remove_synapses(layer, rng.random(w.shape) < 0.6)
    cut = np.zeros((6, 8), bool)
    cut[1, :] = cut[4, :] = True  # two inputs lose every synapse
    net.remove_synapses(0, cut)
    return net, rng.random((30, 6)), rng.integers(0, 2, 30)


def test_subnetwork_of_connected_neurons_is_the_same_function():
    net, X, y = _sparse()
    keep = net.connected_neurons()
    assert 1 not in keep[0] and 4 not in keep[0]
    assert keep[-1].tolist() == [0, 1]
    sub = net.subnetwork(keep)
    assert sub.structure == [k.size for k in keep] and sub.history == []
    assert sub.n_synapses == net.n_synapses
    np.testing.assert_allclose(sub.forward(X[:, keep[0]]), net.forward(X), rtol=0, atol=1e-12)
    # train the small copy, write it back: the big one computes what the small one does
    sub.fit(X[:, keep[0]], y, epochs=2, learning_rate=0.3, seed=1)
    net.update_from_subnetwork(sub, keep)
    np.testing.assert_allclose(sub.forward(X[:, keep[0]]), net.forward(X), rtol=0, atol=1e-12)
    for w, m in zip(net.weights, net.masks, strict=True):
        assert (w[~m] == 0).all()


def test_connected_neurons_none_when_a_layer_is_empty():
    net = FeedForwardNetwork([3, 4, 2])
    net.remove_synapses(0, np.ones((3, 4), bool))
    net.remove_synapses(1, np.ones((4, 2), bool))
    assert net.connected_neurons() is None


def test_snapshot_restore():
    net, X, y = _sparse(1)
    snap = net.snapshot()
    before = net.forward(X)
    net.fit(X, y, epochs=1, learning_rate=0.5)
    assert not np.array_equal(net.forward(X), before)
    net.restore(snap)
    assert net.forward(X).tobytes() == before.tobytes()


def test_remove_dangling_method_matches_pruning_function():
    from thesislib.pruning import remove_dangling

    a, X, _ = _sparse(2)
    b = a.copy()
    assert a.remove_dangling() == remove_dangling(b)
    for x, z in zip(a.biases + a.weights, b.biases + b.weights, strict=True):
        assert x.tobytes() == z.tobytes()
