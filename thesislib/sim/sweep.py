"""The stored sweep: 14 terrains x 6 terrain-noise levels (Table 4.5) x runs, on disk.

:func:`generate_sweep` builds (or resumes) it under ``data/sim/<scale>/``: one chunk per
(terrain, noise level), ``<chunk>.npz`` (arrays) + ``<chunk>.json`` (metadata: per-run terrain
parameters, seeds, drop reasons, model hash, package versions, the npz's sha256), each written
atomically, plus ``manifest.json``; finished chunks are never redone or overwritten (unless
``overwrite``). :func:`load_sweep` reads it back as a :class:`Sweep`, checking every chunk
against its metadata and the current model hash. :func:`main` is the command line,
``python -m thesislib.sim [--scale quick|full] [--threads N] [--overwrite] [--workers N]
[--scheduler ADDRESS]`` (defaults to ``$SCALE``),
also ``make data``. With ``--workers``/``--scheduler`` the chunks run as Dask tasks
(:mod:`thesislib.executor`) and this process writes them.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..checks import (
    check_count,
    check_names,
    check_number,
    check_seed,
    check_vector,
    ensure_folder,
    env_count,
)
from ..config import Scale, data_dir, get_scale
from ..executor import SchedulerUnreachable, check_executor
from ..robot.sensors import SENSOR_NAMES, sensor_index
from ..store import atomic_write, file_lock, sha256_file
from ..terrains import (
    TERRAIN_NAMES,
    TERRAIN_NOISE_LEVELS,
    check_terrain,
    terrain_index,
)
from .batch import BATCH, Runner
from .chunks import (
    _MANIFEST_FORMAT,
    SimulationDataError,
    _check_chunk_meta,
    _chunk_done,
    _chunk_name,
    _load_chunk,
    _read_chunk_meta,
    _simulate_chunk,
    _versions,
    _write_json,
)
from .failures import DROP_REASONS
from .model import EXTRA_NAMES, _base

__all__ = [
    "SWEEP_SEED",
    "SimulationDataError",
    "Sweep",
    "generate_sweep",
    "load_sweep",
    "sweep_dir",
    "sweep_fingerprint",
    "simulate_chunk_task",
    "main",
]

SWEEP_SEED = 2016
"""Base seed of the stored sweep."""


def _resolve_scale(scale: Scale | str | None) -> Scale:
    if isinstance(scale, Scale):
        return scale
    return get_scale(scale)


def sweep_dir(scale: Scale | str | None = None) -> Path:
    """Folder of the stored sweep of ``scale``: ``DATA_DIR / "sim" / scale.name``."""
    return data_dir() / "sim" / _resolve_scale(scale).name


def generate_sweep(
    scale: Scale | str | None = None,
    *,
    seed: int = SWEEP_SEED,
    n_threads: int | None = None,
    overwrite: bool = False,
    progress: bool = True,
    terrains: tuple[str, ...] | None = None,
    noise_levels: tuple[float, ...] | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
) -> Path:
    """Generate (or resume) the sweep of ``scale`` under ``data/sim/<scale>/``.

    One chunk per (terrain, noise level), ``scale.runs_per_terrain`` runs each, seeded as
    ``simulate(terrain, scale.runs_per_terrain, level, seed=seed)``. Finished chunks (valid metadata with
    the same model hash, seed and run count) are skipped; each new chunk is written atomically
    (npz, then json). A chunk made with another configuration or a corrupt one raises
    :class:`SimulationDataError` naming the file and is left untouched (unless ``overwrite``).

    Parameters
    ----------
    scale : Scale or str, optional
        Defaults to :func:`~thesislib.config.get_scale` (``$SCALE``).
    seed : int
        Base seed (default :data:`SWEEP_SEED`).
    n_threads : int, optional
        Rollout threads (results do not depend on it).
    overwrite : bool
        Regenerate chunks whose metadata does not match instead of raising.
    progress : bool
        tqdm progress bar over chunks.
    terrains, noise_levels : tuple, optional
        Subsets (default: all 14 terrains, the 6 levels of Table 4.5).
    workers, scheduler : optional
        Run the chunks on Dask (:func:`thesislib.executor.get_executor`): a local cluster of
        ``workers`` processes, or the scheduler at ``scheduler`` (default ``$THESIS_SCHEDULER``).
        Each chunk is one task (:func:`simulate_chunk_task`, one rollout thread); this process
        writes every chunk as it arrives. The bytes do not depend on where a chunk ran.

    Returns
    -------
    Path
        The sweep folder (with ``manifest.json``).
    """
    sc = _resolve_scale(scale)
    seed = check_seed(seed)
    # every argument is checked before the work is looked at: a bad flag fails even when every
    # chunk is already stored (the scheduler is asked whether it answers)
    n_threads = check_count(n_threads, "n_threads", optional=True, hint="rollout threads")
    if n_threads is None:
        env_count("THESIS_SIM_THREADS", 1, "simulation threads")
    check_executor(workers, scheduler)
    n_runs = int(sc.runs_per_terrain)
    terrains = TERRAIN_NAMES if terrains is None else terrains
    terrains = tuple(
        check_terrain(t) for t in check_names(terrains, "terrains", what="terrain names", minimum=1)
    )
    levels = TERRAIN_NOISE_LEVELS if noise_levels is None else noise_levels
    levels = tuple(_check_level(v) for v in check_vector(levels, "noise_levels"))
    if not levels:
        raise ValueError(f"noise_levels is empty: give levels of {TERRAIN_NOISE_LEVELS}")
    folder = ensure_folder(sweep_dir(sc), "the sweep folder")
    todo = []
    for t in terrains:
        for std in levels:
            name = _chunk_name(t, std)
            try:
                if _chunk_done(folder, name, t, std, n_runs, seed):
                    continue
            except SimulationDataError:
                if not overwrite:
                    raise
            todo.append((t, std, name))
    t_start = time.perf_counter()
    if todo:
        from ..executor import InProcessExecutor, get_executor

        ex = get_executor(workers, scheduler)
        desc = f"sweep {sc.name} ({n_runs} runs a chunk)"
        try:
            with ex:
                if isinstance(ex, InProcessExecutor):
                    # the caller's rollout threads; the chunk's lock is held while it is
                    # simulated, so a second sweep on the folder waits and then skips it
                    def task(t, std, name):
                        with file_lock(folder / name):
                            if not _chunk_stored(folder, (t, std, name), n_runs, seed):
                                arrays, meta = simulate_chunk_task(t, std, n_runs, seed, n_threads)
                                _write_chunk(folder, name, arrays, meta)

                    for _ in ex.as_completed(
                        task, *zip(*todo, strict=True), desc=desc, progress=progress
                    ):
                        pass
                else:
                    # one task (one rollout thread) per chunk; this process writes each one as
                    # it arrives
                    results = ex.as_completed(
                        simulate_chunk_task,
                        [t for t, _, _ in todo],
                        [std for _, std, _ in todo],
                        [n_runs] * len(todo),
                        [seed] * len(todo),
                        [1] * len(todo),
                        desc=desc,
                        progress=progress,
                    )
                    for i, (arrays, meta) in results:
                        name = todo[i][2]
                        with file_lock(folder / name):
                            if not _chunk_stored(folder, todo[i], n_runs, seed):
                                _write_chunk(folder, name, arrays, meta)
        finally:
            _close_task_runner()
    seconds = time.perf_counter() - t_start
    manifest = {
        "format": _MANIFEST_FORMAT,
        "scale": sc.name,
        "runs_per_chunk": n_runs,
        "seed": seed,
        "model_hash": _base().hash,
        "versions": _versions(),
        "terrains": list(terrains),
        "noise_levels": list(levels),
        "chunks": [_chunk_name(t, v) for t in terrains for v in levels],
        "last_generation": {"chunks": len(todo), "runs": len(todo) * n_runs, "seconds": seconds},
    }
    if not todo and (folder / "manifest.json").exists():
        return folder
    _write_json(folder / "manifest.json", manifest)
    return folder


_TASK_RUNNER: list = []  # (key, Runner) of this process, reused across chunk tasks


def _task_runner(batch: int, n_threads: int | None) -> Runner:
    key = (batch, n_threads)
    if _TASK_RUNNER and _TASK_RUNNER[0][0] == key:
        return _TASK_RUNNER[0][1]
    _close_task_runner()
    runner = Runner(batch, n_threads)
    _TASK_RUNNER.append((key, runner))
    return runner


def _close_task_runner() -> None:
    while _TASK_RUNNER:
        _TASK_RUNNER.pop()[1].close()


def simulate_chunk_task(
    terrain: str, noise: float, n_runs: int, seed: int, n_threads: int | None = 1
) -> tuple[dict, dict]:
    """One sweep chunk, simulated and returned (nothing written): ``(arrays, meta)`` as stored
    in ``<chunk>.npz`` / ``<chunk>.json`` (less the npz's sha256, added by the writer). A plain
    top-level function with plain arguments: the task a Dask worker runs."""
    runner = _task_runner(min(BATCH, int(n_runs)), n_threads)
    return _simulate_chunk(terrain, float(noise), int(n_runs), int(seed), runner, None)


def _chunk_stored(folder: Path, item: tuple, n_runs: int, seed: int) -> bool:
    """True if the chunk is stored and matches (a concurrent sweep may have written it)."""
    t, std, name = item
    try:
        return _chunk_done(folder, name, t, std, n_runs, seed)
    except SimulationDataError:
        return False  # (overwrite: the mismatched chunk is redone)


def _write_chunk(folder: Path, name: str, arrays: dict, meta: dict) -> None:
    """npz, then json (with the npz's sha256), each atomically; call under the chunk's lock."""
    npz = folder / f"{name}.npz"
    atomic_write(npz, lambda fh, a=arrays: np.savez(fh, **a))
    meta["npz_sha256"] = sha256_file(npz)
    _write_json(folder / f"{name}.json", meta)


def _check_level(v: float) -> float:
    v = check_number(v, "terrain-noise level", hint=f"one of {TERRAIN_NOISE_LEVELS}")
    if not any(np.isclose(v, lv) for lv in TERRAIN_NOISE_LEVELS):
        raise ValueError(
            f"unknown terrain-noise level {v!r}; the sweep's levels are {TERRAIN_NOISE_LEVELS}"
        )
    return float(min(TERRAIN_NOISE_LEVELS, key=lambda lv: abs(lv - v)))


@dataclass(frozen=True)
class Sweep:
    """A loaded sweep (kept runs of every chunk, concatenated in chunk order).

    Attributes
    ----------
    values : ndarray, shape (n, 100, 24), float32
        Sensors in Table 4.1 order.
    terrain : ndarray, shape (n,), int
        Index into ``TERRAIN_NAMES``.
    terrain_noise : ndarray, shape (n,), float
        Terrain-noise level ``std_p``.
    run : ndarray, shape (n,), int
        Run index within its chunk.
    run_seed : ndarray, shape (n,), uint64
    features : ndarray, shape (n, 5)
        Noised raw terrain features per run.
    extras : dict of str -> ndarray (n, 100, k), float32
        Empty unless loaded with ``extras=True``.
    drop_table : tuple of dict
        Per chunk: terrain, noise, n_runs, dropped and drop reasons.
    scale : str
    sensor_names : tuple of str
    """

    values: np.ndarray
    terrain: np.ndarray
    terrain_noise: np.ndarray
    run: np.ndarray
    run_seed: np.ndarray
    features: np.ndarray
    extras: dict = field(repr=False)
    drop_table: tuple = field(repr=False)
    scale: str = "quick"
    sensor_names: tuple[str, ...] = SENSOR_NAMES

    @property
    def dropped(self) -> int:
        """Failed runs over the whole sweep."""
        return int(sum(c["dropped"] for c in self.drop_table))

    def __len__(self) -> int:
        return len(self.values)

    def select(self, terrain: str | None = None, noise: float | None = None) -> Sweep:
        """Runs of one terrain and/or one noise level (unknown ones raise ``ValueError``)."""
        mask = np.ones(len(self), bool)
        if terrain is not None:
            mask &= self.terrain == terrain_index(terrain)
        if noise is not None:
            mask &= np.isclose(self.terrain_noise, _check_level(noise))
        return Sweep(
            values=self.values[mask],
            terrain=self.terrain[mask],
            terrain_noise=self.terrain_noise[mask],
            run=self.run[mask],
            run_seed=self.run_seed[mask],
            features=self.features[mask],
            extras={k: a[mask] for k, a in self.extras.items()},
            drop_table=self.drop_table,
            scale=self.scale,
        )

    def sensor(self, name: str) -> np.ndarray:
        """Values of one sensor, shape (n, 100)."""
        return self.values[:, :, sensor_index(name)]


def load_sweep(
    scale: Scale | str | None = None,
    *,
    generate: bool = True,
    extras: bool = False,
    n_threads: int | None = None,
    seed: int = SWEEP_SEED,
) -> Sweep:
    """Load the stored sweep of ``scale`` (fields: :class:`Sweep`).

    Parameters
    ----------
    scale : Scale or str, optional
        Defaults to ``$SCALE``.
    generate : bool
        Generate (or finish) the sweep first if chunks are missing; else raise
        ``FileNotFoundError``.
    extras : bool
        Also load the extra channels (actuator forces, IMU, trunk pose).
    n_threads : int, optional
        Threads for generation.
    seed : int
        Base seed of the sweep.

    Returns
    -------
    Sweep

    Raises
    ------
    SimulationDataError
        A corrupt, foreign or differently configured chunk (named in the message).
    """
    sc = _resolve_scale(scale)
    seed = check_seed(seed)
    folder = sweep_dir(sc)
    names = [(t, v, _chunk_name(t, v)) for t in TERRAIN_NAMES for v in TERRAIN_NOISE_LEVELS]
    missing = [n for _, _, n in names if not (folder / f"{n}.json").exists()]
    if missing:
        if not generate:
            raise FileNotFoundError(
                f"sweep {folder} lacks {len(missing)} chunk(s), e.g. {missing[0]}; run "
                f"`SCALE={sc.name} python -m thesislib.sim`"
            )
        generate_sweep(sc, seed=seed, n_threads=n_threads)
    parts, table = [], []
    for t, v, name in names:
        arrays, meta = _load_chunk(folder, name, extras)
        _check_chunk_meta(folder / f"{name}.json", meta, t, v, int(sc.runs_per_terrain), seed)
        kept = np.flatnonzero(arrays["reasons"] == 0)
        parts.append((t, v, kept, arrays))
        table.append(
            {
                "terrain": t,
                "noise": v,
                "n_runs": meta["n_runs"],
                "dropped": meta["dropped"],
                **meta["drop_reasons"],
            }
        )
    cat = np.concatenate
    return Sweep(
        values=cat([a["values"] for *_, a in parts]),
        terrain=cat([np.full(len(k), terrain_index(t)) for t, _, k, _ in parts]),
        terrain_noise=cat([np.full(len(k), v) for _, v, k, _ in parts]),
        run=cat([k for _, _, k, _ in parts]),
        run_seed=cat([a["run_seed"][k] for *_, k, a in parts]),
        features=cat([a["features"][k] for *_, k, a in parts]),
        extras={e: cat([a[f"extra_{e}"] for *_, a in parts]) for e in EXTRA_NAMES}
        if extras
        else {},
        drop_table=tuple(table),
        scale=sc.name,
    )


def sweep_fingerprint(
    scale: Scale | str | None = None, *, seed: int = SWEEP_SEED, generate: bool = True
) -> str:
    """sha256 over every chunk's name and content hash (from the chunks' metadata, checked
    against the configuration): what a dataset cut from the sweep depends on. Generates the
    sweep first if chunks are missing (unless ``generate`` is False)."""
    import hashlib

    sc = _resolve_scale(scale)
    seed = check_seed(seed)
    folder = sweep_dir(sc)
    names = [(t, v, _chunk_name(t, v)) for t in TERRAIN_NAMES for v in TERRAIN_NOISE_LEVELS]
    if generate and any(not (folder / f"{n}.json").exists() for *_, n in names):
        generate_sweep(sc, seed=seed)
    h = hashlib.sha256()
    for t, v, name in names:
        js = folder / f"{name}.json"
        if not js.exists():
            raise FileNotFoundError(f"sweep chunk {js} is missing; run `python -m thesislib.sim`")
        meta = _read_chunk_meta(js)
        _check_chunk_meta(js, meta, t, v, int(sc.runs_per_terrain), seed)
        h.update(f"{name}:{meta.get('npz_sha256')}|".encode())
    return h.hexdigest()


def main(argv: list[str] | None = None) -> int:
    """Command line: generate (or resume) the sweep of ``--scale`` (default ``$SCALE``)."""
    parser = argparse.ArgumentParser(
        prog="python -m thesislib.sim",
        description="Generate the AMOS II terrain sweep (14 terrains x 6 noise levels x runs).",
    )
    parser.add_argument("--scale", default=None, help="quick or full (default: $SCALE or quick)")
    parser.add_argument("--threads", type=int, default=None, help="rollout threads")
    parser.add_argument("--overwrite", action="store_true", help="regenerate mismatched chunks")
    parser.add_argument("--no-progress", action="store_true")
    parser.add_argument(
        "--workers", type=int, default=None, help="run the chunks on a local Dask cluster of N"
    )
    parser.add_argument(
        "--scheduler",
        default=None,
        help="run the chunks on the Dask scheduler at ADDRESS (default: $THESIS_SCHEDULER)",
    )
    args = parser.parse_args(argv)
    for flag, value in (("--threads", args.threads), ("--workers", args.workers)):
        if value is not None and value < 1:
            parser.error(f"{flag} must be a positive integer, got {value}")
    t0 = time.perf_counter()
    try:
        sc = _resolve_scale(args.scale)
        folder = generate_sweep(
            sc,
            n_threads=args.threads,
            overwrite=args.overwrite,
            progress=not args.no_progress,
            workers=args.workers,
            scheduler=args.scheduler,
        )
        seconds = time.perf_counter() - t0
        sweep = load_sweep(sc, generate=False)
    except (SchedulerUnreachable, SimulationDataError, ValueError, TypeError, OSError) as err:
        parser.exit(2, f"error: {err}\n")
    total = sum(c["n_runs"] for c in sweep.drop_table)
    reasons = {r: sum(c[r] for c in sweep.drop_table) for r in DROP_REASONS}
    print(f"sweep {sc.name}: {folder}")
    print(f"  {total} runs, {len(sweep)} kept, {sweep.dropped} dropped {reasons}")
    print(f"  {seconds:.1f} s this call (chunks already stored are not redone)")
    return 0
