"""Feature vectors (section 4.5, Eq 4.6-4.11) and the datasets of Table 4.5 (section 4.6).

:mod:`~thesislib.features.vectors` turns the simulated runs' sensor matrices into normalised,
noised feature vectors; :mod:`~thesislib.features.datasets` defines the datasets (Table 4.5)
and cuts them from runs; :mod:`~thesislib.features.dataset_store` builds, caches and loads
them from the stored sweep (``python -m thesislib.features`` builds all 15). Both are re-exported here. Importing
this package does not import MuJoCo: the sweep is read from :mod:`thesislib.sim` only when a
dataset is built.
"""

from .dataset_store import build_dataset, build_datasets, load_dataset, main, save_dataset
from .datasets import (
    TABLE_4_5,
    Dataset,
    DatasetConfig,
    DatasetError,
    dataset_table,
    get_config,
    make_dataset,
    split_indices,
)
from .vectors import (
    WARMUP_STEPS,
    FeatureVectors,
    add_signal_noise,
    feature_names,
    feature_vectors,
    normalise,
)

__all__ = [
    "WARMUP_STEPS",
    "FeatureVectors",
    "normalise",
    "add_signal_noise",
    "feature_vectors",
    "feature_names",
    "DatasetConfig",
    "Dataset",
    "TABLE_4_5",
    "DatasetError",
    "get_config",
    "split_indices",
    "make_dataset",
    "build_dataset",
    "build_datasets",
    "load_dataset",
    "save_dataset",
    "dataset_table",
    "main",
]
