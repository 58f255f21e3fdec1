"""kitt_nn with its default initialisation learns reliably: on real data it was never tuned on,
every seed reaches scikit-learn's MLPClassifier (sgd, no momentum) minus 0.04.

Same structure, transfer function, batch size, epochs and the same step size: kitt_nn sums the
batch gradient (Eq 3.8) where scikit-learn averages it, so kitt's learning rate is scikit-learn's
divided by the batch size. Features are standardised on the training split. Iris is left out:
its 45-sample test split resolves accuracy in steps of 0.022, so 0.04 is two samples.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from sklearn import datasets
from sklearn.exceptions import ConvergenceWarning
from sklearn.model_selection import train_test_split
from sklearn.neural_network import MLPClassifier
from sklearn.preprocessing import StandardScaler

from thesislib.nn import FeedForwardNetwork

EPOCHS, BATCH = 100, 10
#: dataset -> (loader, scikit-learn's learning rate)
DATASETS = {
    "digits": (datasets.load_digits, 0.1),
    "breast_cancer": (datasets.load_breast_cancer, 0.5),
    "wine": (datasets.load_wine, 0.5),
}


def _split(name, seed):
    X, y = DATASETS[name][0](return_X_y=True)
    Xtr, Xte, ytr, yte = train_test_split(X, y, test_size=0.3, stratify=y, random_state=seed)
    sc = StandardScaler().fit(Xtr)
    return sc.transform(Xtr), ytr, sc.transform(Xte), yte


CASES = [
    (name, hidden)
    for name in DATASETS
    for hidden in ([(10,)] if name == "digits" else [(10,), (20, 20)])  # digits: the slowest
]


@pytest.mark.slow
@pytest.mark.parametrize("transfer", ["sigmoid", "tanh"])
@pytest.mark.parametrize(("name", "hidden"), CASES, ids=[f"{n}-{len(h)}hidden" for n, h in CASES])
def test_every_seed_reaches_sklearn(name, hidden, transfer):
    lr = DATASETS[name][1]
    gaps = []
    for seed in range(3):
        Xtr, ytr, Xte, yte = _split(name, seed)
        k = len(np.unique(ytr))
        mlp = MLPClassifier(
            hidden_layer_sizes=hidden,
            activation="logistic" if transfer == "sigmoid" else "tanh",
            solver="sgd",
            momentum=0.0,
            nesterovs_momentum=False,
            alpha=0.0,
            learning_rate_init=lr,
            batch_size=BATCH,
            max_iter=EPOCHS,
            n_iter_no_change=EPOCHS + 1,
            random_state=seed,
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            ref = mlp.fit(Xtr, ytr).score(Xte, yte)
        net = FeedForwardNetwork([Xtr.shape[1], *hidden, k], transfer=transfer, seed=seed)
        net.fit(Xtr, ytr, epochs=EPOCHS, learning_rate=lr / BATCH, batch_size=BATCH, seed=seed)
        gaps.append(round(ref - net.accuracy(Xte, yte), 3))
    assert max(gaps) <= 0.04, f"{name} {hidden} {transfer}: sklearn - kitt per seed {gaps}"


def test_thesis_initialisation_stays_available():
    net = FeedForwardNetwork([784, 15, 10], seed=0, init="normal")
    assert net.init == "normal" and 0.9 < net.weights[0].std() < 1.1
    default = FeedForwardNetwork([784, 15, 10], seed=0)
    assert default.init == "scaled" and abs(default.weights[0].std() - 1 / 28) < 0.005
