"""The one store: atomic writes, keyed cache entries, refusal of stale, edited or foreign files."""

import json
import os
import subprocess
import sys
import threading
import time
from dataclasses import dataclass

import numpy as np
import pytest

from thesislib import store
from thesislib.store import Entry, StoreError


def _encode(x):
    return Entry(arrays={"x": np.asarray(x)}, meta={"n": int(np.asarray(x).size)})


def _decode(e):
    return e.arrays["x"]


@dataclass(frozen=True)
class Proto:
    lr: float = 0.5
    levels: tuple = (50, 20, 0)


def _cached(folder, calls, config=Proto(), inputs=None, value=None):
    def compute():
        calls.append(1)
        return np.arange(5.0) if value is None else value

    return store.cached(
        folder,
        "demo",
        stage="demo",
        version=1,
        config=config,
        inputs=inputs,
        compute=compute,
        encode=_encode,
        decode=_decode,
    )


def test_cached_computes_once_and_round_trips(tmp_path):
    calls = []
    a = _cached(tmp_path, calls)
    b = _cached(tmp_path, calls)
    assert calls == [1] and np.array_equal(a, b)


def test_changed_config_field_or_input_is_recomputed(tmp_path):
    calls = []
    _cached(tmp_path, calls)
    _cached(tmp_path, calls, config=Proto(levels=(50, 20, 5, 0)))
    assert len(calls) == 2
    x = np.ones(3)
    _cached(tmp_path, calls, inputs={"X": x})
    _cached(tmp_path, calls, inputs={"X": x + 1e-12})
    assert len(calls) == 4
    _cached(tmp_path, calls, inputs={"X": x.copy()})
    assert len(calls) == 4


@pytest.mark.parametrize("damage", ["truncate", "edit_meta", "edit_arrays", "foreign"])
def test_damaged_entry_is_refused_then_recomputed(tmp_path, damage):
    calls = []
    _cached(tmp_path, calls)
    (npz,) = tmp_path.glob("demo-*.npz")
    js = npz.with_suffix(".json")
    if damage == "truncate":
        npz.write_bytes(npz.read_bytes()[:40])
    elif damage == "edit_meta":
        doc = json.loads(js.read_text())
        doc["meta"]["n"] = 7
        js.write_text(json.dumps(doc))
    elif damage == "edit_arrays":
        np.savez(npz, x=np.zeros(5))
    else:
        js.write_text(json.dumps({"format": "something/else"}))
    with pytest.raises(StoreError, match=npz.stem):
        store.load_entry(npz, stage="demo")
    with pytest.warns(RuntimeWarning, match="recomputing"):
        out = _cached(tmp_path, calls)
    assert len(calls) == 2 and np.array_equal(out, np.arange(5.0))
    store.load_entry(npz, stage="demo")  # replaced by a valid entry


def test_wrong_stage_or_key_is_refused(tmp_path):
    _cached(tmp_path, [])
    (npz,) = tmp_path.glob("demo-*.npz")
    with pytest.raises(StoreError, match="not 'other'"):
        store.load_entry(npz, stage="other")
    with pytest.raises(StoreError, match="stale"):
        store.load_entry(npz, stage="demo", key="0" * 64)


def test_failed_compute_keeps_the_stored_result(tmp_path):
    calls = []
    _cached(tmp_path, calls)
    (npz,) = tmp_path.glob("demo-*.npz")
    before = npz.read_bytes()

    def boom():
        raise RuntimeError("crash")

    with pytest.raises(RuntimeError, match="crash"):
        store.cached(
            tmp_path,
            "demo",
            stage="demo",
            version=1,
            config=Proto(),
            compute=boom,
            encode=_encode,
            decode=_decode,
            refresh=True,
        )
    assert npz.read_bytes() == before
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".tmp-")]


def test_atomic_write_unique_temporaries_and_no_litter(tmp_path):
    target = tmp_path / "out.bin"
    errors = []

    def write(i):
        try:
            store.atomic_write(target, lambda fh: (time.sleep(0.01), fh.write(bytes([i]) * 1000)))
        except Exception as err:  # pragma: no cover - reported below
            errors.append(err)

    threads = [threading.Thread(target=write, args=(i,)) for i in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    data = target.read_bytes()
    assert len(data) == 1000 and len(set(data)) == 1  # one whole write, not a mix
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.bin"]


def test_atomic_write_refuses_a_folder(tmp_path):
    with pytest.raises(IsADirectoryError, match="folder"):
        store.atomic_write_text(tmp_path, "x")
    assert list(tmp_path.iterdir()) == []


def test_killed_writer_litter_is_removed_by_the_next_write(tmp_path):
    code = (
        "import os, sys, time\n"
        "from thesislib.store import atomic_write\n"
        "def w(fh):\n"
        "    fh.write(b'x' * 1000); fh.flush(); print('writing', flush=True); time.sleep(60)\n"
        f"atomic_write({str(tmp_path / 'big.bin')!r}, w)\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "writing"
    proc.kill()
    proc.wait()
    assert [p for p in tmp_path.iterdir() if p.name.startswith(".tmp-")]
    store.atomic_write_text(tmp_path / "other.txt", "y")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["other.txt"]


def test_concurrent_processes_compute_an_entry_once(tmp_path):
    code = (
        "import sys, time, numpy as np\n"
        "from thesislib import store\n"
        "def compute():\n"
        "    print('computed', flush=True); time.sleep(1.0); return np.arange(3)\n"
        f"store.cached({str(tmp_path)!r}, 'x', stage='demo', version=1, config={{}},\n"
        "    compute=compute, encode=lambda a: store.Entry({'a': a}, {}),\n"
        "    decode=lambda e: e.arrays['a'])\n"
    )
    env = dict(os.environ)
    procs = [
        subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, env=env)
        for _ in range(2)
    ]
    outs = [p.communicate(timeout=60)[0] for p in procs]
    assert sum(o.count("computed") for o in outs) == 1


def test_fingerprint_distinguishes_content():
    a = np.arange(4.0)
    assert store.fingerprint({"a": a}) == store.fingerprint({"a": a.copy()})
    assert store.fingerprint({"a": a}) != store.fingerprint({"a": a.astype(np.float32)})
    assert store.fingerprint(Proto()) != store.fingerprint(Proto(lr=0.1))
    with pytest.raises(TypeError, match="cannot fingerprint"):
        store.fingerprint(object())
