"""The file format of a kitt_nn network: named numpy arrays plus a JSON header (no pickle).

One format, losing nothing: weights, biases, masks, initial weights and biases, input indices,
and a header with structure, transfer, seed, init, input size and the training history.
:func:`network_arrays` / :func:`network_from_arrays` map a network to named arrays (with a
name prefix, so several networks fit in one ``.npz``, as in a pruning result);
:func:`save` / :func:`load` write and read one network per file, atomically.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np

from ..store import atomic_write
from .checks import check_structure
from .transfer import get_transfer

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "NetworkFileError",
    "fingerprint",
    "network_arrays",
    "network_from_arrays",
    "save",
    "load",
]

FORMAT_NAME = "kitt_nn"
FORMAT_VERSION = 2
"""2: the header carries a sha256 over the arrays and itself (1 had none)."""
_ARRAYS = ("weights", "biases", "masks", "initial_weights", "initial_biases")


class NetworkFileError(ValueError):
    """A network file or array set is unreadable, foreign, edited or inconsistent."""


def _content_hash(meta: dict, arrays: dict[str, np.ndarray], prefix: str) -> str:
    h = hashlib.sha256(
        json.dumps({k: v for k, v in meta.items() if k != "sha256"}, sort_keys=True).encode()
    )
    for name in sorted(k for k in arrays if k.startswith(prefix) and k != f"{prefix}meta_json"):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name[len(prefix) :]}|{a.dtype.str}|{a.shape}|".encode())
        h.update(a.reshape(-1).view(np.uint8))  # the bytes of tobytes(), without a copy
    return h.hexdigest()


def fingerprint(net) -> str:
    """sha256 of what the network computes and how it was initialised: structure, transfer,
    init, seed and every array (not its training history or timings)."""
    arrays = {f"{n}_{i}": a for n in _ARRAYS for i, a in enumerate(getattr(net, n))}
    arrays["input_indices"] = net.input_indices
    meta = {
        "structure": net.structure,
        "transfer": net.transfer,
        "init": net.init,
        "seed": net.seed,
    }
    return _content_hash(meta, arrays, "")


def _meta(net) -> dict:
    return {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "structure": net.structure,
        "transfer": net.transfer,
        "seed": net.seed,
        "init": net.init,
        "n_features_original": int(net.n_features_original),
        "history": net.history,
    }


def network_arrays(net, prefix: str = "") -> dict[str, np.ndarray]:
    """``{prefix + name: array}`` for everything ``net`` holds (header as ``meta_json`` bytes)."""
    arrays = {}
    for name in _ARRAYS:
        for i, a in enumerate(getattr(net, name)):
            arrays[f"{prefix}{name}_{i}"] = a
    arrays[f"{prefix}input_indices"] = net.input_indices
    meta = _meta(net)
    meta["sha256"] = _content_hash(meta, arrays, prefix)
    arrays[f"{prefix}meta_json"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    return arrays


def network_from_arrays(cls, arrays, prefix: str = "", source: str = ""):
    """The ``cls`` network stored by :func:`network_arrays` in the mapping ``arrays``.

    Raises
    ------
    NetworkFileError (a ValueError)
        When the arrays are not a kitt_nn network, were edited (the header's sha256 does not
        match), hold non-finite values or are inconsistent (``source`` names the file).
    """
    where = source or "arrays"
    key = f"{prefix}meta_json"
    if key not in arrays:
        raise NetworkFileError(f"{where} is not a kitt_nn network file (no {key} entry)")
    try:
        meta = json.loads(np.asarray(arrays[key]).tobytes().decode())
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise NetworkFileError(f"{where}: corrupt kitt_nn header: {exc}") from exc
    if (
        not isinstance(meta, dict)
        or meta.get("format") != FORMAT_NAME
        or meta.get("version") != FORMAT_VERSION
    ):
        raise NetworkFileError(
            f"{where}: unsupported format {meta.get('format')!r} version {meta.get('version')!r}"
            f" (expected {FORMAT_NAME!r} version {FORMAT_VERSION}); save the network again"
        )
    try:
        n_layers = len(meta["structure"]) - 1
    except (KeyError, TypeError) as exc:
        raise NetworkFileError(f"{where}: header lacks a valid structure ({exc})") from None
    names = [f"{prefix}{n}_{i}" for n in _ARRAYS for i in range(n_layers)]
    missing = [n for n in [*names, f"{prefix}input_indices"] if n not in arrays]
    if missing:
        raise NetworkFileError(f"{where}: missing array {missing[0]!r}")
    if meta.get("sha256") != _content_hash(meta, arrays, prefix):
        raise NetworkFileError(
            f"{where}: the network's arrays or header (structure, transfer, ...) were changed "
            "after it was saved (its sha256 does not match)"
        )
    net = object.__new__(cls)
    net.structure = check_structure(meta["structure"])
    net.transfer = meta["transfer"]
    net._transfer = get_transfer(net.transfer)
    net.seed = int(meta["seed"])
    net.init = meta.get("init", "normal")
    net.n_features_original = int(meta["n_features_original"])
    net.history = list(meta["history"])
    L = len(net.structure) - 1
    try:
        for name in _ARRAYS:
            setattr(net, name, [arrays[f"{prefix}{name}_{i}"] for i in range(L)])
        net.input_indices = arrays[f"{prefix}input_indices"]
    except KeyError as exc:
        raise NetworkFileError(f"{where}: missing array {exc}") from None
    for i in range(L):
        shape = (net.structure[i], net.structure[i + 1])
        for name in ("weights", "masks", "initial_weights"):
            if getattr(net, name)[i].shape != shape:
                raise NetworkFileError(
                    f"{where}: {name}_{i} has shape {getattr(net, name)[i].shape}"
                )
        for name in ("biases", "initial_biases"):
            if getattr(net, name)[i].shape != shape[1:]:
                raise NetworkFileError(
                    f"{where}: {name}_{i} has shape {getattr(net, name)[i].shape}"
                )
        if net.masks[i].dtype != bool:
            raise ValueError(f"{where}: masks_{i} is not boolean")
        if np.any(net.weights[i][~net.masks[i]] != 0):
            raise NetworkFileError(f"{where}: removed synapses with non-zero weights in layer {i}")
        for name in _ARRAYS[:2] + _ARRAYS[3:]:
            if not np.isfinite(getattr(net, name)[i]).all():
                raise NetworkFileError(f"{where}: {name}_{i} holds NaN or infinite values")
    if net.input_indices.shape != (net.structure[0],):
        raise NetworkFileError(f"{where}: input_indices has shape {net.input_indices.shape}")
    return net


def save(net, path: str | os.PathLike) -> Path:
    """Write ``net`` to one ``.npz`` file, atomically; returns the path (``.npz`` appended)."""
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_name(path.name + ".npz")
    arrays = network_arrays(net)
    return atomic_write(path, lambda fh: np.savez(fh, **arrays))


def load(cls, path: str | os.PathLike):
    """Read a ``cls`` network written by :func:`save` (exact round trip)."""
    path = Path(path)
    if not path.exists() and path.with_name(path.name + ".npz").exists():
        path = path.with_name(path.name + ".npz")
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except FileNotFoundError:
        raise
    except Exception as exc:  # BadZipFile, EOFError, OSError, ValueError: truncated or foreign
        raise NetworkFileError(
            f"{path} is not a readable kitt_nn network file ({type(exc).__name__}: {exc}); "
            "it may be truncated or another kind of file"
        ) from exc
    return network_from_arrays(cls, data, source=str(path))
