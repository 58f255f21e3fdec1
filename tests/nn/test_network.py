"""Tests of kitt_nn (thesislib.nn): gradients, training, pruning support, persistence,
scikit-learn compatibility, input validation."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from sklearn.model_selection import GridSearchCV
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import MinMaxScaler
from sklearn.utils.estimator_checks import parametrize_with_checks

from thesislib.nn import (
    EXPECTED_FAILED_CHECKS,
    TRANSFERS,
    FeedForwardNetwork,
    KittClassifier,
)
from thesislib.xor_mnist import make_xor, train_val_test_split


def _toy(n=40, n_in=4, n_classes=3, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.random((n, n_in))
    y = rng.integers(0, n_classes, n)
    return X, y


def _sum_cost(net, X, T):
    out = net.forward(X)
    return 0.5 * np.sum((out - T) ** 2)


# ------------------------------------------------------------------ gradients
@pytest.mark.parametrize("transfer", sorted(TRANSFERS))
@pytest.mark.parametrize("masked", [False, True])
def test_gradients_match_finite_differences(transfer, masked):
    X, y = _toy(n=12, n_in=4, n_classes=3)
    T = np.eye(3)[y]
    net = FeedForwardNetwork([4, 5, 6, 3], transfer=transfer, seed=3, init="scaled")
    if masked:
        rng = np.random.default_rng(1)
        for layer, w in enumerate(net.weights):
            net.remove_synapses(layer, rng.random(w.shape) < 0.4)
    dW, db = net.gradients(X, y)

    def numeric(param, live):
        """Central differences of the summed cost for every live entry of ``param``."""
        eps = 1e-6
        num = np.zeros_like(param)
        for idx in np.ndindex(num.shape):
            if not live[idx]:
                continue
            p0 = param[idx]
            param[idx] = p0 + eps
            cp = _sum_cost(net, X, T)
            param[idx] = p0 - eps
            cm = _sum_cost(net, X, T)
            param[idx] = p0
            num[idx] = (cp - cm) / (2 * eps)
        return num

    for layer in range(net.n_layers):
        num = numeric(net.weights[layer], net.masks[layer])
        np.testing.assert_allclose(dW[layer], num, rtol=1e-5, atol=1e-8)
        assert np.all(dW[layer][~net.masks[layer]] == 0)
        numb = numeric(net.biases[layer], np.ones(net.biases[layer].shape, dtype=bool))
        np.testing.assert_allclose(db[layer], numb, rtol=1e-5, atol=1e-8)


@pytest.mark.parametrize("transfer", sorted(TRANSFERS))
def test_one_full_batch_step_is_a_gradient_step(transfer):
    """The fast buffered training loop performs exactly W <- W - lr * dJ/dW (Eq 3.8-3.12)."""
    X, y = _toy(n=20)
    net = FeedForwardNetwork([4, 6, 3], transfer=transfer, seed=0, init="scaled")
    net.remove_synapses(0, np.random.default_rng(0).random((4, 6)) < 0.3)
    dW, db = net.gradients(X, y)
    before_w = [w.copy() for w in net.weights]
    before_b = [b.copy() for b in net.biases]
    net.fit(X, y, epochs=1, learning_rate=0.1, batch_size=len(X))
    for layer in range(net.n_layers):
        np.testing.assert_allclose(
            net.weights[layer], before_w[layer] - 0.1 * dW[layer], atol=1e-12
        )
        np.testing.assert_allclose(net.biases[layer], before_b[layer] - 0.1 * db[layer], atol=1e-12)


def test_transfer_functions_and_derivatives():
    z = np.linspace(-6, 6, 101)
    for tr in TRANSFERS.values():
        num = (tr.f(z + 1e-6) - tr.f(z - 1e-6)) / 2e-6
        np.testing.assert_allclose(tr.df(z), num, rtol=1e-6, atol=1e-9)
        a = tr.f(z)
        out = np.empty_like(a)
        tr.grad_from_a(a, out)
        np.testing.assert_allclose(out, tr.df(z), atol=1e-12)
        assert a.min() >= tr.low and a.max() <= tr.high
    np.testing.assert_allclose(TRANSFERS["sigmoid"].f(np.array([0.0])), [0.5])


# ------------------------------------------------------------------ training
def test_xor_learned_to_accuracy_one():
    X, y = make_xor(seed=0, min_distance=0.05)
    Xtr, ytr, Xva, yva, Xte, yte = train_val_test_split(X, y, seed=0)
    net = FeedForwardNetwork([2, 10, 1], seed=1)
    net.fit(Xtr, ytr, epochs=100, learning_rate=0.5, X_val=Xva, y_val=yva)
    assert net.accuracy(Xtr, ytr) == 1.0
    assert net.accuracy(Xte, yte) == 1.0
    h = net.history_frame()
    assert list(h["epoch"]) == list(range(1, 101))
    assert (
        h["train_accuracy"].iloc[0] < 1.0 and h["train_error"].iloc[-1] < h["train_error"].iloc[0]
    )


def test_fit_is_deterministic_and_continues():
    X, y = _toy(n=60)
    a = FeedForwardNetwork([4, 5, 3], seed=2).fit(X, y, epochs=3)
    b = FeedForwardNetwork([4, 5, 3], seed=2).fit(X, y, epochs=3)
    for wa, wb in zip(a.weights, b.weights, strict=True):
        assert wa.tobytes() == wb.tobytes()
    c = FeedForwardNetwork([4, 5, 3], seed=2).fit(X, y, epochs=1).fit(X, y, epochs=2)
    assert [h["epoch"] for h in c.history] == [1, 2, 3]
    for wa, wc in zip(a.weights, c.weights, strict=True):
        assert wa.tobytes() == wc.tobytes()
    d = FeedForwardNetwork([4, 5, 3], seed=2).fit(X, y, epochs=3, seed=99)
    assert not np.array_equal(a.weights[0], d.weights[0])
    for w, w0 in zip(a.weights, a.initial_weights, strict=True):
        assert not np.array_equal(w, w0)
    e = FeedForwardNetwork([4, 5, 3], seed=2)
    for w, w0 in zip(a.initial_weights, e.weights, strict=True):
        assert w.tobytes() == w0.tobytes()


def test_one_hot_targets_equal_class_indices():
    X, y = _toy(n=30)
    a = FeedForwardNetwork([4, 5, 3], seed=0).fit(X, y, epochs=2)
    b = FeedForwardNetwork([4, 5, 3], seed=0).fit(X, np.eye(3)[y], epochs=2)
    for wa, wb in zip(a.weights, b.weights, strict=True):
        assert wa.tobytes() == wb.tobytes()
    assert a.accuracy(X, y) == a.accuracy(X, np.eye(3)[y])


def test_stopping_rules():
    X, y = make_xor(seed=0, n_per_class=100, min_distance=0.1)
    # T1: stops at the first epoch with error below the threshold
    net = FeedForwardNetwork([2, 10, 1], seed=1).fit(
        X, y, epochs=200, learning_rate=0.5, stop_error=0.05
    )
    errs = [h["train_error"] for h in net.history]
    assert errs[-1] < 0.05 and all(e >= 0.05 for e in errs[:-1]) and len(errs) < 200
    # stability threshold: stops after `patience` epochs without improvement, best weights back
    Xtr, ytr, Xva, yva, _, _ = train_val_test_split(X, y, seed=0)
    net = FeedForwardNetwork([2, 10, 1], seed=1)
    start = net.accuracy(Xva, yva)
    net.fit(Xtr, ytr, epochs=300, learning_rate=0.5, X_val=Xva, y_val=yva, patience=5)
    val = [h["val_accuracy"] for h in net.history]
    best = max([start, *val])
    assert len(val) < 300
    assert max(val[-5:]) <= max([start, *val[:-5]])  # no improvement in the last 5 epochs
    assert net.accuracy(Xva, yva) == best


def test_patience_restores_start_when_training_only_hurts():
    X, y = make_xor(seed=0, n_per_class=100, min_distance=0.1)
    Xtr, ytr, Xva, yva, _, _ = train_val_test_split(X, y, seed=0)
    net = FeedForwardNetwork([2, 10, 1], seed=1).fit(Xtr, ytr, epochs=100, learning_rate=0.5)
    good = net.copy()
    # a huge learning rate destroys the solution; patience must hand back the starting weights
    net.fit(Xtr, ytr, epochs=50, learning_rate=500.0, X_val=Xva, y_val=yva, patience=3)
    for w, wg in zip(net.weights, good.weights, strict=True):
        assert w.tobytes() == wg.tobytes()


@pytest.mark.parametrize("patience", [1, 3, 6])
def test_error_window_stability_is_the_thesis_codes_rule(patience):
    """``stability="error_window"`` stops at the first epoch whose validation error is no lower
    than any of the ``patience - 1`` before it (kitt_nn's ``BackPropagation.try_to_train``),
    never earlier than ``patience`` epochs: checked against a plain loop over the recorded
    errors."""
    from thesislib.nn.checks import labels_from_targets, targets
    from thesislib.nn.training import TrainingRules, run_epochs

    X, y = make_xor(seed=0, n_per_class=100, min_distance=0.1)
    Xtr, ytr, Xva, yva, _, _ = train_val_test_split(X, y, seed=0)
    stops = []
    for lr in (0.3, 3.0, 30.0):  # smooth descent, noisy, diverging-ish
        net = FeedForwardNetwork([2, 10, 1], seed=2)
        T, Tv = targets(ytr, len(ytr), 1), targets(yva, len(yva), 1)
        rng = np.random.default_rng(0)
        rules = TrainingRules(max_epochs=80, patience=patience, stability="error_window")
        run, _ = run_epochs(
            net, Xtr, T, labels_from_targets(T), rules, learning_rate=lr, batch_size=10,
            next_order=lambda r=rng: r.permutation(len(ytr)), val=(Xva, Tv, labels_from_targets(Tv)),
        )  # fmt: skip
        errs = [h["val_error"] for h in net.history]
        assert run == len(errs)
        expected = 80
        for i in range(patience - 1, len(errs)):
            prev = errs[i - patience + 1 : i]
            if not prev or errs[i] >= max(prev):
                expected = i + 1
                break
        assert run == expected
        stops.append(run)
    assert min(stops) >= patience
    if patience > 1:
        assert max(stops) > patience  # the rule does not always fire at once
    with pytest.raises(ValueError, match="stability"):
        TrainingRules(max_epochs=1, stability="loss")


# ------------------------------------------------------------------ synapse removal
def _pruned_net(seed=0):
    X, y = _toy(n=80, n_in=6, n_classes=3, seed=seed)
    net = FeedForwardNetwork([6, 8, 5, 3], seed=seed, init="scaled").fit(X, y, epochs=2)
    rng = np.random.default_rng(seed)
    for layer, w in enumerate(net.weights):
        net.remove_synapses(layer, rng.random(w.shape) < 0.5)
    # force dead neurons of every kind
    m0 = np.zeros_like(net.masks[0])
    m0[2, :] = True  # input 2 has no outgoing synapses
    m0[:, 1] = True  # hidden (1, 1) has no incoming synapses: constant, folded into biases
    net.remove_synapses(0, m0)
    m1 = np.zeros_like(net.masks[1])
    m1[4, :] = True  # hidden (1, 4) has no outgoing synapses
    net.remove_synapses(1, m1)
    return net, X, y


def test_removed_synapses_stay_exactly_zero_after_training():
    net, X, y = _pruned_net()
    removed = [~m for m in net.masks]
    n_live = net.n_synapses
    net.fit(X, y, epochs=5, learning_rate=0.5)
    for w, r in zip(net.weights, removed, strict=True):
        assert np.all(w[r] == 0.0)
        assert np.any(w[~r] != 0.0)
    assert net.n_synapses == n_live == sum(int((~r).sum()) for r in removed)


def test_remove_synapses_validation_and_counts():
    net = FeedForwardNetwork([3, 4, 2])
    assert net.n_synapses == 3 * 4 + 4 * 2
    mask = np.zeros((3, 4), dtype=bool)
    mask[0, 0] = mask[1, 2] = True
    net.remove_synapses(0, mask).remove_synapses(0, mask)
    assert net.n_synapses == 18 and net.n_synapses_per_layer() == [10, 8]
    assert net.weights[0][0, 0] == 0 and not net.masks[0][0, 0]
    with pytest.raises(ValueError, match="shape"):
        net.remove_synapses(0, np.zeros((4, 3), dtype=bool))
    with pytest.raises(ValueError, match="boolean"):
        net.remove_synapses(0, np.zeros((3, 4)))
    with pytest.raises(ValueError, match="layer"):
        net.remove_synapses(2, np.zeros((3, 4), dtype=bool))


def test_dead_neurons_and_live_structure():
    net = FeedForwardNetwork([3, 4, 2])
    m0 = np.zeros((3, 4), dtype=bool)
    m0[1, :] = True  # input 1 dead
    m0[:, 3] = True  # hidden 3: no incoming
    net.remove_synapses(0, m0)
    m1 = np.zeros((4, 2), dtype=bool)
    m1[2, :] = True  # hidden 2: no outgoing
    net.remove_synapses(1, m1)
    assert net.live_structure() == [2, 2, 2]
    dead = net.dead_neurons()
    assert dead[0].tolist() == [1] and dead[1].tolist() == [2, 3] and dead[2].tolist() == []
    # propagation: when hidden 0 and 1 lose their outgoing synapses, every input dies
    m1 = np.zeros((4, 2), dtype=bool)
    m1[:2, :] = True
    net.remove_synapses(1, m1)
    assert net.live_structure() == [0, 0, 0]


def test_compact_gives_identical_predictions():
    net, X, y = _pruned_net()
    small = net.compact()
    assert small.structure == net.live_structure()[:-1] + [3]
    assert small.structure[0] < 6 and small.structure[1] < 8
    assert 2 not in small.input_indices
    alive = [np.ones(n, dtype=bool) for n in net.structure]
    for layer, dead in enumerate(net.dead_neurons()[:-1]):
        alive[layer][dead] = False
    expected = sum(int(m[np.ix_(alive[i], alive[i + 1])].sum()) for i, m in enumerate(net.masks))
    assert small.n_synapses == expected < net.n_synapses
    np.testing.assert_allclose(small.forward(X), net.forward(X), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(small.predict(X), net.predict(X))
    np.testing.assert_array_equal(small.predict(X[:, small.input_indices]), net.predict(X))
    # compact networks keep training with their masks
    small.fit(X, y, epochs=2)
    for w, m in zip(small.weights, small.masks, strict=True):
        assert np.all(w[~m] == 0)
    # compacting again is a no-op on the structure, and input indices compose
    again = small.compact()
    assert again.structure == small.structure
    np.testing.assert_array_equal(again.input_indices, small.input_indices)
    assert [w.shape for w in small.initial_weights] == [w.shape for w in small.weights]


def test_compact_synapse_count_drops_only_dead_ones():
    net, X, _ = _pruned_net(seed=4)
    small = net.compact()
    assert small.n_synapses <= net.n_synapses
    assert small.live_structure()[:-1] == small.structure[:-1]


def test_copy_is_independent():
    net, X, y = _pruned_net()
    twin = net.copy()
    net.fit(X, y, epochs=1)
    net.remove_synapses(0, np.ones_like(net.masks[0]))
    net.history.append({"epoch": -1})
    assert twin.n_synapses > net.n_synapses
    assert len(twin.history) == len(net.history) - 2
    assert not np.array_equal(twin.weights[1], net.weights[1])
    twin.initial_weights[0][0, 0] = 123.0
    assert net.initial_weights[0][0, 0] != 123.0


def test_save_load_round_trip(tmp_path):
    net, X, y = _pruned_net()
    net.fit(X, y, epochs=2, X_val=X, y_val=y)
    small = net.compact()
    for n in (net, small):
        path = n.save(tmp_path / "net")
        assert path.suffix == ".npz"
        back = FeedForwardNetwork.load(path)
        assert back.structure == n.structure and back.transfer == n.transfer
        for name in ("weights", "biases", "masks", "initial_weights", "initial_biases"):
            for a, b in zip(getattr(n, name), getattr(back, name), strict=True):
                assert a.dtype == b.dtype and a.tobytes() == b.tobytes()
        np.testing.assert_array_equal(back.input_indices, n.input_indices)
        pd.testing.assert_frame_equal(back.history_frame(), n.history_frame(), check_exact=True)
        assert back.forward(X).tobytes() == n.forward(X).tobytes()
    assert not list(tmp_path.glob("*.tmp*"))


def test_load_rejects_foreign_or_corrupt_files(tmp_path):
    np.savez(tmp_path / "other.npz", a=np.arange(3))
    with pytest.raises(ValueError, match="not a kitt_nn"):
        FeedForwardNetwork.load(tmp_path / "other.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip file")
    with pytest.raises(ValueError, match="not a readable"):
        FeedForwardNetwork.load(tmp_path / "junk.npz")


def test_summary_and_repr():
    net, _, _ = _pruned_net()
    s = net.summary()
    assert "[6, 8, 5, 3]" in s and str(net.live_structure()) in s and str(net.n_synapses) in s
    assert "FeedForwardNetwork" in repr(net)


# ------------------------------------------------------------------ bad input
def test_clear_errors_for_bad_input():
    net = FeedForwardNetwork([4, 5, 3])
    X, y = _toy(n=10)
    with pytest.raises(ValueError, match="3 features"):
        net.predict(X[:, :3])
    with pytest.raises(ValueError, match="2-D"):
        net.predict(X[0])
    bad = X.copy()
    bad[0, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        net.fit(bad, y)
    bad[0, 0] = np.inf
    with pytest.raises(ValueError, match="NaN or infinite"):
        net.predict(bad)
    with pytest.raises(ValueError, match="outside the classes"):
        net.fit(X, np.full(10, 3))
    with pytest.raises(ValueError, match="outside the classes"):
        net.fit(X, np.full(10, -1))
    with pytest.raises(ValueError, match="integer"):
        net.fit(X, np.full(10, 0.5))
    with pytest.raises(ValueError, match="rows"):
        net.fit(X, y[:5])
    with pytest.raises(ValueError, match="columns"):
        net.fit(X, np.eye(4)[y])
    with pytest.raises(ValueError, match="outside the classes"):
        FeedForwardNetwork([4, 2, 1]).fit(X, np.full(10, 2))
    with pytest.raises(ValueError, match="unknown transfer"):
        FeedForwardNetwork([4, 3], transfer="relu")
    with pytest.raises(ValueError, match="structure"):
        FeedForwardNetwork([4])
    with pytest.raises(ValueError, match="positive"):
        FeedForwardNetwork([4, 0, 2])
    with pytest.raises(ValueError, match="learning_rate"):
        net.fit(X, y, learning_rate=-1)
    with pytest.raises(ValueError, match="X_val"):
        net.fit(X, y, X_val=X)


# ------------------------------------------------------------------ scikit-learn
@parametrize_with_checks(
    [KittClassifier(epochs=5, random_state=0)],
    expected_failed_checks=lambda est: EXPECTED_FAILED_CHECKS,
)
def test_sklearn_compatible(estimator, check):
    check(estimator)


def test_classifier_in_pipeline_and_grid_search():
    X, y = make_xor(seed=1, n_per_class=100, min_distance=0.1)
    labels = np.array(["even", "odd"])[y]
    pipe = make_pipeline(MinMaxScaler(), KittClassifier(hidden_layer_sizes=(10,), random_state=0))
    grid = GridSearchCV(pipe, {"kittclassifier__learning_rate": [0.05, 0.5]}, cv=2)
    grid.fit(X, labels)
    assert grid.best_params_["kittclassifier__learning_rate"] in (0.05, 0.5)
    assert set(grid.predict(X)) <= {"even", "odd"}
    clf = KittClassifier(hidden_layer_sizes=(10,), learning_rate=0.5, epochs=100, random_state=1)
    clf.fit(X, labels)
    assert clf.score(X, labels) > 0.97
    proba = clf.predict_proba(X)
    assert proba.shape == (200, 2)
    np.testing.assert_allclose(proba.sum(axis=1), 1)
    np.testing.assert_array_equal(clf.classes_[proba.argmax(axis=1)], clf.predict(X))
    assert clf.network_.structure == [2, 10, 1]


def test_classifier_multiclass_matches_network():
    X, y = _toy(n=60, n_classes=4)
    clf = KittClassifier(hidden_layer_sizes=(7, 5), transfer="tanh", epochs=3, random_state=0)
    clf.fit(X, y + 10)
    assert clf.network_.structure == [4, 7, 5, 4]
    np.testing.assert_array_equal(clf.predict(X), clf.network_.predict(X) + 10)
    with pytest.raises(ValueError, match="2 classes"):
        KittClassifier().fit(X, np.zeros(60))


def test_a_learning_rate_far_too_large_warns_of_saturation():
    from thesislib.nn.training import SaturationWarning

    rng = np.random.default_rng(0)
    X, y = rng.random((200, 4)), rng.integers(0, 2, 200)
    net = FeedForwardNetwork([4, 8, 2], seed=0)
    with pytest.warns(SaturationWarning, match="saturated|diverged"):
        net.fit(X, y, epochs=3, learning_rate=1e6, batch_size=10)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", SaturationWarning)
        FeedForwardNetwork([4, 8, 2], seed=0).fit(X, y, epochs=3, learning_rate=0.1)
