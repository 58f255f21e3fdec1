"""The thesis's experiments (chapter 5), one line a module.

- :mod:`.verification` -- 5.1: kitt_nn against scikit-learn's MLPClassifier (Table 5.1)
- :mod:`.pruning_study` -- 5.2: XOR and MNIST pruning runs, tables, figures (Table 5.2)
- :mod:`.pruning_figures` -- Figs 3.12, 3.14: the minimal XOR nets, a traced MNIST digit
- :mod:`.timing` -- wall-time helpers shared with ``bench/``
- :mod:`.classifiers` -- 5.3's shared parts: observations, preprocessing, classifiers, metrics
- :mod:`.terrain_budget` -- every count of the terrain classification per scale
- :mod:`.terrain_classification` -- 5.3: a classifier over a dataset's observations, cached
- :mod:`.terrain_tables` -- Table 5.3, the classifier comparison, the grid search (4.7.3)
- :mod:`.terrain_studies` -- 5.3's studies: parameters, timesteps, noise, sensors, terrains
- :mod:`.terrain_pruning` -- pruning on the terrain data (4.7.2): data, protocol, cached runs
- :mod:`.terrain_pruning_analysis` -- surviving sensors, tables, comparison, speed, retraining
- :mod:`.terrain_pruning_figures` -- the terrain pruning figures (sensor x timestep, per class)
- :mod:`.sim_sensitivity` -- servo stiffness and signal noise against terrain separability
- :mod:`.comparison` -- every number of the thesis beside ours (thesis_vs_reproduction)
- :mod:`.literature` -- published terrain classification results for legged robots (2.4)

Beyond the thesis (notebooks 11-12):

- :mod:`.online_data` -- the realistic protocol's runs, channel sets, windows, splits, budgets
- :mod:`.online` -- the online classifier (phase-folded windows, kitt_nn), full and pruned
- :mod:`.online_eval` -- walks across terrain patches: time to detect, per-tick accuracy, timing
- :mod:`.online_studies` -- classifiers side by side, channels, window length, cached
- :mod:`.gait_choice` -- cost of transport per terrain and gait, switching on detection
"""

from .verification import MNIST_SETTINGS, XOR_SETTINGS, VerificationSettings, verification_run

__all__ = ["VerificationSettings", "XOR_SETTINGS", "MNIST_SETTINGS", "verification_run"]
