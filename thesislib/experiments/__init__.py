"""The thesis's experiments, one module each (chapter 5).

- :mod:`~thesislib.experiments.verification` section 5.1: kitt_nn against scikit-learn's
  ``MLPClassifier`` (Figs 5.1-5.2, Table 5.1);
- :mod:`~thesislib.experiments.pruning_study` section 5.2: the pruning study's runs, tables and
  figures (Figs 5.3-5.7, Table 5.2);
- :mod:`~thesislib.experiments.timing` wall-time helpers shared with ``bench/``.
"""

from .verification import MNIST_SETTINGS, XOR_SETTINGS, VerificationSettings, verification_run

__all__ = ["VerificationSettings", "XOR_SETTINGS", "MNIST_SETTINGS", "verification_run"]
