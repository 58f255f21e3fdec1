"""A stored pruning result keeps both networks whole (through thesislib.nn.io)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from thesislib.nn import FeedForwardNetwork
from thesislib.pruning import load_result, prune, save_result
from thesislib.xor_mnist import make_xor, train_val_test_split


def test_result_networks_round_trip(tmp_path):
    X, y = make_xor(seed=1)
    Xtr, ytr, Xv, yv, _, _ = train_val_test_split(X, y, seed=1)
    net = FeedForwardNetwork([2, 10, 1], seed=1)
    res = prune(net, Xtr, ytr, Xv, yv, 0.9, [50, 0], learning_rate=0.2, train_epochs=100, seed=5)
    back = load_result(save_result(res, tmp_path / "r.npz"))
    for a, b in ((res.network, back.network), (res.initial_network, back.initial_network)):
        assert (a.structure, a.transfer, a.seed, a.init) == (
            b.structure,
            b.transfer,
            b.seed,
            b.init,
        )
        for name in ("weights", "biases", "masks", "initial_weights", "initial_biases"):
            for x, z in zip(getattr(a, name), getattr(b, name), strict=True):
                assert x.dtype == z.dtype and x.tobytes() == z.tobytes(), name
        np.testing.assert_array_equal(a.input_indices, b.input_indices)
        pd.testing.assert_frame_equal(a.history_frame(), b.history_frame(), check_exact=True)
    for a, b in zip(back.initial_network.initial_biases, net.initial_biases, strict=True):
        assert a.tobytes() == b.tobytes()  # the true initial biases, not a fresh draw
