"""Process lifetime: children that die with their parent, workers that never re-run a script.

Two promises of the project live here, for every process it starts:

- **Nothing outlives its run.** :func:`watch_parent` starts a thread that notices, within
  :data:`WATCH_INTERVAL` seconds, that the process which started this one is gone (killed by
  SIGKILL, SIGTERM or SIGINT, or crashed): the runner's jobs (:mod:`thesislib.runner.job`)
  then kill their kernel and everything below it (:func:`kill_descendants`) and exit; the
  executor's pool workers (:mod:`thesislib.executor`) exit at once. A notebook's kernel already
  exits with its job (ipykernel polls its parent); the pool's resource tracker exits when the
  last of its users is gone.
- **Workers do not re-import the main module.** Python's ``spawn`` start method runs the main
  script's top level again in every worker it starts (as ``__mp_main__``): a script without an
  ``if __name__ == "__main__":`` guard then repeats its work in every worker (and deadlocks on
  the store's lock that its parent holds), and a main module without a file (``python -``, a
  heredoc) makes every worker die looking for ``<stdin>``. The executor's workers run only the
  library's own functions, so :func:`worker_context` starts them without the main module, from
  any main: a script with or without a guard, standard input, ``python -c``, a REPL, a
  notebook. Spawned processes of other pools (a Dask ``LocalCluster``'s, a user's own) still
  import the main module; for those, :func:`check_not_bootstrapping` turns library work started
  while a worker re-imports an unguarded script into a :class:`MainGuardError` naming the guard
  (within the call, not a hang), and :func:`unguarded_main_call` finds such a call in the parent
  before any worker is started.

Linux only, like the rest of the project's process handling (``/proc``, ``fcntl``).
"""

from __future__ import annotations

import ast
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from multiprocessing import context as _mp_context
from pathlib import Path

__all__ = [
    "RUNNER_PID_ENV",
    "WATCH_INTERVAL",
    "MainGuardError",
    "watch_parent",
    "descendants",
    "kill_descendants",
    "worker_context",
    "install_preparation_hook",
    "main_importable",
    "check_not_bootstrapping",
    "unguarded_main_call",
    "defined_in_main",
    "check_main_task",
]

RUNNER_PID_ENV = "THESIS_RUNNER_PID"
"""The runner's pid, set for its jobs: a job exits when its parent is no longer that process."""

WATCH_INTERVAL = 0.2
"""Seconds between two looks at the parent: how late a child notices that it is orphaned."""


class MainGuardError(RuntimeError):
    """Library work started from a main script's top level that worker processes re-run."""


# ---------------------------------------------------------------------------------------------
# Orphans
# ---------------------------------------------------------------------------------------------


def watch_parent(
    parent_pid: int, on_death: Callable[[], object], interval: float = WATCH_INTERVAL
) -> threading.Thread | None:
    """Call ``on_death()`` (once, from a daemon thread) as soon as ``parent_pid`` is no longer
    this process's parent: the parent died and this process was handed to init or a subreaper.
    When it is already gone, ``on_death()`` runs at once, in this thread (and ``None`` is
    returned). ``on_death`` should end the process (``os._exit``)."""
    if os.getppid() != parent_pid:
        on_death()
        return None

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(interval)
        on_death()

    thread = threading.Thread(target=watch, name=f"watch-parent-{parent_pid}", daemon=True)
    thread.start()
    return thread


def _proc_table() -> dict[int, tuple[int, int]]:
    """pid -> (parent pid, process group) of every process (from ``/proc``)."""
    table = {}
    for name in os.listdir("/proc"):
        if not name.isdigit():
            continue
        try:
            with open(f"/proc/{name}/stat", "rb") as fh:
                stat = fh.read()
        except OSError:  # gone meanwhile
            continue
        fields = stat[stat.rfind(b")") + 2 :].split()  # after "pid (comm) "
        table[int(name)] = (int(fields[1]), int(fields[2]))
    return table


def descendants(pid: int | None = None) -> list[int]:
    """The pids of every process below ``pid`` (default: this one), children first."""
    root = os.getpid() if pid is None else pid
    table = _proc_table()
    children: dict[int, list[int]] = {}
    for p, (ppid, _) in table.items():
        children.setdefault(ppid, []).append(p)
    out, todo = [], list(children.get(root, []))
    while todo:
        p = todo.pop(0)
        out.append(p)
        todo += children.get(p, [])
    return out


def kill_descendants(pid: int | None = None, sig: int = signal.SIGKILL, rounds: int = 3) -> int:
    """Send ``sig`` to every process below ``pid`` (default: this one) and to the process groups
    they lead (a kernel leads its own session, with its workers in it), a few rounds so that a
    child started meanwhile goes too. Returns how many processes were signalled."""
    own_group = os.getpgrp()
    hit: set[int] = set()
    for _ in range(rounds):
        pids = descendants(pid)
        if not pids:
            break
        table = _proc_table()
        groups = {table[p][1] for p in pids if p in table} & set(pids)
        for g in groups - {own_group}:
            try:
                os.killpg(g, sig)
            except OSError:
                pass
        for p in pids:
            try:
                os.kill(p, sig)
                hit.add(p)
            except OSError:
                pass
        time.sleep(0.05)
    return len(hit)


# ---------------------------------------------------------------------------------------------
# Workers without the main module
# ---------------------------------------------------------------------------------------------

_WORKER_MARK = "thesislib-worker"
_MAIN_KEYS = ("init_main_from_path", "init_main_from_name")
_PATCH: dict = {}


def main_importable() -> bool:
    """Whether a spawned process can import this process's main module as ``spawn`` does: by
    its module name (``python -m``), from its file, or not at all (``-c``, a REPL). A main
    module whose file does not exist (``python -``: ``<stdin>``) cannot."""
    main = sys.modules.get("__main__")
    if getattr(getattr(main, "__spec__", None), "name", None):
        return True
    path = getattr(main, "__file__", None)
    return path is None or os.path.isfile(path)


def install_preparation_hook() -> None:
    """Wrap ``multiprocessing.spawn.get_preparation_data`` (once): the data a spawned child
    prepares itself with names no main module when the process is one of the executor's
    workers, or when the main module cannot be imported at all (it would only crash there)."""
    from multiprocessing import spawn

    if _PATCH:
        return
    original = spawn.get_preparation_data

    def get_preparation_data(name):
        data = original(name)
        if str(name).startswith(_WORKER_MARK) or not main_importable():
            for key in _MAIN_KEYS:
                data.pop(key, None)
        return data

    get_preparation_data.__wrapped__ = original
    spawn.get_preparation_data = get_preparation_data
    _PATCH["original"] = original


class WorkerProcess(_mp_context.SpawnProcess):
    """A spawned process that starts without the main module (its name carries the mark)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.name = f"{_WORKER_MARK}-{self.name}"


class WorkerContext(_mp_context.SpawnContext):
    """``spawn``, with :class:`WorkerProcess` processes."""

    Process = WorkerProcess


def worker_context(import_main: bool = False):
    """A ``spawn`` multiprocessing context for the executor's pool: its processes start
    without importing the main module (``import_main=False``), or as ``spawn`` always does
    (needed only for a task function defined in the main script)."""
    from multiprocessing import get_context

    install_preparation_hook()
    return get_context("spawn") if import_main else WorkerContext()


def _main_file() -> str:
    main = sys.modules.get("__mp_main__") or sys.modules.get("__main__")
    return str(getattr(main, "__file__", None) or "the main script")


def check_not_bootstrapping(what: str) -> None:
    """Raise :class:`MainGuardError` when this process is a spawned worker still importing the
    main script (``spawn`` re-runs a script's top level in each worker): library work started
    there would repeat the parent's, or wait forever on a lock the parent holds."""
    from multiprocessing import current_process

    if getattr(current_process(), "_inheriting", False):
        raise MainGuardError(
            f"{what} was started while a spawned worker process re-imports {_main_file()}: "
            "multiprocessing's 'spawn' runs the main script's top level again in every worker "
            "it starts, so the work would repeat (or wait forever on a lock its parent holds). "
            'Put the script\'s main code under `if __name__ == "__main__":`'
        )


def _guard_test(test: ast.expr) -> str | None:
    """``"body"`` for ``__name__ == "__main__"``, ``"orelse"`` for ``!=``, else None."""
    if not (isinstance(test, ast.Compare) and len(test.ops) == 1 and len(test.comparators) == 1):
        return None
    sides = (test.left, test.comparators[0])
    names = [s for s in sides if isinstance(s, ast.Name) and s.id == "__name__"]
    values = [s for s in sides if isinstance(s, ast.Constant) and s.value == "__main__"]
    if not (names and values):
        return None
    return {ast.Eq: "body", ast.NotEq: "orelse"}.get(type(test.ops[0]))


def unguarded_main_call() -> tuple[str, int] | None:
    """``(file, line)`` when the current call comes from the main script's top level outside an
    ``if __name__ == "__main__":`` block, where a spawned worker that imports the main module
    would run it again; None when it does not (a guarded line, a function called later, ``-m``
    packages, ``-c``, standard input, a REPL, a notebook)."""
    main = sys.modules.get("__main__")
    name = getattr(getattr(main, "__spec__", None), "name", None) or ""
    if name == "__main__" or name.endswith(".__main__"):
        return None  # spawn does not re-import a package's __main__
    path = getattr(main, "__file__", None)
    if not path or not os.path.isfile(path):
        return None
    frame = sys._getframe(1)
    while frame is not None and not (
        frame.f_globals is vars(main) and frame.f_code.co_name == "<module>"
    ):
        frame = frame.f_back
    if frame is None:
        return None
    line = frame.f_lineno
    try:
        tree = ast.parse(Path(path).read_text(encoding="utf-8"))
    except (OSError, SyntaxError, ValueError):
        return None
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and (branch := _guard_test(node.test)):
            body = getattr(node, branch)
            if body and body[0].lineno <= line <= (body[-1].end_lineno or body[-1].lineno):
                return None
    return str(path), line


def defined_in_main(fn) -> bool:
    """Whether the task function ``fn`` (or a ``functools.partial`` of one) is defined in the
    main module."""
    fn = getattr(fn, "func", fn)  # functools.partial
    return getattr(fn, "__module__", None) == "__main__"


def check_main_task(fn) -> None:
    """A task defined in the main module: the workers must import it, so it must be a file
    whose top level does not start this map (else :class:`MainGuardError`)."""
    name = getattr(getattr(fn, "func", fn), "__qualname__", repr(fn))
    main = sys.modules.get("__main__")
    path = getattr(main, "__file__", None)
    spec = getattr(getattr(main, "__spec__", None), "name", None) or ""
    if spec == "__main__" or spec.endswith(".__main__"):
        path = f"{path} (a package's __main__, which spawn never imports)"
    if path is None or not main_importable() or not os.path.isfile(path):
        where = path or "a notebook, `python -c` or a REPL"
        raise MainGuardError(
            f"task {name} is defined in the main module ({where}), which worker processes "
            "cannot import: define it in a module (a .py file) and import it from there"
        )
    call = unguarded_main_call()
    if call is not None:
        raise MainGuardError(
            f"task {name} is defined in {call[0]}, whose top level starts this map (line "
            f'{call[1]}) outside `if __name__ == "__main__":`; the workers import that '
            "script and would run it again: put its main code under the guard"
        )
