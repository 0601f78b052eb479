"""Known answers that mutmut's survivors of ``dftseq.cli`` showed missing: piped lines keep
every trailing character but spaces, help text keeps its indentation, and ``show`` names a
run without a recorded id by its directory and prints the recorded result."""

from __future__ import annotations

import io
import json

from test_cli_listing import fake_run

from dftseq.cli import console as C
from dftseq.cli import listing

A = "20261214-101010_pick_place_tlearn_abcdef"


def test_stripped_lines_drop_only_spaces_and_start_afresh_after_a_flush():
    target = io.StringIO()
    s = C._StrippedLines(target)
    s.write("BOX  \nTAX X  ")
    s.flush()
    assert target.getvalue() == "BOX\nTAX X"                    # an X is not a space
    s.write("tab \t")
    s.flush()
    assert target.getvalue() == "BOX\nTAX Xtab \t"              # a tab is not a space
    s.write("more\n")
    assert target.getvalue() == "BOX\nTAX Xtab \tmore\n"


def test_reflow_strips_only_the_blank_lines_around_the_text():
    assert C.reflow("\n  dftseq a\n  dftseq b\n") == "  dftseq a\n  dftseq b"
    assert C.reflow("X marks\nthe spot\n") == "X marks the spot"


def test_show_names_a_run_without_an_id_by_its_directory_and_prints_its_result(
        tmp_path, capsys):
    run = fake_run(tmp_path, A, "completed", "2026-12-14T10:10:10Z", "pick_place")
    manifest = json.loads((run / "manifest.json").read_text())
    del manifest["run_id"]
    (run / "manifest.json").write_text(json.dumps(manifest))
    listing.show_run(run, False)
    lines = [line.rstrip() for line in capsys.readouterr().out.splitlines()]
    assert lines[0] == f"run {A}"
    assert [[cell.strip() for cell in line.split("│")[1:3]] for line in lines[3:5]] == [
        ["trials × transitions", "100 × 150,000"], ["final policy correctness (mean)", "0.824"]]
    assert any("74 % [65, 82] (74/100)" in line for line in lines)
