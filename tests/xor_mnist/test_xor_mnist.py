"""Tests of thesislib.xor_mnist: the XOR generator and the sha256-checked MNIST loader."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from thesislib.config import ROOT
from thesislib.xor_mnist import (
    MNIST_FILES,
    XOR_TRUTH_TABLE,
    load_mnist,
    make_xor,
    mnist_dir,
    train_val_test_split,
)


def _real_mnist_dir() -> Path | None:
    for cand in (os.environ.get("THESIS_MNIST_DIR"), ROOT.parent / "shared" / "data" / "mnist"):
        if cand and all((Path(cand) / name).is_file() for name, _ in MNIST_FILES.values()):
            return Path(cand)
    return None


needs_mnist = pytest.mark.skipif(_real_mnist_dir() is None, reason="MNIST files not available")


# ------------------------------------------------------------------ XOR
def test_xor_matches_the_thesis_description():
    X, y = make_xor(seed=0)
    assert X.shape == (2000, 2) and y.shape == (2000,)
    assert np.bincount(y).tolist() == [1000, 1000]
    assert X.min() >= 0 and X.max() <= 1
    # labels follow Table 3.1: the corners (0, 1) and (1, 0) are class 1, (0, 0) and (1, 1) 0
    d = X[:, 1] - X[:, 0]
    np.testing.assert_array_equal(y, (np.abs(d) > 0.5).astype(int))
    for corner in ((0.0, 1.0), (1.0, 0.0), (0.0, 0.0), (1.0, 1.0)):
        nearest = np.argmin(((X - corner) ** 2).sum(1))
        assert y[nearest] == XOR_TRUTH_TABLE[2 * int(corner[0]) + int(corner[1]), 2]
    # the 'red' class half-and-half between its two areas
    assert (d[y == 1] > 0).sum() == 500
    # two lines separate the classes: a [2, 2, 1]-style rule is exact
    assert np.array_equal(y, ((d > 0.5) | (d < -0.5)).astype(int))
    # minimal distance between points of different classes
    a, b = X[y == 0], X[y == 1]
    dist = np.sqrt(((a[:, None, :] - b[None, :, :]) ** 2).sum(-1)).min()
    assert dist >= 0.001


def test_xor_is_seeded():
    a, b, c = make_xor(seed=3), make_xor(seed=3), make_xor(seed=4)
    assert a[0].tobytes() == b[0].tobytes() and np.array_equal(a[1], b[1])
    assert not np.array_equal(a[0], c[0])
    X, y = make_xor(seed=0, n_per_class=11, min_distance=0.2)
    assert np.bincount(y).tolist() == [11, 11]
    assert (np.abs(np.abs(X[:, 1] - X[:, 0]) - 0.5) / np.sqrt(2)).min() >= 0.1
    with pytest.raises(ValueError, match="n_per_class"):
        make_xor(n_per_class=1)
    with pytest.raises(ValueError, match="min_distance"):
        make_xor(min_distance=2)


def test_train_val_test_split_is_stratified_and_disjoint():
    X, y = make_xor(seed=0)
    parts = train_val_test_split(X, y, seed=1)
    sizes = [len(p) for p in parts[1::2]]
    assert sizes == [1000, 500, 500]
    for yy in parts[1::2]:
        assert abs(np.mean(yy) - 0.5) < 1e-9
    rows = np.concatenate(parts[0::2])
    assert len(np.unique(rows, axis=0)) == 2000
    with pytest.raises(ValueError, match="fractions"):
        train_val_test_split(X, y, fractions=(0.5, 0.5, 0.5))


# ------------------------------------------------------------------ MNIST
def test_mnist_dir_from_environment(monkeypatch, tmp_path):
    monkeypatch.setenv("THESIS_MNIST_DIR", str(tmp_path))
    assert mnist_dir() == tmp_path
    monkeypatch.delenv("THESIS_MNIST_DIR")
    assert mnist_dir().name == "mnist"


def test_mnist_missing_folder_or_file_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="THESIS_MNIST_DIR"):
        load_mnist(folder=tmp_path / "nowhere")
    with pytest.raises(FileNotFoundError, match="train-images"):
        load_mnist(folder=tmp_path)


@needs_mnist
def test_mnist_wrong_file_is_rejected(tmp_path):
    src = _real_mnist_dir()
    for name, _ in MNIST_FILES.values():
        shutil.copy(src / name, tmp_path / name)
    target = tmp_path / MNIST_FILES["test_labels"][0]
    data = bytearray(target.read_bytes())
    data[-1] ^= 0xFF
    target.chmod(0o644)
    target.write_bytes(bytes(data))
    with pytest.raises(ValueError, match="sha256"):
        load_mnist(folder=tmp_path)


@needs_mnist
def test_mnist_split_and_contents():
    X_tr, y_tr, X_va, y_va, X_te, y_te = load_mnist(folder=_real_mnist_dir())
    assert X_tr.shape == (50_000, 784) and X_va.shape == (10_000, 784)
    assert X_te.shape == (10_000, 784)
    for X in (X_tr, X_va, X_te):
        assert X.dtype == np.float64 and X.min() == 0.0 and X.max() == 1.0
    # counts from ../shared/data/mnist/README.md
    train_counts = [5923, 6742, 5958, 6131, 5842, 5421, 5918, 6265, 5851, 5949]
    test_counts = [980, 1135, 1032, 1010, 982, 892, 958, 1028, 974, 1009]
    assert (np.bincount(y_tr, minlength=10) + np.bincount(y_va, minlength=10)).tolist() == (
        train_counts
    )
    assert np.bincount(y_te).tolist() == test_counts
    assert y_tr[:10].tolist() == [5, 0, 4, 1, 9, 2, 1, 3, 1, 4]
    # quick-scale subsets are prefixes of the full splits
    s = load_mnist(100, 20, 30, folder=_real_mnist_dir(), dtype=np.float32)
    assert [len(a) for a in s] == [100, 100, 20, 20, 30, 30]
    assert s[0].dtype == np.float32
    np.testing.assert_array_equal(s[2], X_va[:20].astype(np.float32))
    np.testing.assert_array_equal(s[5], y_te[:30])
    with pytest.raises(ValueError, match="n_train"):
        load_mnist(n_train=60_000, folder=_real_mnist_dir())


# ----------------------------------------------------------------------------- download
@pytest.fixture
def mirror(tmp_path):
    """Two mirrors on 127.0.0.1: /bad/ serves corrupt files, /good/ the originals (if known)."""
    import functools
    import http.server
    import shutil
    import threading

    from thesislib.xor_mnist import MNIST_FILES, mnist_dir

    root = tmp_path / "www"
    (root / "bad").mkdir(parents=True)
    (root / "good").mkdir()
    have = True
    for name, _ in MNIST_FILES.values():
        (root / "bad" / name).write_bytes(b"\x1f\x8b not the original " * 50)
        src = mnist_dir() / name
        if src.is_file():
            shutil.copy(src, root / "good" / name)
        else:
            have = False
    handler = functools.partial(
        type("Quiet", (http.server.SimpleHTTPRequestHandler,), {"log_message": lambda *a: None}),
        directory=str(root),
    )
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}", have
    server.shutdown()
    server.server_close()


def test_download_rejects_corrupt_then_takes_good_mirror(tmp_path, mirror):
    from thesislib.xor_mnist import download_mnist, load_mnist

    base, have = mirror
    if not have:
        pytest.skip("needs the original MNIST files to serve (THESIS_MNIST_DIR)")
    out = tmp_path / "mnist"
    download_mnist(out, mirrors=[f"{base}/bad/", f"{base}/good/"], progress=False)
    X, y, *_ = load_mnist(10, 10, 10, folder=out)
    assert X.shape == (10, 784) and y[:4].tolist() == [5, 0, 4, 1]


def test_download_with_only_corrupt_or_unreachable_mirrors_says_where_to_put_files(
    tmp_path, mirror, monkeypatch
):
    from thesislib.xor_mnist import MNISTUnavailableError, download_mnist

    base, _ = mirror
    out = tmp_path / "mnist"
    with pytest.raises(MNISTUnavailableError, match=r"sha256 .* is not the original") as info:
        download_mnist(out, mirrors=[f"{base}/bad/", "http://127.0.0.1:9/"], progress=False)
    assert str(out) in str(info.value) and "THESIS_MNIST_DIR" in str(info.value)
    assert not out.exists() or not [p for p in out.iterdir() if p.suffix == ".gz"]
    # the environment variable is tried first
    monkeypatch.setenv("THESIS_MNIST_MIRROR", f"{base}/bad/")
    with pytest.raises(MNISTUnavailableError, match="127.0.0.1"):
        download_mnist(out, progress=False, timeout=2)
