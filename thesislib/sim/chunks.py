"""Sweep chunks on disk: one (terrain, noise level) of the sweep as ``<chunk>.npz`` + ``.json``.

A chunk's json records what produced it (terrain, noise level, run count, base seed, model hash,
package versions), every run's seed, noised features and fate, and the npz's sha256. Reading a
chunk checks all of it against the arrays and against what the configuration says they must be
(the seeds are recomputed, the counts recounted), so an edited or foreign chunk is refused with
:class:`SimulationDataError` naming the file.
"""

from __future__ import annotations

import json
import platform
import time
from pathlib import Path

import mujoco
import numpy as np

from ..robot.sensors import SENSOR_NAMES
from ..store import atomic_write_text, sha256_file
from ..terrains import FEATURE_NAMES, terrain_index
from .batch import RunOptions, _draw
from .failures import DROP_REASONS
from .model import EXTRA_NAMES, N_SAMPLES, _base
from .runs import run_seeds, simulate_seeds


class SimulationDataError(RuntimeError):
    """A stored sweep chunk is corrupt, foreign or was made with another model/configuration."""


# stored format names (written into every chunk and manifest: unchanged since thesislib.simulation)
_CHUNK_FORMAT = "thesislib.simulation.chunk/1"
_MANIFEST_FORMAT = "thesislib.simulation.sweep/1"
_CHUNK_KEYS = ("values", "reasons", "features", "run_seed") + tuple(
    f"extra_{k}" for k in EXTRA_NAMES
)


def _chunk_name(terrain: str, std: float) -> str:
    return f"{terrain_index(terrain):02d}_{terrain}_noise{std:.2f}"


def _versions() -> dict[str, str]:
    return {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "mujoco": mujoco.__version__,
    }


def _write_json(path: Path, obj: dict) -> None:
    atomic_write_text(path, json.dumps(obj, indent=1))


def _read_chunk_meta(path: Path) -> dict:
    try:
        meta = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise SimulationDataError(f"corrupt sweep chunk metadata {path}: {err}") from err
    if not isinstance(meta, dict) or meta.get("format") != _CHUNK_FORMAT:
        raise SimulationDataError(
            f"{path} is not a thesislib simulation chunk (format {_CHUNK_FORMAT!r} expected)"
        )
    return meta


def _check_chunk_meta(path: Path, meta: dict, terrain: str, std: float, n_runs: int, seed: int):
    want = {
        "terrain": terrain,
        "noise": std,
        "n_runs": n_runs,
        "seed": seed,
        "model_hash": _base().hash,
    }
    bad = {k: (meta.get(k), v) for k, v in want.items() if meta.get(k) != v}
    if bad:
        detail = ", ".join(f"{k}: stored {a!r} != expected {b!r}" for k, (a, b) in bad.items())
        raise SimulationDataError(
            f"sweep chunk {path} was made with another configuration ({detail}); remove "
            f"{path.parent} or pass overwrite=True (--overwrite) to regenerate it"
        )


def _simulate_chunk(terrain, std, n_runs, seed, runner, bar) -> tuple[dict, dict]:
    seeds = run_seeds(terrain, std, n_runs, seed)
    t0 = time.perf_counter()
    res = simulate_seeds(terrain, seeds, std, _runner=runner, _bar=bar)
    seconds = time.perf_counter() - t0
    # all runs' features (kept or not) for the metadata
    base = _base()
    feats = np.stack([_draw(terrain, std, int(s), RunOptions(), base)["features"] for s in seeds])
    arrays = {
        "values": res.values,
        "reasons": res.reasons,
        "features": feats,
        "run_seed": seeds,
    }
    for k, a in res.extras.items():
        arrays[f"extra_{k}"] = a
    counts = {r: int((res.reasons == i + 1).sum()) for i, r in enumerate(DROP_REASONS)}
    meta = {
        "format": _CHUNK_FORMAT,
        "terrain": terrain,
        "terrain_index": terrain_index(terrain),
        "noise": std,
        "n_runs": n_runs,
        "n_kept": int(len(res.values)),
        "dropped": int(res.dropped),
        "drop_reasons": counts,
        "seed": seed,
        "model_hash": base.hash,
        "versions": _versions(),
        "seconds": round(seconds, 3),
        "sensor_names": list(SENSOR_NAMES),
        "feature_names": list(FEATURE_NAMES),
        "runs": [
            {
                "run": r,
                "seed": int(seeds[r]),
                "features": [float(v) for v in feats[r]],
                "status": "kept" if res.reasons[r] == 0 else DROP_REASONS[res.reasons[r] - 1],
            }
            for r in range(n_runs)
        ],
    }
    return arrays, meta


def _chunk_done(folder: Path, name: str, t: str, std: float, n_runs: int, seed: int) -> bool:
    """True if the chunk is stored and matches its configuration; False if it is not stored;
    :class:`SimulationDataError` if a stored chunk is corrupt or was made otherwise."""
    js = folder / f"{name}.json"
    if not js.exists():
        return False
    meta = _read_chunk_meta(js)
    _check_chunk_meta(js, meta, t, std, n_runs, seed)
    npz = folder / f"{name}.npz"
    if not npz.exists() or sha256_file(npz) != meta.get("npz_sha256"):
        raise SimulationDataError(
            f"sweep chunk {npz} is missing or does not match its metadata {js}; remove both "
            "files or pass overwrite=True (--overwrite) to regenerate it"
        )
    return True


def _load_chunk(folder: Path, name: str, extras: bool) -> tuple[dict, dict]:
    js, npz = folder / f"{name}.json", folder / f"{name}.npz"
    meta = _read_chunk_meta(js)
    if not npz.exists():
        raise SimulationDataError(f"sweep chunk {npz} is missing (metadata {js} exists)")
    if sha256_file(npz) != meta.get("npz_sha256"):
        raise SimulationDataError(f"sweep chunk {npz} is corrupt: its sha256 differs from {js}")
    try:
        with np.load(npz, allow_pickle=False) as z:
            keys = set(z.files)
            missing = [k for k in _CHUNK_KEYS if k not in keys]
            if missing:
                raise SimulationDataError(f"sweep chunk {npz} lacks arrays {missing}")
            want = [k for k in _CHUNK_KEYS if extras or not k.startswith("extra_")]
            arrays = {k: z[k] for k in want}
    except (OSError, ValueError) as err:
        raise SimulationDataError(f"cannot read sweep chunk {npz}: {err}") from err
    _check_chunk_content(npz, arrays, meta)
    return arrays, meta


def _check_chunk_content(npz: Path, arrays: dict, meta: dict) -> None:
    """The arrays against what produced them: the seeds the chunk should have, and every count
    and per-run entry of the metadata."""

    def bad(what: str):
        raise SimulationDataError(
            f"sweep chunk {npz}: {what}; the chunk is inconsistent (edited or corrupt): remove "
            f"it and its json to regenerate it"
        )

    try:
        n_runs = int(meta["n_runs"])
        seeds = run_seeds(meta["terrain"], float(meta["noise"]), n_runs, int(meta["seed"]))
        runs = meta["runs"]
        counts = meta["drop_reasons"]
    except (KeyError, TypeError, ValueError) as err:
        bad(f"metadata incomplete ({err!r})")
    reasons = arrays["reasons"]
    if reasons.shape != (n_runs,) or arrays["run_seed"].shape != (n_runs,):
        bad(f"reasons/run_seed shapes {reasons.shape}/{arrays['run_seed'].shape} != ({n_runs},)")
    if not np.array_equal(arrays["run_seed"], seeds):
        bad("its run seeds are not the seeds of (terrain, noise, run, seed)")
    n_kept = int((reasons == 0).sum())
    if meta.get("n_kept") != n_kept or meta.get("dropped") != n_runs - n_kept:
        bad(f"n_kept/dropped {meta.get('n_kept')}/{meta.get('dropped')} != reasons' {n_kept}")
    if arrays["values"].shape != (n_kept, N_SAMPLES, len(SENSOR_NAMES)):
        bad(f"values shape {arrays['values'].shape} does not match {n_kept} kept runs")
    want = {r: int((reasons == i + 1).sum()) for i, r in enumerate(DROP_REASONS)}
    if counts != want:
        bad(f"drop_reasons {counts} != the reasons array's {want}")
    if len(runs) != n_runs:
        bad(f"{len(runs)} per-run entries for {n_runs} runs")
    for r, entry in enumerate(runs):
        status = "kept" if reasons[r] == 0 else DROP_REASONS[reasons[r] - 1]
        if (
            entry.get("run") != r
            or entry.get("seed") != int(seeds[r])
            or entry.get("status") != status
            or not np.array_equal(np.asarray(entry.get("features"), float), arrays["features"][r])
        ):
            bad(f"per-run entry {r} does not match the arrays")
