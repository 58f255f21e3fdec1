"""thesislib.features.datasets: Table 4.5, splits, targets, the cache."""

import json

import numpy as np
import pytest

import thesislib.features as F
from thesislib.features import datasets as D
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
    npz = F.save_dataset(ds, tmp_path / "t.npz")
    meta = npz.with_suffix(".json")
    back = F.load_dataset(npz, cfg)
    for k in D._ARRAYS:
        np.testing.assert_array_equal(getattr(back, k), getattr(ds, k))
    assert back.sha256 == ds.sha256 and back.config == cfg
    with pytest.raises(D.DatasetError, match="differs from requested"):
        F.load_dataset(npz, D.DatasetConfig("t", samples=10))
    # relabel the classes in the json: refused, not silently accepted
    doc = json.loads(meta.read_text())
    doc["meta"]["terrain_names"][:2] = doc["meta"]["terrain_names"][1::-1]
    meta.write_text(json.dumps(doc))
    with pytest.raises(D.DatasetError, match="edited"):
        F.load_dataset(npz)
    # an extra or a missing key
    F.save_dataset(ds, npz)
    for edit in ("extra", "missing"):
        doc = json.loads(meta.read_text())
        if edit == "extra":
            doc["meta"]["surprise"] = 1
        else:
            del doc["meta"]["n_clipped"]
        meta.write_text(json.dumps(doc))
        with pytest.raises(D.DatasetError, match="edited"):
            F.load_dataset(npz)
        F.save_dataset(ds, npz)
    # tamper with one value: same shapes, different content
    with np.load(npz) as z:
        arrays = {k: z[k].copy() for k in z.files}
    arrays["X_test"][0, 0] += 0.5
    np.savez(npz, **arrays)
    with pytest.raises(D.DatasetError, match="corrupt"):
        F.load_dataset(npz)
    npz.write_bytes(b"not a zip")
    with pytest.raises(D.DatasetError, match="corrupt"):
        F.load_dataset(npz)
    meta.write_text(json.dumps({"format": "something else"}))
    with pytest.raises(D.DatasetError, match="not a thesislib stored result"):
        F.load_dataset(npz)
    meta.unlink()
    with pytest.raises(D.DatasetError, match="missing"):
        F.load_dataset(npz)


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


class _FakeSweep:
    def __init__(self, runs_per_terrain, seed=0):
        self.values, self.terrain = fake_sweep(runs_per_terrain, seed)
        self.terrain_noise = np.zeros(len(self.terrain))


def test_cache_key_follows_run_count_and_sweep_content(tmp_path, monkeypatch):
    """A cached dataset is rebuilt when the scale's run count or the sweep's content changes."""
    import thesislib.sim as sim
    from thesislib.config import get_scale

    monkeypatch.setenv("THESIS_DATA_DIR", str(tmp_path))
    state = {"runs": 10, "seed": 0, "loads": 0}

    def fake_load(scale, **kw):
        state["loads"] += 1
        return _FakeSweep(state["runs"], state["seed"])

    monkeypatch.setattr(sim, "load_sweep", fake_load)
    monkeypatch.setattr(
        sim, "sweep_fingerprint", lambda sc, **kw: f"{state['runs']}-{state['seed']}"
    )
    cfg = D.DatasetConfig("t", samples=500)
    a = F.build_dataset(cfg, scale=get_scale("quick", runs_per_terrain=10))
    b = F.build_dataset(cfg, scale=get_scale("quick", runs_per_terrain=10))
    assert state["loads"] == 1 and a.sha256 == b.sha256  # a cache hit
    state["runs"] = 12
    c = F.build_dataset(cfg, scale=get_scale("quick", runs_per_terrain=12))
    assert state["loads"] == 2 and c.samples_per_terrain == 12
    state["seed"] = 1  # same count, other sweep content
    d = F.build_dataset(cfg, scale=get_scale("quick", runs_per_terrain=12))
    assert state["loads"] == 3 and d.sha256 != c.sha256
