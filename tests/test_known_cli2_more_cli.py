"""More known answers for dftseq.cli: consoles forced to colour or on a terminal, h5py's
frame in a traceback, error lines never wrapped (tests added for what the mutmut
run of the cli package showed untested)."""

from __future__ import annotations

import io
import sys

import pytest
from rich.console import Console

from dftseq.cli import console as C


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_out_forced_to_colour_on_a_pipe_wraps_at_the_width_and_highlights_nothing(monkeypatch):
    buf = io.StringIO()
    monkeypatch.setattr(sys, "stdout", buf)
    monkeypatch.setenv("FORCE_COLOR", "1")
    monkeypatch.setenv("TERM", "xterm")
    monkeypatch.setenv("COLUMNS", "80")
    monkeypatch.delenv("NO_COLOR", raising=False)
    console = C.out()
    assert console.is_terminal and console.width == 80            # rich: FORCE_COLOR
    console.print("a 123 " + "x" * 90)
    console.file.flush()
    assert buf.getvalue() == "a 123\n" + "x" * 80 + "\n" + "x" * 10 + "\n"


def test_err_on_a_colour_terminal_highlights_nothing(monkeypatch):
    tty = _Tty()
    monkeypatch.setattr(sys, "stderr", tty)
    monkeypatch.setenv("TERM", "xterm-256color")
    monkeypatch.delenv("NO_COLOR", raising=False)
    monkeypatch.delenv("FORCE_COLOR", raising=False)
    console = C.err()
    assert console.is_terminal and console.file is tty
    console.print("a 123 'b' 4.5", soft_wrap=True)
    assert tty.getvalue() == "a 123 'b' 4.5\n"


def _raise_in_h5py():
    """KeyError raised by a function whose file lies in an h5py directory, two calls deep."""
    namespace: dict = {}
    code = compile("def boom():\n    raise KeyError('no such object')\n",
                   "/site-packages/h5py/_fake.py", "exec")
    exec(code, namespace)  # noqa: S102 - a frame with h5py's file name
    namespace["boom"]()


def test_from_hdf5_looks_at_the_innermost_frame_only():
    try:
        _raise_in_h5py()
    except KeyError as exc:
        frames = [f.filename for f in __import__("traceback").extract_tb(exc.__traceback__)]
        assert len(frames) == 3 and "h5py" in frames[-1]
        assert "h5py" not in frames[0] and "h5py" not in frames[1]
        assert C._from_hdf5(exc) is True
    try:
        namespace: dict = {}
        exec(compile("def call(f):\n    f()\n", "/site-packages/h5py/_wrap.py", "exec"),
             namespace)  # noqa: S102
        namespace["call"](lambda: (_ for _ in ()).throw(KeyError("x")))
    except KeyError as exc:
        assert C._from_hdf5(exc) is False                        # raised by our code


@pytest.mark.parametrize("hint", [None, "h"])
def test_error_lines_are_never_wrapped(capsys, hint):
    C.print_error("m" * 150, hint and "h" * 150)
    C.print_note("n" * 150)
    lines = capsys.readouterr().err.splitlines()
    assert lines == ["error: " + "m" * 150, *(["hint: " + "h" * 150] if hint else []),
                     "n" * 150]


def test_sim_text_at_the_unit_boundaries():
    from dftseq.cli.progress import sim_text

    assert sim_text(lambda: 1_000_000) == "sim 1.0M steps"
    assert sim_text(lambda: 1_000_000_000) == "sim 1.0G steps"
    assert sim_text(lambda: 999_999_999) == "sim 1000.0M steps"


def test_plain_progress_rate_over_less_than_a_second(monkeypatch):
    from dftseq.cli import progress as P
    from dftseq.run.events import ProgressEvent

    now = [10.0]
    monkeypatch.setattr(P.time, "perf_counter", lambda: now[0])
    buf = io.StringIO()
    bar = P.PlainProgress(Console(file=buf, width=200), "x", 0.0)
    bar(ProgressEvent(0, 100, 1, None, False))
    now[0] += 0.25
    bar(ProgressEvent(50, 100, 1, None, False))        # 50 transitions in a quarter second
    assert buf.getvalue().splitlines()[1] == "x: 50/100 transitions x 1 trials, 200 tr/s, pc -, 0 s"


def test_evaluation_rate_rounds_each_bound_of_its_interval():
    from dftseq.cli import robot

    # the interval is printed as given: a lower bound of 0.9641 is 96 %, not 97 %
    assert robot._rate({"count": 10, "of": 10, "rate": 1.0, "ci95": [0.9641, 1.0]}) == \
        "10/10 = 100 %  [96, 100]"
    assert robot._rate({"count": 1, "of": 3, "rate": 1 / 3, "ci95": [0.0615, 0.7923]}) == \
        "1/3 = 33 %  [6, 79]"
