"""Workers from any main module: no deadlock without a ``__main__`` guard, no crash from stdin.

Each case is a real interpreter on a fresh data folder at quick scale with two cores (so the
executor's pool is used) and a tiny count: a script without a guard that calls
``realistic_runs`` (which holds the store's lock while its workers run), the sweep from standard
input (``python -``), from ``python -c`` and from a REPL, a task defined in an unguarded script,
a local Dask cluster started from one, and a process of the user's own pool that re-imports an
unguarded script while its parent holds the store's lock.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import time

import pytest

LIMIT = 180  # s: a deadlock would run into it; every case here takes seconds


@pytest.fixture
def env(tmp_path):
    return {
        **os.environ,
        "THESIS_DATA_DIR": str(tmp_path / "data"),
        "THESIS_CORES": "2",
        "SCALE": "quick",
        "PYTHONUNBUFFERED": "1",
    }


def _python(args, env, cwd, stdin: str | None = None) -> tuple[subprocess.CompletedProcess, float]:
    t0 = time.monotonic()
    r = subprocess.run(
        [sys.executable, *args], input=stdin, env=env, cwd=cwd, capture_output=True, text=True,
        timeout=LIMIT,
    )  # fmt: skip
    return r, time.monotonic() - t0


SWEEP = """
from thesislib.config import get_scale
from thesislib.sim import generate_sweep, load_sweep
sc = get_scale("quick", runs_per_terrain=2)
folder = generate_sweep(sc, terrains=("ice", "foam"), noise_levels=(0.0,), progress=False)
print("chunks", len(list(folder.glob("[0-9]*.npz"))))
"""


def test_a_script_without_a_guard_calling_realistic_runs_finishes(env, tmp_path):
    script = tmp_path / "unguarded.py"
    marker = tmp_path / "top_level_runs"
    script.write_text(textwrap.dedent(f"""
        from pathlib import Path
        with open({str(marker)!r}, "a") as fh:
            fh.write("x")
        from thesislib.experiments.online.data import realistic_runs
        runs = realistic_runs(1, seed=5, terrains=("mud", "grass"))
        print("runs", len(runs.y))
    """))  # fmt: skip
    r, _ = _python([str(script)], env, tmp_path)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "runs 2" in r.stdout
    assert marker.read_text() == "x"  # the workers did not run the script's top level again


@pytest.mark.parametrize("how", ["stdin", "-c", "repl"])
def test_the_sweep_from_a_main_module_without_a_file(env, tmp_path, how):
    if how == "stdin":  # python - <<'EOF'
        r, _ = _python(["-"], env, tmp_path, stdin=SWEEP)
    elif how == "-c":
        r, _ = _python(["-c", SWEEP], env, tmp_path)
    else:  # an interactive interpreter fed line by line
        lines = "\n".join(line for line in SWEEP.strip().splitlines()) + "\n"
        r, _ = _python(["-i", "-q"], env, tmp_path, stdin=lines)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "chunks 2" in r.stdout, r.stdout + r.stderr[-3000:]
    assert "BrokenProcessPool" not in r.stderr and "<stdin>" not in r.stderr


def test_a_task_defined_in_an_unguarded_script_is_refused_at_once(env, tmp_path):
    script = tmp_path / "own_task.py"
    script.write_text(textwrap.dedent("""
        from thesislib.executor import get_executor
        def double(x):
            return 2 * x
        print(list(get_executor().map(double, [1, 2, 3], progress=False)))
    """))  # fmt: skip
    r, seconds = _python([str(script)], env, tmp_path)
    assert r.returncode != 0 and seconds < 60
    assert "MainGuardError" in r.stderr and 'if __name__ == "__main__":' in r.stderr
    assert "own_task.py" in r.stderr and "line 5" in r.stderr
    guarded = tmp_path / "own_task_guarded.py"
    guarded.write_text(textwrap.dedent("""
        from thesislib.executor import get_executor
        def double(x):
            return 2 * x
        if __name__ == "__main__":
            print(list(get_executor().map(double, [1, 2, 3], progress=False)))
    """))  # fmt: skip
    r, _ = _python([str(guarded)], env, tmp_path)
    assert r.returncode == 0 and "[2, 4, 6]" in r.stdout, r.stderr[-3000:]
    r, _ = _python(
        ["-"], env, tmp_path, stdin=guarded.read_text().replace("if __name__", "if 1 or __name__")
    )
    assert r.returncode != 0 and "which worker processes cannot import" in r.stderr


def test_a_local_dask_cluster_from_an_unguarded_script_is_refused_at_once(env, tmp_path):
    script = tmp_path / "dask_unguarded.py"
    script.write_text("from thesislib.executor import get_executor\nget_executor(workers=2)\n")
    r, seconds = _python([str(script)], env, tmp_path)
    assert r.returncode != 0 and seconds < 60, r.stderr[-3000:]
    assert "MainGuardError" in r.stderr and "dask_unguarded.py (line 2)" in r.stderr


def test_a_worker_that_re_imports_an_unguarded_script_under_the_lock_fails_by_name(env, tmp_path):
    """The user's own spawn pool: its process re-runs the script's top level while the parent
    holds the store's lock; it must fail at once, naming the guard, instead of waiting."""
    script = tmp_path / "own_pool.py"
    script.write_text(textwrap.dedent("""
        import multiprocessing as mp
        import os
        import numpy as np
        from thesislib import store
        from thesislib.config import data_dir

        def compute():
            child = mp.get_context("spawn").Process(target=os.getpid)
            child.start()
            child.join(120)
            return child.exitcode

        code = store.cached(
            data_dir() / "own", "pool", stage="own", version=1, config={}, compute=compute,
            encode=lambda r: store.Entry({"v": np.array([r])}, {}),
            decode=lambda e: int(e.arrays["v"][0]),
        )
        print("child exit code", code)
    """))  # fmt: skip
    r, seconds = _python([str(script)], env, tmp_path)
    assert r.returncode == 0 and seconds < 60, r.stderr[-3000:]
    assert "child exit code 1" in r.stdout
    assert "MainGuardError" in r.stderr and 'if __name__ == "__main__":' in r.stderr


def test_a_local_dask_cluster_from_standard_input(env, tmp_path):
    code = textwrap.dedent("""
        from thesislib.executor import get_executor, noop
        with get_executor(workers=2, verbose=False) as ex:
            print("results", list(ex.map(noop, [4, 5, 6], progress=False)))
    """)  # fmt: skip
    r, _ = _python(["-"], env, tmp_path, stdin=code)
    assert r.returncode == 0 and "results [4, 5, 6]" in r.stdout, r.stderr[-3000:]
