"""One job of the runner, in a process of its own: a stage, or one notebook.

``python -m thesislib.runner.job stage NAME`` computes a stage (:data:`.needs.STAGES`) into its
cache; ``python -m thesislib.runner.job notebook PATH --out DIR --timeout S`` executes one
notebook (:func:`.execute.run_notebook`). The runner starts each job as a child process, so
notebooks running side by side never share an environment, and it reads the job's wall and
CPU time (the kernel and its worker processes included) when the child ends. A failing
notebook prints the :class:`~.execute.NotebookError` (its cell, source and traceback) and exits
with status 1.

A job takes its work with it. Started by the runner (``$THESIS_RUNNER_PID``), it watches the
runner (:func:`thesislib.processes.watch_parent`): when the runner is gone, however it died,
and on SIGTERM or SIGINT, the job gives up its run token, kills its kernel and everything the
kernel started (pool workers, their resource tracker) and exits, within a fraction of a second.
It also claims its run token first (``$THESIS_RUN_DIR``, ``$THESIS_RUN_ID``:
:mod:`thesislib.run_token`), so that even a job that somehow survives its runner can never
write over the outputs of a newer run of the same notebook or stage: it exits with
:data:`SUPERSEDED` instead.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
from pathlib import Path

__all__ = ["SUPERSEDED", "run_stage", "main"]

SUPERSEDED = 3
"""Exit status of a job whose outputs a newer run owns (it wrote nothing more)."""

_CLAIM: dict = {}
_ABANDONED: list = []


def _abandon(reason: str, status: int = 1) -> None:
    """Give up the run: release the token, kill the kernel and all below, exit now."""
    from ..processes import kill_descendants
    from ..run_token import release_run
    from .execute import abandon_kernels

    _ABANDONED.append(reason)
    if _CLAIM:
        release_run(_CLAIM["file"], _CLAIM["token"])  # nothing still in flight may land
    kill_descendants()
    abandon_kernels()
    try:
        print(f"[job {os.getpid()}] {reason}: stopped its kernel and workers", file=sys.stderr,
              flush=True)  # fmt: skip
    finally:
        os._exit(status)


def _take_the_run(kind: str, name: str) -> None:
    """Claim the run token and tie this job's life to the runner's (module docstring)."""
    from ..processes import RUNNER_PID_ENV, watch_parent
    from ..run_token import RUN_DIR_ENV, RUN_ID_ENV, TOKEN_ENV, TOKEN_FILE_ENV, claim_run

    folder, token = os.environ.get(RUN_DIR_ENV, ""), os.environ.get(RUN_ID_ENV, "")
    if folder and token:
        file = Path(folder) / f"{kind}-{name}.token"
        claim_run(file, token)
        _CLAIM.update(file=file, token=token)
        os.environ[TOKEN_FILE_ENV], os.environ[TOKEN_ENV] = str(file), token  # kernel, workers

    def stop(signum, *_):
        _abandon(signal.Signals(signum).name, 128 + signum)

    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, stop)
    from .execute import on_signal

    on_signal(stop)  # (nbclient replaces the handlers while a notebook runs)
    runner = os.environ.get(RUNNER_PID_ENV, "").strip()
    if runner.isdigit():
        watch_parent(int(runner), lambda: _abandon("the runner is gone"))


def _sweep(scale) -> None:
    from ..sim import generate_sweep

    generate_sweep(scale, progress=True)


def _datasets(scale) -> None:
    from ..features import build_datasets

    build_datasets(scale=scale.name, progress=True)


def _mnist(scale) -> None:
    from ..xor_mnist import load_mnist

    load_mnist(scale.mnist_train, scale.mnist_val, scale.mnist_test)  # sha256-checked


def _realistic_runs(scale) -> None:
    from ..experiments.online.data import online_budget, realistic_runs

    # exactly the call of notebook 11, so that it finds the result in the store
    realistic_runs(online_budget(scale).runs_per_terrain, seed=0, progress=True)


_RUN = {
    "sweep": _sweep,
    "datasets": _datasets,
    "mnist": _mnist,
    "realistic_runs": _realistic_runs,
}


def run_stage(name: str) -> None:
    """Compute stage ``name`` at the scale of ``$SCALE`` (a no-op when its cache is complete).

    Raises
    ------
    ValueError
        For an unknown stage.
    """
    from ..config import get_scale
    from .needs import STAGES

    if name not in STAGES:
        raise ValueError(f"unknown stage {name!r}: choose one of {sorted(STAGES)}")
    _RUN[name](get_scale())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m thesislib.runner.job")
    sub = parser.add_subparsers(dest="kind", required=True)
    st = sub.add_parser("stage")
    st.add_argument("name")
    nb = sub.add_parser("notebook")
    nb.add_argument("path", type=Path)
    nb.add_argument("--out", type=Path, default=None)
    nb.add_argument("--timeout", type=int, default=3600)
    args = parser.parse_args(argv)
    from ..mujoco_log import start_job_log
    from ..run_token import RunSuperseded

    _take_the_run(args.kind, args.name if args.kind == "stage" else args.path.stem)
    start_job_log()  # this job's MuJoCo log starts empty (its kernel and workers append)
    try:
        if args.kind == "stage":
            run_stage(args.name)
            return 0
        from .execute import NotebookError, run_notebook

        try:
            run_notebook(args.path, out_dir=args.out, timeout=args.timeout)
        except NotebookError as exc:
            print(exc, file=sys.stderr)
            return 1
    except RunSuperseded as exc:
        if not _ABANDONED:  # (abandoned: the process is about to end, it said why)
            print(f"stopped, nothing more written: {exc}", file=sys.stderr)
        return SUPERSEDED
    return 0


if __name__ == "__main__":
    sys.exit(main())
