"""thesislib.sim.sweep: chunked storage, resuming, corruption, loading the quick sweep."""

import json
import os

import numpy as np
import pytest

from thesislib import sim
from thesislib.config import get_scale
from thesislib.sim import sweep as sweep_mod
from thesislib.terrains import TERRAIN_NAMES, TERRAIN_NOISE_LEVELS


class _Interrupted(Exception):
    pass


@pytest.fixture
def tmp_data(tmp_path, monkeypatch):
    monkeypatch.setenv("THESIS_DATA_DIR", str(tmp_path))
    return tmp_path


def test_sweep_chunks_resume_and_corruption(tmp_data, monkeypatch):
    sc = get_scale("quick", runs_per_terrain=2)
    kw = dict(terrains=("ice", "rock"), noise_levels=(0.0, 0.1), progress=False)
    calls = []
    calls_after_interrupt = []
    orig = sweep_mod._simulate_chunk

    def failing(*a, **k):
        calls.append(a[:2])
        if len(calls) == 3 and not calls_after_interrupt:
            raise _Interrupted  # interrupted in the middle of the sweep
        return orig(*a, **k)

    monkeypatch.setattr(sweep_mod, "_simulate_chunk", failing)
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
    arrays, _ = sweep_mod._load_chunk(folder, "08_rock_noise0.10", extras=False)
    direct = sim.simulate("rock", 2, terrain_noise=0.1, seed=sim.SWEEP_SEED)
    assert arrays["values"].tobytes() == direct.values.tobytes()
    # corrupt chunk: a clear error naming the file, and nothing is overwritten
    npz = folder / "08_rock_noise0.10.npz"
    npz.write_bytes(npz.read_bytes()[:-10])
    with pytest.raises(sim.SimulationDataError, match="08_rock_noise0.10.npz"):
        sweep_mod._load_chunk(folder, "08_rock_noise0.10", extras=False)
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
    sweep_mod._load_chunk(folder, "08_rock_noise0.10", extras=False)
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


def _tiny_sweep(tmp_data):
    sc = get_scale("quick", runs_per_terrain=2)
    sim.generate_sweep(sc, terrains=("ice",), noise_levels=(0.0,), progress=False)
    return tmp_data / "sim" / "quick", "05_ice_noise0.00"


@pytest.mark.parametrize(
    "edit, match",
    [
        (lambda m: m["runs"][0].update(seed=m["runs"][1]["seed"]), "per-run entry 0"),
        (lambda m: m.update(dropped=m["dropped"] + 1), "n_kept/dropped"),
        (lambda m: m["drop_reasons"].update(flipped=1), "drop_reasons"),
        (lambda m: m["runs"][1]["features"].__setitem__(0, 9.0), "per-run entry 1"),
        (lambda m: m.pop("runs"), "metadata incomplete"),
    ],
)
def test_edited_chunk_metadata_is_refused(tmp_data, edit, match):
    folder, name = _tiny_sweep(tmp_data)
    js = folder / f"{name}.json"
    meta = json.loads(js.read_text())
    edit(meta)
    js.write_text(json.dumps(meta))
    with pytest.raises(sim.SimulationDataError, match=match):
        sweep_mod._load_chunk(folder, name, extras=False)


def test_chunk_with_foreign_seeds_is_refused(tmp_data):
    folder, name = _tiny_sweep(tmp_data)
    npz = folder / f"{name}.npz"
    with np.load(npz) as z:
        arrays = {k: z[k].copy() for k in z.files}
    arrays["run_seed"] = arrays["run_seed"][::-1].copy()
    np.savez(npz, **arrays)
    js = folder / f"{name}.json"
    meta = json.loads(js.read_text())
    meta["npz_sha256"] = __import__("thesislib.store").store.sha256_file(npz)
    js.write_text(json.dumps(meta))
    with pytest.raises(sim.SimulationDataError, match="run seeds"):
        sweep_mod._load_chunk(folder, name, extras=False)


def test_two_sweeps_at_once_compute_each_chunk_once(tmp_data):
    import subprocess
    import sys

    code = (
        "from thesislib import sim\n"
        "from thesislib.sim import sweep as s\n"
        "from thesislib.config import get_scale\n"
        "n = []\n"
        "orig = s._simulate_chunk\n"
        "s._simulate_chunk = lambda *a, **k: (n.append(1), orig(*a, **k))[1]\n"
        "sim.generate_sweep(get_scale('quick', runs_per_terrain=2), terrains=('ice', 'rock'),\n"
        "    noise_levels=(0.0,), progress=False, n_threads=1)\n"
        "print('computed', len(n))\n"
    )
    env = {**os.environ, "THESIS_DATA_DIR": str(tmp_data)}
    procs = [
        subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, env=env)
        for _ in range(2)
    ]
    outs = [p.communicate(timeout=300)[0] for p in procs]
    assert all(p.returncode == 0 for p in procs)
    assert sum(int(o.split()[-1]) for o in outs) == 2, outs
