"""thesislib.thesis_data: the thesis's recordings, converted, checked and loaded."""

import zipfile

import numpy as np
import pytest

from thesislib import thesis_data as td
from thesislib.robot.sensors import SENSOR_NAMES
from thesislib.terrains import TERRAIN_NAMES


def _text(rng, rows):
    lines = []
    for t in range(1, rows + 1):
        vals = rng.normal(0, 0.2, 24)
        vals[18:] = rng.choice([0.0, 0.5, 1.0], 6)
        lines.append(f"{t};" + ";".join(f"{v:.6g}" for v in vals) + ";")
    return "\n".join(lines) + "\n"


def _repo(tmp_path, level="no_noise", terrains=("ice", "mud", "tiles"), n=3):
    folder, prefix, _ = td.LEVELS[level]
    rng = np.random.default_rng(0)
    root = tmp_path / "master_thesis_2016-61cd5766" / "data" / folder
    for t in terrains:
        d = root / f"{prefix}_{t}"
        d.mkdir(parents=True)
        for j in (3, 1, 2)[:n]:  # written out of order: conversion sorts by file name
            (d / f"{prefix}_{t}_tripod_job{j:05d}.txt").write_text(_text(rng, 95 + j))
    return tmp_path


@pytest.fixture
def recordings(tmp_path, monkeypatch):
    src = _repo(tmp_path / "src")
    out = tmp_path / "out"
    monkeypatch.setenv("THESIS_ORIGINAL_DIR", str(out))
    paths = td.convert_archive(src, out)
    return src, out, paths


def test_convert_and_load_round_trip(recordings):
    src, out, paths = recordings
    assert [p.name for p in paths] == ["thesis_runs_no_noise.npz"]
    assert (out / "thesis_runs_no_noise.json").is_file()  # the sealed record (sha256)
    runs = td.load_thesis_runs("no_noise")
    assert runs.values.shape == (6, 100, 24) and runs.values.dtype == np.float32
    assert runs.sensor_names == SENSOR_NAMES
    # our terrain order (ice before mud), then file order; tiles only on request
    assert list(runs.terrain) == ["ice"] * 3 + ["mud"] * 3
    np.testing.assert_array_equal(runs.job, [1, 2, 3, 1, 2, 3])
    np.testing.assert_array_equal(runs.lengths, [96, 97, 98, 96, 97, 98])
    np.testing.assert_array_equal(runs.terrain_index, [TERRAIN_NAMES.index("ice")] * 3
                                  + [TERRAIN_NAMES.index("mud")] * 3)  # fmt: skip
    assert np.isnan(runs.values[0, 96:]).all() and np.isfinite(runs.values[0, :96]).all()
    # the values are the files' (float16 storage: 3 significant digits)
    first = src / "master_thesis_2016-61cd5766/data/no_noise/nn_ice/nn_ice_tripod_job00001.txt"
    row = [float(v) for v in first.read_text().splitlines()[4].split(";")[1:25]]
    np.testing.assert_allclose(runs.values[0, 4], row, rtol=2e-3, atol=1e-3)
    with_tiles = td.load_thesis_runs("no_noise", include_tiles=True)
    assert len(with_tiles) == 9 and with_tiles.terrain[-1] == "tiles"
    assert with_tiles.terrain_index[-1] == -1
    assert with_tiles.counts() == {"ice": 3, "mud": 3, "tiles": 3}


def test_zip_archive_converts_like_the_folder(recordings, tmp_path):
    src, out, _ = recordings
    archive = tmp_path / "archive.zip"
    with zipfile.ZipFile(archive, "w") as z:
        for p in sorted(src.rglob("*.txt")):
            z.write(p, p.relative_to(src).as_posix())
    out2 = tmp_path / "out2"
    td.convert_archive(archive, out2)
    a = np.load(out / "thesis_runs_no_noise.npz")
    b = np.load(out2 / "thesis_runs_no_noise.npz")
    for k in a.files:
        np.testing.assert_array_equal(a[k], b[k])


def test_bad_input_is_named(recordings, tmp_path, monkeypatch):
    _, out, _ = recordings
    with pytest.raises(ValueError, match="unknown level 'noise_7p'"):
        td.load_thesis_runs("noise_7p")
    with pytest.raises(ValueError, match="unknown level"):
        td.thesis_data_available(3)
    # a level that is not converted: where to get it
    monkeypatch.setenv("THESIS_DATA_DIR", str(tmp_path / "nodata"))
    with pytest.raises(td.ThesisDataMissing, match="--download"):
        td.load_thesis_runs("noise_20p")
    # a truncated file is refused (its sealed sha256 no longer matches)
    npz = out / "thesis_runs_no_noise.npz"
    data = npz.read_bytes()
    npz.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="corrupt or truncated"):
        td.load_thesis_runs("no_noise")
    # a foreign npz under the distributed name, with no record: its sha256 is not the known one
    npz.unlink()
    (out / "thesis_runs_no_noise.json").unlink()
    np.savez(npz, values=np.zeros((2, 100, 24)))
    with pytest.raises(ValueError, match="differs from"):
        td.load_thesis_runs("no_noise")
    # THESIS_ORIGINAL_DIR pointing at a file
    monkeypatch.setenv("THESIS_ORIGINAL_DIR", str(npz))
    with pytest.raises(NotADirectoryError, match="THESIS_ORIGINAL_DIR"):
        td.load_thesis_runs("no_noise")


def test_bad_text_files_are_named(tmp_path):
    src = _repo(tmp_path / "src", terrains=("ice",), n=1)
    bad = next(src.rglob("*.txt"))
    bad.write_text("1;0.1;0.2\n")
    with pytest.raises(ValueError, match=r"line 1: 3 fields, expected 25"):
        td.convert_archive(src, tmp_path / "out")
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ValueError, match="holds no thesis recordings"):
        td.convert_archive(empty, tmp_path / "o2")
    (tmp_path / "notzip.zip").write_text("hello")
    with pytest.raises(ValueError, match="neither a folder nor a zip"):
        td.convert_archive(tmp_path / "notzip.zip", tmp_path / "o3")
    with pytest.raises(FileNotFoundError):
        td.convert_archive(tmp_path / "missing", tmp_path / "o4")


@pytest.mark.skipif(not td.thesis_data_available("no_noise"), reason="no thesis recordings here")
def test_the_shared_recordings_load_and_have_the_documented_layout(monkeypatch):
    monkeypatch.delenv("THESIS_ORIGINAL_DIR", raising=False)
    runs = td.load_thesis_runs("no_noise")
    assert len(runs) == 7019 and set(runs.counts()) == set(TERRAIN_NAMES)
    assert runs.lengths.min() >= 95 and runs.lengths.max() <= 98
    assert runs.sha256 == td.KNOWN_SHA256["thesis_runs_no_noise.npz"]
    w = runs.values[:, 10:50]
    assert np.isfinite(w).all()
    feet = w[:, :, 18:]
    assert feet.min() >= 0 and feet.max() <= 1  # lpzrobots' clipped contact sensor


def test_terraced_fields_have_rough1s_statistics():
    """The generated ground repeats rough1.ppm's levels and their area fractions; with the
    image at hand, its brick sizes too."""
    from scipy import ndimage

    from thesislib.sim.model import FIELD_FRACTIONS, FIELD_LEVELS, terraced_field

    f = np.stack([terraced_field(s, 256, 256) for s in range(4)])
    levels, counts = np.unique(f, return_counts=True)
    np.testing.assert_allclose(levels, FIELD_LEVELS)
    np.testing.assert_allclose(counts / counts.sum(), FIELD_FRACTIONS, atol=0.03)
    if not td.thesis_data_available("no_noise"):
        return
    try:
        img = td.load_rough1()
    except td.ThesisDataMissing:
        return
    lv, cnt = np.unique(img, return_counts=True)
    np.testing.assert_allclose(lv, FIELD_LEVELS)
    np.testing.assert_allclose(cnt / cnt.sum(), FIELD_FRACTIONS, atol=0.002)

    def median_brick(a, level):
        lab, _ = ndimage.label(a == level)
        return np.median(np.bincount(lab.ravel())[1:])

    for level in FIELD_LEVELS[1:]:
        ours = np.median([median_brick(x, level) for x in f])
        assert 0.5 < ours / median_brick(img, level) < 2.0, level


# ---- faults named at the entry point (issue: silent and obscure cases) ------------------------


def test_a_level_copied_over_another_is_refused(tmp_path, monkeypatch):
    src = _repo(tmp_path / "src", level="noise_20p", terrains=("foam", "snow"), n=2)
    _repo(tmp_path / "src", level="noise_3p", terrains=("foam", "snow"), n=2)
    out = tmp_path / "out"
    td.convert_archive(src, out)
    monkeypatch.setenv("THESIS_ORIGINAL_DIR", str(out))
    assert td.load_thesis_runs("noise_3p").terrain_noise == 0.03
    for suffix in ("npz", "json"):  # the 20 % runs put where the 3 % ones belong
        (out / f"thesis_runs_noise_3p.{suffix}").write_bytes(
            (out / f"thesis_runs_noise_20p.{suffix}").read_bytes()
        )
    with pytest.raises(ValueError, match=r"hold the 'noise_20p' level, not 'noise_3p'"):
        td.load_thesis_runs("noise_3p")


@pytest.mark.parametrize("field", ["NaN", "-inf", "Infinity", "1e400", "nan"])
def test_a_recording_with_a_non_finite_field_is_refused_naming_it(tmp_path, field):
    src = _repo(tmp_path / "src", terrains=("rock",), n=2)
    bad = sorted(src.rglob("*.txt"))[1]
    lines = bad.read_text().splitlines()
    cells = lines[6].split(";")
    cells[20] = field  # column 20: the foot contact fr_m
    lines[6] = ";".join(cells)
    bad.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=rf"{bad.name} line 7: column fr_m is '{field}'"):
        td.convert_archive(src, tmp_path / "out")
    assert not (tmp_path / "out" / "thesis_runs_no_noise.npz").exists()


def test_a_sealed_file_with_non_finite_values_is_refused_at_load(tmp_path, monkeypatch):
    from thesislib import store
    from thesislib.thesis_convert import STAGE, VERSION, level_key

    src = _repo(tmp_path / "src", terrains=("gravel",), n=2)
    out = tmp_path / "out"
    path = td.convert_archive(src, out)[0]
    entry = store.load_entry(path, stage=STAGE)
    arrays = dict(entry.arrays)
    arrays["values"] = arrays["values"].copy()
    arrays["values"][1, 40, 3] = np.inf  # inside run 1's recorded rows: a foreign writer's file
    store.save_entry(path, store.Entry(arrays, entry.meta), stage=STAGE,
                     key=level_key("no_noise"), version=VERSION)  # fmt: skip
    monkeypatch.setenv("THESIS_ORIGINAL_DIR", str(out))
    with pytest.raises(ValueError, match=r"run 1 \(job 3\) row 41 column atl_f = inf"):
        td.load_thesis_runs("no_noise")


def test_values_beyond_float16_are_stored_as_float32(tmp_path, monkeypatch):
    src = _repo(tmp_path / "src", terrains=("grass",), n=1)
    f = next(src.rglob("*.txt"))
    lines = f.read_text().splitlines()
    cells = lines[3].split(";")
    cells[5] = "-123456.75"
    lines[3] = ";".join(cells)
    f.write_text("\n".join(lines) + "\n")
    out = tmp_path / "out"
    td.convert_archive(src, out)
    assert np.load(out / "thesis_runs_no_noise.npz")["values"].dtype == np.float32
    monkeypatch.setenv("THESIS_ORIGINAL_DIR", str(out))
    runs = td.load_thesis_runs("no_noise")
    assert runs.values[0, 3, 4] == np.float32(-123456.75)  # not -inf
    plain = _repo(tmp_path / "plain", terrains=("grass",), n=1)
    td.convert_archive(plain, tmp_path / "out2")
    assert np.load(tmp_path / "out2" / "thesis_runs_no_noise.npz")["values"].dtype == np.float16


def test_a_damaged_archive_member_and_a_binary_file_are_named(recordings, tmp_path, capsys):
    src, _, _ = recordings
    archive = tmp_path / "archive.zip"
    members = sorted(src.rglob("*.txt"))
    with zipfile.ZipFile(archive, "w", compression=zipfile.ZIP_DEFLATED) as z:
        for p in members:
            z.write(p, p.relative_to(src).as_posix())
    data = bytearray(archive.read_bytes())
    with zipfile.ZipFile(archive) as z:
        info = z.infolist()[2]
    start = info.header_offset + 30 + len(info.filename) + 10  # inside its compressed bytes
    data[start : start + 8] = b"\xff" * 8
    archive.write_bytes(bytes(data))
    assert td.main(["--convert", str(archive), "--out", str(tmp_path / "o1")]) == 1
    err = capsys.readouterr().err
    assert f"its member {info.filename} cannot be read" in err and str(archive) in err
    assert "Traceback" not in err
    members[0].write_bytes(b"1;\xff\xfe;0.2\n")  # not UTF-8: a binary file in the folder
    with pytest.raises(ValueError, match=rf"{members[0].name} is no text"):
        td.convert_archive(src, tmp_path / "o2")
