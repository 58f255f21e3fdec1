"""Where MuJoCo's own log goes: ``build/mujoco.log``, not ``MUJOCO_LOG.TXT`` beside the caller.

MuJoCo writes every warning (e.g. "Nan, Inf or huge value in QACC ... The simulation is
unstable") to ``MUJOCO_LOG.TXT`` in the process's working folder and prints it on the C
stdout. A notebook's kernel works in ``notebooks/``, so a run that went unstable left a stray
``notebooks/MUJOCO_LOG.TXT`` and a raw line in a cell's output that says neither which run it
was nor that the run was dropped. The simulation detects those runs itself, drops them and
counts them per reason (:data:`thesislib.sim.DROP_REASONS`, ``"unstable"``), and the notebook
that simulates says so; MuJoCo's text goes to a file of the build folder instead
(:func:`route_mujoco_log`, called when :mod:`thesislib.sim` is imported, in every process that
simulates: the runner's jobs, kernels and worker processes), one per runner job
(:func:`mujoco_log_path`), and the report shows, per notebook, how many lines MuJoCo wrote
(:func:`mujoco_log_lines`).
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = [
    "MUJOCO_LOG",
    "route_mujoco_log",
    "mujoco_log_path",
    "mujoco_log_lines",
    "job_mujoco_log",
    "start_job_log",
]

MUJOCO_LOG = "mujoco.log"
"""The log's file name in the build folder (``$THESIS_BUILD_DIR``, else ``build/``)."""


def mujoco_log_path() -> Path:
    """Where this process's MuJoCo log goes, absolute: under the runner, beside the job's
    output log (``build/notebooks/logs/NN_name.mujoco.log``, :data:`thesislib.outputs.OUTPUT_LOG_ENV`:
    the notebook's kernel and its worker processes share the file, and the report says which
    notebook it was); else ``build/mujoco.log`` (in ``$THESIS_BUILD_DIR`` when set)."""
    from .config import build_dir
    from .outputs import OUTPUT_LOG_ENV

    job = os.environ.get(OUTPUT_LOG_ENV, "").strip()
    if job:
        return Path(job).with_suffix(".mujoco.log").resolve()
    return (build_dir() / MUJOCO_LOG).resolve()


def job_mujoco_log(logs: str | Path, name: str) -> Path:
    """The MuJoCo log of the runner's job ``name`` in its ``logs`` folder."""
    return Path(logs) / f"{name}.mujoco.log"


def start_job_log() -> None:
    """Under the runner: empty this job's MuJoCo log before the job simulates anything (the
    job process calls it first; its kernel and workers then append)."""
    from .outputs import OUTPUT_LOG_ENV

    if os.environ.get(OUTPUT_LOG_ENV, "").strip():
        mujoco_log_path().unlink(missing_ok=True)


def route_mujoco_log(path: str | Path | None = None) -> Path | None:
    """Send MuJoCo's log of this process to ``path`` (default :func:`mujoco_log_path`) and not to
    the console. Returns the path, or ``None`` when its folder cannot be made (a read-only
    checkout: MuJoCo then keeps its default, ``MUJOCO_LOG.TXT`` in the working folder)."""
    import mujoco

    path = Path(path).resolve() if path is not None else mujoco_log_path()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    config = mujoco.MjLogConfig.get()
    config.logfile = str(path)
    config.logto_file = True
    config.logto_console = False
    config.set()
    return path


def mujoco_log_lines(path: str | Path | None = None) -> list[str]:
    """The lines of MuJoCo's log (empty when there is none)."""
    path = Path(path) if path is not None else mujoco_log_path()
    try:
        text = path.read_text(errors="replace")
    except OSError:
        return []
    return [line for line in text.splitlines() if line.strip()]
