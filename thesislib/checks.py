"""Checks of the parameters every stage shares: seeds, counts, numbers, arrays, names, folders.

One helper per kind of parameter, so a bad value gives the same clear error (naming the
parameter, the value and what to pass) wherever it enters: :func:`check_seed`,
:func:`check_count`, :func:`check_number`, :func:`check_vector`, :func:`check_array`,
:func:`check_names`, :func:`check_index`, :func:`check_type` and :func:`env_count` raise
``ValueError`` / ``TypeError``. Bools are not numbers here (``seed=True`` is a mistake, not
seed 1, ``voltage=True`` not 1 V), any numpy number is one (``np.float32(18.5)``), a float is
never truncated to an int, NaN and infinity are refused wherever a number is meant (an array's
NaN too: it would pass every comparison silently), and a string is never read as a sequence of
its letters (``terrains="ice"``).

Folders: :func:`check_folder_path` (a path whose folder, or one above it, is a regular file
raises ``NotADirectoryError`` naming it), :func:`check_existing_folder` (a folder to read:
``FileNotFoundError`` / ``NotADirectoryError``) and :func:`ensure_folder` (a folder to write
into, made if missing: ``NotADirectoryError`` / ``PermissionError`` naming it), used by every
writer of the project (:func:`thesislib.store.atomic_path`) and by the configured folders
(:mod:`thesislib.config`); :func:`check_writable_folder` (a folder this process can write into,
tried with a file before any work: ``PermissionError`` naming it).
"""

from __future__ import annotations

import errno
import math
import numbers
import os
from pathlib import Path

import numpy as np

__all__ = [
    "check_seed",
    "check_count",
    "check_number",
    "check_vector",
    "check_array",
    "check_names",
    "check_index",
    "check_type",
    "env_count",
    "check_folder_path",
    "check_existing_folder",
    "ensure_folder",
    "check_writable_folder",
]


def _is_int(value) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool | np.bool_)


def check_seed(value, name: str = "seed", *, generator: bool = False, optional: bool = False):
    """Return ``value`` as a seed: a non-negative int (Python or numpy integer, returned as
    ``int``), or, with ``generator=True``, also a ``numpy.random.Generator`` or ``SeedSequence``
    (returned as they are); ``None`` passes with ``optional=True``.

    Raises
    ------
    ValueError
        For anything else (``1.5``, ``True``, ``"1"``, ``-1``), naming ``name``.
    """
    if value is None and optional:
        return None
    if generator and isinstance(value, np.random.Generator | np.random.SeedSequence):
        return value
    if _is_int(value) and value >= 0:
        return int(value)
    kinds = "a non-negative integer" + (
        " or a numpy.random.Generator / SeedSequence" if generator else ""
    )
    raise ValueError(
        f"{name} must be {kinds}, got {value!r} ({type(value).__name__}); "
        f"pass e.g. {name}=0 (a float or bool is not truncated to a seed)"
    )


def check_count(
    value,
    name: str,
    minimum: int = 1,
    maximum: int | None = None,
    *,
    optional: bool = False,
    hint: str = "",
) -> int | None:
    """Return ``value`` as an int in ``[minimum, maximum]`` (a Python or numpy integer, not a
    bool or a float, not even ``2.0``; ``None`` passes with ``optional=True``), else raise a
    ``ValueError`` naming ``name`` (``hint`` is appended: what the bound means)."""
    if value is None and optional:
        return None
    if _is_int(value) and value >= minimum and (maximum is None or value <= maximum):
        return int(value)
    what = "a positive integer" if minimum == 1 else f"an integer >= {minimum}"
    if maximum is not None:
        what += f" (at most {maximum})"
    msg = f"{name} must be {what}{' or None' if optional else ''}, got {value!r} "
    msg += f"({type(value).__name__})"
    raise ValueError(f"{msg}; {hint}" if hint else msg)


def check_number(
    value,
    name: str,
    minimum: float | None = None,
    maximum: float | None = None,
    hint: str = "",
    *,
    above: float | None = None,
    below: float | None = None,
) -> float:
    """Return ``value`` as a finite float in ``[minimum, maximum]`` (either bound optional;
    ``above`` / ``below``: strictly greater / less than it), else raise a ``ValueError`` naming
    ``name`` (strings, bools, None and NaN are refused; any numpy number is taken). ``hint`` is
    appended to the message (what the range means, what to pass)."""
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)
    v = float(value) if ok else math.nan
    if ok and math.isfinite(v):
        if (minimum is None or v >= minimum) and (maximum is None or v <= maximum):
            if (above is None or v > above) and (below is None or v < below):
                return v
    if minimum is not None:
        lo = f"[{minimum:g}"
    else:
        lo = f"({above:g}" if above is not None else None
    if maximum is not None:
        hi = f"{maximum:g}]"
    else:
        hi = f"{below:g})" if below is not None else None
    if lo and hi:
        where = f" in {lo}, {hi}"
    elif lo:  # one bound: "> 0", ">= 0"
        where = (" >= " if lo[0] == "[" else " > ") + lo[1:]
    elif hi:  # "<= 1", "< 1"
        where = (" <= " if hi[-1] == "]" else " < ") + hi[:-1]
    else:
        where = ""
    msg = f"{name} must be a finite number{where}, got {value!r}"
    if isinstance(value, bool | np.bool_):
        msg += " (a bool is not a number)"
    raise ValueError(f"{msg}; {hint}" if hint else msg)


def check_vector(
    value,
    name: str,
    length: int | None = None,
    minimum: float | None = None,
    maximum: float | None = None,
    hint: str = "",
) -> tuple[float, ...]:
    """Return ``value`` (a sequence or 1-D array of real numbers, ``length`` of them if given)
    as a tuple of finite floats in ``[minimum, maximum]``, else raise a ``ValueError`` naming
    ``name`` (a string, a scalar, None, a nested list, a bool or NaN is refused)."""
    n = "" if length is None else f"{length} "
    msg = f"{name} must be a sequence of {n}finite numbers"
    if minimum is not None or maximum is not None:
        lo = "-inf" if minimum is None else f"{minimum:g}"
        hi = "inf" if maximum is None else f"{maximum:g}"
        msg += f" in [{lo}, {hi}]"
    msg += f", got {value!r}"
    msg = f"{msg}; {hint}" if hint else msg
    if isinstance(value, str | bytes) or not hasattr(value, "__len__"):
        raise ValueError(msg)
    items = list(value)
    if length is not None and len(items) != length:
        raise ValueError(f"{msg} ({len(items)} values)")
    out = []
    for v in items:
        ok = isinstance(v, numbers.Real) and not isinstance(v, bool | np.bool_)
        f = float(v) if ok else math.nan
        if not math.isfinite(f) or (minimum is not None and f < minimum):
            raise ValueError(msg)
        if maximum is not None and f > maximum:
            raise ValueError(msg)
        out.append(f)
    return tuple(out)


def check_array(
    value,
    name: str,
    *,
    shape: tuple | None = None,
    ndim: int | None = None,
    finite: bool = True,
    minimum: float | None = None,
    hint: str = "",
) -> np.ndarray:
    """Return ``value`` as a float ndarray, else raise a ``ValueError`` naming ``name``: not
    numbers (a string, None, a ragged list, bools), another ``shape`` (``None`` in it: any
    length there) or ``ndim``, a NaN or infinity (``finite``: NaN passes every comparison, so a
    NaN operating point would count as "inside"), a value below ``minimum``. An ndarray that is
    already float64 is returned as it is (no copy)."""
    what = f"{name} must be an array of {'finite ' if finite else ''}numbers"
    if shape is not None:
        dims = ", ".join("n" if d is None else str(d) for d in shape)
        what += f" of shape ({dims}{',' if len(shape) == 1 else ''})"
    elif ndim is not None:
        what += f" with {ndim} dimension(s)"
    if minimum is not None:
        what += f", each >= {minimum:g}"

    def bad(detail: str):
        msg = f"{what}; got {detail}"
        raise ValueError(f"{msg}; {hint}" if hint else msg)

    if isinstance(value, str | bytes) or value is None:
        bad(f"{type(value).__name__} {value!r:.80}")
    if type(value) is np.ndarray and value.dtype == np.float64:
        a = value
    else:
        try:
            raw = np.asarray(value)
            if raw.dtype.kind in "bUSMmV":  # bools, strings, dates: not numbers
                bad(f"{type(value).__name__} of dtype {raw.dtype} {value!r:.80}")
            a = raw.astype(float, copy=False)
        except (TypeError, ValueError, OverflowError) as err:
            if str(err).startswith(what):
                raise
            bad(f"{type(value).__name__} {value!r:.80}")
    if shape is not None and (
        a.ndim != len(shape)
        or any(d is not None and d != n for d, n in zip(shape, a.shape, strict=False))
    ):
        bad(f"shape {a.shape}")
    if ndim is not None and a.ndim != ndim:
        bad(f"shape {a.shape}")
    if finite and not np.isfinite(a).all():
        bad(f"{int((~np.isfinite(a)).sum())} NaN or infinite value(s), e.g. at index "
            f"{tuple(int(i) for i in np.argwhere(~np.isfinite(a))[0])}")  # fmt: skip
    if minimum is not None and a.size and not np.nanmin(a) >= minimum:
        bad(f"a minimum of {float(np.nanmin(a))!r}")
    return a


def check_names(value, name: str, known=None, *, what: str = "names", minimum: int = 0) -> tuple:
    """Return ``value`` (a sequence of strings) as a tuple, else raise naming ``name``: a single
    string (``terrains="ice"`` is not the letters i, c, e: pass ``("ice",)``) or a scalar is a
    ``TypeError``, an item that is no string or not in ``known``, or fewer than ``minimum``
    items, a ``ValueError``."""
    if isinstance(value, str | bytes):
        raise TypeError(
            f"{name} must be a sequence of {what}, got the string {value!r}: a string is not "
            f"read as its letters; pass ({value!r},) for one"
        )
    try:
        items = tuple(value)
    except TypeError:
        raise TypeError(
            f"{name} must be a sequence of {what}, got {type(value).__name__} {value!r:.80}"
        ) from None
    for item in items:
        if not isinstance(item, str):
            raise ValueError(f"{name} must hold {what} (strings), got {item!r} in {items!r:.80}")
        if known is not None and item not in known:
            raise ValueError(f"unknown {what[:-1] if what.endswith('s') else what} {item!r} in "
                             f"{name}; known: {', '.join(known)}")  # fmt: skip
    if len(items) < minimum:
        need = f"is empty: give {what}" if not items else f"needs at least {minimum} {what}"
        raise ValueError(f"{name} {need}, got {items!r}")
    return items


def check_index(value, name: str, n: int, what: str = "") -> int:
    """Return ``value`` as an int in ``[0, n)`` (a Python or numpy integer: not a bool, a float
    such as ``1.0``, a string or None), else raise a ``ValueError`` (a number out of range) or a
    ``TypeError`` (not an integer) naming ``name``; ``what`` says what it indexes."""
    into = f" into {what}" if what else ""
    if not _is_int(value):
        raise TypeError(
            f"{name} must be an integer index{into} (0 to {n - 1}), got {value!r} "
            f"({type(value).__name__})"
        )
    if not 0 <= value < n:
        raise ValueError(f"{name} must be an index{into} from 0 to {n - 1}, got {value!r}")
    return int(value)


def check_type(value, name: str, kind: type | tuple, what: str = ""):
    """Return ``value`` if it is an instance of ``kind``, else a ``TypeError`` naming ``name``,
    the type given and ``what`` is expected (default: the class name)."""
    if isinstance(value, kind):
        return value
    if not what:
        kinds = kind if isinstance(kind, tuple) else (kind,)
        what = " or ".join(f"a {k.__name__}" for k in kinds)
    raise TypeError(f"{name} must be {what}, got {type(value).__name__} {value!r:.80}")


def env_count(variable: str, default: int, what: str) -> int:
    """A positive integer from the environment variable ``variable`` (unset or empty:
    ``default``); anything else raises a ``ValueError`` naming the variable and what to set.
    ``what`` says what the number counts (for the message)."""
    raw = os.environ.get(variable, "").strip()
    if not raw:
        return default
    try:
        n = int(raw)
    except ValueError:
        n = 0
    if n < 1:
        raise ValueError(
            f"{variable}={raw!r} is not a positive integer: set it to the number of {what} "
            f"(e.g. {variable}=2) or unset it to use {default}"
        )
    return n


# ---------------------------------------------------------------------------------------------
# Folders
# ---------------------------------------------------------------------------------------------


def _blocking_file(path: Path) -> Path | None:
    """The first of ``path`` and its parents that exists and is not a folder, if any."""
    for p in (path, *path.parents):
        try:
            if p.exists():
                return None if p.is_dir() else p
        except OSError:  # e.g. a parent without search permission
            return None
    return None


def check_folder_path(path, what: str = "folder") -> Path:
    """``path`` as a ``Path`` to a folder that exists or can be made: neither it nor a folder
    above it is a regular file (``NotADirectoryError`` naming the file and ``what`` the path
    is, e.g. ``"$THESIS_DATA_DIR"``). Nothing is created."""
    path = Path(path)
    blocking = _blocking_file(path)
    if blocking is not None:
        inside = "" if blocking == path else f" (its parent {blocking} is one)"
        why = f"{blocking} is a regular file{inside}; give a folder path"
        raise NotADirectoryError(
            errno.ENOTDIR, f"{what} {path} cannot be a folder: {why}", str(path)
        )
    return path


def check_existing_folder(path, what: str = "folder") -> Path:
    """``path`` as a ``Path`` to an existing folder to read from: ``FileNotFoundError`` when it
    does not exist, ``NotADirectoryError`` when it (or a parent) is a regular file, each
    naming the path and ``what`` it is."""
    path = check_folder_path(path, what)
    if not path.is_dir():
        raise FileNotFoundError(errno.ENOENT, f"{what} {path} does not exist", str(path))
    return path


def ensure_folder(path, what: str = "folder") -> Path:
    """Make the folder ``path`` (and its parents) if missing, to write into.

    Raises
    ------
    NotADirectoryError
        ``path`` or a folder above it is a regular file (nothing is created).
    PermissionError
        The folder cannot be made (a read-only or foreign parent); the message names it.
    """
    path = check_folder_path(path, what)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except (PermissionError, OSError) as err:
        if isinstance(err, FileExistsError | NotADirectoryError):  # a race with a file
            check_folder_path(path, what)
        if err.errno in (errno.EACCES, errno.EPERM, errno.EROFS):
            raise PermissionError(
                err.errno,
                f"cannot make {what} {path}: {err.strerror} ({err.filename}); give a folder "
                "this process may write to",
                str(path),
            ) from None
        raise
    return path


def check_writable_folder(path, what: str = "folder") -> Path:
    """``path`` as a ``Path`` to a folder this process can write into, tried by creating (and
    removing) a file in it, or in the nearest folder above it that exists when it is still to
    be made: call it before work whose result will be written there, so that a read-only
    folder fails at once and by name, not after the work. Nothing is left behind.

    Raises
    ------
    NotADirectoryError
        ``path`` or a folder above it is a regular file.
    PermissionError
        The folder (or the one it would be made in) cannot be written; the message names it.
    """
    import tempfile

    path = check_folder_path(path, what)
    probe_in = path
    while not probe_in.is_dir() and probe_in != probe_in.parent:
        probe_in = probe_in.parent
    try:
        fd, probe = tempfile.mkstemp(prefix=".probe-", dir=probe_in)
    except OSError as err:
        if err.errno not in (errno.EACCES, errno.EPERM, errno.EROFS):
            raise
        where = "" if probe_in == path else f" (it would be made in {probe_in})"
        why = f"{err.strerror}; give a folder this process may write to"
        raise PermissionError(
            err.errno, f"cannot write {what} {path}{where}: {why}", str(path)
        ) from None
    os.close(fd)
    os.unlink(probe)
    return path
