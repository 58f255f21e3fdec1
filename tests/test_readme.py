"""The README's generated results tables: written from figures/ between markers, checked by
``--check``, read by table and column name, and failing clearly when one is missing."""

import json
from pathlib import Path

import pytest

from thesislib.runner import readme
from thesislib.runner.readme import BLOCKS, Block, ReadmeError, check, main, update

LONG = "the thesis code tests the last of 500 epochs, whose accuracy moves from epoch to epoch"
BLOCK = Block(
    "repro",
    "thesis_vs_reproduction",
    "10_thesis_vs_reproduction",
    (("quantity", "quantity"), ("thesis", "thesis"), ("ours", "ours"), ("reason", "why")),
    notes="reason",
    caption="Thesis against ours.",
)
TABLE = Block(
    "t53", "table5.3_classification", "07_terrain_classification",
    (("dataset", "dataset"), ("accuracy", "accuracy")),
)  # fmt: skip


def _figures(folder: Path, ours_ds02="0.8123") -> Path:
    folder.mkdir(exist_ok=True)
    (folder / "thesis_vs_reproduction.csv").write_text(
        "quantity,source,thesis,ours,ours std,ratio,reason\n"
        f'ds_01 accuracy,Table 5.3,0.923,0.881,0.01,0.95,"{LONG}"\n'
        f'ds_02 accuracy,Table 5.3,0.682,{ours_ds02},0.02,1.19,"{LONG}"\n'
        "xor synapses,5.2.1,6,6,0,1.0,within 5 %\n"
        "ds_03 accuracy,Table 5.3,0.708,0.75,0.01,1.06,within 5 %\n"
    )
    (folder / "table5.3_classification.csv").write_text(
        "dataset,accuracy,thesis accuracy\nds_01,0.995 ± 0.003,0.923\nds_02,0.989 ± 0.004,0.682\n"
    )
    return folder


def _readme(path: Path, blocks=(BLOCK, TABLE)) -> Path:
    text = "# README\n\nprose 0.919 typed by hand (commit abc1234)\n\n"
    for b in blocks:
        text += f"{readme._begin(b.name)}\nnot written yet\n{readme._end(b.name)}\n\ntext\n"
    path.write_text(text)
    return path


RUN = {"scale": "full", "date": "2026-12-24T10:00:00+00:00", "commit": "0123456789abcdef"}


def test_update_writes_every_block_and_check_then_agrees(tmp_path):
    figures = _figures(tmp_path / "figures")
    text = _readme(tmp_path / "README.md").read_text()
    new = update(text, figures, RUN, (BLOCK, TABLE))
    assert new.startswith("# README\n\nprose 0.919 typed by hand")  # prose untouched
    assert "| ds_02 accuracy | 0.682 | 0.812 | note 1 |" in new
    assert new.count(LONG) == 1 and "1. " + LONG in new  # a shared long reason said once
    assert "| xor synapses | 6 | 6 | within 5 % |" in new  # a short one stays in its row
    assert "| ds_02 | 0.989 ± 0.004 |" in new
    assert "commit 0123456789ab" in new and "figures/table5.3_classification.csv" in new
    assert check(new, figures, RUN, (BLOCK, TABLE)) == []
    assert update(new, figures, RUN, (BLOCK, TABLE)) == new  # idempotent


def test_check_names_the_number_that_differs(tmp_path):
    figures = _figures(tmp_path / "figures")
    text = update(_readme(tmp_path / "README.md").read_text(), figures, RUN, (BLOCK, TABLE))
    _figures(figures, ours_ds02="0.79")  # the table moved on, the README did not
    diffs = check(text, figures, RUN, (BLOCK, TABLE))
    assert diffs == [
        "README block 'repro' (figures/thesis_vs_reproduction.csv): row 'ds_02 accuracy', "
        "column 'ours': the README says '0.812', the table '0.790'"
    ]
    assert check(_readme(tmp_path / "R2.md").read_text(), figures, RUN, (BLOCK, TABLE))


def test_a_missing_table_column_or_marker_fails_by_name(tmp_path):
    figures = _figures(tmp_path / "figures")
    text = _readme(tmp_path / "README.md").read_text()
    (figures / "table5.3_classification.csv").unlink()
    with pytest.raises(ReadmeError, match=r"table5\.3_classification\.csv is missing.*07_terrain"):
        update(text, figures, RUN, (BLOCK, TABLE))
    renamed = Block("t53", "thesis_vs_reproduction", "10", (("quantity", "q"), ("accuracy", "a")))
    with pytest.raises(ReadmeError, match=r"lacks the column\(s\) \['accuracy'\]"):
        update(text, figures, RUN, (renamed,))
    with pytest.raises(ReadmeError, match="lacks the markers of block 'other'"):
        update(text, figures, RUN, (Block("other", "thesis_vs_reproduction", "10", BLOCK.columns),))
    (figures / "thesis_vs_reproduction.csv").write_bytes(b"\x89PNG\r\n\x00\xff")
    with pytest.raises(ReadmeError, match="is not a table"):
        update(text, figures, RUN, (BLOCK,))


def test_the_command_line_writes_only_from_a_full_scale_run(tmp_path, monkeypatch, capsys):
    figures = _figures(tmp_path / "figures")
    path = _readme(tmp_path / "README.md")
    timings = tmp_path / "timings.json"
    monkeypatch.setattr(readme, "BLOCKS", (BLOCK, TABLE))
    args = ["--readme", str(path), "--figures", str(figures), "--timings", str(timings)]
    timings.write_text(json.dumps({**RUN, "scale": "quick"}))
    assert main(args) == 2 and "not full" in capsys.readouterr().err
    assert "not written yet" in path.read_text()  # nothing written
    assert main([*args, "--check"]) == 1 and "differ" in capsys.readouterr().out
    timings.write_text(json.dumps(RUN))
    assert main(args) == 0 and "| ds_01 | 0.995 ± 0.003 |" in path.read_text()
    assert main([*args, "--check"]) == 0 and "matches" in capsys.readouterr().out
    timings.write_text("[1]")
    assert main(args) == 2 and str(timings) in capsys.readouterr().err


def test_the_readme_has_the_markers_of_every_block_and_names_the_run_it_needs():
    text = Path(readme.README).read_text()
    for b in BLOCKS:
        i, j = readme._span(text, b)
        assert i < j, b.name
    for ln, header, rows in readme.markdown_tables(text):
        if header[:2] == ["what", "measured"]:  # hand-typed numbers name their commit
            assert header[-1] == "typed in at"
            assert all(len(r) == len(header) and len(r[-1]) >= 7 for r in rows), ln
