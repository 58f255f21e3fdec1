"""Nothing outlives a killed run, and no older job writes over a newer run's outputs.

Real processes, really killed: ``python -m thesislib.runner`` mid-notebook (its job, the kernel
and the kernel's pool workers) and ``python -m thesislib.sim`` mid-sweep (its pool workers and
their resource tracker), each by SIGKILL, SIGTERM and SIGINT; then every process of the run
must be gone within 15 s and the bytes on disk must be those of a finished run. The run token
is tested on its own: a job that outlives everything (started here, by hand) finishes after a
newer run and must not replace its outputs.
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

GONE_WITHIN = 15.0  # s: the bound for every process of a killed run


def _table() -> dict[int, int]:
    out = {}
    for name in os.listdir("/proc"):
        if name.isdigit():
            try:
                stat = Path(f"/proc/{name}/stat").read_bytes()
            except OSError:
                continue
            out[int(name)] = int(stat[stat.rfind(b")") + 2 :].split()[1])
    return out


def _tree(pid: int) -> list[int]:
    kids: dict[int, list[int]] = {}
    for p, ppid in _table().items():
        kids.setdefault(ppid, []).append(p)
    out, todo = [], [pid]
    while todo:
        for c in kids.get(todo.pop(), []):
            out.append(c)
            todo.append(c)
    return out


def _alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_bytes()
    except OSError:
        return False
    return stat[stat.rfind(b")") + 2 : stat.rfind(b")") + 3] != b"Z"  # a zombie has exited


def _cmd(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()[:120]
    except OSError:
        return "?"


def _wait_for(what, predicate, timeout: float):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        value = predicate()
        if value:
            return value
        time.sleep(0.1)
    raise AssertionError(f"timed out after {timeout:.0f} s waiting for {what}")


def _kill_and_check(proc: subprocess.Popen, sig: int, family: list[int]) -> float:
    """Send ``sig`` to ``proc``; every process of ``family`` (and ``proc``) must be gone within
    :data:`GONE_WITHIN` s. Returns how long it took."""
    t0 = time.monotonic()
    proc.send_signal(sig)
    everyone = [proc.pid, *family]
    while time.monotonic() - t0 < GONE_WITHIN and any(map(_alive, everyone)):
        proc.poll()  # (reaps our own child)
        time.sleep(0.1)
    left = [f"{p}: {_cmd(p)}" for p in everyone if _alive(p)]
    for p in everyone:  # never leave litter behind, even when failing
        if _alive(p):
            os.kill(p, signal.SIGKILL)
    assert not left, f"alive {GONE_WITHIN:.0f} s after {signal.Signals(sig).name}: {left}"
    proc.wait(timeout=10)
    return time.monotonic() - t0


def _as_from_a_terminal() -> None:
    """``preexec_fn``: SIGINT as a terminal's Ctrl-C finds it (a pytest-xdist worker, like a
    shell's background job, ignores it, and the child would inherit that)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


# ---- the runner -------------------------------------------------------------------------------

NOTEBOOK = """# %%
import time
from thesislib.config import figures_dir
from thesislib.executor import get_executor
from thesislib.outputs import record_output
from thesislib.store import atomic_write_text
{work}
record_output(atomic_write_text(figures_dir() / "lifetime_table.csv", "{content}\\n"))
"""

# the kernel's pool: two workers that sleep (no CPU), so that the kill lands mid-notebook
SLOW = "list(get_executor().map(time.sleep, [60, 60], progress=False))"


@pytest.fixture
def folders(tmp_path):
    env = {
        **os.environ,
        "THESIS_FIGURES_DIR": str(tmp_path / "figures"),
        "THESIS_RECORDINGS_DIR": str(tmp_path / "rec"),
        "THESIS_BUILD_DIR": str(tmp_path / "build"),
        "THESIS_DATA_DIR": str(tmp_path / "data"),
        "THESIS_CORES": "2",
        "SCALE": "quick",
    }
    (tmp_path / "nb").mkdir()
    return tmp_path, env


def _runner(env, nb: Path, out: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "thesislib.runner", str(nb), "--out", str(out), "--no-report"],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        preexec_fn=_as_from_a_terminal,
    )  # fmt: skip


def _job_family(runner: int) -> list[int]:
    """The runner's job, kernel, pool workers and resource tracker, once they all run."""

    def ready():
        family = _tree(runner)
        cmds = [_cmd(p) for p in family]
        kernel = any("ipykernel" in c for c in cmds)
        workers = sum("spawn_main" in c for c in cmds)
        tracker = any("resource_tracker" in c for c in cmds)
        return family if kernel and workers >= 2 and tracker else None

    return _wait_for("the job, its kernel and two pool workers", ready, 120)


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM, signal.SIGINT])
def test_a_killed_runner_takes_its_job_kernel_and_workers_with_it(folders, sig):
    tmp, env = folders
    nb = tmp / "nb" / "01_life.py"
    nb.write_text(NOTEBOOK.format(work=SLOW, content="old"))
    out = tmp / "build" / "notebooks"
    proc = _runner(env, nb, out)
    family = _job_family(proc.pid)
    took = _kill_and_check(proc, sig, family)
    assert took < GONE_WITHIN
    printed = proc.stdout.read()
    if sig != signal.SIGKILL:
        assert "interrupted" in printed, printed[-2000:]
    # nothing of the killed run was kept: no table, no executed copy, no record
    assert not (tmp / "figures" / "lifetime_table.csv").exists()
    assert not (out / "01_life.ipynb").exists() and not (out / "01_life.run.json").exists()
    if sig == signal.SIGKILL:  # the case: edit, rerun, and the rerun's bytes stay
        nb.write_text(NOTEBOOK.format(work="", content="new"))
        rerun = _runner(env, nb, out)
        assert rerun.wait(timeout=180) == 0, rerun.stdout.read()[-3000:]
        table, executed = tmp / "figures" / "lifetime_table.csv", out / "01_life.ipynb"
        before = (_sha(table), _sha(executed))
        time.sleep(2.0)
        assert table.read_text() == "new\n" and (_sha(table), _sha(executed)) == before
        assert "time.sleep" not in executed.read_text()


def test_a_killed_runner_takes_a_running_stage_and_its_workers_with_it(folders):
    tmp, env = folders
    nb = tmp / "nb" / "03_stage.py"
    header = "# ---\n# jupyter:\n#   thesis:\n#     needs: [sweep]\n# ---\n\n"
    nb.write_text(header + NOTEBOOK.format(work="", content="after the sweep"))
    proc = _runner(env, nb, tmp / "build" / "notebooks")

    def stage_working():
        family = _tree(proc.pid)
        cmds = [_cmd(p) for p in family]
        stage = any("runner.job stage sweep" in c for c in cmds)
        return family if stage and sum("spawn_main" in c for c in cmds) >= 2 else None

    family = _wait_for("the sweep stage and its two pool workers", stage_working, 120)
    _kill_and_check(proc, signal.SIGKILL, family)
    folder = tmp / "data" / "sim" / "quick"
    stored = {p: _sha(p) for p in folder.iterdir() if p.is_file()} if folder.is_dir() else {}
    time.sleep(1.0)
    assert ({p: _sha(p) for p in folder.iterdir() if p.is_file()} if stored else {}) == stored
    assert not (tmp / "figures" / "lifetime_table.csv").exists()


def _claimed_job(env, nb: Path, out: Path, run_id: str) -> subprocess.Popen:
    """A job of an older run, started by hand: nothing watches or kills it."""
    job_env = {**env, "THESIS_RUN_DIR": str(out / ".runs"), "THESIS_RUN_ID": run_id}
    job_env.pop("THESIS_RUNNER_PID", None)
    return subprocess.Popen(
        [sys.executable, "-m", "thesislib.runner.job", "notebook", str(nb), "--out", str(out),
         "--timeout", "120"],
        env=job_env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip


def test_an_older_job_never_writes_over_a_newer_runs_outputs(folders):
    """The token alone (no watchdog involved): the old job lives on and finishes last."""
    tmp, env = folders
    go = tmp / "go"
    nb = tmp / "nb" / "02_token.py"
    wait = f"while not __import__('os').path.exists({str(go)!r}): time.sleep(0.1)"
    nb.write_text(NOTEBOOK.format(work=wait, content="old"))
    out = tmp / "build" / "notebooks"
    old = _claimed_job(env, nb, out, "0" * 32)
    _wait_for("the old job's kernel", lambda: any("ipykernel" in _cmd(p) for p in _tree(old.pid)),
              120)  # fmt: skip
    nb.write_text(NOTEBOOK.format(work="", content="new"))
    newer = _runner(env, nb, out)
    assert newer.wait(timeout=180) == 0, newer.stdout.read()[-3000:]
    table, executed, record = (tmp / "figures" / "lifetime_table.csv", out / "02_token.ipynb",
                               out / "02_token.run.json")  # fmt: skip
    assert table.read_text() == "new\n"
    before = {p: _sha(p) for p in (table, executed, record)}
    go.touch()  # the old job goes on: its table, then its executed copy, would land now
    status = old.wait(timeout=120)
    printed = old.stdout.read()
    assert status == 3, printed[-3000:]  # thesislib.runner.job.SUPERSEDED
    assert "a newer run owns the outputs" in printed and "lifetime_table.csv" in printed
    assert {p: _sha(p) for p in before} == before  # the newer run's bytes, all of them
    assert json.loads(record.read_text())["outputs"] == {str(table.resolve()): before[table]}
    again = subprocess.run(
        [sys.executable, "-m", "thesislib.runner", str(nb), "--out", str(out), "--no-report"],
        env=env, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert "up to date, skipped" in again.stdout, again.stdout + again.stderr


# ---- the sweep --------------------------------------------------------------------------------


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM, signal.SIGINT])
def test_a_killed_sweep_leaves_no_workers_and_only_whole_chunks(folders, sig):
    from thesislib.sim.chunks import _chunk_done
    from thesislib.sim.sweep import SWEEP_SEED, simulate_chunk_task
    from thesislib.store import sha256_file

    tmp, env = folders
    proc = subprocess.Popen(
        [sys.executable, "-m", "thesislib.sim", "--no-progress"], env=env,
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        preexec_fn=_as_from_a_terminal,
    )  # fmt: skip
    folder = tmp / "data" / "sim" / "quick"

    def working():
        family = _tree(proc.pid)
        workers = sum("spawn_main" in _cmd(p) for p in family)
        return family if workers >= 2 and list(folder.glob("[0-9]*.json")) else None

    family = _wait_for("two pool workers and a first chunk", working, 120)
    _kill_and_check(proc, sig, family)
    stored = {p: _sha(p) for p in folder.iterdir() if p.is_file()}
    time.sleep(1.0)
    assert {p: _sha(p) for p in folder.iterdir() if p.is_file()} == stored  # nobody writes
    # (a write the kill cut short leaves a .tmp-<pid>-... file: removed by the next write)
    chunks = sorted(p.stem for p in folder.glob("[0-9]*.json"))
    assert chunks, "no chunk was stored before the kill"
    name = chunks[0]
    terrain, noise = name.split("_", 1)[1].rsplit("_noise", 1)
    for c in chunks:  # every chunk on disk is whole: its json describes its npz
        t, std = c.split("_", 1)[1].rsplit("_noise", 1)
        assert _chunk_done(folder, c, t, float(std), 10, SWEEP_SEED)
    # the bytes are those of the chunk computed afresh here (same seed, same bytes)
    arrays, _ = simulate_chunk_task(terrain, float(noise), 10, SWEEP_SEED, 1)
    import io

    import numpy as np

    buf = io.BytesIO()
    np.savez(buf, **arrays)
    assert hashlib.sha256(buf.getvalue()).hexdigest() == sha256_file(folder / f"{name}.npz")
