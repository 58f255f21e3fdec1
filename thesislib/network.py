"""kitt_nn: the thesis's own feedforward neural network, vectorised (chapter 3, appendix A2.2).

- :class:`FeedForwardNetwork` -- structure ``[n_in, h1, ..., n_out]``, sigmoid or tanh transfer
  (Eq 3.1-3.2), forward propagation (Eq 3.3-3.6), SSE cost (Eq 3.7), backpropagation and
  mini-batch SGD (Eq 3.8-3.12), stopping rules T1/T2 and the stability threshold (section 3.4.2),
  removal of single synapses with frozen zero weights, dead-neuron detection and
  :meth:`~FeedForwardNetwork.compact` (a physically smaller, equivalent network), ``copy``,
  ``summary``, and ``save``/``load`` as npz + JSON (no pickle).
- :class:`KittClassifier` -- the same network as a scikit-learn classifier.
- :data:`TRANSFERS` -- registry of transfer functions.

Example
-------
>>> from thesislib.data import make_xor
>>> from thesislib.network import FeedForwardNetwork
>>> X, y = make_xor(seed=0)
>>> net = FeedForwardNetwork([2, 10, 1], seed=0).fit(X, y, epochs=50, learning_rate=0.5)
>>> net.accuracy(X, y) > 0.95
True
"""

from ._estimator import EXPECTED_FAILED_CHECKS, KittClassifier
from ._network import (
    TRANSFERS,
    FeedForwardNetwork,
    Transfer,
    sigmoid,
    sigmoid_derivative,
    tanh,
    tanh_derivative,
)

__all__ = [
    "FeedForwardNetwork",
    "KittClassifier",
    "EXPECTED_FAILED_CHECKS",
    "TRANSFERS",
    "Transfer",
    "sigmoid",
    "sigmoid_derivative",
    "tanh",
    "tanh_derivative",
]
