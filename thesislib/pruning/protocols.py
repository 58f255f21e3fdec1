"""The parameters of the pruning experiments of section 5.2: percentile levels and protocols.

:data:`XOR_PROTOCOL` (section 5.2.1) and :data:`MNIST_PROTOCOL` (section 5.2.2) hold every
parameter of one experiment, with the deviations from the thesis noted where they are set;
:meth:`PruningProtocol.prune_kwargs` feeds :func:`thesislib.pruning.prune`.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..nn import FeedForwardNetwork

__all__ = [
    "DEFAULT_LEVELS",
    "XOR_LEVELS",
    "MNIST_LEVELS",
    "PruningProtocol",
    "XOR_PROTOCOL",
    "MNIST_PROTOCOL",
]

DEFAULT_LEVELS: tuple[float, ...] = (75, 50, 20, 5, 1)
"""Percentile levels by default (section 3.4.2)."""

XOR_LEVELS: tuple[float, ...] = (50, 20, 5, 0)
"""Percentile levels of the XOR run (section 5.2.1)."""

MNIST_LEVELS: tuple[float, ...] = (50, 35, 20, 10, 5, 0)
"""Percentile levels of the MNIST run (section 5.2.2; also the original code's default)."""


@dataclass(frozen=True)
class PruningProtocol:
    """The parameters of one pruning experiment of section 5.2, in one place.

    Attributes
    ----------
    name : str
    structure : tuple of int
        The oversized, fully connected start.
    required_accuracy : float
    levels : tuple of float
    learning_rate : float
        What we use with this project's network (summed mini-batch gradient, Eq 3.8).
    thesis_learning_rate : float
        What the thesis states; differs from ``learning_rate`` where noted.
    batch_size, train_epochs, retrain_epochs, patience, stability, retrain_until,
    improve_patience, final_epochs
        As in :func:`prune`.
    init : {"scaled", "normal"}
        Initial weights of :meth:`network`: N(0, 1/n_in) (the network's default) or N(0, 1)
        (the thesis's code).

    The defaults are the thesis code's loop (``kitt_prune`` and ``try_to_train``): retrain every
    pruned candidate up to 100 epochs, giving up once the validation error has stopped falling
    for 10 epochs (``stability="error_window"``), and keep the best weights.
    """

    name: str
    structure: tuple[int, ...]
    required_accuracy: float
    levels: tuple[float, ...]
    learning_rate: float
    thesis_learning_rate: float
    retrain_learning_rate: float | None = None
    batch_size: int = 1
    train_epochs: int = 100
    retrain_epochs: int = 100
    patience: int | None = 10
    stability: str = "error_window"
    retrain_until: str = "best"
    improve_patience: int | None = None
    final_epochs: int = 0
    init: str = "scaled"

    def network(self, seed: int = 0) -> FeedForwardNetwork:
        """A fresh fully connected :class:`~thesislib.nn.FeedForwardNetwork`."""
        return FeedForwardNetwork(list(self.structure), seed=seed, init=self.init)

    @property
    def dense_synapses(self) -> int:
        """Synapses of the fully connected start (MNIST [784, 15, 10]: 11910)."""
        return sum(a * b for a, b in zip(self.structure[:-1], self.structure[1:], strict=True))

    def prune_kwargs(self, **overrides) -> dict:
        """Keyword arguments of :func:`prune` (``required_accuracy``, ``levels``, ...)."""
        kw = {
            "required_accuracy": self.required_accuracy,
            "levels": self.levels,
            "learning_rate": self.learning_rate,
            "retrain_learning_rate": self.retrain_learning_rate,
            "batch_size": self.batch_size,
            "train_epochs": self.train_epochs,
            "retrain_epochs": self.retrain_epochs,
            "patience": self.patience,
            "stability": self.stability,
            "retrain_until": self.retrain_until,
            "improve_patience": self.improve_patience,
            "final_epochs": self.final_epochs,
        }
        kw.update(overrides)
        return kw


XOR_PROTOCOL = PruningProtocol(
    name="xor",
    structure=(2, 100, 1),
    required_accuracy=0.9,
    levels=XOR_LEVELS,
    # Section 5.2.1 states learning rate 0.5 but no batch size. This project's network sums the
    # mini-batch gradient (Eq 3.8), so a batch of b takes a b times larger step: with batches of
    # 10, 6 of 10 [2, 100, 1] nets trained at lr 0.5 stay at validation accuracy 0.5-0.76. With
    # single-sample updates lr 0.5 trains every seed, and pruning reached [2, 2, 1] with 6
    # synapses on 10 of 10 seeds (test accuracy 0.974-0.996).
    learning_rate=0.5,
    thesis_learning_rate=0.5,
    batch_size=1,
    train_epochs=100,
)
"""Section 5.2.1: XOR, [2, 100, 1], required 0.9, levels [50, 20, 5, 0]."""

MNIST_PROTOCOL = PruningProtocol(
    name="mnist",
    structure=(784, 15, 10),
    required_accuracy=0.89,
    levels=MNIST_LEVELS,
    learning_rate=0.1,
    thesis_learning_rate=0.1,
    batch_size=10,
    train_epochs=10,
    # The thesis's code drew N(0, 1) weights. With 784 inputs that saturates the hidden sigmoids,
    # and the weight change then mostly measures which of those large random weights training
    # happened to move: the loop stalled at 295-313 synapses (N(0, 1), seed 0) against 219 with
    # N(0, 1/784) at the same accuracy. The weight-change criterion itself is unchanged.
    init="scaled",
    # Retraining as in the thesis code: up to 100 epochs, the error window of 10 epochs
    # (stability="error_window"), stopping as soon as the requirement holds (the code's
    # try_to_train returns at the first epoch that reaches it). Training accepted candidates on
    # while they improve ("best") kept more synapses on MNIST: seeds 0-3 ended at 237, 263, 298
    # and 270 synapses with improve_patience 1 (accuracy rule) against 224, 231, 252 and 218
    # with "required"; with the error window, seeds 9, 0, 2, 8 at 248, 218, 289, 262 against
    # 280, 210, 254, 246 (issue 12).
    retrain_until="required",
)
"""Section 5.2.2: MNIST, [784, 15, 10], required 0.89, levels [50, 35, 20, 10, 5, 0]."""
