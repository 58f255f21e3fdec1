import json

import numpy as np
import pytest

from thesislib import datasets as D
from thesislib.terrains import TERRAIN_NAMES

RANGES = np.array([[-1.0, 1.0]] * 18 + [[0.0, 1.0]] * 6)


def fake_sweep(runs_per_terrain=20, seed=0):
    """Sensor matrices whose level encodes the terrain, so splits can be checked."""
    rng = np.random.default_rng(seed)
    terrain = np.repeat(np.arange(14), runs_per_terrain)
    values = rng.uniform(0, 0.1, size=(len(terrain), 100, 24)) + terrain[:, None, None] * 0.05
    return values, terrain


def test_table_4_5_is_data():
    assert list(D.TABLE_4_5) == [f"ds_{i:02d}" for i in range(1, 16)]
    assert D.get_config("ds_03").sensors == "foot"
    assert D.get_config("ds_06").timesteps == 80
    assert D.get_config("ds_10").signal_noise == 0.1
    assert D.get_config("ds_15").terrain_noise == 0.2
    assert all(c.samples == 500 and c.terrains == "all" for c in D.TABLE_4_5.values())
    with pytest.raises(ValueError, match="unknown dataset 'ds_99'"):
        D.get_config("ds_99")


def test_split_stratified_disjoint_seeded():
    y = np.repeat(np.arange(14), 50)
    tr, va, te = D.split_indices(y, (0.8, 0.1, 0.1), seed=3)
    assert len(set(tr) | set(va) | set(te)) == len(y)
    assert not (set(tr) & set(va) or set(tr) & set(te) or set(va) & set(te))
    for part, n in ((tr, 40), (va, 5), (te, 5)):
        np.testing.assert_array_equal(np.bincount(y[part], minlength=14), n)
    again = D.split_indices(y, (0.8, 0.1, 0.1), seed=3)
    assert all(np.array_equal(a, b) for a, b in zip((tr, va, te), again, strict=True))
    other = D.split_indices(y, (0.8, 0.1, 0.1), seed=4)
    assert not np.array_equal(tr, other[0])


def test_make_dataset_targets_and_sizes():
    values, terrain = fake_sweep()
    cfg = D.DatasetConfig("t", timesteps=40, samples=10)
    ds = D.make_dataset(values, terrain, cfg, ranges=RANGES)
    assert ds.sizes() == {"train": 112, "val": 14, "test": 14}
    assert ds.X_train.shape == (112, 960)
    assert ds.samples_per_terrain == 10
    onehot = ds.onehot(ds.y_test)
    assert onehot.shape == (14, 14) and np.all(onehot.sum(axis=1) == 1)
    assert TERRAIN_NAMES[np.argmax(ds.onehot([1])[0])] == "concrete"  # Fig 4.19
    # the level encodes the terrain: mean feature of ATRf grows with the label
    means = [ds.X_train[ds.y_train == k, :40].mean() for k in range(14)]
    assert np.all(np.diff(means) > 0)


def test_terrain_subset_and_missing_terrain():
    values, terrain = fake_sweep()
    cfg = D.DatasetConfig("t", terrains=("ice", "foam"), samples=10)
    ds = D.make_dataset(values, terrain, cfg, ranges=RANGES)
    assert ds.terrain_names == ("ice", "foam")
    # label 0 is ice (index 5 in Table 4.4): its level is above foam's (index 2)
    assert ds.X_train[ds.y_train == 0].mean() > ds.X_train[ds.y_train == 1].mean()
    keep = terrain != TERRAIN_NAMES.index("ice")
    with pytest.raises(ValueError, match="terrain 'ice' has 0 runs"):
        D.make_dataset(values[keep], terrain[keep], cfg, ranges=RANGES)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"terrain_noise": 0.07}, "not a simulated level"),
        ({"sensors": "knee"}, "unknown sensor"),
        ({"terrains": ()}, "empty terrain"),
        ({"terrains": ("lava",)}, "unknown terrain"),
        ({"data_split_ratio": (0.5, 0.1, 0.1)}, "data_split_ratio"),
        ({"timesteps": 0}, "timesteps"),
    ],
)
def test_bad_config(kwargs, match):
    with pytest.raises(ValueError, match=match):
        D.DatasetConfig("bad", **kwargs)


def test_save_load_round_trip_and_tamper(tmp_path):
    values, terrain = fake_sweep()
    cfg = D.DatasetConfig("t", samples=10, signal_noise=0.05, seed=2)
    ds = D.make_dataset(values, terrain, cfg, scale="quick", ranges=RANGES)
    npz, meta = D._paths(cfg, "quick", tmp_path)
    D._save(ds, npz, meta)
    back = D.load_dataset(npz, cfg)
    for k in D._ARRAYS:
        np.testing.assert_array_equal(getattr(back, k), getattr(ds, k))
    assert back.sha256 == ds.sha256 and back.config == cfg
    with pytest.raises(D.DatasetError, match="differs from requested"):
        D.load_dataset(npz, D.DatasetConfig("t", samples=10))
    # tamper with one value: same shapes, different content
    with np.load(npz) as z:
        arrays = {k: z[k].copy() for k in z.files}
    arrays["X_test"][0, 0] += 0.5
    np.savez(npz, **arrays)
    with pytest.raises(D.DatasetError, match="content hash"):
        D.load_dataset(npz)
    npz.write_bytes(b"not a zip")
    with pytest.raises(D.DatasetError, match="cannot read"):
        D.load_dataset(npz)
    meta.write_text(json.dumps({"format": "something else"}))
    with pytest.raises(D.DatasetError, match="not a thesislib dataset"):
        D.load_dataset(npz)


def test_deterministic_bytes():
    values, terrain = fake_sweep()
    cfg = D.DatasetConfig("t", samples=10, signal_noise=0.03, seed=5)
    a = D.make_dataset(values, terrain, cfg, ranges=RANGES)
    b = D.make_dataset(values, terrain, cfg, ranges=RANGES)
    assert a.sha256 == b.sha256
    c = D.make_dataset(
        values, terrain, D.DatasetConfig("t", samples=10, signal_noise=0.03, seed=6), ranges=RANGES
    )
    assert c.sha256 != a.sha256
