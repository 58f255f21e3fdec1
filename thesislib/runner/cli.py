"""``python -m thesislib.runner``: plan, run side by side, record, time, report.

Before anything runs or is written, every input is checked and named when it is wrong: each
notebook must be a percent-format ``.py`` script or a readable ``.ipynb`` (another file, a
folder, a broken notebook: an error naming it), and ``--out`` (or ``build/notebooks``) a folder
this process can write to. Each run has an id; every job claims its notebook's or stage's token
with it (:mod:`thesislib.run_token`) and the runner writes a notebook's record, the timings and
the report only while the run still owns them, so an older run never overwrites a newer one's.
SIGTERM is an interrupt like Ctrl-C: the jobs stop their kernels and workers, and a runner
killed outright takes them with it (each job watches the runner, :mod:`.job`).
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from ..checks import check_folder_path, check_writable_folder
from ..config import ROOT, build_dir
from ..processes import RUNNER_PID_ENV
from ..run_token import (
    RUN_DIR_ENV,
    RUN_ID_ENV,
    RunSuperseded,
    claim_run,
    new_token,
    owning,
    release_run,
)
from ..store import atomic_write_text, sha256_file
from .execute import library_hash, record_path, run_key, up_to_date
from .needs import PlanError, plan, read_needs
from .schedule import Outcome, job_durations, run_jobs
from .timings import timings_path

__all__ = ["main", "timings_path"]


def _positive(what: str, meaning: str):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or value < 1:
            raise argparse.ArgumentTypeError(
                f"{what} must be a positive integer ({meaning}), got {text!r}"
            )
        return value

    return parse


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m thesislib.runner",
        description="Execute the notebooks headless, side by side as their needs allow.",
    )
    p.add_argument("notebooks", nargs="+", type=Path)
    p.add_argument(
        "--jobs", "-j", type=_positive("--jobs", "notebooks at a time"), default=None,
        help="notebooks and stages at a time (default: the cores: $THESIS_CORES or the machine's)",
    )  # fmt: skip
    p.add_argument(
        "--timeout", type=_positive("--timeout", "seconds per cell; there is no 'no limit'"),
        default=3600, help="seconds per cell (default 3600)",
    )  # fmt: skip
    p.add_argument("--out", type=Path, default=None, help="folder for executed copies")
    p.add_argument("--force", action="store_true", help="execute up-to-date notebooks too")
    p.add_argument("--no-report", action="store_true", help="do not write build/report/")
    return p


class _Keys:
    """Each notebook's run key, its upstream notebooks' keys included (read from the files)."""

    def __init__(self):
        self.library = library_hash()
        self.keys: dict[Path, str] = {}

    def __call__(self, path: Path, _seen: tuple = ()) -> str:
        path = path.resolve()
        if path in self.keys:
            return self.keys[path]
        if path in _seen:
            chain = " -> ".join(p.stem for p in (*_seen, path))
            raise PlanError(f"cycle in the notebooks' needs: {chain}")
        ups = []
        for need in read_needs(path):
            sibling = path.parent / f"{need}.py"
            if sibling.is_file():
                ups.append(self(sibling, (*_seen, path)))
        self.keys[path] = run_key(path, self.library, tuple(ups))
        return self.keys[path]


def _previous(out: Path | None) -> dict:
    try:
        doc = json.loads(timings_path(out).read_text())
        return doc if isinstance(doc, dict) else {}
    except (OSError, ValueError):
        return {}


def _commit() -> str:
    try:
        sha = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True, timeout=10
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT,
            capture_output=True, text=True, timeout=10,
        ).stdout.strip()  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return (sha + (" (with uncommitted changes)" if dirty else "")) if sha else "unknown"


def _summary(rows: list[tuple[str, str, float, float]], total: float, cpu: float, cores: int):
    print("[runner] summary (wall / CPU seconds):")
    for name, status, wall, cpu_s in rows:
        print(f"[runner]   {name:32s} {status:8s} {wall:9.1f} {cpu_s:9.1f}")
    busy = cpu / (total * cores) if total > 0 else 0.0
    print(f"[runner]   {'total':32s} {'':8s} {total:9.1f} {cpu:9.1f}  "
          f"({busy:.0%} of {cores} cores busy)")  # fmt: skip


def _check_notebook(nb: Path) -> str | None:
    """What is wrong with ``nb`` as a notebook to run (None: nothing)."""
    if not nb.exists():
        return f"notebook not found: {nb}"
    if nb.is_dir():
        return f"{nb} is a folder, not a notebook"
    if nb.suffix not in (".py", ".ipynb"):
        return (f"{nb} is not a notebook: give a percent-format .py script (notebooks/NN_name.py) "
                "or an .ipynb")  # fmt: skip
    try:
        text = nb.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        return f"cannot read the notebook {nb}: {err}"
    if nb.suffix == ".ipynb":
        import nbformat

        try:
            nbformat.validate(nbformat.reads(text, as_version=4))
        except Exception as err:  # NotJSONError, ValidationError, KeyError, ...
            first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
            return f"{nb} is not a readable notebook ({type(err).__name__}: {first[:200]})"
    return None


def _check_out(out: Path | None) -> str | None:
    """What is wrong with the folder of executed copies (None: nothing)."""
    where = out if out is not None else build_dir() / "notebooks"
    what = "--out" if out is not None else "the executed notebooks' folder"
    try:
        check_writable_folder(check_folder_path(where, what), what)
    except (NotADirectoryError, PermissionError) as err:
        return str(err.strerror or err)
    return None


@contextlib.contextmanager
def _run_environment(out: Path | None):
    """The environment this run's jobs inherit (the runner's pid, the run's id and token
    folder), and SIGTERM as an interrupt like SIGINT, each releasing the run's tokens first;
    all undone afterwards. Yields (folder, run id)."""
    folder = (out or build_dir() / "notebooks") / ".runs"
    run_id = new_token()
    env = {RUNNER_PID_ENV: str(os.getpid()), RUN_DIR_ENV: str(folder), RUN_ID_ENV: run_id}
    saved = {k: os.environ.get(k) for k in env}
    os.environ.update(env)

    def interrupt(signum, frame):
        # the run is given up: nothing its jobs still have in flight may land, whatever they
        # do with the signal they get next (thesislib.run_token)
        for token_file in folder.glob("*.token"):
            release_run(token_file, run_id)
        raise KeyboardInterrupt(signal.Signals(signum).name)

    previous = {}
    with contextlib.suppress(ValueError):  # (not the main thread: left alone)
        for sig in (signal.SIGINT, signal.SIGTERM):
            if signal.getsignal(sig) is not signal.SIG_IGN:  # (ignored, e.g. by nohup: kept so)
                previous[sig] = signal.signal(sig, interrupt)
    try:
        yield folder, run_id
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def main(argv: list[str] | None = None) -> int:
    from ..cores import cores as machine_cores

    t_start = time.perf_counter()
    args = _parser().parse_args(argv)
    scale = os.environ.get("SCALE", "quick")
    try:
        cores = machine_cores()
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    n_jobs = args.jobs or cores
    problems = [p for p in map(_check_notebook, args.notebooks) if p]
    problems += [p for p in [_check_out(args.out)] if p]
    if problems:
        print("\n".join(f"error: {p}" for p in problems), file=sys.stderr)
        return 2
    notebooks = [nb.resolve() for nb in args.notebooks]
    keys = _Keys()
    folders = sorted({nb.parent for nb in notebooks})

    def available(stem: str) -> bool:  # a needed notebook not given: are its outputs current?
        for f in folders:
            if (f / f"{stem}.py").is_file():
                return up_to_date(f / f"{stem}.py", keys(f / f"{stem}.py"), args.out)
        return False

    try:  # every need checked before anything runs
        jobs = plan(notebooks, available=available)
        key_of = {nb.stem: keys(nb) for nb in notebooks}
    except (PlanError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2

    previous = _previous(args.out)
    prev_nb = previous.get("notebooks", {}) if previous.get("scale") == scale else {}
    skipped = []
    run_nb = []
    for nb in notebooks:
        if not args.force and up_to_date(nb, key_of[nb.stem], args.out):
            skipped.append(nb.stem)
        else:
            run_nb.append(nb.stem)
    # a notebook reruns when a notebook it needs reruns (its key changes with it anyway)
    changed = True
    while changed:
        changed = False
        for name in list(skipped):
            if any(n in run_nb for n in jobs[name].needs):
                skipped.remove(name)
                run_nb.append(name)
                changed = True
    for name in skipped:
        print(f"[runner] {name} (SCALE={scale}): up to date, skipped (--force to run)")
    stages = set()
    todo_stack = [n for name in run_nb for n in jobs[name].needs if jobs[n].kind == "stage"]
    while todo_stack:
        s = todo_stack.pop()
        if s not in stages:
            stages.add(s)
            todo_stack += jobs[s].needs
    given = [nb.stem for nb in notebooks]
    todo = sorted(stages) + [n for n in given if n in run_nb]
    jobs = {n: j for n, j in jobs.items() if n in todo or j.kind == "notebook"}
    print(f"[runner] SCALE={scale}: {len(run_nb)} notebook(s) and {len(stages)} stage(s) to run, "
          f"{n_jobs} at a time on {cores} cores", flush=True)  # fmt: skip
    logs = (args.out or build_dir() / "notebooks") / "logs"
    try:
        with _run_environment(args.out) as (tokens, run_id):
            claim_run(tokens / "runner.token", run_id)  # the timings and the report
            return _run(args, jobs, todo, given, skipped, key_of, notebooks, prev_nb, scale,
                        cores, n_jobs, logs, t_start, tokens, run_id)  # fmt: skip
    except KeyboardInterrupt:
        print("[runner] interrupted: the running jobs stopped their kernels and workers; "
              "nothing they had not finished was recorded", file=sys.stderr, flush=True)  # fmt: skip
        return 130


def _run(args, jobs, todo, given, skipped, key_of, notebooks, prev_nb, scale, cores, n_jobs,
         logs, t_start, tokens, run_id) -> int:  # fmt: skip
    def on_start(job, running):
        what = "stage" if job.kind == "stage" else "notebook"
        print(f"[runner] {job.name} ({what}) started, {running} running", flush=True)

    def on_done(o: Outcome):
        if o.status == "done":
            where = ""
            if o.kind == "notebook":
                nb = jobs[o.name].path
                exe = (args.out or build_dir() / "notebooks") / f"{o.name}.ipynb"
                where = f" -> {exe}"
                outputs = {str(f): sha256_file(f) for f in o.outputs if f.is_file()}
                try:
                    with owning(tokens / f"notebook-{o.name}.token", run_id):
                        atomic_write_text(
                            record_path(nb, args.out),
                            json.dumps({"key": key_of[o.name], "outputs": outputs,
                                        "seconds": o.wall_s, "cpu_s": o.cpu_s}, indent=1),
                        )  # fmt: skip
                except RunSuperseded:
                    where += " (a newer run owns its outputs: no record written)"
            print(f"[runner] {o.name}: done in {o.wall_s:.1f} s wall, {o.cpu_s:.1f} s CPU{where}",
                  flush=True)  # fmt: skip
        else:
            print(f"[runner] {o.name}: FAILED after {o.wall_s:.1f} s (log {o.log})\n{o.error}",
                  file=sys.stderr, flush=True)  # fmt: skip

    outcomes = run_jobs(
        jobs, todo, n_jobs=n_jobs, cores=cores, logs=logs, out=args.out, timeout=args.timeout,
        priority=lambda n: float(_last_wall(prev_nb.get(n, {}))),
        durations=job_durations(timings_path(args.out), scale, jobs),
        on_start=on_start, on_done=on_done,
    )  # fmt: skip
    total = time.perf_counter() - t_start
    failed = [o.name for o in outcomes.values() if o.status != "done"]
    not_run = [n for n in todo if n not in outcomes]
    doc = _timings(scale, cores, n_jobs, total, given, skipped, outcomes, prev_nb, failed)
    with owning(tokens / "runner.token", run_id):
        try:
            atomic_write_text(timings_path(args.out), json.dumps(doc, indent=1) + "\n")
        except RunSuperseded as err:
            print(f"[runner] {err}", file=sys.stderr)
            return 1
        rows = [(n, "stage", o.wall_s, o.cpu_s) for n, o in outcomes.items() if o.kind == "stage"]
        for n in given:
            e = doc["notebooks"][n]
            rows.append((n, e["status"], e["wall_s"], e["cpu_s"]))
        _summary(rows, total, sum(o.cpu_s for o in outcomes.values()), cores)
        if failed or not_run:
            print(f"[runner] failed: {', '.join(failed)}; not run: {', '.join(not_run) or 'none'}",
                  file=sys.stderr)  # fmt: skip
            return 1
        if not args.no_report:
            from .report import ReportError, write_report

            try:
                index = write_report(notebooks, out=args.out)
            except (ReportError, OSError) as exc:  # an input of the report named, no traceback
                print(f"error: the report was not written: {exc}", file=sys.stderr)
                return 1
            print(f"[runner] report: {index}")
    return 0


def _last_wall(entry: dict) -> float:
    """The wall time of a notebook's last run, from a ``timings.json`` entry (0 if unknown)."""
    if not isinstance(entry, dict):
        return 0.0
    return float((entry.get("last_run") or entry).get("wall_s", 0.0) or 0.0)


def _timings(scale, cores, n_jobs, total, given, skipped, outcomes, prev_nb, failed) -> dict:
    notebooks = {}
    for n in given:
        if n in outcomes:
            o = outcomes[n]
            notebooks[n] = {"wall_s": round(o.wall_s, 2), "cpu_s": round(o.cpu_s, 2),
                            "status": "ran" if o.status == "done" else "failed"}  # fmt: skip
        elif n in skipped:
            last = prev_nb.get(n, {})
            last = last.get("last_run", last) if isinstance(last, dict) else {}
            entry = {"wall_s": 0.0, "cpu_s": 0.0, "status": "up to date"}
            if "wall_s" in last and last.get("status", "ran") in ("ran", "up to date"):
                entry["last_run"] = {"wall_s": last["wall_s"], "cpu_s": last["cpu_s"]}
            notebooks[n] = entry
        else:
            notebooks[n] = {"wall_s": 0.0, "cpu_s": 0.0, "status": "not run"}
    stages = {
        n: {"wall_s": round(o.wall_s, 2), "cpu_s": round(o.cpu_s, 2), "status": o.status}
        for n, o in outcomes.items()
        if o.kind == "stage"
    }
    return {
        "scale": scale,
        "cores": cores,
        "jobs": n_jobs,
        "total_s": round(total, 2),
        "cpu_s": round(sum(o.cpu_s for o in outcomes.values()), 2),
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "commit": _commit(),
        "notebooks": notebooks,
        "stages": stages,
        "failed": failed,
    }
