"""The one store: atomic writes, checksums, and every cached result keyed by what produced it.

Every file the project writes goes through :func:`atomic_write` (a uniquely named temporary file
in the target's folder, synced and renamed over the target: readers see the old file or the new
one, never half of one; temporary files left by a killed process are removed by the next write
into that folder). Every expensive result is cached with :func:`cached`, as one ``.npz`` (arrays,
no pickle) plus one ``.json`` (the configuration, the content hashes of the inputs, the format
version, the result's metadata and a hash over all of it), named by a key over the
configuration, the input hashes and the version: change any of them and the result is computed
anew, never silently reused. A stored entry that is corrupt, truncated, edited or foreign is
refused with :class:`StoreError` naming the file (:func:`load_entry`); :func:`cached` then warns,
recomputes and replaces it. Concurrent writers of one entry are serialised by a lock file, so a
second process waits for the first one's result instead of computing it again. A valid stored
entry is read without the lock, so a read-only (or shared) data folder can be read; computing
an entry there raises ``PermissionError`` naming the folder before any work. A target whose
folder (or one above it) is a regular file raises ``NotADirectoryError`` naming it, before
anything is written (:func:`thesislib.checks.ensure_folder`). An entry computed on a physics
profile other than lpzrobots' (the configuration names it, :func:`config_physics`) records it, and
is refused, naming both profiles, when it is read as another profile's.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import re
import warnings
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from .atomic_files import atomic_path, atomic_write, atomic_write_text, file_lock, sha256_file

__all__ = [
    "StoreError",
    "Entry",
    "sha256_file",
    "atomic_write",
    "atomic_write_text",
    "atomic_path",
    "fingerprint",
    "arrays_hash",
    "entry_key",
    "config_physics",
    "entry_path",
    "save_entry",
    "load_entry",
    "cached",
    "file_lock",
]

STORE_FORMAT = "thesislib.store/1"
T = TypeVar("T")


class StoreError(RuntimeError):
    """A stored file is corrupt, truncated, edited, foreign or stale (the message names it)."""


def _canonical(obj: Any) -> Any:
    """A JSON-able canonical form of configs: dataclasses, mappings, sequences, arrays, scalars."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {
            "__type__": type(obj).__name__,
            **{f.name: _canonical(getattr(obj, f.name)) for f in dataclasses.fields(obj)},
        }
    if isinstance(obj, Mapping):
        return {str(k): _canonical(v) for k, v in sorted(obj.items(), key=lambda kv: str(kv[0]))}
    if isinstance(obj, np.ndarray):
        return {"__array__": arrays_hash({"a": obj})}
    if isinstance(obj, list | tuple):
        return [_canonical(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, float) and not np.isfinite(obj):
        return repr(obj)
    if obj is None or isinstance(obj, bool | int | float | str):
        return obj
    if isinstance(obj, Path):
        return str(obj)
    if callable(obj):
        return f"{getattr(obj, '__module__', '')}.{getattr(obj, '__qualname__', repr(obj))}"
    fp = getattr(obj, "fingerprint", None)
    if callable(fp):
        return {"__fingerprint__": fp()}
    raise TypeError(f"cannot fingerprint {type(obj).__name__} {obj!r}")


def fingerprint(obj: Any) -> str:
    """sha256 (hex) of an object's canonical content: configs, arrays, objects with a
    ``fingerprint()`` method (networks, datasets), and nestings of these."""
    text = json.dumps(_canonical(obj), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def arrays_hash(arrays: Mapping[str, np.ndarray]) -> str:
    """sha256 over every array's name, dtype, shape and bytes, in name order."""
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}|{a.dtype.str}|{a.shape}|".encode())
        h.update(a.reshape(-1).view(np.uint8))  # the bytes of tobytes(), without a copy
    return h.hexdigest()


# ---------------------------------------------------------------------------------------------
# Entries: one npz + one json
# ---------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Entry:
    """A stored result: ``arrays`` (name -> ndarray) and ``meta`` (a JSON-able dict)."""

    arrays: dict[str, np.ndarray]
    meta: dict


def entry_key(stage: str, version: int, config: Any, inputs: Mapping[str, Any] | None) -> str:
    """The key of a cached result: a hash over the stage, format version, configuration and the
    content hashes of the inputs."""
    spec = {
        "stage": stage,
        "version": int(version),
        "config": _canonical(config),
        "inputs": {k: fingerprint(v) for k, v in sorted((inputs or {}).items())},
    }
    return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()


DEFAULT_PHYSICS = "lpzrobots"


def config_physics(config: Any) -> str:
    """The physics profile a configuration names: the value of a ``physics`` entry anywhere in
    it (e.g. :class:`~thesislib.sim.batch.RunOptions` of a field profile, or their ``asdict``),
    else ``"lpzrobots"``, the default profile (whose configurations name none). Two different
    profiles in one configuration raise ``ValueError``."""
    found = set()

    def walk(obj):
        if isinstance(obj, dict):
            v = obj.get("physics")
            if isinstance(v, str):
                found.add(v)
            for x in obj.values():
                walk(x)
        elif isinstance(obj, list):
            for x in obj:
                walk(x)

    walk(_canonical(config))
    if len(found) > 1:
        raise ValueError(f"a configuration names two physics profiles: {sorted(found)}")
    return found.pop() if found else DEFAULT_PHYSICS


def entry_path(folder: str | Path, name: str, key: str) -> Path:
    """``<folder>/<name>-<key[:16]>.npz`` (its metadata is the ``.json`` beside it)."""
    if not re.fullmatch(r"[A-Za-z0-9_.+-]+", name):
        raise ValueError(f"entry name {name!r} must be letters, digits and _ . + -")
    return Path(folder) / f"{name}-{key[:16]}.npz"


def _seal(doc: dict) -> str:
    body = {k: v for k, v in doc.items() if k != "seal"}
    return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()


def _json_meta(meta: Any, path: Path, where: str = "meta") -> Any:
    """``meta`` as JSON data (numpy scalars and numeric arrays become numbers and lists), else a
    ``TypeError`` naming the entry, the item and its type: a set (no order to store), an object
    array, anything else JSON has no form for."""
    if isinstance(meta, Mapping):
        out = {}
        for k, v in meta.items():
            if not isinstance(k, str | int | float | bool | None):
                raise TypeError(
                    f"cannot store {path.name}: its metadata {where} has the key {k!r} "
                    f"({type(k).__name__}); JSON keys are strings (or numbers, bools, None)"
                )
            out[k if isinstance(k, str) else json.dumps(k)] = _json_meta(v, path, f"{where}[{k!r}]")
        return out
    if isinstance(meta, list | tuple):
        return [_json_meta(v, path, f"{where}[{i}]") for i, v in enumerate(meta)]
    if isinstance(meta, np.ndarray) and meta.dtype.kind in "biuf":
        return meta.tolist()
    if isinstance(meta, np.generic) and meta.dtype.kind in "biufU":
        return meta.item()
    if meta is None or isinstance(meta, bool | int | float | str):
        return meta
    kind = f"an array of dtype {meta.dtype}" if isinstance(meta, np.ndarray) else None
    raise TypeError(
        f"cannot store {path.name}: its metadata {where} is {kind or type(meta).__name__} "
        f"{meta!r:.60}; metadata must be JSON: dicts, lists, strings, numbers, bools, None "
        "(a set has no order: pass a sorted list; arrays belong in the entry's arrays)"
    )


def save_entry(
    path: str | Path,
    entry: Entry,
    *,
    stage: str,
    key: str,
    version: int,
    physics: str = DEFAULT_PHYSICS,
) -> Path:
    """Write ``entry`` as ``path`` (npz) + ``path.with_suffix('.json')``, atomically each.

    The json holds the stage, key, version, the arrays' content hash and the metadata (and the
    physics profile, when not lpzrobots'), sealed by a hash over all of it; the npz is written
    first, so a json always describes a whole npz. Metadata that JSON cannot hold (a set, an
    object array) is a ``TypeError`` naming the item, before anything is written.
    """
    path = Path(path)
    buf = io.BytesIO()
    np.savez(buf, **entry.arrays)
    data = buf.getvalue()
    doc = {
        "format": STORE_FORMAT,
        "stage": stage,
        "key": key,
        "version": int(version),
        "arrays": {k: [str(a.dtype), list(a.shape)] for k, a in sorted(entry.arrays.items())},
        "arrays_sha256": arrays_hash(entry.arrays),
        "npz_sha256": hashlib.sha256(data).hexdigest(),
        "meta": _json_meta(entry.meta, path),
    }
    if physics != DEFAULT_PHYSICS:  # (absent for lpzrobots: its entries' bytes unchanged)
        doc["physics"] = physics
    doc["seal"] = _seal(doc)
    atomic_write(path, lambda fh: fh.write(data))
    atomic_write_text(path.with_suffix(".json"), json.dumps(doc, indent=1))
    return path


def load_entry(
    path: str | Path,
    *,
    stage: str,
    key: str | None = None,
    version: int | None = None,
    physics: str | None = None,
) -> Entry:
    """Read an entry written by :func:`save_entry`, checking everything it claims (with
    ``physics``, also that it was computed on that physics profile).

    Raises
    ------
    FileNotFoundError
        If the npz or its json is missing.
    StoreError
        If either is unreadable, foreign (another format or stage, or another physics profile
        than ``physics``: the message names both), stale (another key or version), edited (the
        seal does not match) or corrupt (the arrays do not match).
    """
    path = Path(path)
    js = path.with_suffix(".json")
    for p in (path, js):
        if p.is_dir():
            raise IsADirectoryError(f"stored result {p} is a folder, not a file")
        if not p.is_file():
            raise FileNotFoundError(f"stored result {p} is missing")
    try:
        doc = json.loads(js.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise StoreError(f"cannot read {js}: {err}; delete it to recompute") from err
    if not isinstance(doc, dict) or doc.get("format") != STORE_FORMAT:
        raise StoreError(f"{js} is not a thesislib stored result ({STORE_FORMAT!r} expected)")
    if doc.get("stage") != stage:
        raise StoreError(f"{js} holds a {doc.get('stage')!r} result, not {stage!r}")
    if doc.get("seal") != _seal(doc):
        raise StoreError(f"{js} was edited after it was written (its seal does not match)")
    stored = doc.get("physics", DEFAULT_PHYSICS)
    if physics is not None and stored != physics:
        raise StoreError(
            f"{js} holds a result of the {stored!r} physics profile, not of {physics!r}: "
            "results of one profile are never read as another's"
        )
    if key is not None and doc.get("key") != key:
        raise StoreError(f"{js} is stale: it was made from another configuration or input")
    if version is not None and doc.get("version") != version:
        raise StoreError(f"{js} has format version {doc.get('version')}, expected {version}")
    try:
        data = path.read_bytes()
        if hashlib.sha256(data).hexdigest() != doc.get("npz_sha256"):
            raise StoreError(f"{path} is corrupt or truncated (its sha256 differs from {js.name})")
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except StoreError:
        raise
    except Exception as err:  # zipfile.BadZipFile, ValueError, OSError, EOFError
        raise StoreError(f"cannot read {path}: {err}; delete it to recompute") from err
    if arrays_hash(arrays) != doc.get("arrays_sha256"):
        raise StoreError(f"{path}: the arrays do not match their recorded content hash")
    return Entry(arrays=arrays, meta=doc.get("meta", {}))


def cached(
    folder: str | Path,
    name: str,
    *,
    stage: str,
    version: int,
    config: Any,
    compute: Callable[[], T],
    encode: Callable[[T], Entry],
    decode: Callable[[Entry], T],
    inputs: Mapping[str, Any] | None = None,
    refresh: bool = False,
) -> T:
    """Return the stored result for (stage, version, config, inputs), computing it if needed.

    Parameters
    ----------
    folder, name : the entry lives at ``<folder>/<name>-<key>.npz`` (+ ``.json``).
    stage : str
        What kind of result (e.g. ``"pruning"``); a file of another stage is refused.
    version : int
        Format version of the result: bump it when the computation or encoding changes.
    config : any
        Everything that determines the result besides the inputs (dataclasses, dicts, scalars).
    compute : callable
        Makes the result when it is not stored (or ``refresh``).
    encode, decode : callables
        Result -> :class:`Entry` and back.
    inputs : mapping, optional
        Inputs whose *content* the result depends on (arrays, networks, datasets; hashed with
        :func:`fingerprint`).
    refresh : bool
        Recompute and replace even when a valid entry exists.

    Notes
    -----
    A valid entry is returned as it is. A corrupt or edited one triggers a warning naming it,
    then a recomputation. The new result is written only after ``compute`` returned, so a
    failed run never replaces a stored one. Two processes computing the same entry at once are
    serialised: the second waits and reads the first one's result. A valid entry is read
    without the lock, so a read-only folder can be read; computing an entry into one raises
    ``PermissionError`` naming it before ``compute`` runs.
    """
    key = entry_key(stage, version, config, inputs)
    path = entry_path(folder, name, key)
    physics = config_physics(config)
    if not refresh and path.exists() and path.with_suffix(".json").exists():
        # a valid entry needs no lock (entries are replaced atomically): read-only folders work
        try:
            return decode(load_entry(path, stage=stage, key=key, version=version, physics=physics))
        except (StoreError, KeyError, ValueError, OSError):
            pass  # damaged, or being replaced: checked again under the lock
    with file_lock(path):
        if not refresh and path.exists() and path.with_suffix(".json").exists():
            try:
                return decode(
                    load_entry(path, stage=stage, key=key, version=version, physics=physics)
                )
            except (StoreError, KeyError, ValueError) as err:
                warnings.warn(f"recomputing {path}: {err}", RuntimeWarning, stacklevel=2)
        result = compute()
        save_entry(path, encode(result), stage=stage, key=key, version=version, physics=physics)
        return result
