"""One job of the runner, in a process of its own: a stage, or one notebook.

``python -m thesislib.runner.job stage NAME`` computes a stage (:data:`.needs.STAGES`) into its
cache; ``python -m thesislib.runner.job notebook PATH --out DIR --timeout S`` executes one
notebook (:func:`.execute.run_notebook`). The runner starts each job as a child process, so
notebooks running side by side never share an environment, and it reads the job's wall and
CPU time (the kernel and its worker processes included) when the child ends. A failing
notebook prints the :class:`~.execute.NotebookError` (its cell, source and traceback) and exits
with status 1.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["run_stage", "main"]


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

    start_job_log()  # this job's MuJoCo log starts empty (its kernel and workers append)
    if args.kind == "stage":
        run_stage(args.name)
        return 0
    from .execute import NotebookError, run_notebook

    try:
        run_notebook(args.path, out_dir=args.out, timeout=args.timeout)
    except NotebookError as exc:
        print(exc, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
