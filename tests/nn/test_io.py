"""The kitt_nn file format (thesislib.nn.io): a saved network comes back with everything."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from thesislib.nn import FeedForwardNetwork
from thesislib.nn.io import network_arrays, network_from_arrays

_ARRAYS = ("weights", "biases", "masks", "initial_weights", "initial_biases")


def _trained_pruned(seed=0):
    rng = np.random.default_rng(seed)
    X, y = rng.random((60, 5)), rng.integers(0, 3, 60)
    net = FeedForwardNetwork([5, 7, 4, 3], transfer="tanh", seed=seed + 3, init="scaled")
    net.fit(X, y, epochs=2, learning_rate=0.2, X_val=X, y_val=y)
    for layer, w in enumerate(net.weights):
        net.remove_synapses(layer, rng.random(w.shape) < 0.4)
    return net, X


def _assert_same(a, b):
    assert type(a) is type(b)
    for attr in ("structure", "transfer", "seed", "init", "n_features_original"):
        assert getattr(a, attr) == getattr(b, attr), attr
    for name in _ARRAYS:
        for x, z in zip(getattr(a, name), getattr(b, name), strict=True):
            assert x.dtype == z.dtype and x.shape == z.shape and x.tobytes() == z.tobytes(), name
    np.testing.assert_array_equal(a.input_indices, b.input_indices)
    pd.testing.assert_frame_equal(a.history_frame(), b.history_frame(), check_exact=True)


@pytest.mark.parametrize("compact", [False, True])
def test_save_load_keeps_everything(tmp_path, compact):
    net, X = _trained_pruned()
    net = net.compact() if compact else net
    # training moved the biases away from the initial ones: both must come back
    assert not any(
        np.array_equal(b, b0) for b, b0 in zip(net.biases, net.initial_biases, strict=True)
    )
    back = FeedForwardNetwork.load(net.save(tmp_path / "net.npz"))
    _assert_same(net, back)
    assert back.forward(X).tobytes() == net.forward(X).tobytes()
    # training goes on identically from the loaded copy (seed, history length, masks)
    net.fit(X, np.zeros(len(X), int), epochs=1, learning_rate=0.1)
    back.fit(X, np.zeros(len(X), int), epochs=1, learning_rate=0.1)
    for a, b in zip(net.weights, back.weights, strict=True):
        assert a.tobytes() == b.tobytes()


def test_arrays_with_prefix_round_trip():
    net, _ = _trained_pruned(1)
    other, _ = _trained_pruned(2)
    arrays = {**network_arrays(net, "a_"), **network_arrays(other, "b_")}
    _assert_same(net, network_from_arrays(FeedForwardNetwork, arrays, "a_"))
    _assert_same(other, FeedForwardNetwork.from_arrays(arrays, "b_"))
    with pytest.raises(ValueError, match="no c_meta_json entry"):
        FeedForwardNetwork.from_arrays(arrays, "c_")
    del arrays["a_initial_biases_1"]
    with pytest.raises(ValueError, match="missing array"):
        FeedForwardNetwork.from_arrays(arrays, "a_")


def _rewrite(path, edit):
    import json

    with np.load(path) as z:
        arrays = {k: z[k].copy() for k in z.files}
    meta = json.loads(arrays["meta_json"].tobytes().decode())
    edit(arrays, meta)
    arrays["meta_json"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    np.savez(path, **arrays)


def test_tampered_or_truncated_network_files_are_refused(tmp_path):
    from thesislib.nn.io import NetworkFileError

    net, _ = _trained_pruned()
    path = net.save(tmp_path / "net.npz")
    _rewrite(path, lambda a, m: m.update(transfer="sigmoid"))  # changed transfer function
    with pytest.raises(NetworkFileError, match="net.npz: the network's arrays or header"):
        FeedForwardNetwork.load(path)
    net.save(path)

    def nan(a, m):
        a["weights_0"][0, 0] = np.nan
        m["sha256"] = None

    _rewrite(path, nan)
    with pytest.raises(NetworkFileError, match="net.npz"):
        FeedForwardNetwork.load(path)
    net.save(path)
    path.write_bytes(path.read_bytes()[:300])  # truncated: no raw BadZipFile
    with pytest.raises(NetworkFileError, match="net.npz is not a readable kitt_nn network"):
        FeedForwardNetwork.load(path)
    with pytest.raises(FileNotFoundError):
        FeedForwardNetwork.load(tmp_path / "missing.npz")


def test_nan_weights_are_refused_even_with_a_matching_hash():
    import json

    from thesislib.nn.io import NetworkFileError, _content_hash

    net, _ = _trained_pruned()
    arrays = network_arrays(net)
    arrays["weights_0"] = arrays["weights_0"].copy()
    arrays["weights_0"][0, 0] = np.nan
    meta = json.loads(arrays["meta_json"].tobytes().decode())
    meta["sha256"] = _content_hash(meta, arrays, "")
    arrays["meta_json"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    with pytest.raises(NetworkFileError, match="NaN"):
        network_from_arrays(FeedForwardNetwork, arrays)


def test_fingerprint_follows_weights_not_history():
    a = FeedForwardNetwork([3, 4, 2], seed=1)
    b = FeedForwardNetwork([3, 4, 2], seed=1)
    assert a.fingerprint() == b.fingerprint()
    b.history.append({"epoch": 1, "seconds": 0.1})
    assert a.fingerprint() == b.fingerprint()
    assert a.fingerprint() != FeedForwardNetwork([3, 4, 2], seed=2).fingerprint()
    assert a.fingerprint() != FeedForwardNetwork([3, 4, 2], seed=1, transfer="tanh").fingerprint()
