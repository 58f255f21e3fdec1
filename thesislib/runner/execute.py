"""Execute one notebook headless with nbclient, and the key that says it is up to date.

A notebook is a jupytext *percent* script (``notebooks/NN_name.py``); :func:`run_notebook`
reads it, executes it with nbclient in its folder (so relative paths work), with a timeout per
cell, and writes the executed copy to ``build/notebooks/NN_name.ipynb`` (never over the source).
A failing cell, a cell that runs past its timeout and a kernel that dies are each reported with
the notebook, the cell's number and its source (and the traceback where there is one). The
kernel talks to the runner over local IPC sockets, not TCP. An interrupted run (Ctrl-C,
SIGTERM) or one that a newer run superseded (:class:`thesislib.run_token.RunSuperseded`)
leaves the previous executed copy as it was: only a finished or failed run writes one.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from ..config import build_dir
from ..store import atomic_write_text, sha256_file
from .executed import finish_progress_bars

__all__ = [
    "on_signal",
    "abandon_kernels",
    "NotebookError",
    "RunResult",
    "run_notebook",
    "run_key",
    "up_to_date",
    "library_hash",
    "record_path",
]

_ANSI = re.compile(r"\x1b\[[0-9;]*m")


class NotebookError(RuntimeError):
    """A notebook cell failed; the message holds the cell's source and traceback."""


_LIVE: dict[int, dict] = {}  # the kernels this process runs: their socket folder, connection
_ON_SIGNAL: list = []  # set by a runner job: what SIGINT / SIGTERM do while a notebook runs


def on_signal(handler) -> None:
    """Have SIGINT and SIGTERM call ``handler(signum)`` while a notebook runs, instead of
    nbclient's own handlers (which shut the kernel down gently and record the interrupted
    cells as a failed run): a runner job abandons its run at once (:mod:`.job`)."""
    _ON_SIGNAL[:] = [handler]


def abandon_kernels() -> None:
    """Remove the socket folders and connection files of this process's kernels (for a job
    that is abandoned: its kernels are killed, no shutdown will clean them up)."""
    for live in list(_LIVE.values()):
        shutil.rmtree(live.get("sockets", ""), ignore_errors=True)
        conn = live.get("connection_file")
        if conn:
            Path(conn).unlink(missing_ok=True)


@dataclass(frozen=True)
class RunResult:
    source: Path
    executed: Path
    seconds: float


def _read(path: Path):
    import jupytext

    if path.suffix == ".ipynb":
        import nbformat

        return nbformat.read(path, as_version=4)
    return jupytext.read(path, fmt="py:percent")


def run_notebook(
    path: str | Path,
    out_dir: str | Path | None = None,
    timeout: int = 3600,
    kernel_name: str = "python3",
    env: dict[str, str] | None = None,
) -> RunResult:
    """Execute one notebook headless and write the executed copy.

    Parameters
    ----------
    path : str or Path
        A percent-format ``.py`` notebook (or an ``.ipynb``).
    out_dir : str or Path, optional
        Folder for the executed ``.ipynb`` (default ``build/notebooks``).
    timeout : int
        Seconds allowed per cell.
    kernel_name : str
        Jupyter kernel; ``python3`` is the project venv's own kernel.
    env : dict, optional
        Extra environment variables for the kernel (e.g. ``{"SCALE": "quick"}``), on top of
        this process's.

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    NotebookError
        If a cell raises; the message names the cell and shows its source and traceback.
    thesislib.run_token.RunSuperseded
        A newer run owns the notebook's outputs (under the runner): nothing more is written.
    """
    import nbformat
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError, CellTimeoutError, DeadKernelError
    from traitlets.config import Config

    path = Path(path).resolve()
    if not path.is_file():
        raise FileNotFoundError(f"notebook not found: {path}")
    out_dir = Path(out_dir) if out_dir is not None else build_dir() / "notebooks"
    out_dir.mkdir(parents=True, exist_ok=True)
    executed = out_dir / (path.stem + ".ipynb")

    nb = _read(path)
    nb.metadata["kernelspec"] = {
        "name": kernel_name,
        "display_name": "Python 3",
        "language": "python",
    }
    kernel_env = {**os.environ, **(env or {})}
    t0 = time.perf_counter()
    # IPC sockets (files beside the connection file) instead of TCP ports on localhost
    # (an absolute socket path: the kernel runs in the notebook's folder)
    sockets = tempfile.mkdtemp(prefix="thesis-kernel-")
    # (configured, not passed in: the client then owns the kernel and shuts it down)
    ipc = Config({"KernelManager": {"transport": "ipc", "ip": f"{sockets}/k"}})
    client = NotebookClient(
        nb,
        config=ipc,
        timeout=timeout,
        kernel_name=kernel_name,
        resources={"metadata": {"path": str(path.parent)}},
    )
    current: dict = {}

    def _on_cell_start(cell, cell_index):
        current.update(cell=cell, index=cell_index)

    def _on_notebook_start(notebook):
        live["connection_file"] = getattr(client.km, "connection_file", None)
        if _ON_SIGNAL:  # (nbclient installed its handlers on the loop just before this)
            import asyncio
            import signal

            loop = asyncio.get_running_loop()
            for sig in (signal.SIGINT, signal.SIGTERM):
                loop.add_signal_handler(sig, _ON_SIGNAL[0], sig)

    client.on_cell_start = _on_cell_start
    client.on_notebook_start = _on_notebook_start
    live = _LIVE.setdefault(id(client), {"sockets": sockets})
    finished = False  # False: interrupted or superseded, nothing written
    try:
        client.execute(env=kernel_env)
        finished = True
    except CellTimeoutError:
        finished = True
        raise NotebookError(
            f"{path.name}: cell {current.get('index')} ran past the timeout of {timeout} s per "
            f"cell (raise it with --timeout)\n--- source ---\n"
            f"{current.get('cell', {}).get('source', '<unknown cell>')}"
        ) from None
    except DeadKernelError as exc:
        finished = True
        raise NotebookError(
            f"{path.name}: the kernel died while running cell {current.get('index')} (out of "
            f"memory, a crash in native code, or killed): {exc}\n--- source ---\n"
            f"{current.get('cell', {}).get('source', '<unknown cell>')}"
        ) from None
    except CellExecutionError as exc:
        finished = not _superseded(nb)
        failed = next(
            (
                (i, c)
                for i, c in enumerate(nb.cells)
                if c.cell_type == "code"
                and any(o.get("output_type") == "error" for o in c.get("outputs", []))
            ),
            (None, None),
        )
        i, cell = failed
        src = cell.source if cell is not None else "<unknown cell>"
        err = _ANSI.sub("", str(exc)).split("------------------")[-1].strip()
        if not finished:
            from ..run_token import RunSuperseded

            last = err.strip().splitlines()[-1] if err.strip() else ""
            raise RunSuperseded(f"{path.name}: cell {i}: {last}") from None
        raise NotebookError(
            f"{path.name}: cell {i} failed\n--- source ---\n{src}\n--- traceback ---\n{err}"
        ) from None
    finally:
        _LIVE.pop(id(client), None)
        shutil.rmtree(sockets, ignore_errors=True)
        if finished:
            # the executed copy is a plain notebook: not paired with a script (opened in
            # JupyterLab, jupytext would otherwise write a .py beside it on save)
            nb.metadata.get("jupytext", {}).pop("formats", None)
            finish_progress_bars(nb)  # tqdm widgets -> their final text (no widget manager needed)
            atomic_write_text(executed, nbformat.writes(nb))
    return RunResult(path, executed, time.perf_counter() - t0)


def _superseded(nb) -> bool:
    """Whether a cell failed because a newer run owns the outputs (nothing more is written)."""
    return any(
        o.get("output_type") == "error" and o.get("ename") == "RunSuperseded"
        for c in nb.cells
        if c.cell_type == "code"
        for o in c.get("outputs", [])
    )


_KEY_ENV = ("SCALE", "THESIS_DATA_DIR", "THESIS_FIGURES_DIR", "THESIS_RECORDINGS_DIR",
            "THESIS_MNIST_DIR", "THESIS_BENCH_SEED")  # fmt: skip


def library_hash() -> str:
    """sha256 over the library's source files (every file of ``thesislib/`` that is code or data)."""
    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for f in sorted(root.rglob("*")):
        if f.is_file() and f.suffix in {".py", ".xml", ".json", ".md"}:
            h.update(f.relative_to(root).as_posix().encode() + b"\0" + f.read_bytes())
    return h.hexdigest()


def run_key(path: Path, library: str, upstream: tuple[str, ...] = ()) -> str:
    """What a notebook's outputs depend on: its source, the library, the scale and folders, and
    the keys of the notebooks whose outputs it reads (``upstream``)."""
    env = {k: os.environ.get(k, "") for k in _KEY_ENV}
    doc = {"nb": sha256_file(path), "lib": library, "env": env}
    if upstream:
        doc["upstream"] = list(upstream)
    blob = json.dumps(doc, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()


def record_path(path: Path, out_dir: Path | None) -> Path:
    """``build/notebooks/NN_name.run.json``: the record of a notebook's last successful run."""
    return (out_dir or build_dir() / "notebooks") / f"{path.stem}.run.json"


def up_to_date(path: Path, key: str, out_dir: Path | None = None) -> bool:
    """True when the last successful run of ``path`` had ``key`` and its outputs are intact."""
    rec = record_path(path, out_dir)
    try:
        doc = json.loads(rec.read_text())
    except (OSError, ValueError):
        return False
    if not isinstance(doc, dict) or doc.get("key") != key or not doc.get("outputs"):
        return False
    return all(Path(f).is_file() and sha256_file(f) == sha for f, sha in doc["outputs"].items())
