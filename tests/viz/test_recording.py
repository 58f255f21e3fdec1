import numpy as np
import pytest

from thesislib.nn import FeedForwardNetwork
from thesislib.viz.recording import network_lines, read_rrd, record_gait, record_training
from thesislib.xor_mnist import make_xor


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
    # colour encodes the sign: red for positive, blue for negative (last 8 lines: layer 1)
    assert np.all((colours[-8:, 0] > colours[-8:, 2]) == (w >= 0))
    assert radii.max() == pytest.approx(0.04)


def test_read_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="recording not found"):
        read_rrd(tmp_path / "none.rrd")


def test_gait_recording_equals_simulation(tmp_path):
    from thesislib.sim import SENSOR_NAMES, simulate

    path = tmp_path / "gait_ice.rrd"
    values = record_gait("ice", path, seed=1)
    stored = simulate("ice", 1, 0.0, seed=1).values[0]
    np.testing.assert_array_equal(values, stored)  # recording does not change the run
    rec = read_rrd(path)
    times = None
    for j, name in enumerate(SENSOR_NAMES):
        group = "foot_contact" if name.startswith("F") else None
        matches = [k for k in rec if k.endswith(f"/{name}") and k.startswith("/sensors/")]
        assert len(matches) == 1, name
        if group:
            assert matches[0] == f"/sensors/foot_contact/{name}"
        series = rec[matches[0]]
        assert len(series) == 100
        np.testing.assert_array_equal(_scalar(series), values[:, j].astype(float))
        t = series["sim_time"].to_numpy()
        times = t if times is None else times
        np.testing.assert_array_equal(t, times)  # all series share the 10 Hz rows
    assert times[0] == 100_000_000 and np.all(np.diff(times) == 100_000_000)
    assert len(rec["/cpg/o1"]) == 100 and len(rec["/cpg/o2"]) == 100
    trunk = rec["/world/robot/trunk"]
    assert len(trunk) == 1000  # a pose after every physics step
    assert set(trunk["sim_time"].to_numpy()[9::10]) >= set(times)  # joins the sensor rows
    info = rec["/run/info"]["TextDocument:text"].iloc[0][0]
    assert "terrain: ice" in info and "seed: 1" in info
    assert "/world/terrain" in rec


def test_gait_recording_bad_terrain(tmp_path):
    with pytest.raises(ValueError, match="unknown terrain 'lava'"):
        record_gait("lava", tmp_path / "x.rrd")
    assert not list(tmp_path.iterdir())  # nothing half-written


def test_pruning_recording_round_trip(tmp_path):
    from thesislib.pruning import XOR_PROTOCOL, prune
    from thesislib.viz.recording import logged, record_pruning
    from thesislib.xor_mnist import train_val_test_split

    X, y = make_xor(2)
    X_tr, y_tr, X_va, y_va, X_te, y_te = train_val_test_split(X, y, seed=2)
    kw = XOR_PROTOCOL.prune_kwargs(levels=(50, 20))
    steps = []
    result = prune(
        XOR_PROTOCOL.network(seed=2),
        X_tr, y_tr, X_va, y_va,
        X_test=X_te, y_test=y_te, seed=2,
        callback=lambda step, net, row: steps.append(net.copy()),
        **kw,
    )  # fmt: skip
    path = tmp_path / "prune.rrd"
    df = record_pruning(steps, result.history, path)
    rec = read_rrd(path)
    n = len(result.history)
    left = rec["/pruning/synapses/synapses_left"]
    assert list(left["pruning_step"]) == list(range(n))
    np.testing.assert_array_equal(logged(left, "Scalars:scalars"), result.history["synapses left"])
    drawn = rec["/network/synapses"]["LineStrips2D:strips"]
    assert [len(s) for s in drawn] == [net.n_synapses for net in steps]
    assert steps[-1].n_synapses == result.network.n_synapses  # the last drawing is the minimum
    np.testing.assert_array_equal(df["accepted net synapses"], [s.n_synapses for s in steps])
    with pytest.raises(ValueError, match="networks for"):
        record_pruning(steps[:-1], result.history, tmp_path / "bad.rrd")


# --------------------------------------------------------------------------- atomic writes (issue 11)
def _dead_pid() -> int:
    import subprocess
    import sys

    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_two_gait_recordings_of_one_file_at_once_both_succeed(tmp_path):
    from concurrent.futures import ThreadPoolExecutor

    from thesislib.sim import SENSOR_NAMES

    path = tmp_path / "gait_ice.rrd"
    with ThreadPoolExecutor(2) as pool:
        futures = [pool.submit(record_gait, "ice", path, seed=s) for s in (1, 2)]
        values = [f.result() for f in futures]  # neither call raises
    rec = read_rrd(path)  # one whole, readable recording: that of either call
    name = SENSOR_NAMES[0]
    (entity,) = [k for k in rec if k.startswith("/sensors/") and k.endswith(f"/{name}")]
    got = _scalar(rec[entity])
    info = rec["/run/info"]["TextDocument:text"].iloc[0][0]
    k = 0 if "seed: 1," in info else 1
    np.testing.assert_array_equal(got, values[k][:, 0].astype(float))
    assert len(rec["/world/robot/trunk"]) == 1000
    assert [p.name for p in tmp_path.iterdir()] == ["gait_ice.rrd"]  # no temporary left


def test_recording_into_a_folder_is_refused_without_litter(tmp_path):
    sub = tmp_path / "sub"
    sub.mkdir()
    with pytest.raises(IsADirectoryError, match="sub: it is a folder; give a file name"):
        record_gait("ice", sub, seed=1)
    X, y = make_xor(0)
    with pytest.raises(IsADirectoryError, match="it is a folder"):
        record_training(FeedForwardNetwork([2, 2, 1]), X[:20], y[:20], sub, epochs=1)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sub"]  # no sub.tmp
    assert not list(sub.iterdir())


def test_failed_recording_leaves_no_litter_and_keeps_the_old_file(tmp_path):
    X, y = make_xor(0)
    path = tmp_path / "train.rrd"
    record_training(FeedForwardNetwork([2, 3, 1], seed=1), X[:40], y[:40], path, epochs=1)
    before = path.read_bytes()
    bad_y = np.full(40, 7)  # not a class of a 1-output network: fit raises mid-recording
    with pytest.raises(ValueError, match="labels outside the classes"):
        record_training(FeedForwardNetwork([2, 3, 1], seed=1), X[:40], bad_y, path, epochs=1)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["train.rrd"]


def test_a_killed_recordings_temporary_file_is_removed_by_the_next_write(tmp_path):
    litter = tmp_path / f".tmp-{_dead_pid()}-0123abcd-train.rrd"
    litter.write_bytes(b"\0" * 1000)  # what a killed `save` leaves
    X, y = make_xor(0)
    record_training(FeedForwardNetwork([2, 2, 1]), X[:20], y[:20], tmp_path / "t.rrd", epochs=1)
    assert [p.name for p in tmp_path.iterdir()] == ["t.rrd"]


@pytest.mark.parametrize("run", [-1, 1.0, 1.5, True, "0"])
def test_gait_recording_bad_run_index(tmp_path, run):
    with pytest.raises(ValueError, match="run must be an integer >= 0"):
        record_gait("ice", tmp_path / "x.rrd", run=run)
    assert not list(tmp_path.iterdir())
