"""Known answers for ``dftseq.cli.console``: the ``error:``/``hint:`` lines and exit code of
every kind of failure, piped output without trailing spaces, help text reflowing, "did
you mean", and errors put in the words the user typed."""

from __future__ import annotations

import errno
import io
import signal
import sys

import h5py
import pytest
import typer

from dftseq.cli import console as C
from dftseq.errors import RunInterrupted, SpecError, UserError


@pytest.fixture(autouse=True)
def _no_debug(monkeypatch):
    monkeypatch.setattr(C.State, "debug", False)


def test_exit_codes_and_defaults():
    assert (C.EXIT_OK, C.EXIT_FAILED, C.EXIT_BAD_INPUT, C.EXIT_INTERRUPTED) == (0, 1, 2, 130)
    assert C.UNLIMITED == 100_000


def test_stripped_lines_drop_trailing_spaces_of_each_line():
    target = io.StringIO()
    s = C._StrippedLines(target)
    assert s.isatty() is False
    assert s.write("a  \nb") == 5
    assert target.getvalue() == "a\n"
    assert s.write(" \t \n\n  c  ") == 10
    assert target.getvalue() == "a\nb \t\n\n"                 # only spaces are dropped
    s.flush()
    assert target.getvalue() == "a\nb \t\n\n  c"
    s.flush()
    assert target.getvalue() == "a\nb \t\n\n  c"


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_out_on_a_pipe_is_unlimited_and_stripped(monkeypatch):
    buf = io.StringIO()
    monkeypatch.setattr(sys, "stdout", buf)
    for wide in (False, True):
        console = C.out(wide)
        assert isinstance(console.file, C._StrippedLines) and console.width == C.UNLIMITED
        assert console.is_terminal is False
    console = C.out()
    console.print("[bold]x[/]  1  ")
    console.file.flush()
    assert buf.getvalue() == "x  1\n"                        # no highlight codes, no padding


def test_out_on_a_terminal_keeps_its_width_unless_wide(monkeypatch):
    tty = _Tty()
    monkeypatch.setattr(sys, "stdout", tty)
    monkeypatch.setenv("COLUMNS", "77")
    monkeypatch.delenv("NO_COLOR", raising=False)
    monkeypatch.setenv("TERM", "xterm-256color")
    console = C.out()
    assert console.file is tty and console.is_terminal and console.width == 77
    console.print("a 123 'b' " + "x" * 80)                  # wrapped, not highlighted
    assert tty.getvalue() == "a 123 'b' \n" + "x" * 77 + "\nxxx\n"
    assert C.out(wide=True).width == C.UNLIMITED


def test_err_is_stderr_without_highlighting(monkeypatch):
    buf = io.StringIO()
    monkeypatch.setattr(sys, "stderr", buf)
    console = C.err()
    assert console.file is buf
    console = C.err()
    monkeypatch.setattr(console, "_force_terminal", True)
    console.print("123 'x'")
    assert buf.getvalue().strip() == "123 'x'"


def test_reflow_joins_prose_and_keeps_examples():
    text = "\nFirst line\nof prose. \nStill it.  \n\nExamples\n\n  dftseq a\n  dftseq b\n\n"
    assert C.reflow(text) == "First line of prose. Still it.\n\nExamples\n\n  dftseq a\n  dftseq b"
    assert C.reflow("one") == "one"
    assert C.reflow("a\n\tb\n\nc\nd") == "a\n\tb\n\nc d"


def test_did_you_mean():
    assert C.did_you_mean("tlern", ["sarsa", "tlearn"]) == "did you mean 'tlearn'?"
    assert C.did_you_mean("sars", iter(["sarsa", "tlearn"])) == "did you mean 'sarsa'?"
    assert C.did_you_mean("zzz", ["sarsa", "tlearn"]) is None
    # difflib's ratio of "abcd" and "abxy" is 0.5, of "abcde" and "abcxy" 0.6: the cutoff
    assert C.did_you_mean("abcd", ["abxy"]) is None
    assert C.did_you_mean("abcde", ["abcxy"]) == "did you mean 'abcxy'?"


def test_in_user_words_blames_what_was_typed():
    typed = {"run.trials=0": "--trials 0"}
    with pytest.raises(SpecError) as info, C.in_user_words(typed):
        raise SpecError("must be at least 1", file="--set run.trials=0", key="run.trials")
    assert (info.value.file, info.value.key) == ("--trials 0", None)
    assert str(info.value) == "--trials 0: must be at least 1"
    for file in ("--set run.seed=1", "run.trials=0", None, "x.yaml"):
        with pytest.raises(SpecError) as info, C.in_user_words(typed):
            raise SpecError("bad", file=file, key="k")
        assert (info.value.file, info.value.key) == (file, "k")
    with pytest.raises(UserError), C.in_user_words(typed):
        raise UserError("other")
    with C.in_user_words(typed):
        pass


def _lines(capsys) -> list[str]:
    return capsys.readouterr().err.splitlines()


def test_error_and_note_lines(capsys):
    C.print_error("bad [x] " + "y" * 100, "try [z]")
    C.print_error("alone")
    C.print_error("empty hint", "")
    C.print_note("[b]note[/b] " + "n" * 100)
    assert _lines(capsys) == ["error: bad [x] " + "y" * 100, "hint: try [z]", "error: alone",
                              "error: empty hint", "[b]note[/b] " + "n" * 100]


def test_python_interrupts_puts_the_handler_back():
    def mine(signum, frame):
        pass

    previous = signal.signal(signal.SIGINT, mine)
    try:
        with C.python_interrupts():
            assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
        assert signal.getsignal(signal.SIGINT) is mine
        with pytest.raises(ValueError), C.python_interrupts():
            raise ValueError
        assert signal.getsignal(signal.SIGINT) is mine
    finally:
        signal.signal(signal.SIGINT, previous)


def _guarded(exc: BaseException) -> int:
    with pytest.raises(typer.Exit) as info, C.guard():
        raise exc
    return info.value.exit_code


def test_guard_user_error(capsys):
    assert _guarded(UserError("bad spec", hint="fix it")) == 2
    assert _lines(capsys) == ["error: bad spec", "hint: fix it"]
    assert _guarded(UserError("no hint")) == 2
    captured = capsys.readouterr()
    assert captured.err == "error: no hint\n" and "Traceback" not in captured.err


def test_guard_with_debug_prints_the_traceback(capsys, monkeypatch):
    monkeypatch.setattr(C.State, "debug", True)
    assert _guarded(UserError("bad spec")) == 2
    assert _guarded(OSError(errno.ENOSPC, "No space left on device", "/f")) == 2
    assert _guarded(LookupError("x")) == 1
    err = capsys.readouterr().err
    assert err.count("Traceback (most recent call last)") == 3
    assert "error: internal error: LookupError: x" in err
    assert "rerun with --debug" not in err and "hint:" not in err.split("LookupError: x")[-1]


def test_guard_interrupts(capsys):
    assert _guarded(KeyboardInterrupt()) == 130
    assert _guarded(RunInterrupted("stopped at 1000", hint="resume it")) == 130
    assert _guarded(RunInterrupted("stopped")) == 130
    assert _lines(capsys) == ["error: interrupted", "error: stopped at 1000", "hint: resume it",
                              "error: stopped"]


def test_guard_exits_pass_through():
    for exc, code in ((typer.Exit(3), 3), (typer.Exit(), 0)):
        assert _guarded(exc) == code
    with pytest.raises(typer.Abort), C.guard():
        raise typer.Abort()
    with C.guard():
        pass


def test_guard_file_system_errors_are_bad_input(capsys):
    assert _guarded(OSError(errno.ENOSPC, "No space left on device", "/runs/x")) == 2
    assert _guarded(PermissionError(errno.EACCES, "Permission denied", "/ro")) == 2
    lines = _lines(capsys)
    assert lines[0] == "error: /runs/x: No space left on device"
    assert lines[1].startswith("hint: ")
    assert lines[2] == "error: /ro: Permission denied"


def test_guard_other_os_errors_are_internal(capsys):
    assert _guarded(ConnectionResetError(errno.ECONNRESET, "reset")) == 1
    assert _lines(capsys) == ["error: internal error: ConnectionResetError: [Errno 104] reset",
                              "hint: rerun with --debug for the traceback"]


def test_guard_bugs_are_internal_errors(capsys):
    assert _guarded(ZeroDivisionError("division by zero")) == 1
    assert _lines(capsys) == ["error: internal error: ZeroDivisionError: division by zero",
                              "hint: rerun with --debug for the traceback"]


def _h5_error(tmp_path, kind: str) -> BaseException:
    path = tmp_path / "f.h5"
    with h5py.File(path, "w") as f:
        f["a"] = [1, 2]
    try:
        with h5py.File(path, "r") as f:
            if kind == "key":
                f["missing"]  # noqa: B018
            elif kind == "type":
                f.create_dataset(3.5, data=[1])
    except Exception as exc:  # noqa: BLE001
        return exc
    raise AssertionError("h5py raised nothing")


def test_guard_hdf5_errors_are_the_files_fault(tmp_path, capsys):
    exc = _h5_error(tmp_path, "key")
    assert isinstance(exc, KeyError) and C._from_hdf5(exc)
    assert _guarded(exc) == 2
    lines = _lines(capsys)
    assert lines[0].startswith("error: cannot read an HDF5 file: ")
    assert lines[0] == f"error: cannot read an HDF5 file: {C._first_line(exc)}"
    assert lines[1] == "hint: the file is damaged or was changed after it was written"


def test_from_hdf5_needs_an_h5py_frame_and_a_file_error_type(tmp_path):
    assert C._from_hdf5(ValueError("x")) is False              # no traceback at all
    try:
        raise ValueError("mine")
    except ValueError as exc:
        assert C._from_hdf5(exc) is False                      # raised here, not in h5py
    typed = _h5_error(tmp_path, "type")
    assert not isinstance(typed, OSError | RuntimeError | KeyError | ValueError)
    assert C._from_hdf5(typed) is False
    for cls in (OSError, RuntimeError, KeyError, ValueError):
        exc = cls("x")
        exc.__traceback__ = _h5_error(tmp_path, "key").__traceback__
        assert C._from_hdf5(exc) is True


def test_first_line():
    assert C._first_line(ValueError("  one\ntwo  ")) == "one"
    assert C._first_line(ValueError("")) == "ValueError"
    assert C._first_line(KeyError()) == "KeyError"
    assert C._first_line(ValueError("x" * 300)) == "x" * 200
    assert C._first_line(ValueError("  \n ")) == "ValueError"


def test_internal_error(capsys, monkeypatch):
    with pytest.raises(typer.Exit) as info:
        C._internal_error(TypeError("t"))
    assert info.value.exit_code == 1
    monkeypatch.setattr(C.State, "debug", True)
    with pytest.raises(typer.Exit):
        C._internal_error(TypeError("u"))
    assert _lines(capsys) == ["error: internal error: TypeError: t",
                              "hint: rerun with --debug for the traceback",
                              "error: internal error: TypeError: u"]
