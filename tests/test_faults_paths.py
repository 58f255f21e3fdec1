"""Issue 25, root causes 3 and 4: folders that are files, and read-only data folders.

Every writer checks its folder through one helper (``thesislib.checks.ensure_folder``, used by
``store.atomic_path``): a folder on the way that is a regular file raises
``NotADirectoryError`` naming it, before anything is written; the configured folders
(``$THESIS_*_DIR``, ``$THESIS_MNIST_DIR``) are refused the same way, naming the variable. A
valid stored result is read without the store's lock, so a data folder without write
permission can be read; computing into it raises ``PermissionError`` naming the folder before
any work. The read-only cases run in a child process without root's permission overrides
(``CAP_DAC_OVERRIDE``), so that the folder's mode holds for it even when the tests run as root.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from thesislib import store


@pytest.fixture
def plain(tmp_path):
    """A regular file where callers expect a folder."""
    f = tmp_path / "plain.txt"
    f.write_text("not a folder\n")
    return f


def _save_net(path):
    from thesislib.nn import FeedForwardNetwork

    FeedForwardNetwork([3, 2, 2], seed=0).save(path)


def _save_entry(path):
    store.save_entry(path, store.Entry({"a": np.arange(3)}, {}), stage="s", key="k", version=1)


def _cached(folder):
    store.cached(
        folder, "e", stage="s", version=1, config={}, compute=lambda: 1,
        encode=lambda r: store.Entry({}, {"r": r}), decode=lambda e: e.meta["r"],
    )  # fmt: skip


def _recording(path):
    from thesislib.viz.recording import record_crossing

    record_crossing(None, None, path)  # the path is checked before the arguments are used


WRITERS = {
    "network save": lambda f: _save_net(f / "net.npz"),
    "network save, deeper": lambda f: _save_net(f / "a" / "b" / "net"),
    "store entry": lambda f: _save_entry(f / "e.npz"),
    "atomic text": lambda f: store.atomic_write_text(f / "sub" / "t.txt", "x"),
    "cached result": lambda f: _cached(f / "cache"),
    "lock": lambda f: store.file_lock(f / "x").__enter__(),
    "recording": lambda f: _recording(f / "walk.rrd"),
}


@pytest.mark.parametrize("writer", list(WRITERS))
def test_a_writer_whose_folder_is_a_file_names_it(plain, writer):
    with pytest.raises(NotADirectoryError, match=plain.name):
        WRITERS[writer](plain)
    assert plain.read_text() == "not a folder\n"
    assert sorted(p.name for p in plain.parent.iterdir()) == [plain.name]


def test_the_store_lock_folder_being_a_file_is_named(tmp_path):
    (tmp_path / "cache").mkdir()
    (tmp_path / "cache" / ".locks").write_text("")
    with pytest.raises(NotADirectoryError, match=r"\.locks"):
        _cached(tmp_path / "cache")


@pytest.mark.parametrize(
    "variable, use",
    [
        ("THESIS_DATA_DIR", "data_dir"),
        ("THESIS_FIGURES_DIR", "figures_dir"),
        ("THESIS_RECORDINGS_DIR", "recordings_dir"),
        ("THESIS_BUILD_DIR", "build_dir"),
        ("THESIS_MNIST_DIR", "mnist_dir"),
    ],
)
@pytest.mark.parametrize("deeper", [False, True], ids=["file", "below a file"])
def test_a_configured_folder_that_is_a_file_names_the_variable(
    plain, monkeypatch, variable, use, deeper
):
    from thesislib import config, xor_mnist

    monkeypatch.setenv(variable, str(plain / "x" if deeper else plain))
    fn = getattr(xor_mnist if use == "mnist_dir" else config, use)
    with pytest.raises(NotADirectoryError, match=rf"\${variable}.*{plain.name}"):
        fn()


def test_figures_and_mnist_entry_points_refuse_a_file(plain, monkeypatch):
    import pandas as pd

    from thesislib.viz.style import save_table
    from thesislib.xor_mnist import download_mnist, load_mnist, main

    monkeypatch.setenv("THESIS_FIGURES_DIR", str(plain))
    with pytest.raises(NotADirectoryError, match="THESIS_FIGURES_DIR"):
        save_table(pd.DataFrame({"a": [1]}), "t")
    with pytest.raises(NotADirectoryError, match=plain.name):  # before any download
        download_mnist(plain / "mnist", mirrors=["http://127.0.0.1:1/"])
    monkeypatch.setenv("THESIS_MNIST_DIR", str(plain))
    with pytest.raises(NotADirectoryError, match=plain.name):
        load_mnist(10, 10, 10)
    assert main(["--folder", str(plain)]) == 1  # one line, no traceback


def test_the_recordings_command_line_refuses_an_out_that_is_a_file(plain, capsys):
    from thesislib.viz.recording.__main__ import main

    with pytest.raises(SystemExit) as exit_:
        main(["--out", str(plain), "--terrains", "gravel", "--no-network"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert plain.name in err and "Traceback" not in err


# ---- read-only data folders -------------------------------------------------------------------


def _read_only(tmp_path, data, code: str, preexec) -> subprocess.CompletedProcess:
    """Run ``code`` with ``$THESIS_DATA_DIR`` a copy of ``data`` that nobody may write."""
    ro = tmp_path / "ro"
    shutil.copytree(data, ro)
    for p in [ro, *ro.rglob("*")]:
        p.chmod(p.stat().st_mode & ~0o222)
    env = {**os.environ, "THESIS_DATA_DIR": str(ro), "SCALE": "quick"}
    try:
        r = subprocess.run(
            [sys.executable, "-c", textwrap.dedent(code)], env=env, capture_output=True,
            text=True, preexec_fn=preexec, timeout=300,
        )  # fmt: skip
    finally:
        for p in [ro, *ro.rglob("*")]:
            p.chmod(p.stat().st_mode | 0o200)
    probe = ro / "probe"
    assert not probe.exists()
    return r


@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    """A data folder holding a cached store entry and a tiny complete sweep."""
    from thesislib import sim
    from thesislib.config import get_scale

    data = tmp_path_factory.mktemp("stored") / "data"
    mp = pytest.MonkeyPatch()
    mp.setenv("THESIS_DATA_DIR", str(data))
    try:
        store.cached(
            data / "results", "answer", stage="s", version=1, config={"n": 3},
            compute=lambda: 42, encode=lambda r: store.Entry({"v": np.array([r])}, {}),
            decode=lambda e: int(e.arrays["v"][0]),
        )  # fmt: skip
        sc = get_scale("quick", runs_per_terrain=2)
        sim.generate_sweep(sc, n_threads=1, terrains=("mud",), noise_levels=(0.0,), progress=False)
    finally:
        mp.undo()
    return data


def test_a_read_only_data_folder_can_be_read(tmp_path, stored, obey_file_modes):
    r = _read_only(
        tmp_path,
        stored,
        """
        import os
        from pathlib import Path
        import numpy as np
        from thesislib import sim, store
        from thesislib.config import data_dir, get_scale
        try:  # the folder really is read-only for this process
            (data_dir() / "probe").write_text("x")
        except PermissionError:
            pass
        else:
            raise SystemExit("the folder is writable")
        got = store.cached(
            data_dir() / "results", "answer", stage="s", version=1, config={"n": 3},
            compute=lambda: 0, encode=lambda r: store.Entry({"v": np.array([r])}, {}),
            decode=lambda e: int(e.arrays["v"][0]),
        )
        assert got == 42, got
        sc = get_scale("quick", runs_per_terrain=2)
        sim.generate_sweep(sc, terrains=("mud",), noise_levels=(0.0,), progress=False)
        print("read", got)
        """,
        obey_file_modes,
    )
    assert r.returncode == 0 and "read 42" in r.stdout, r.stderr[-2000:]


def test_computing_into_a_read_only_folder_names_it_before_any_work(
    tmp_path, stored, obey_file_modes
):
    r = _read_only(
        tmp_path,
        stored,
        """
        from thesislib import store
        from thesislib.config import data_dir
        def compute():
            raise SystemExit("computed")
        try:
            store.cached(
                data_dir() / "results", "other", stage="s", version=1, config={},
                compute=compute, encode=None, decode=None,
            )
        except PermissionError as err:
            print("PermissionError:", err)
        """,
        obey_file_modes,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    assert "PermissionError:" in r.stdout and "results" in r.stdout
