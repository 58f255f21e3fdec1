"""Execute the project's notebooks headless with nbclient.

Notebooks are committed as jupytext *percent* scripts (``notebooks/NN_name.py``): plain Python
with ``# %%`` cell markers, so diffs stay readable and no stale output is ever committed. This
runner reads each one, executes it with nbclient in the ``notebooks/`` folder (so relative paths
work), with a timeout per cell, and writes the executed copy to ``build/notebooks/NN_name.ipynb``
(never over the source). A failing cell, a cell that runs past its timeout and a kernel that
dies are each reported with the notebook, the cell's number and its source (and the traceback
where there is one). The kernel talks to the runner over local IPC sockets, not TCP.

The command line skips a notebook that is up to date, as ``make`` would: one whose source, the
library's source (every file of ``thesislib/``), the scale and the ``THESIS_*`` folders are what
they were at its last successful run, and whose outputs (the figures, tables and recordings it
wrote then) are all still there with the same content. Everything a notebook shows is made by
code from data the code produced with explicit seeds, so an unchanged key means unchanged
outputs; ``--force`` executes every notebook anyway. The record of a run is
``build/notebooks/NN_name.run.json``.

Command line::

    python -m thesislib.runner notebooks/01_terrains.py [...] [--timeout 1800] [--force]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import re
import shutil
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from .config import build_dir, figures_dir, recordings_dir
from .store import atomic_write_text, sha256_file

__all__ = ["NotebookError", "run_notebook", "main"]

_ANSI = re.compile(r"\x1b\[[0-9;]*m")


class NotebookError(RuntimeError):
    """A notebook cell failed; the message holds the cell's source and traceback."""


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
        Extra environment variables for the kernel (e.g. ``{"SCALE": "quick"}``).

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    NotebookError
        If a cell raises; the message names the cell and shows its source and traceback.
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
    old_env = {k: os.environ.get(k) for k in (env or {})}
    os.environ.update(env or {})  # the kernel inherits the environment of this process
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

    client.on_cell_start = _on_cell_start
    try:
        client.execute()
    except CellTimeoutError:
        raise NotebookError(
            f"{path.name}: cell {current.get('index')} ran past the timeout of {timeout} s per "
            f"cell (raise it with --timeout)\n--- source ---\n"
            f"{current.get('cell', {}).get('source', '<unknown cell>')}"
        ) from None
    except DeadKernelError as exc:
        raise NotebookError(
            f"{path.name}: the kernel died while running cell {current.get('index')} (out of "
            f"memory, a crash in native code, or killed): {exc}\n--- source ---\n"
            f"{current.get('cell', {}).get('source', '<unknown cell>')}"
        ) from None
    except CellExecutionError as exc:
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
        raise NotebookError(
            f"{path.name}: cell {i} failed\n--- source ---\n{src}\n--- traceback ---\n{err}"
        ) from None
    finally:
        for k, v in old_env.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
        atomic_write_text(executed, nbformat.writes(nb))
        shutil.rmtree(sockets, ignore_errors=True)
    return RunResult(path, executed, time.perf_counter() - t0)


_KEY_ENV = ("SCALE", "THESIS_DATA_DIR", "THESIS_FIGURES_DIR", "THESIS_RECORDINGS_DIR",
            "THESIS_MNIST_DIR", "THESIS_BENCH_SEED")  # fmt: skip


def _library_hash() -> str:
    root = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for f in sorted(root.rglob("*")):
        if f.is_file() and f.suffix in {".py", ".xml", ".json", ".md"}:
            h.update(f.relative_to(root).as_posix().encode() + b"\0" + f.read_bytes())
    return h.hexdigest()


def run_key(path: Path, library: str) -> str:
    """What a notebook's outputs depend on: its source, the library, the scale and folders."""
    env = {k: os.environ.get(k, "") for k in _KEY_ENV}
    blob = json.dumps({"nb": sha256_file(path), "lib": library, "env": env}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()


def _snapshot(folders) -> dict[str, int]:
    out = {}
    for folder in folders:
        if folder.is_dir():
            for f in folder.rglob("*"):
                if f.is_file() and not f.name.startswith("."):
                    out[str(f)] = f.stat().st_mtime_ns
    return out


def _record_path(path: Path, out_dir: Path | None) -> Path:
    return (out_dir or build_dir() / "notebooks") / f"{path.stem}.run.json"


def up_to_date(path: Path, key: str, out_dir: Path | None = None) -> bool:
    """True when the last successful run of ``path`` had ``key`` and its outputs are intact."""
    rec = _record_path(path, out_dir)
    try:
        doc = json.loads(rec.read_text())
    except (OSError, ValueError):
        return False
    if not isinstance(doc, dict) or doc.get("key") != key or not doc.get("outputs"):
        return False
    return all(Path(f).is_file() and sha256_file(f) == sha for f, sha in doc["outputs"].items())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("notebooks", nargs="+", type=Path)
    parser.add_argument("--timeout", type=int, default=3600, help="seconds per cell")
    parser.add_argument("--out", type=Path, default=None, help="folder for executed copies")
    parser.add_argument("--force", action="store_true", help="execute up-to-date notebooks too")
    args = parser.parse_args(argv)
    scale = os.environ.get("SCALE", "quick")
    library = _library_hash()
    watched = [figures_dir(), recordings_dir()]
    for nb in args.notebooks:
        key = run_key(nb, library) if nb.is_file() else ""
        if not args.force and key and up_to_date(nb, key, args.out):
            print(f"[runner] {nb} (SCALE={scale}): up to date, skipped (--force to run)")
            continue
        print(f"[runner] {nb} (SCALE={scale}) ...", flush=True)
        before = _snapshot(watched)
        try:
            res = run_notebook(nb, out_dir=args.out, timeout=args.timeout)
        except NotebookError as exc:
            print(exc, file=sys.stderr)
            return 1
        after = _snapshot(watched)
        outputs = {f: sha256_file(f) for f, t in after.items() if before.get(f) != t}
        atomic_write_text(
            _record_path(nb.resolve(), args.out),
            json.dumps({"key": key, "outputs": outputs, "seconds": res.seconds}, indent=1),
        )
        print(f"[runner] {nb}: done in {res.seconds:.1f} s -> {res.executed}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
