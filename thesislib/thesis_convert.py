"""The thesis's recordings as published, and their conversion into the project's files.

The layout of the thesis author's public repository (``kitt10/master_thesis_2016`` at
:data:`THESIS_COMMIT`): one text file per run, ``data/<folder>/<prefix>_<terrain>/
<prefix>_<terrain>_tripod_jobNNNNN.txt``, a row per control step (10 Hz): ``t;`` then the 18
joint angles and the 6 foot contacts in lpzrobots' units (:data:`RECORDED_NAMES`); six folders,
one per terrain-noise level (:data:`LEVELS`). :func:`convert_texts` / :func:`convert_archive`
turn them into one sealed store entry per level (``thesis_runs_<level>.npz`` + ``.json``, the
level in its key and metadata); :func:`download` fetches the archive first. Every field must
be a finite number (a ``nan`` or ``inf`` in a recording is refused, naming the file, the line
and the column); values are stored as float16 (three significant digits, as recorded), or as
float32 for a level where one would overflow float16. A corrupt member of an archive, or a
file that is no UTF-8 text, is named with the archive or the file. Loading is
:mod:`thesislib.thesis_data`.
"""

from __future__ import annotations

import hashlib
import math
import os
import re
import zipfile
import zlib
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from . import store
from .config import data_dir
from .terrains import TERRAIN_NAMES

__all__ = [
    "THESIS_COMMIT",
    "THESIS_REPO",
    "LEVELS",
    "RECORDED_NAMES",
    "check_level",
    "level_key",
    "convert_texts",
    "convert_archive",
    "download",
]

#: The thesis repository's commit whose ``data/`` folder holds the recordings ("Final version
#: for printing done."; the next commit deleted the folder).
THESIS_COMMIT = "61cd5766"
THESIS_REPO = "kitt10/master_thesis_2016"
_DEFAULT_URL = f"https://github.com/{THESIS_REPO}/archive/{THESIS_COMMIT}.zip"

#: Level name -> (folder in the repository's ``data/``, file prefix, terrain noise of Table 4.5).
LEVELS: dict[str, tuple[str, str, float]] = {
    "no_noise": ("no_noise", "nn", 0.0),
    "noise_1p": ("noise_1p", "n1p", 0.01),
    "noise_3p": ("noise_3p", "n3p", 0.03),
    "noise_5p": ("noise_5p", "n5p", 0.05),
    "noise_10p": ("noise_10p", "n10p", 0.1),
    "noise_20p": ("noise_20p", "n20p", 0.2),
}

#: The recorded columns (the thesis code's ``sensors.json``), in the files' order.
RECORDED_NAMES: tuple[str, ...] = tuple(
    [f"a{j}{s}_{p}" for j in ("t", "c", "f") for s in ("r", "l") for p in ("f", "m", "h")]
    + [f"f{s}_{p}" for s in ("r", "l") for p in ("f", "m", "h")]
)
STEPS = 100  # rows kept per run (the files have 95-98)
STAGE = "thesis-runs"
VERSION = 1
_FILE = re.compile(r"(?:^|/)(?P<prefix>[a-z0-9]+)_(?P<terrain>[a-z]+)_tripod_job(?P<job>\d+)\.txt$")
EXTRA_TERRAINS = ("tiles",)  # recorded by the thesis code, not among Table 4.4's 14 classes


def check_level(level: str) -> str:
    """``level`` if it is a key of :data:`LEVELS`, else a ``ValueError`` listing them."""
    if not isinstance(level, str) or level not in LEVELS:
        raise ValueError(f"unknown level {level!r}; known levels: {', '.join(LEVELS)}")
    return level


def level_key(level: str) -> str:
    """The store key of a level's converted file: its level and the commit it came from."""
    return store.entry_key(STAGE, VERSION, {"level": level, "commit": THESIS_COMMIT}, {})


class _NoRecordings(ValueError):
    """No file of the level asked for is in the source."""


def _parse_run(text: str, where: str) -> np.ndarray:
    rows = []
    for i, line in enumerate(text.strip().splitlines()):
        cells = [c for c in line.strip().split(";") if c != ""]
        if len(cells) != 1 + len(RECORDED_NAMES):
            raise ValueError(f"{where} line {i + 1}: {len(cells)} fields, expected 25")
        try:
            row = [float(c) for c in cells[1:]]
        except ValueError:
            raise ValueError(f"{where} line {i + 1}: a field is not a number") from None
        for j, v in enumerate(row):  # float() reads "nan", "inf", "1e999": none is a recording
            if not math.isfinite(v):
                raise ValueError(
                    f"{where} line {i + 1}: column {RECORDED_NAMES[j]} is {cells[j + 1]!r}, not "
                    "a finite number (a recording never holds NaN or infinity)"
                )
        rows.append(row)
    if not rows or len(rows) > STEPS:
        raise ValueError(f"{where}: {len(rows)} rows, expected 1..{STEPS}")
    return np.array(rows)


_FLOAT16_MAX = float(np.finfo(np.float16).max)


def convert_texts(files: Iterable[tuple[str, str]], level: str, out_dir: str | Path) -> Path:
    """Convert one level's text files into ``<out_dir>/thesis_runs_<level>.npz`` (a sealed store
    entry: npz + json with its sha256), written atomically.

    ``files`` yields ``(path inside the repository, text)``; paths of other levels are skipped.
    Runs are kept in file-name order. Returns the written path.
    """
    check_level(level)
    folder, prefix, _ = LEVELS[level]
    runs = []
    for name, text in files:
        m = _FILE.search(name)
        if not m or f"/{folder}/" not in f"/{name}" or m["prefix"] != prefix:
            continue
        runs.append((Path(name).name, m["terrain"], int(m["job"]), _parse_run(text, name)))
    if not runs:
        raise _NoRecordings(f"no {level} recordings ({folder}/{prefix}_<terrain>/...txt) found")
    runs.sort(key=lambda r: r[0])
    names = sorted({r[1] for r in runs})
    unknown = set(names) - set(TERRAIN_NAMES) - set(EXTRA_TERRAINS)
    if unknown:
        raise ValueError(f"{level}: unknown terrains {sorted(unknown)} in the recordings")
    n = len(runs)
    # float16 holds the recordings' three digits; a value beyond its range would become inf
    big = max(float(np.abs(r[3]).max()) for r in runs) > _FLOAT16_MAX
    values = np.full((n, STEPS, len(RECORDED_NAMES)), np.nan, np.float32 if big else np.float16)
    for i, r in enumerate(runs):
        values[i, : len(r[3])] = r[3]
    arrays = {
        "values": values,
        "length": np.array([len(r[3]) for r in runs], np.int16),
        "terrain": np.array([names.index(r[1]) for r in runs], np.int8),
        "terrain_names": np.array(names),
        "job": np.array([r[2] for r in runs], np.int32),
        "sensor_names": np.array(RECORDED_NAMES),
    }
    path = Path(out_dir) / f"thesis_runs_{level}.npz"
    meta = {"level": level, "commit": THESIS_COMMIT, "runs": n}
    store.save_entry(
        path, store.Entry(arrays, meta), stage=STAGE, key=level_key(level), version=VERSION
    )
    return path


def convert_archive(source: str | Path, out_dir: str | Path | None = None) -> list[Path]:
    """Convert every level found in ``source`` (GitHub's zip of the repository, or a folder that
    holds its ``data/``) into ``out_dir`` (default ``<data>/thesis_runs``); returns the paths."""
    source = Path(source)
    out_dir = Path(out_dir) if out_dir is not None else data_dir() / "thesis_runs"
    if not source.exists():
        raise FileNotFoundError(f"{source} does not exist")
    written = []
    for level in LEVELS:
        try:
            written.append(convert_texts(_iter_texts(source), level, out_dir))
        except _NoRecordings:
            pass
    if not written:
        raise ValueError(f"{source} holds no thesis recordings (data/<level>/...txt)")
    rough = _rough1_from(source)
    if rough is not None:
        store.atomic_write(out_dir / "rough1.ppm", lambda fh: fh.write(rough))
    return written


# what reading a damaged member raises: a bad CRC or header, a truncated stream, an unknown
# compression method, an encrypted member
_ZIP_ERRORS = (zipfile.BadZipFile, zlib.error, EOFError, NotImplementedError, RuntimeError,
               OSError)  # fmt: skip


def _member(zf: zipfile.ZipFile, info: zipfile.ZipInfo, source: Path) -> bytes:
    try:
        return zf.read(info)
    except _ZIP_ERRORS as err:
        raise ValueError(
            f"{source}: its member {info.filename} cannot be read ({type(err).__name__}: {err}); "
            "the archive is damaged: download it again"
        ) from None


def _decode(data: bytes, where: str) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ValueError(f"{where} is no text (byte {err.start}: {err.reason})") from None


def _iter_texts(source: Path):
    if source.is_dir():
        for p in sorted(source.rglob("*_tripod_job*.txt")):
            try:
                data = p.read_bytes()
            except OSError as err:
                raise ValueError(f"cannot read {p}: {err.strerror}") from None
            yield p.relative_to(source).as_posix(), _decode(data, str(p))
        return
    try:
        zf = zipfile.ZipFile(source)
    except (zipfile.BadZipFile, OSError) as err:
        raise ValueError(f"{source} is neither a folder nor a zip archive ({err})") from None
    with zf:
        for info in zf.infolist():
            if info.filename.endswith(".txt") and "_tripod_job" in info.filename:
                where = f"{source}: {info.filename}"
                yield info.filename, _decode(_member(zf, info, source), where)


def _rough1_from(source: Path) -> bytes | None:
    if source.is_dir():
        hits = sorted(source.rglob("rough1.ppm"))
        return hits[0].read_bytes() if hits else None
    with zipfile.ZipFile(source) as zf:
        for info in zf.infolist():
            if info.filename.endswith("/rough1.ppm"):
                return _member(zf, info, source)
    return None


def download(out_dir: str | Path | None = None, url: str | None = None) -> list[Path]:
    """Fetch the repository's archive at :data:`THESIS_COMMIT` (``$THESIS_ORIGINAL_URL`` or
    ``url`` overrides the address) and convert it (:func:`convert_archive`)."""
    import tempfile
    import urllib.request

    url = url or os.environ.get("THESIS_ORIGINAL_URL", "").strip() or _DEFAULT_URL
    out_dir = Path(out_dir) if out_dir is not None else data_dir() / "thesis_runs"
    with tempfile.TemporaryDirectory() as tmp:
        target = Path(tmp) / "archive.zip"
        try:
            with urllib.request.urlopen(url, timeout=60) as resp, open(target, "wb") as fh:
                h = hashlib.sha256()
                while chunk := resp.read(1 << 20):
                    fh.write(chunk)
                    h.update(chunk)
        except OSError as err:
            raise ConnectionError(f"cannot download {url}: {err}") from None
        print(f"downloaded {target.stat().st_size / 1e6:.0f} MB, sha256 {h.hexdigest()}")
        return convert_archive(target, out_dir)
