"""More known answers for dftseq.cli: ``show`` on a narrow terminal and the listing's edge
layouts (tests added for what the mutmut run of the cli package showed untested)."""

from __future__ import annotations

import io
import json

from rich.console import Console
from test_cli_listing import fake_run

from dftseq.cli import listing
from dftseq.errors import UserError

A = "20261214-101010_pick_place_tlearn_abcdef"


def test_show_on_a_narrow_terminal_keeps_its_lines_whole_and_literal(tmp_path, monkeypatch):
    import dftseq.record.reader as reader

    run = fake_run(tmp_path, A, "completed", "2026-12-14T10:10:10Z", "pick_place")
    manifest = json.loads((run / "manifest.json").read_text())
    manifest["run_id"] = "a[bold]b[/bold]" + "c" * 60
    (run / "manifest.json").write_text(json.dumps(manifest))
    problem = "dataset [red]values[/red]: checksum mismatch " + "z" * 40

    def verify(run_dir):
        raise UserError(f"{run_dir / 'data.h5'}: {problem}")

    monkeypatch.setattr(reader, "verify_run", verify)
    buf = io.StringIO()
    monkeypatch.setattr(listing, "out", lambda wide=False: Console(
        file=buf, force_terminal=True, color_system=None, width=40, soft_wrap=False))
    listing.show_run(run, False)
    lines = buf.getvalue().splitlines()
    assert lines[0] == "run a[bold]b[/bold]" + "c" * 60
    assert f"damaged: {problem}" in lines


