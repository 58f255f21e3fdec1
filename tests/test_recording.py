import numpy as np
import pytest

from thesislib.data import make_xor
from thesislib.network import FeedForwardNetwork
from thesislib.recording import network_lines, read_rrd, record_training


def _scalar(df):
    return np.array([v[0] for v in df["Scalars:scalars"]])


def test_training_recording_round_trip(tmp_path):
    X, y = make_xor(0)
    net = FeedForwardNetwork([2, 6, 1], seed=1)
    path = tmp_path / "train.rrd"
    df = record_training(net, X[:400], y[:400], path, epochs=4, learning_rate=0.5, seed=3)
    assert path.is_file() and not (tmp_path / "train.rrd.tmp").exists()
    rec = read_rrd(path)
    for col in ("train_accuracy", "val_accuracy", "train_error", "val_error"):
        group = "accuracy" if col.endswith("accuracy") else "error"
        series = rec[f"/metrics/{group}/{col}"]
        assert list(series["epoch"]) == list(range(5))
        np.testing.assert_array_equal(_scalar(series), df[col].to_numpy())
    assert len(rec["/network/synapses"]) == 5 and len(rec["/xor/regions"]) == 5
    # the last drawing is the trained network: one line per live synapse
    strips = rec["/network/synapses"]["LineStrips2D:strips"].iloc[-1]
    assert len(strips) == net.n_synapses == 18
    # the logged accuracy equals the network's own after training
    assert df["train_accuracy"].iloc[-1] == net.accuracy(X[:400], y[:400])


def test_network_lines_follow_masks():
    net = FeedForwardNetwork([3, 4, 2], seed=0)
    mask = np.zeros((3, 4), dtype=bool)
    mask[0, :] = True  # input 0 loses every synapse
    net.remove_synapses(0, mask)
    strips, colours, radii, points, _ = network_lines(net)
    assert len(strips) == net.n_synapses == 8 + 8
    assert len(points) == 2 + 4 + 2  # the dead input is not drawn
    w = net.weights[1].ravel()
    # colour encodes the sign: blue for positive, red for negative (last 8 lines: layer 1)
    assert np.all((colours[-8:, 2] > colours[-8:, 0]) == (w >= 0))
    assert radii.max() == pytest.approx(0.04)


def test_read_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="recording not found"):
        read_rrd(tmp_path / "none.rrd")
