"""The long stages give the same bytes on one core (in this process) and on two (workers).

Each stage that goes through :func:`thesislib.executor.get_executor` by default is run twice on
a small problem: with ``THESIS_CORES=1`` (:class:`InProcessExecutor`) and ``THESIS_CORES=2``
(:class:`LocalExecutor`, worker processes), each into its own data folder, and the results are
compared exactly. (The sweep on a Dask cluster: tests/test_executor.py.)
"""

from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from thesislib.config import get_scale


def _twice(monkeypatch, tmp_path, compute):
    out = []
    for cores in ("1", "2"):
        monkeypatch.setenv("THESIS_CORES", cores)
        monkeypatch.setenv("THESIS_DATA_DIR", str(tmp_path / f"cores{cores}"))
        out.append(compute())
    return out


def _same_frames(a: pd.DataFrame, b: pd.DataFrame, skip=()):
    assert list(a.columns) == list(b.columns)
    for col in a.columns:
        if col in skip:
            continue
        x, y = a[col].to_numpy(), b[col].to_numpy()
        if x.dtype.kind == "f":
            assert x.tobytes() == y.tobytes(), col
        else:
            assert list(x) == list(y), col


@pytest.mark.slow
def test_verification_runs(monkeypatch, tmp_path):
    from thesislib.experiments.verification.runs import XOR_SETTINGS, verification_run

    sc = get_scale("quick", observations=3)
    (c1, f1), (c2, f2) = _twice(
        monkeypatch, tmp_path, lambda: verification_run(XOR_SETTINGS, sc, 3, cache=False)
    )
    _same_frames(c1, c2, skip=("seconds",))  # epoch times are measured, not computed
    _same_frames(f1, f2)


@pytest.mark.slow
def test_realistic_runs_and_the_online_comparison(monkeypatch, tmp_path):
    from thesislib.experiments.online.data import online_budget, realistic_runs
    from thesislib.experiments.online.studies import compare_classifiers

    budget = replace(online_budget("quick"), epochs=3, mlp_epochs=3, forest_trees=5)

    def compute():
        runs = realistic_runs(10, seed=5, terrains=("ice", "rock", "mud"))
        table = compare_classifiers(
            runs, budget, [{"kind": "phase"}, {"kind": "raw", "window": 10}],
            classifiers=("kitt", "random_forest"), observations=2, cache={"test": 1},
        )  # fmt: skip
        return runs, table

    (r1, t1), (r2, t2) = _twice(monkeypatch, tmp_path, compute)
    for name in ("values", "phase", "y", "run_seed"):
        assert getattr(r1, name).tobytes() == getattr(r2, name).tobytes(), name
    for k in r1.extras:
        assert r1.extras[k].tobytes() == r2.extras[k].tobytes(), k
    assert len(t1) == 2 * 2 * 2
    _same_frames(t1, t2)


@pytest.mark.slow
def test_gait_walk_batch(monkeypatch, tmp_path):
    from thesislib.experiments.gait.walks import walk_batch

    def compute():
        b = walk_batch(["tripod", "wave", "tripod"], "rock", [1, 2, 3], 2.0)
        return b.metrics

    a, b = _twice(monkeypatch, tmp_path, compute)
    assert len(a) == 3
    _same_frames(a, b)


@pytest.mark.slow
def test_mnist_pruning_seeds(monkeypatch, tmp_path):
    from thesislib.experiments.pruning.study import mnist_protocol_runs
    from thesislib.pruning import MNIST_PROTOCOL

    sc = get_scale("quick", mnist_train=300, mnist_val=100, mnist_test=100)
    proto = replace(MNIST_PROTOCOL, structure=(784, 4, 10), required_accuracy=0.2,
                    train_epochs=3, retrain_epochs=3)  # fmt: skip
    a, b = _twice(monkeypatch, tmp_path, lambda: mnist_protocol_runs(sc, n=2, protocol=proto))
    for x, y in zip(a, b, strict=True):
        assert x.n_synapses == y.n_synapses and x.structure == y.structure
        for wx, wy in zip(x.network.weights, y.network.weights, strict=True):
            assert np.asarray(wx).tobytes() == np.asarray(wy).tobytes()
        _same_frames(x.history, y.history, skip=("seconds",))
