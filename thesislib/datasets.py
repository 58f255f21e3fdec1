"""The datasets of Table 4.5 (thesis section 4.6): feature vectors, targets, 80/10/10 splits.

A dataset is made from the stored simulation sweep (:mod:`thesislib.simulation`) by a
:class:`DatasetConfig`: which terrain-noise level's runs, how many per terrain, which sensors
and timesteps, what signal noise. The 15 configurations of Table 4.5 are data
(:data:`TABLE_4_5`); any other configuration is built the same way with :func:`build_dataset`.

Targets are terrain indices in Table 4.4's order (``y_*``) and the one-hot vectors of Fig 4.19
(:meth:`Dataset.onehot`). Splits are stratified per terrain, disjoint and seeded.

Datasets are cached as ``data/datasets/<scale>/<name>-<confighash>.npz`` (arrays, no pickle)
with a ``.json`` twin (config, shapes, sha256 of the content). Loading checks that the json
parses, that its config equals the requested one and that the arrays hash to the stored value;
building an existing dataset is a cache hit. ``python -m thesislib.datasets`` (``make data``)
builds all 15 at the current scale.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from . import config as _config
from ._io import atomic_write, atomic_write_text
from .features import feature_vectors, select_sensors
from .terrains import TERRAIN_NAMES, TERRAIN_NOISE_LEVELS, check_terrain

__all__ = [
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
    "dataset_table",
]

FORMAT_VERSION = 1


class DatasetError(ValueError):
    """A dataset file is missing, corrupt, foreign, or does not match its config."""


@dataclass(frozen=True)
class DatasetConfig:
    """One row of Table 4.5 (or any other dataset).

    Attributes
    ----------
    name : str
        ``ds_01`` ... ``ds_15`` for the thesis's datasets.
    terrain_noise : float
        Terrain-noise level ``std_p`` of the runs used (Eq 4.3), one of
        :data:`~thesislib.terrains.TERRAIN_NOISE_LEVELS`.
    signal_noise : float
        Signal-noise standard deviation (Eq 4.8-4.11).
    timesteps : int
        Steps per feature vector (after the warm-up skip).
    sensors : str or tuple of str
        Sensor selection (:func:`thesislib.features.select_sensors`).
    terrains : str or tuple of str
        ``"all"`` or terrain names.
    samples : int
        Samples per terrain at full scale (quick scale uses at most its runs per terrain).
    data_split_ratio : tuple of float
        Train/validation/test fractions (section 4.6: 0.8/0.1/0.1).
    seed : int
        Seed of the split and the signal noise.
    skip : int
        Warm-up steps skipped before the window.
    """

    name: str
    terrain_noise: float = 0.0
    signal_noise: float = 0.0
    timesteps: int = 40
    sensors: str | tuple[str, ...] = "all"
    terrains: str | tuple[str, ...] = "all"
    samples: int = 500
    data_split_ratio: tuple[float, float, float] = (0.8, 0.1, 0.1)
    seed: int = 0
    skip: int = 10

    def __post_init__(self):
        if self.terrain_noise not in TERRAIN_NOISE_LEVELS:
            raise ValueError(
                f"terrain_noise {self.terrain_noise!r} is not a simulated level "
                f"{TERRAIN_NOISE_LEVELS}"
            )
        if not np.isfinite(self.signal_noise) or self.signal_noise < 0:
            raise ValueError(f"signal_noise must be >= 0, got {self.signal_noise!r}")
        if int(self.timesteps) != self.timesteps or self.timesteps < 1:
            raise ValueError(f"timesteps must be a positive integer, got {self.timesteps!r}")
        if int(self.samples) != self.samples or self.samples < 3:
            raise ValueError(f"samples per terrain must be an integer >= 3, got {self.samples!r}")
        select_sensors(self.sensors)  # raises on unknown names
        names = self.terrain_names
        if not names:
            raise ValueError("empty terrain selection")
        if len(set(names)) != len(names):
            raise ValueError(f"duplicate terrains in {names}")
        r = self.data_split_ratio
        if len(r) != 3 or min(r) < 0 or not np.isclose(sum(r), 1.0) or r[0] == 0:
            raise ValueError(f"data_split_ratio must be 3 fractions summing to 1, got {r!r}")

    @property
    def terrain_names(self) -> tuple[str, ...]:
        if self.terrains == "all":
            return TERRAIN_NAMES
        items = (self.terrains,) if isinstance(self.terrains, str) else tuple(self.terrains)
        return tuple(check_terrain(t) for t in items)

    def to_json(self) -> dict:
        d = asdict(self)
        d["sensors"] = self.sensors if isinstance(self.sensors, str) else list(self.sensors)
        d["terrains"] = self.terrains if isinstance(self.terrains, str) else list(self.terrains)
        d["data_split_ratio"] = list(self.data_split_ratio)
        return d

    def key(self, scale: str, source: str = "") -> str:
        """Short hash of the config, the scale and the data source (names the cached file).

        ``source`` identifies the sweep the runs come from (the simulation's model hash), so a
        changed robot, terrain mapping or MuJoCo version never reuses a stale dataset.
        """
        blob = json.dumps(
            {"config": self.to_json(), "scale": scale, "source": source}, sort_keys=True
        )
        return hashlib.sha256(blob.encode()).hexdigest()[:12]


def _row(name, tn, sn, ts, sensors):
    return DatasetConfig(name, terrain_noise=tn, signal_noise=sn, timesteps=ts, sensors=sensors)


#: Table 4.5: the 15 generated datasets (all use every terrain and 500 samples per terrain).
TABLE_4_5: dict[str, DatasetConfig] = {
    c.name: c
    for c in [
        _row("ds_01", 0.0, 0.0, 40, "all"),
        _row("ds_02", 0.0, 0.0, 40, "angle"),
        _row("ds_03", 0.0, 0.0, 40, "foot"),
        _row("ds_04", 0.0, 0.0, 1, "all"),
        _row("ds_05", 0.0, 0.0, 10, "all"),
        _row("ds_06", 0.0, 0.0, 80, "all"),
        _row("ds_07", 0.0, 0.01, 40, "all"),
        _row("ds_08", 0.0, 0.03, 40, "all"),
        _row("ds_09", 0.0, 0.05, 40, "all"),
        _row("ds_10", 0.0, 0.1, 40, "all"),
        _row("ds_11", 0.01, 0.0, 40, "all"),
        _row("ds_12", 0.03, 0.0, 40, "all"),
        _row("ds_13", 0.05, 0.0, 40, "all"),
        _row("ds_14", 0.1, 0.0, 40, "all"),
        _row("ds_15", 0.2, 0.0, 40, "all"),
    ]
}


def get_config(name: str) -> DatasetConfig:
    """The Table 4.5 config called ``name`` (``"ds_01"`` ... ``"ds_15"``)."""
    if name not in TABLE_4_5:
        raise ValueError(f"unknown dataset {name!r}; Table 4.5 has {', '.join(TABLE_4_5)}")
    return TABLE_4_5[name]


@dataclass(frozen=True)
class Dataset:
    """Train/validation/test samples and targets of one dataset.

    Attributes
    ----------
    X_train, X_val, X_test : ndarray, shape (n_*, n_features)
        Normalised feature vectors in [0, 1].
    y_train, y_val, y_test : ndarray of int, shape (n_*,)
        Terrain indices into :attr:`terrain_names` (Table 4.4 order).
    config : DatasetConfig
    terrain_names : tuple of str
    feature_names : tuple of str
        ``"ATRf[0]"``, ... in feature-vector order.
    scale : str
    samples_per_terrain : int
        Samples per terrain actually used (at most ``config.samples``).
    n_clipped : int
        Values clipped by the normalisation (Eq 4.7).
    sha256 : str
        Hash of the arrays' contents.
    """

    X_train: np.ndarray
    y_train: np.ndarray
    X_val: np.ndarray
    y_val: np.ndarray
    X_test: np.ndarray
    y_test: np.ndarray
    config: DatasetConfig
    terrain_names: tuple[str, ...]
    feature_names: tuple[str, ...]
    scale: str
    samples_per_terrain: int
    n_clipped: int
    sha256: str = field(default="")

    def onehot(self, y: np.ndarray) -> np.ndarray:
        """Target vectors of Fig 4.19: shape (n, n_terrains), a single 1 per row."""
        return np.eye(len(self.terrain_names))[np.asarray(y, dtype=int)]

    @property
    def n_features(self) -> int:
        return self.X_train.shape[1]

    def sizes(self) -> dict[str, int]:
        return {"train": len(self.y_train), "val": len(self.y_val), "test": len(self.y_test)}


_ARRAYS = ("X_train", "y_train", "X_val", "y_val", "X_test", "y_test")


def _content_hash(arrays: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for k in _ARRAYS:
        a = np.ascontiguousarray(arrays[k])
        h.update(k.encode())
        h.update(str(a.dtype).encode())
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def split_indices(
    y: np.ndarray, ratio: Sequence[float] = (0.8, 0.1, 0.1), seed: int = 0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stratified, disjoint, seeded train/validation/test indices.

    Per class, the samples are permuted and cut at ``round(ratio[0] * n)`` and
    ``round((ratio[0] + ratio[1]) * n)``; each set is then shuffled.

    Returns
    -------
    train, val, test : ndarray of int
    """
    y = np.asarray(y)
    rng = np.random.default_rng(seed)
    parts: list[list[np.ndarray]] = [[], [], []]
    for c in np.unique(y):
        members = np.flatnonzero(y == c)
        members = members[rng.permutation(len(members))]
        n = len(members)
        a = int(round(ratio[0] * n))
        b = int(round((ratio[0] + ratio[1]) * n))
        for part, sl in zip(parts, (slice(0, a), slice(a, b), slice(b, n)), strict=True):
            part.append(members[sl])
    out = []
    for part in parts:
        idx = np.concatenate(part) if part else np.array([], dtype=int)
        out.append(idx[rng.permutation(len(idx))])
    return tuple(out)


def make_dataset(
    values: np.ndarray,
    terrain: np.ndarray,
    config: DatasetConfig,
    scale: str = "custom",
    ranges: np.ndarray | None = None,
) -> Dataset:
    """Build a dataset from sensor matrices already in memory (no caching).

    Parameters
    ----------
    values : ndarray, shape (n_runs, n_steps, 24)
        Raw sensor values of runs at ``config.terrain_noise``.
    terrain : ndarray of int, shape (n_runs,)
        Terrain index (Table 4.4 order) of each run.
    config : DatasetConfig
    scale : str
        Recorded in the dataset.
    ranges : ndarray, shape (24, 2), optional
        Normalisation ranges (default: the simulation's).

    The first ``config.samples`` runs of each selected terrain are used; a terrain with no
    runs is an error.
    """
    terrain = np.asarray(terrain, dtype=int)
    if len(terrain) != len(values):
        raise ValueError(f"{len(values)} runs but {len(terrain)} terrain labels")
    names = config.terrain_names
    picked, labels, per_terrain = [], [], []
    for k, name in enumerate(names):
        runs = np.flatnonzero(terrain == TERRAIN_NAMES.index(name))[: config.samples]
        if len(runs) < 3:
            raise ValueError(f"terrain {name!r} has {len(runs)} runs, at least 3 needed")
        picked.append(runs)
        labels.append(np.full(len(runs), k))
        per_terrain.append(len(runs))
    idx = np.concatenate(picked)
    y = np.concatenate(labels)
    fv = feature_vectors(
        np.asarray(values)[idx],
        timesteps=config.timesteps,
        sensors=config.sensors,
        skip=config.skip,
        ranges=ranges,
        signal_noise=config.signal_noise,
        seed=np.random.default_rng([config.seed, 1]),
    )
    tr, va, te = split_indices(y, config.data_split_ratio, seed=config.seed)
    arrays = {
        "X_train": fv.X[tr],
        "y_train": y[tr],
        "X_val": fv.X[va],
        "y_val": y[va],
        "X_test": fv.X[te],
        "y_test": y[te],
    }
    return Dataset(
        **arrays,
        config=config,
        terrain_names=names,
        feature_names=tuple(fv.feature_names),
        scale=scale,
        samples_per_terrain=min(per_terrain),
        n_clipped=fv.n_clipped,
        sha256=_content_hash(arrays),
    )


def _paths(
    config: DatasetConfig, scale: str, root: Path | None, source: str = ""
) -> tuple[Path, Path]:
    folder = (root or _config.DATA_DIR / "datasets") / scale
    stem = f"{config.name}-{config.key(scale, source)}"
    return folder / f"{stem}.npz", folder / f"{stem}.json"


def _save(ds: Dataset, npz: Path, meta: Path) -> None:
    # arrays first: a json only ever describes a complete npz
    atomic_write(npz, lambda fh: np.savez(fh, **{k: getattr(ds, k) for k in _ARRAYS}))
    info = {
        "format": "thesislib.dataset",
        "version": FORMAT_VERSION,
        "config": ds.config.to_json(),
        "scale": ds.scale,
        "terrain_names": list(ds.terrain_names),
        "feature_names": list(ds.feature_names),
        "samples_per_terrain": ds.samples_per_terrain,
        "n_clipped": ds.n_clipped,
        "sizes": ds.sizes(),
        "sha256": ds.sha256,
    }
    atomic_write_text(meta, json.dumps(info, indent=1))


def load_dataset(path: str | Path, config: DatasetConfig | None = None) -> Dataset:
    """Load a cached dataset (``.npz`` or its ``.json``), checking format, config and hash.

    Raises
    ------
    DatasetError
        If a file is missing, not a thesislib dataset, its config differs from ``config``,
        or its arrays do not hash to the stored value (corrupt or tampered).
    """
    path = Path(path)
    npz, meta = path.with_suffix(".npz"), path.with_suffix(".json")
    for p in (npz, meta):
        if not p.is_file():
            raise DatasetError(f"dataset file missing: {p}")
    try:
        info = json.loads(meta.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise DatasetError(f"{meta}: not valid JSON ({exc})") from None
    if not isinstance(info, dict) or info.get("format") != "thesislib.dataset":
        raise DatasetError(f"{meta}: not a thesislib dataset file")
    if info.get("version") != FORMAT_VERSION:
        raise DatasetError(f"{meta}: format version {info.get('version')} != {FORMAT_VERSION}")
    cfg_json = info["config"]
    stored = DatasetConfig(
        **{
            **cfg_json,
            "sensors": cfg_json["sensors"]
            if isinstance(cfg_json["sensors"], str)
            else tuple(cfg_json["sensors"]),
            "terrains": cfg_json["terrains"]
            if isinstance(cfg_json["terrains"], str)
            else tuple(cfg_json["terrains"]),
            "data_split_ratio": tuple(cfg_json["data_split_ratio"]),
        }
    )
    if config is not None and stored != config:
        raise DatasetError(f"{meta}: stored config {stored} differs from requested {config}")
    try:
        with np.load(npz, allow_pickle=False) as z:
            arrays = {k: z[k] for k in _ARRAYS}
    except Exception as exc:  # zipfile/format errors: the file is not a readable npz
        raise DatasetError(f"{npz}: cannot read arrays ({type(exc).__name__}: {exc})") from None
    digest = _content_hash(arrays)
    if digest != info.get("sha256"):
        raise DatasetError(f"{npz}: content hash {digest[:12]} != stored {info.get('sha256')}")
    return Dataset(
        **arrays,
        config=stored,
        terrain_names=tuple(info["terrain_names"]),
        feature_names=tuple(info["feature_names"]),
        scale=info["scale"],
        samples_per_terrain=int(info["samples_per_terrain"]),
        n_clipped=int(info["n_clipped"]),
        sha256=digest,
    )


def build_dataset(
    name: str | DatasetConfig,
    scale: str | None = None,
    cache: bool = True,
    root: str | Path | None = None,
    sweep=None,
) -> Dataset:
    """Build (or load from the cache) a dataset of Table 4.5 or any :class:`DatasetConfig`.

    Parameters
    ----------
    name : str or DatasetConfig
        ``"ds_01"`` ... ``"ds_15"``, or a config.
    scale : str, optional
        ``"quick"`` or ``"full"``; default ``$SCALE`` (see :func:`thesislib.config.get_scale`).
        The stored sweep of that scale is used (generated first if missing).
    cache : bool
        Read/write ``data/datasets/<scale>/``.
    root : path, optional
        Cache folder instead of ``data/datasets``.
    sweep : thesislib.simulation.Sweep, optional
        The stored sweep of ``scale``, already loaded (:func:`build_datasets` loads it once for
        many datasets); default: loaded here, only on a cache miss.
    """
    from .simulation import load_sweep, model_hash

    cfg = get_config(name) if isinstance(name, str) else name

    sc = _config.get_scale(scale)
    npz, meta = _paths(cfg, sc.name, Path(root) if root else None, source=model_hash())
    if cache and npz.is_file() and meta.is_file():
        return load_dataset(npz, cfg)
    sweep = load_sweep(sc.name) if sweep is None else sweep
    sel = np.flatnonzero(np.isclose(sweep.terrain_noise, cfg.terrain_noise))
    ds = make_dataset(sweep.values[sel], sweep.terrain[sel], cfg, scale=sc.name)
    if cache:
        _save(ds, npz, meta)
    return ds


def build_datasets(
    names: Sequence[str | DatasetConfig] | None = None,
    scale: str | None = None,
    progress: bool = True,
    sweep=None,
) -> list[Dataset]:
    """:func:`build_dataset` for many datasets (default: all of Table 4.5), reading the stored
    sweep at most once, at the first dataset not in the cache (or using ``sweep``, if given)."""
    from tqdm.auto import tqdm

    from .simulation import load_sweep, model_hash

    sc = _config.get_scale(scale)
    source = model_hash()
    built = []
    for name in tqdm(list(names or TABLE_4_5), desc="datasets", disable=not progress):
        cfg = get_config(name) if isinstance(name, str) else name
        npz, meta = _paths(cfg, sc.name, None, source=source)
        if sweep is None and not (npz.is_file() and meta.is_file()):
            sweep = load_sweep(sc.name)
        built.append(build_dataset(cfg, scale=sc.name, sweep=sweep))
    return built


def dataset_table(datasets: Sequence[Dataset]):
    """A DataFrame like Table 4.5, with the sizes and hashes of built datasets."""
    import pandas as pd

    rows = []
    for ds in datasets:
        c = ds.config
        rows.append(
            {
                "name": c.name,
                "ter. noise": c.terrain_noise,
                "sig. noise": c.signal_noise,
                "timesteps": c.timesteps,
                "sensors": c.sensors if isinstance(c.sensors, str) else ",".join(c.sensors),
                "terrains": c.terrains if isinstance(c.terrains, str) else len(c.terrain_names),
                "samples": ds.samples_per_terrain,
                "features": ds.n_features,
                **ds.sizes(),
                "clipped": ds.n_clipped,
                "sha256": ds.sha256[:12],
            }
        )
    return pd.DataFrame(rows).set_index("name")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Build the 15 datasets of Table 4.5.")
    parser.add_argument("names", nargs="*", default=list(TABLE_4_5))
    parser.add_argument("--scale", default=None, help="quick or full (default: $SCALE)")
    args = parser.parse_args(argv)
    built = build_datasets(args.names, scale=args.scale)
    print(dataset_table(built).to_string())
    return 0


if __name__ == "__main__":
    sys.exit(main())
