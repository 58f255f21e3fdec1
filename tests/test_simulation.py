"""thesislib.simulation: runs, determinism, the terrain mapping, failure detection, the sweep."""

import json
import os

import numpy as np
import pytest

from thesislib import simulation as sim
from thesislib.config import get_scale
from thesislib.terrains import TERRAIN_NAMES, TERRAIN_NOISE_LEVELS, terrain_features, terrain_noise


@pytest.fixture(scope="module")
def concrete():
    return sim.simulate("concrete", 4, seed=3)


def test_simulate_shapes_and_names(concrete):
    r = concrete
    assert r.values.shape == (4 - r.dropped, 100, 24) and r.values.dtype == np.float32
    assert r.sensor_names == sim.SENSOR_NAMES and len(set(r.sensor_names)) == 24
    assert np.isfinite(r.values).all()
    fc = r.values[:, :, 18:]
    assert fc.min() >= 0 and fc.max() <= 1
    # a tripod carries the weight: on average about half the feet are loaded, sum of loads ~ 1
    assert 0.8 < fc[:, 20:].sum(axis=2).mean() < 1.2
    for k, c in sim.EXTRA_NAMES.items():
        assert r.extras[k].shape == (len(r.values), 100, c)
    assert r.features.shape == (len(r.values), 5)
    np.testing.assert_array_equal(r.features, np.tile(terrain_features("concrete"), (4, 1)))


def test_same_seed_same_bytes_other_seed_differs(concrete):
    again = sim.simulate("concrete", 4, seed=3)
    assert again.values.tobytes() == concrete.values.tobytes()
    other = sim.simulate("concrete", 4, seed=4)
    assert not np.array_equal(other.values, concrete.values)


def test_one_and_two_threads_give_identical_bytes():
    a = sim.simulate("grass", 5, terrain_noise=0.1, seed=1, n_threads=1)
    b = sim.simulate("grass", 5, terrain_noise=0.1, seed=1, n_threads=2)
    assert a.values.tobytes() == b.values.tobytes()
    for k in a.extras:
        assert a.extras[k].tobytes() == b.extras[k].tobytes()


def test_run_features_are_terrain_noise_draws():
    r = sim.simulate("mud", 3, terrain_noise=0.05, seed=2)
    seeds = sim.run_seeds("mud", 0.05, 3, 2)
    for k, i in enumerate(r.run_index):
        want = terrain_noise("mud", 0.05, seed=np.random.default_rng(int(seeds[i])))
        np.testing.assert_array_equal(r.features[k], want)


def test_terrain_physics_mapping_is_monotonic():
    base = terrain_features("grass")

    def phys(i, v):
        f = base.copy()
        f[i] = v
        return {k: float(a[0]) for k, a in sim.terrain_physics(f).items()}

    assert phys(0, 9.0)["friction"] > phys(0, 1.0)["friction"]  # roughness
    assert phys(1, 80.0)["friction"] < phys(1, 0.0)["friction"] / 5  # slipperiness
    assert phys(2, 100.0)["timeconst"] < phys(2, 0.0)["timeconst"]  # hardness
    assert phys(2, 100.0)["timeconst"] >= 2 * sim.DT  # MuJoCo's floor, never silently raised
    hi, lo = phys(3, 2.0), phys(3, 0.0)  # elasticity: damping only, same stiffness
    assert hi["dampratio"] < lo["dampratio"]
    assert hi["timeconst"] * hi["dampratio"] == pytest.approx(lo["timeconst"] * lo["dampratio"])
    assert phys(4, 0.1)["amplitude"] > phys(4, 0.02)["amplitude"] > phys(4, 0.0)["amplitude"] == 0
    with pytest.raises(ValueError, match="finite"):
        sim.terrain_physics([np.nan, 0, 0, 0, 0])


def _summary(v):
    v = v[:, 10:]
    return np.concatenate([v.mean(axis=1), v.std(axis=1)], axis=1)


@pytest.mark.parametrize(
    "feature, value",
    [(0, 1.0), (1, 80.0), (2, 10.0), (3, 2.0)],
    ids=["roughness", "slipperiness", "hardness", "elasticity"],
)
def test_each_contact_feature_changes_the_signals(feature, value):
    """Changing one feature of concrete shifts per-run signal statistics (time mean / std of
    the 24 sensors) by more than 5 standard errors of the run-to-run spread."""
    n = 6
    seeds = sim.run_seeds("concrete", 0.0, n, 7)
    f0 = terrain_features("concrete")
    f1 = f0.copy()
    f1[feature] = value
    a = _summary(sim.simulate_seeds("concrete", seeds, features=np.tile(f0, (n, 1))).values)
    b = _summary(sim.simulate_seeds("concrete", seeds, features=np.tile(f1, (n, 1))).values)
    se = np.sqrt(a.var(0, ddof=1) / n + b.var(0, ddof=1) / n) + 1e-9
    assert (np.abs(a.mean(0) - b.mean(0)) / se).max() > 5


def test_height_feature_changes_the_signals():
    """A higher heightfield makes runs differ from each other (the per-timestep spread across
    runs, as in Fig 4.9) much more than on the flat floor."""
    n = 6
    seeds = sim.run_seeds("concrete", 0.0, n, 7)
    f0 = terrain_features("concrete")
    f1 = f0.copy()
    f1[4] = 0.1
    a = sim.simulate_seeds("concrete", seeds, features=np.tile(f0, (n, 1))).values[:, 10:]
    b = sim.simulate_seeds("concrete", seeds, features=np.tile(f1, (n, 1))).values[:, 10:]
    assert b.std(axis=0).mean() > 3 * a.std(axis=0).mean()


def test_options_random_phase_and_noise():
    plain = sim.simulate("wood", 3, seed=5)
    phase = sim.simulate("wood", 3, seed=5, options=sim.RunOptions(random_phase=True))
    assert not np.array_equal(plain.values, phase.values)
    noisy = sim.simulate("wood", 3, seed=5, options=sim.RunOptions(sensor_noise=0.05))
    assert noisy.values.shape == plain.values.shape
    assert 0.01 < np.abs(noisy.values[:, :, :18] - plain.values[:, :, :18]).mean() < 0.2
    ctrl = sim.simulate("wood", 3, seed=5, options=sim.RunOptions(control_noise=0.05))
    assert not np.array_equal(ctrl.values, plain.values)
    with pytest.raises(ValueError, match="control_noise"):
        sim.RunOptions(control_noise=-1)


def test_failure_detection_on_doctored_rollouts():
    """The detector flags NaN, MuJoCo's instability reset, a flip and sunk feet."""
    base = sim._base()
    opts = sim.RunOptions()
    seeds = sim.run_seeds("concrete", 0.0, 5, 0)
    draws = [sim._draw("concrete", 0.0, int(s), opts, base) for s in seeds]
    phys = sim.terrain_physics(np.stack([d["features"] for d in draws]))
    runner = sim._Runner(base, 5, 1)
    seen = {}
    orig = runner._postprocess

    def grab(draws_, phys_, state, sens):
        seen["state"], seen["sens"] = state.copy(), sens.copy()
        return orig(draws_, phys_, state, sens)

    runner._postprocess = grab
    _, _, reasons = runner.run(draws, phys, opts)
    assert (reasons == 0).all()
    state, sens = seen["state"], seen["sens"]
    state[0, 500, 3] = np.nan
    state[1, 600:, 0] -= 6.0  # time jumps back: mj_step reset the data after a warning
    sens[2, 300:, base.extra_cols["trunk_zaxis"][2]] = -0.9  # upside down
    sens[3, 100:, base.foot_cols[1, 2]] = -0.2  # a foot 20 cm below the floor
    sens[4, 995:, base.foot_cols[1, 2]] = -0.2  # only the last sample: still >= 95 valid
    _, _, reasons = orig(draws, phys, state, sens)
    assert reasons.tolist() == [1, 2, 3, 4, 0]
    assert [sim.DROP_REASONS[r - 1] for r in reasons[:4]] == list(sim.DROP_REASONS)


def test_bad_input():
    with pytest.raises(ValueError, match="unknown terrain 'lava'"):
        sim.simulate("lava", 2)
    with pytest.raises(ValueError, match="terrain_noise"):
        sim.simulate("ice", 2, terrain_noise=-0.1)
    with pytest.raises(ValueError, match="n_runs"):
        sim.simulate("ice", 0)
    with pytest.raises(ValueError, match="unknown sensor"):
        sim.simulate("ice", 1).sensor("XYZ")
    with pytest.raises(ValueError, match="n_threads"):
        sim.simulate("ice", 1, n_threads=0)


# ------------------------------------------------------------------ sweep storage


class _Interrupted(Exception):
    pass


@pytest.fixture
def tmp_data(tmp_path, monkeypatch):
    monkeypatch.setattr(sim, "DATA_DIR", tmp_path)
    return tmp_path


def test_sweep_chunks_resume_and_corruption(tmp_data, monkeypatch):
    sc = get_scale("quick", runs_per_terrain=2)
    kw = dict(terrains=("ice", "rock"), noise_levels=(0.0, 0.1), progress=False)
    calls = []
    calls_after_interrupt = []
    orig = sim._simulate_chunk

    def failing(*a, **k):
        calls.append(a[:2])
        if len(calls) == 3 and not calls_after_interrupt:
            raise _Interrupted  # interrupted in the middle of the sweep
        return orig(*a, **k)

    monkeypatch.setattr(sim, "_simulate_chunk", failing)
    with pytest.raises(_Interrupted):
        sim.generate_sweep(sc, **kw)
    folder = tmp_data / "sim" / "quick"
    done = sorted(p.name for p in folder.glob("*.json"))
    assert done == ["05_ice_noise0.00.json", "05_ice_noise0.10.json"]
    assert not list(folder.glob(".tmp-*"))
    stamp = (folder / "05_ice_noise0.00.npz").stat().st_mtime_ns
    calls.clear()
    calls_after_interrupt.append(True)
    sim.generate_sweep(sc, **kw)  # resumes: only the two rock chunks are made
    assert [c[0] for c in calls] == ["rock", "rock"]
    assert (folder / "05_ice_noise0.00.npz").stat().st_mtime_ns == stamp
    meta = json.loads((folder / "08_rock_noise0.10.json").read_text())
    assert meta["n_runs"] == 2 and len(meta["runs"]) == 2 and meta["model_hash"]
    assert set(meta["versions"]) >= {"mujoco", "numpy", "python"}
    # the stored chunk equals simulate() with the sweep's seed
    arrays, _ = sim._load_chunk(folder, "08_rock_noise0.10", extras=False)
    direct = sim.simulate("rock", 2, terrain_noise=0.1, seed=sim.SWEEP_SEED)
    assert arrays["values"].tobytes() == direct.values.tobytes()
    # corrupt chunk: a clear error naming the file, and nothing is overwritten
    npz = folder / "08_rock_noise0.10.npz"
    npz.write_bytes(npz.read_bytes()[:-10])
    with pytest.raises(sim.SimulationDataError, match="08_rock_noise0.10.npz"):
        sim._load_chunk(folder, "08_rock_noise0.10", extras=False)
    with pytest.raises(sim.SimulationDataError, match="08_rock_noise0.10"):
        sim.generate_sweep(sc, **kw)
    assert npz.stat().st_size > 0
    # foreign metadata
    (folder / "05_ice_noise0.10.json").write_text(json.dumps({"format": "something else"}))
    with pytest.raises(sim.SimulationDataError, match="not a thesislib simulation chunk"):
        sim.generate_sweep(sc, **kw)
    # another configuration (run count): refused unless overwrite
    (folder / "05_ice_noise0.10.json").unlink()
    with pytest.raises(sim.SimulationDataError, match="another configuration"):
        sim.generate_sweep(get_scale("quick", runs_per_terrain=3), **kw)
    sim.generate_sweep(sc, overwrite=True, **kw)
    sim._load_chunk(folder, "08_rock_noise0.10", extras=False)
    with pytest.raises(ValueError, match="unknown terrain-noise level"):
        sim.generate_sweep(sc, terrains=("ice",), noise_levels=(0.07,), progress=False)


def test_load_sweep_quick():
    """The stored quick sweep (generated if missing, as `make test` does on CI)."""
    sc = get_scale("quick")
    sw = sim.load_sweep(sc, extras=True)
    total = len(TERRAIN_NAMES) * len(TERRAIN_NOISE_LEVELS) * sc.runs_per_terrain
    assert len(sw) + sw.dropped == total
    assert sw.values.shape == (len(sw), 100, 24)
    assert set(np.unique(sw.terrain)) == set(range(14))
    assert set(np.unique(sw.terrain_noise)) == set(TERRAIN_NOISE_LEVELS)
    assert sw.features.shape == (len(sw), 5) and sw.run_seed.dtype == np.uint64
    assert sw.extras["imu_accel"].shape == (len(sw), 100, 3)
    # dropped runs are reported and rare at noise 0
    table = [c for c in sw.drop_table if c["noise"] == 0.0]
    assert sum(c["dropped"] for c in table) <= 0.1 * len(table) * sc.runs_per_terrain
    g = sw.select(terrain="gravel", noise=0.03)
    assert (g.terrain == TERRAIN_NAMES.index("gravel")).all() and len(g) <= sc.runs_per_terrain
    assert g.sensor("ATRf").shape == (len(g), 100)
    with pytest.raises(ValueError, match="unknown terrain-noise level"):
        sw.select(noise=0.07)
    with pytest.raises(ValueError, match="unknown terrain"):
        sw.select(terrain="lava")
    assert os.path.isfile(sim.sweep_dir(sc) / "manifest.json")
