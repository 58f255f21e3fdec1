"""Which neurons and synapses of a kitt_nn network are alive, and smaller equivalent networks.

The implementations behind :class:`~thesislib.nn.FeedForwardNetwork`'s structure methods
(:meth:`live_structure`, :meth:`dead_neurons`, :meth:`compact`, :meth:`connected_neurons`,
:meth:`subnetwork`, :meth:`update_from_subnetwork`, :meth:`remove_dangling`); call those
methods, not these functions.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = [
    "liveness",
    "compact",
    "connected_neurons",
    "subnetwork",
    "update_from_subnetwork",
    "remove_dangling",
]

# The constant output f(bias) of a hidden neuron without inputs, as remove_dangling folds it
# into the next biases. sigmoid is written out (not scipy's expit, which the forward pass uses):
# the two differ in the last bit for ~2 % of inputs, and pruning results must stay identical.
_CONSTANT_OUTPUT: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "sigmoid": lambda z: 1.0 / (1.0 + np.exp(-z)),
    "tanh": np.tanh,
}


def liveness(net) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """(variable, useful) flags per layer.

    ``variable[l][j]``: neuron j depends on the inputs through live synapses (inputs always
    do). ``useful[l][j]``: neuron j reaches an output neuron through live synapses (outputs
    always do). A neuron is alive when it is both; a hidden neuron that is not variable
    outputs a constant (its bias through f), which :func:`compact` folds into the next biases.
    """
    L = net.n_layers
    variable = [np.ones(net.structure[0], dtype=bool)]
    for layer in range(L):
        variable.append(net.masks[layer][variable[layer]].any(axis=0))
    useful = [None] * (L + 1)
    useful[L] = np.ones(net.structure[-1], dtype=bool)
    for layer in range(L - 1, -1, -1):
        useful[layer] = net.masks[layer][:, useful[layer + 1]].any(axis=1)
    return variable, useful


def compact(net):
    """A new, smaller network with dead neurons physically removed (see ``compact``)."""
    variable, useful = liveness(net)
    L = net.n_layers
    keep = [variable[layer] & useful[layer] for layer in range(L + 1)]
    keep[L] = np.ones(net.structure[-1], dtype=bool)
    # constants of the non-variable neurons, propagated forward
    const = [np.zeros(net.structure[0])]
    for layer in range(L):
        wm = net.weights[layer]
        c_in = np.where(variable[layer], 0.0, const[layer])
        const.append(net._transfer.f(c_in @ wm + net.biases[layer]))
    new = object.__new__(type(net))
    new.transfer = net.transfer
    new._transfer = net._transfer
    new.init = net.init
    new.seed = net.seed
    new.structure = [int(k.sum()) for k in keep]
    if any(s == 0 for s in new.structure):
        raise ValueError(
            f"cannot compact: a layer has no live neuron (live structure {new.structure}); "
            "the network no longer depends on its inputs"
        )
    new.weights, new.biases, new.masks = [], [], []
    new.initial_weights, new.initial_biases = [], []
    for layer in range(L):
        rows, cols = keep[layer], keep[layer + 1]
        folded = np.where(~variable[layer], const[layer], 0.0) @ net.weights[layer]
        new.weights.append(net.weights[layer][np.ix_(rows, cols)].copy())
        new.biases.append((net.biases[layer] + folded)[cols].copy())
        new.masks.append(net.masks[layer][np.ix_(rows, cols)].copy())
        new.initial_weights.append(net.initial_weights[layer][np.ix_(rows, cols)].copy())
        new.initial_biases.append(net.initial_biases[layer][cols].copy())
    new.history = [dict(h) for h in net.history]
    new.input_indices = net.input_indices[keep[0]].copy()
    new.n_features_original = net.n_features_original
    return new


def connected_neurons(net) -> list[np.ndarray] | None:
    """Indices per layer of the neurons touching a live synapse (every output is kept).

    None when some layer has no such neuron.
    """
    masks = net.masks
    keep = [np.flatnonzero(masks[0].any(axis=1))]
    for i in range(1, len(masks)):
        keep.append(np.flatnonzero(masks[i - 1].any(axis=0) | masks[i].any(axis=1)))
    keep.append(np.arange(masks[-1].shape[1]))
    if any(k.size == 0 for k in keep):
        return None
    return keep


def subnetwork(net, keep: list[np.ndarray]):
    """The network restricted to the neurons ``keep`` (index arrays per layer), no folding."""
    new = object.__new__(type(net))
    new.transfer = net.transfer
    new._transfer = net._transfer
    new.init = net.init
    new.seed = net.seed
    new.structure = [int(k.size) for k in keep]
    new.weights, new.biases, new.masks = [], [], []
    new.initial_weights, new.initial_biases = [], []
    for i in range(net.n_layers):
        ix = np.ix_(keep[i], keep[i + 1])
        mask = net.masks[i][ix]
        w = net.weights[i][ix]
        w[~mask] = 0.0
        new.weights.append(w)
        new.biases.append(net.biases[i][keep[i + 1]])
        new.masks.append(mask)
        new.initial_weights.append(net.initial_weights[i][ix])
        new.initial_biases.append(net.initial_biases[i][keep[i + 1]])
    new.history = []
    new.input_indices = net.input_indices[keep[0]]
    new.n_features_original = net.n_features_original
    return new


def update_from_subnetwork(net, sub, keep: list[np.ndarray]) -> None:
    """Write the weights and biases of ``sub`` (made by :func:`subnetwork`) back into ``net``."""
    for i in range(net.n_layers):
        ix = np.ix_(keep[i], keep[i + 1])
        net.weights[i][ix] = sub.weights[i]
        net.biases[i][keep[i + 1]] = sub.biases[i]


def remove_dangling(net) -> int:
    """Remove the synapses that cannot influence any output, in place (see ``remove_dangling``).

    Returns the number of synapses removed.
    """
    before = int(net.n_synapses)
    f = _CONSTANT_OUTPUT.get(str(net.transfer))
    n_layers = len(net.masks)
    changed = True
    while changed:
        changed = False
        # hidden layer h: the outputs of weights[h - 1], the inputs of weights[h]
        for h in range(1, n_layers):
            m_in, m_out = net.masks[h - 1], net.masks[h]
            has_in, has_out = m_in.any(axis=0), m_out.any(axis=1)
            no_out = ~has_out & has_in
            if no_out.any():
                cut = np.zeros_like(m_in)
                cut[:, no_out] = m_in[:, no_out]
                net.remove_synapses(h - 1, cut)
                changed = True
            no_in = ~has_in & has_out
            if f is not None and no_in.any():
                const = f(np.asarray(net.biases[h - 1], dtype=float)[no_in])
                w = np.asarray(net.weights[h], dtype=float)[no_in] * m_out[no_in]
                net.biases[h][...] = np.asarray(net.biases[h]) + const @ w
                cut = np.zeros_like(m_out)
                cut[no_in, :] = m_out[no_in, :]
                net.remove_synapses(h, cut)
                changed = True
    return before - int(net.n_synapses)
