"""The thesis's own lpzrobots recordings: load, check, download and convert them.

The thesis author's public repository (``kitt10/master_thesis_2016`` on GitHub) held, at commit
:data:`THESIS_COMMIT`, the sensor recordings its classifiers were trained on: one text file per
run, ``data/<folder>/<prefix>_<terrain>/<prefix>_<terrain>_tripod_jobNNNNN.txt``, a row per
control step (10 Hz): ``t;`` then the 18 joint angles and the 6 foot contacts in lpzrobots'
units, in the order of Table 4.1 (the thesis code's ``sensors.json``). Six folders, one per
terrain-noise level (:data:`LEVELS`). The data carries no licence file: use it for research
reproduction, cite the thesis, and never commit it (like MNIST).

:func:`load_thesis_runs` returns one level as the sweep's arrays (:class:`ThesisRuns`): values
``(n_runs, 100, 24)`` in :data:`~thesislib.robot.sensors.SENSOR_NAMES` order (rows after a run's
length are NaN), the lengths, the terrain names, runs ordered by
:data:`~thesislib.terrains.TERRAIN_NAMES` and, within a terrain, by file name (the thesis code's
``sorted(glob(...))``). It reads, in this order, ``$THESIS_ORIGINAL_DIR``, the project's own
download (``data/thesis_runs/``) and the shared copy beside the checkout
(``../shared/data/thesis_runs/``), and checks every file's sha256: the shared ``no_noise`` file
against :data:`KNOWN_SHA256`, a converted file against the sealed record written beside it,
whose key and metadata must name the level asked for (a converted ``noise_1p`` file copied
over ``no_noise`` is refused, not loaded as ``no_noise``). A recording with a NaN or infinite
value within its recorded rows is refused naming the run. The conversion and the files'
layout are :mod:`thesislib.thesis_convert`.

``python -m thesislib.thesis_data --download`` fetches GitHub's archive of the pinned commit
(about 900 MB of text, ``$THESIS_ORIGINAL_URL`` overrides the address) and converts all six
levels into ``data/thesis_runs/``; ``--convert FOLDER`` converts an archive or an unpacked
``data/`` folder that is already on disk.
"""

from __future__ import annotations

import argparse
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import store
from .checks import check_type
from .config import ROOT, data_dir
from .robot.sensors import SENSOR_NAMES
from .terrains import TERRAIN_NAMES
from .thesis_convert import (
    EXTRA_TERRAINS,
    LEVELS,
    RECORDED_NAMES,
    STAGE,
    STEPS,
    THESIS_COMMIT,
    THESIS_REPO,
    VERSION,
    check_level,
    convert_archive,
    convert_texts,
    download,
    level_key,
)

__all__ = [
    "LEVELS",
    "THESIS_COMMIT",
    "KNOWN_SHA256",
    "ThesisRuns",
    "ThesisDataMissing",
    "thesis_data_folders",
    "thesis_data_available",
    "load_thesis_runs",
    "load_rough1",
    "convert_texts",
    "convert_archive",
    "download",
    "main",
]


#: sha256 of the files as distributed in the project's shared folder.
KNOWN_SHA256: dict[str, str] = {
    "thesis_runs_no_noise.npz": "6e182c65b732fd50f4f51a4e44d4d2c557d5cf876b3ee78d2ed5ae1adb84e9f6",
    "rough1.ppm": "c4ce7fc6b610f52a44bd79fe07fb9c71f2058c280860c77777d2ed638405b53e",
}


class ThesisDataMissing(FileNotFoundError):
    """The thesis's recordings are not on this machine (the message says where to get them)."""


@dataclass(frozen=True)
class ThesisRuns:
    """One terrain-noise level of the thesis's recordings, as the sweep's arrays.

    Attributes
    ----------
    level : str
        A key of :data:`LEVELS`.
    terrain_noise : float
        Its terrain-noise level (Table 4.5).
    values : ndarray, shape (n_runs, 100, 24), float32
        Sensor values in lpzrobots' units, :data:`sensor_names` order; NaN after ``lengths``.
    lengths : ndarray of int, shape (n_runs,)
        Recorded rows per run (95-98).
    terrain : ndarray of str, shape (n_runs,)
        Terrain name of each run, runs in :data:`~thesislib.terrains.TERRAIN_NAMES` order.
    terrain_index : ndarray of int, shape (n_runs,)
        Index into ``TERRAIN_NAMES`` (``-1`` for ``tiles``, loaded only on request).
    job : ndarray of int, shape (n_runs,)
        The run's number in its file name.
    sensor_names : tuple of str
        :data:`~thesislib.robot.sensors.SENSOR_NAMES`.
    source : Path
        The file read.
    sha256 : str
        Its sha256.
    """

    level: str
    terrain_noise: float
    values: np.ndarray = field(repr=False)
    lengths: np.ndarray = field(repr=False)
    terrain: np.ndarray = field(repr=False)
    terrain_index: np.ndarray = field(repr=False)
    job: np.ndarray = field(repr=False)
    sensor_names: tuple[str, ...] = SENSOR_NAMES
    source: Path | None = None
    sha256: str = ""

    def __len__(self) -> int:
        return len(self.lengths)

    def counts(self) -> dict[str, int]:
        """Runs per terrain, in terrain order."""
        names, counts = np.unique(self.terrain, return_counts=True)
        found = dict(zip(names.tolist(), counts.tolist(), strict=True))
        return {t: found[t] for t in (*TERRAIN_NAMES, *EXTRA_TERRAINS) if t in found}


def thesis_data_folders() -> list[Path]:
    """Where the recordings are looked for, in order: ``$THESIS_ORIGINAL_DIR`` (if set), the
    project's download ``<data>/thesis_runs``, the shared copy ``<repo>/../shared/data/thesis_runs``."""
    out = []
    env = os.environ.get("THESIS_ORIGINAL_DIR", "").strip()
    if env:
        path = Path(env)
        if path.exists() and not path.is_dir():
            raise NotADirectoryError(f"THESIS_ORIGINAL_DIR={env} is a file, not a folder")
        out.append(path)
    out += [data_dir() / "thesis_runs", ROOT.parent / "shared" / "data" / "thesis_runs"]
    return out


def _where_to_get(what: str) -> str:
    tried = ", ".join(str(p) for p in thesis_data_folders())
    return (
        f"{what} not found (looked in {tried}). The thesis's recordings are the data/ folder of "
        f"github.com/{THESIS_REPO} at commit {THESIS_COMMIT}: run `python -m "
        "thesislib.thesis_data --download` (needs internet), or point THESIS_ORIGINAL_DIR at a "
        "folder holding thesis_runs_<level>.npz"
    )


def _find(name: str) -> Path | None:
    for folder in thesis_data_folders():
        if (folder / name).is_file():
            return folder / name
    return None


def thesis_data_available(level: str = "no_noise") -> bool:
    """Whether :func:`load_thesis_runs` finds ``level`` (no checksum is computed)."""
    return _find(f"thesis_runs_{check_level(level)}.npz") is not None


def _read_checked(path: Path, level: str) -> tuple[dict[str, np.ndarray], str]:
    """The arrays of a recordings file after checking its sha256 (sealed record or known) and,
    for a converted file, that it holds ``level``."""
    record = path.with_suffix(".json")
    if record.is_file():  # converted here: a sealed store entry
        try:
            entry = store.load_entry(path, stage=STAGE, version=VERSION)
        except store.StoreError as err:
            raise ValueError(f"thesis recordings {path}: {err}") from None
        stored = entry.meta.get("level") if isinstance(entry.meta, dict) else None
        if stored != level or _record_key(record) != level_key(level):
            raise ValueError(
                f"thesis recordings {path} hold the {stored!r} level, not {level!r} (a file of "
                f"another level copied under this name?): convert the {level} recordings "
                "again (`python -m thesislib.thesis_data --convert SOURCE`)"
            )
        return entry.arrays, store.sha256_file(path)
    digest = store.sha256_file(path)
    known = KNOWN_SHA256.get(path.name)
    if known is None:
        raise ValueError(
            f"{path} has no sealed record ({record.name}) and is not a known distributed file: "
            "convert the recordings with `python -m thesislib.thesis_data --convert`"
        )
    if digest != known:
        raise ValueError(f"{path}: sha256 {digest[:16]}... differs from {known[:16]}... "
                         "(a truncated, edited or foreign file)")  # fmt: skip
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}, digest
    except Exception as err:  # zipfile.BadZipFile, ValueError, OSError
        raise ValueError(f"cannot read thesis recordings {path}: {err}") from None


def _record_key(record: Path) -> str | None:
    import json

    try:
        doc = json.loads(record.read_text())
    except (OSError, ValueError):
        return None
    return doc.get("key") if isinstance(doc, dict) else None


def _check_arrays(arrays: dict, path: Path) -> None:
    need = {"values", "length", "terrain", "terrain_names", "job", "sensor_names"}
    missing = need - set(arrays)
    if missing:
        raise ValueError(f"{path} is not a thesis recordings file: missing {sorted(missing)}")
    v = arrays["values"]
    n = len(v)
    if v.ndim != 3 or v.shape[2] != len(RECORDED_NAMES) or v.shape[1] > STEPS:
        raise ValueError(f"{path}: values must have shape (n, <= {STEPS}, 24), got {v.shape}")
    for k in ("length", "terrain", "job"):
        if arrays[k].shape != (n,):
            raise ValueError(f"{path}: {k} must have shape ({n},), got {arrays[k].shape}")
    if tuple(str(s) for s in arrays["sensor_names"]) != RECORDED_NAMES:
        raise ValueError(f"{path}: unexpected sensor columns {list(arrays['sensor_names'])}")
    names = [str(s) for s in arrays["terrain_names"]]
    unknown = set(names) - set(TERRAIN_NAMES) - set(EXTRA_TERRAINS)
    if unknown:
        raise ValueError(f"{path}: unknown terrains {sorted(unknown)}")
    t = arrays["terrain"].astype(int)
    if n and (t.min() < 0 or t.max() >= len(names)):
        raise ValueError(f"{path}: terrain indices outside 0..{len(names) - 1}")
    if v.dtype.kind != "f":
        raise ValueError(f"{path}: values must be floats, got dtype {v.dtype}")
    length = arrays["length"].astype(int)
    if n and (length.min() < 1 or length.max() > v.shape[1]):
        raise ValueError(f"{path}: run lengths outside 1..{v.shape[1]}")
    recorded = np.arange(v.shape[1])[None, :] < length[:, None]  # rows after a run's end: NaN
    bad = recorded[:, :, None] & ~np.isfinite(v)
    if bad.any():
        run, row, col = (int(i) for i in np.argwhere(bad)[0])
        raise ValueError(
            f"{path}: {int(bad.any(axis=(1, 2)).sum())} run(s) hold NaN or infinite values, e.g. "
            f"run {run} (job {int(arrays['job'][run])}) row {row + 1} column "
            f"{RECORDED_NAMES[col]} = {float(v[run, row, col])}; convert the recordings again"
        )


def load_thesis_runs(level: str = "no_noise", *, include_tiles: bool = False) -> ThesisRuns:
    """The recordings of one terrain-noise level (see the module docstring).

    Parameters
    ----------
    level : str
        A key of :data:`LEVELS` (``"no_noise"``, ``"noise_1p"`` ... ``"noise_20p"``).
    include_tiles : bool
        Also return the ``tiles`` runs (a 15th terrain of the thesis code, not classified),
        after the 14 terrains, with ``terrain_index`` -1.

    Raises
    ------
    ValueError
        An unknown level, or a file that is truncated, edited, foreign or of another layout.
    ThesisDataMissing
        The level's file is in none of :func:`thesis_data_folders` (the message says where to
        get it).
    """
    check_level(level)
    check_type(include_tiles, "include_tiles", bool | np.bool_, "True or False")
    name = f"thesis_runs_{level}.npz"
    path = _find(name)
    if path is None:
        raise ThesisDataMissing(_where_to_get(f"the {level!r} recordings ({name})"))
    arrays, digest = _read_checked(path, level)
    _check_arrays(arrays, path)
    names = [str(s) for s in arrays["terrain_names"]]
    run_terrain = np.array(names)[arrays["terrain"].astype(int)]
    order_names = list(TERRAIN_NAMES) + (list(EXTRA_TERRAINS) if include_tiles else [])
    rank = {t: i for i, t in enumerate(order_names)}
    keep = np.array([t in rank for t in run_terrain], bool)
    idx = np.flatnonzero(keep)
    job = arrays["job"].astype(np.int64)
    # terrain order, then file order (zero-padded job numbers sort like the file names)
    idx = idx[np.lexsort((job[idx], [rank[t] for t in run_terrain[idx]]))]
    raw = arrays["values"][idx].astype(np.float32)
    values = np.full((len(idx), STEPS, len(SENSOR_NAMES)), np.nan, np.float32)
    values[:, : raw.shape[1]] = raw  # columns already in Table 4.1 order (RECORDED_NAMES)
    terrain = run_terrain[idx]
    return ThesisRuns(
        level=level,
        terrain_noise=LEVELS[level][2],
        values=values,
        lengths=arrays["length"][idx].astype(np.int64),
        terrain=terrain,
        terrain_index=np.array(
            [TERRAIN_NAMES.index(t) if t in TERRAIN_NAMES else -1 for t in terrain], np.int64
        ),  # fmt: skip
        job=job[idx],
        source=path,
        sha256=digest,
    )


def load_rough1() -> np.ndarray:
    """The thesis simulation's ground image ``rough1.ppm`` as heights in [0, 1), shape (256, 256)
    (lpzrobots' ``TerrainGround``: red channel / 256; row 0 is the lowest y).

    Raises :class:`ThesisDataMissing` when absent, ``ValueError`` for another file.
    """
    path = _find("rough1.ppm")
    if path is None:
        raise ThesisDataMissing(_where_to_get("rough1.ppm"))
    digest = store.sha256_file(path)
    if digest != KNOWN_SHA256["rough1.ppm"]:
        raise ValueError(f"{path}: sha256 {digest[:16]}... is not the thesis's rough1.ppm")
    raw = path.read_bytes()
    head = raw.split(b"\n", 3)
    w, h = (int(x) for x in head[1].split())
    img = np.frombuffer(head[3], np.uint8).reshape(h, w, 3)
    return img[:, :, 0].astype(float) / 256.0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--download", action="store_true", help="fetch and convert all levels")
    group.add_argument("--convert", type=Path, metavar="SOURCE", help="zip or data/ folder")
    group.add_argument("--check", action="store_true", help="load and check every level found")
    parser.add_argument("--out", type=Path, default=None, help="folder for the converted files")
    args = parser.parse_args(argv)
    try:
        if args.check:
            for level in LEVELS:
                if thesis_data_available(level):
                    runs = load_thesis_runs(level, include_tiles=True)
                    print(f"{level}: {len(runs)} runs, {runs.source} ok")
                else:
                    print(f"{level}: not found")
            return 0
        paths = download(args.out) if args.download else convert_archive(args.convert, args.out)
    except (OSError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    for p in paths:
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
