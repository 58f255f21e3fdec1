"""Run tokens: an older job never writes over a newer run's outputs.

The runner gives every job it starts a token file (``<out>/.runs/<kind>-<name>.token``) and
its run's id; the job writes that id into the file when it starts (:func:`claim_run`), so a
newer run of the same notebook or stage replaces the older one's claim. From then on every
file the job, its kernel and the kernel's workers write through the store
(:func:`thesislib.store.atomic_path`: every writer of the project) is renamed into place only
while the file still holds the job's id, checked and renamed under the token file's lock
(:func:`replace`); otherwise the rename is refused with :class:`RunSuperseded` and the new file
is dropped. A job that dies half-way, or that a killed runner left behind, can thus never put
its old tables, figures or executed notebook over those of a run started after it, whether or
not it is still alive when that run ends (the runner's jobs also die with it:
:mod:`thesislib.processes`).

The job's claim reaches its kernel and workers through the environment
(:data:`TOKEN_FILE_ENV`, :data:`TOKEN_ENV`); :func:`owning` sets it for one block of this
process (the runner's own records). Without either, writes are not checked.
"""

from __future__ import annotations

import contextlib
import contextvars
import fcntl
import os
import secrets
from collections.abc import Iterator
from pathlib import Path

__all__ = [
    "TOKEN_FILE_ENV",
    "TOKEN_ENV",
    "RUN_DIR_ENV",
    "RUN_ID_ENV",
    "RunSuperseded",
    "new_token",
    "claim_run",
    "release_run",
    "current_owner",
    "owning",
    "replace",
]

TOKEN_FILE_ENV = "THESIS_RUN_TOKEN_FILE"
"""A job's token file (set by the job for itself, its kernel and their workers)."""
TOKEN_ENV = "THESIS_RUN_TOKEN"
"""The token a job's writes must find in its token file."""
RUN_DIR_ENV = "THESIS_RUN_DIR"
"""The runner's folder of token files (``<out>/.runs``), one per notebook or stage."""
RUN_ID_ENV = "THESIS_RUN_ID"
"""The runner's run id, which each of its jobs claims its token file with."""

_OWNER: contextvars.ContextVar[tuple[Path, str] | None] = contextvars.ContextVar(
    "thesislib_run_owner", default=None
)


class RunSuperseded(RuntimeError):
    """A newer run owns these outputs: this (older) job may no longer write them."""


def new_token() -> str:
    """A fresh run id (random, 128 bits)."""
    return secrets.token_hex(16)


@contextlib.contextmanager
def _locked(token_file: Path) -> Iterator[None]:
    lock = token_file.with_name(token_file.name + ".lock")
    fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # (drops the lock)


def _read(token_file: Path) -> str | None:
    try:
        return token_file.read_text().strip() or None
    except (FileNotFoundError, NotADirectoryError):
        return None


def _write(token_file: Path, token: str) -> None:
    tmp = token_file.with_name(f".tmp-{os.getpid()}-{secrets.token_hex(4)}-{token_file.name}")
    try:
        tmp.write_text(token + "\n")
        os.replace(tmp, token_file)
    finally:
        tmp.unlink(missing_ok=True)


def claim_run(token_file: str | Path, token: str) -> str:
    """Make ``token`` the owner of the outputs that ``token_file`` guards (a newer run's claim
    replaces an older one's); returns ``token``. The folder is made if missing."""
    from .checks import ensure_folder

    token_file = Path(token_file)
    ensure_folder(token_file.parent, "the run tokens' folder")
    with _locked(token_file):
        _write(token_file, token)
    return token


def release_run(token_file: str | Path, token: str) -> bool:
    """Give up the claim of ``token`` (a job that is abandoned: nothing it still has in flight
    may land), unless a newer run owns the file already; True when it was still ours."""
    token_file = Path(token_file)
    with contextlib.suppress(OSError), _locked(token_file):
        if _read(token_file) == token:
            _write(token_file, f"released-{token}")
            return True
    return False


def current_owner() -> tuple[Path, str] | None:
    """The (token file, token) this process writes under: :func:`owning`'s, else the
    environment's (a job's kernel and workers), else None (writes are not checked)."""
    owner = _OWNER.get()
    if owner is not None:
        return owner
    file, token = os.environ.get(TOKEN_FILE_ENV, ""), os.environ.get(TOKEN_ENV, "")
    return (Path(file), token) if file and token else None


@contextlib.contextmanager
def owning(token_file: str | Path, token: str) -> Iterator[None]:
    """Check every write of this block (this thread or task) against ``token``."""
    reset = _OWNER.set((Path(token_file), token))
    try:
        yield
    finally:
        _OWNER.reset(reset)


def replace(tmp: Path, path: Path) -> None:
    """``os.replace(tmp, path)``, but only while this process's run still owns its outputs
    (:func:`current_owner`; no owner: always).

    Raises
    ------
    RunSuperseded
        A newer run claimed the token file (or it was removed): ``path`` is left as it is.
    """
    owner = current_owner()
    if owner is None:
        os.replace(tmp, path)
        return
    token_file, token = owner
    try:
        lock = _locked(token_file)
        lock.__enter__()
    except FileNotFoundError:  # the whole folder is gone (e.g. `make clean`)
        lock = None
    try:
        holder = _read(token_file) if lock is not None else None
        if holder != token:
            if holder == f"released-{token}":
                why = "this job's run was abandoned (its runner is gone, or it was stopped)"
            else:
                who = "no run" if holder is None else f"run {holder[:12]}"
                why = (f"a newer run owns the outputs guarded by {token_file} ({who} now, this "
                       f"job's run {token[:12]}): this older job's results are dropped")  # fmt: skip
            raise RunSuperseded(f"not writing {path}: {why}")
        os.replace(tmp, path)
    finally:
        if lock is not None:
            lock.__exit__(None, None, None)
