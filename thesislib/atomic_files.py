"""Files written whole or not at all, and the lock that serialises their writers.

:func:`atomic_write` writes a uniquely named temporary file in the target's folder, syncs it and
renames it over the target (readers see the old file or the new one, never half of one; only
while this job's run owns its outputs, :mod:`thesislib.run_token`); temporary files left by a
killed process are removed by the next write into that folder. :func:`file_lock` serialises the
writers of one result across processes. :mod:`thesislib.store` builds its cache on these.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import hashlib
import os
import re
import secrets
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import BinaryIO

from . import run_token
from .checks import ensure_folder
from .processes import check_not_bootstrapping

__all__ = ["sha256_file", "atomic_write", "atomic_write_text", "atomic_path", "file_lock"]

_TMP = re.compile(r"^\.tmp-(\d+)-[0-9a-f]+-")


def sha256_file(path: str | Path, block: int = 1 << 20) -> str:
    """Hex sha256 of a file's bytes, read in blocks."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(block), b""):
            h.update(chunk)
    return h.hexdigest()


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _clean_stale_temporaries(folder: Path) -> None:
    """Remove temporary files of processes that no longer run (a killed write's litter)."""
    try:
        names = os.listdir(folder)
    except OSError:
        return
    for name in names:
        m = _TMP.match(name)
        if m and int(m.group(1)) != os.getpid() and not _pid_alive(int(m.group(1))):
            with contextlib.suppress(OSError):
                (folder / name).unlink()


def atomic_write(path: str | Path, writer: Callable[[BinaryIO], object]) -> Path:
    """Write ``path`` all or nothing.

    ``writer(fh)`` fills a temporary file with a unique name in the same folder, which is synced
    and renamed over ``path``; on any error the temporary file is removed and an existing
    ``path`` is left as it was. Two writers of one path never share a temporary file.

    Raises
    ------
    IsADirectoryError
        If ``path`` is an existing folder.
    """
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            writer(fh)
            fh.flush()
            os.fsync(fh.fileno())
    return Path(path)


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a unique temporary path beside ``path`` for a writer that needs a file name (e.g.
    rerun's ``save``); on a normal exit it is renamed over ``path``, on an error removed.

    The temporary name is ``.tmp-<pid>-<random>-<name>`` in ``path``'s folder, so two writers
    never share one and a killed writer's file is removed by the next write into the folder.

    Under a run of the runner the rename happens only while the job's run still owns its
    outputs (:mod:`thesislib.run_token`).

    Raises
    ------
    IsADirectoryError
        If ``path`` is an existing folder (checked before anything is written).
    thesislib.run_token.RunSuperseded
        A newer run of the same notebook or stage owns the outputs (``path`` is left as it is).
    NotADirectoryError
        If ``path``'s folder, or one above it, is a regular file.
    PermissionError
        If the folder cannot be made or written to (the message names it).
    """
    path = Path(path)
    if path.is_dir():
        raise IsADirectoryError(f"cannot write {path}: it is a folder; give a file name")
    ensure_folder(path.parent, f"the folder of {path.name}")
    _clean_stale_temporaries(path.parent)
    tmp = path.with_name(f".tmp-{os.getpid()}-{secrets.token_hex(4)}-{path.name}")
    try:
        try:
            yield tmp
        except PermissionError as err:
            if err.filename is not None and Path(err.filename) == tmp:
                raise PermissionError(
                    err.errno, f"cannot write {path}: its folder is not writable", str(path)
                ) from err
            raise
        if not tmp.exists():
            raise FileNotFoundError(f"nothing was written for {path} (temporary {tmp.name})")
        run_token.replace(tmp, path)  # only while this job's run owns its outputs
    finally:
        if tmp.exists():
            tmp.unlink()


def atomic_write_text(path: str | Path, text: str) -> Path:
    """:func:`atomic_write` of a UTF-8 text."""
    return atomic_write(path, lambda fh: fh.write(text.encode("utf-8")))


@contextlib.contextmanager
def file_lock(path: str | Path) -> Iterator[None]:
    """Hold an exclusive lock on ``<folder>/.locks/<name>.lock`` (waits for another holder).

    Raises
    ------
    NotADirectoryError
        ``.locks`` (or a folder above it) is a regular file.
    thesislib.processes.MainGuardError
        Called while a spawned worker process re-imports an unguarded main script.
    PermissionError
        The lock cannot be created: the folder is read-only (reading needs no lock; writing
        there does). The message names the folder.
    """
    path = Path(path)
    check_not_bootstrapping(f"computing {path.name}")  # (its parent may hold this very lock)
    lock_dir = ensure_folder(path.parent / ".locks", "the store's lock folder")
    lock = lock_dir / f"{path.name}.lock"
    try:
        fh = open(lock, "a+b")  # noqa: SIM115 - closed below
    except PermissionError as err:
        raise PermissionError(
            err.errno,
            f"cannot lock {lock}: {lock_dir} is not writable (a read-only data folder can be "
            "read, not written: point THESIS_DATA_DIR at a writable folder to compute and store "
            "results)",
            str(lock),
        ) from None
    except OSError as err:
        if err.errno != errno.EROFS:
            raise
        raise PermissionError(
            err.errno, f"cannot lock {lock}: {lock_dir} is on a read-only file system", str(lock)
        ) from None
    with fh:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


# ---------------------------------------------------------------------------------------------
# Content hashes
# ---------------------------------------------------------------------------------------------
