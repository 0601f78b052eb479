"""Known answers for the sweep package without worker processes (issue 21, item 5: the
mutmut survivors of ``dftseq.sweep``): grid parsing and its exact messages, labels,
the cell summary against hand-computed rates and intervals, ``sweep.yaml``'s checks,
the markers, the results table and CSV, the sweep lock, and the driver on an in-process
executor."""

from __future__ import annotations

import hashlib
import json
import os
import socket
from concurrent.futures import Future
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from dftseq.errors import UserError
from dftseq.record import manifest as M
from dftseq.sweep import layout
from dftseq.sweep.grid import Axis, Cell, expand, grid_mapping, parse_axis, parse_grid, short_names
from dftseq.sweep.summary import summarize, wilson
from dftseq.sweep.work import CellJob, train_command

# ------------------------------------------------------------------------------ grid


def test_parse_axis_strips_key_and_values_and_parses_each():
    a = parse_axis("  learner.alpha = 0.5 , 1 ,true,x=y ")
    assert a == Axis("learner.alpha", ("0.5", "1", "true", "x=y"), (0.5, 1, True, "x=y"))


@pytest.mark.parametrize("item, message, hint", [
    ("learner.alpha", "--grid expects KEY.PATH=V1,V2,..., got 'learner.alpha'",
     "for example --grid learner.alpha=0.05,0.1"),
    ("learner.alpha=1,", "--grid 'learner.alpha=1,': empty key or value",
     "--grid learner.alpha=0.05,0.1"),
    (" =1", "--grid ' =1': empty key or value", "--grid learner.alpha=0.05,0.1"),
    ("a.b=1,2,1", "--grid 'a.b=1,2,1': a value is listed twice", None),
], ids=[f"case{i}" for i in range(4)])
def test_parse_axis_errors_say_what_and_how(item, message, hint):
    with pytest.raises(UserError) as info:
        parse_axis(item)
    assert info.value.message == message and info.value.hint == hint


def test_parse_axis_value_errors_name_the_grid_value():
    with pytest.raises(UserError, match=r"a\.b=\[1"):
        parse_axis("a.b=[1")


def test_parse_grid_keeps_order_and_names_the_repeated_key():
    axes = parse_grid(["b.x=1", "a.y=2,3"])
    assert [a.key for a in axes] == ["b.x", "a.y"]
    assert parse_grid([]) == []
    with pytest.raises(UserError) as info:
        parse_grid(["b.x=1", "a.y=2", "b.x=3"])
    assert info.value.message == "--grid b.x is given twice"
    assert info.value.hint == "list all its values in one option"


def test_short_names_by_hand():
    assert short_names([]) == {}
    assert short_names(["alpha"]) == {"alpha": "alpha"}
    assert short_names(["a.b.c", "x.b.c", "y.c"]) == {"a.b.c": "a.b.c", "x.b.c": "x.b.c",
                                                      "y.c": "y.c"}
    assert short_names(["p.q.r", "s.t.r", "u.v"]) == {"p.q.r": "q.r", "s.t.r": "t.r",
                                                     "u.v": "v"}


def test_expand_labels_overrides_and_values():
    cells = expand(parse_grid(["learner.alpha=0.5,1", "x.kind=a b"]))
    assert cells == [
        Cell(0, (("learner.alpha", "0.5"), ("x.kind", "a b")), "c000_alpha=0.5_kind=a-b"),
        Cell(1, (("learner.alpha", "1"), ("x.kind", "a b")), "c001_alpha=1_kind=a-b"),
    ]
    assert cells[1].overrides == ["learner.alpha=1", "x.kind=a b"]
    assert cells[0].value("x.kind") == "a b"
    assert expand([]) == [Cell(0, (), "c000")]
    big = expand([parse_axis("k=" + ",".join(str(i) for i in range(1001)))])
    assert big[1000].label == "c1000_k=1000" and big[7].label == "c007_k=7"


def test_grid_mapping_is_plain_data():
    m = grid_mapping(parse_grid(["a.b=1,2", "c=x"]))
    assert m == {"a.b": ["1", "2"], "c": ["x"]}
    assert type(m["a.b"]) is list


# --------------------------------------------------------------------------- summary


def _wilson_formula(k: int, n: int) -> tuple[float, float]:
    z = stats.norm.ppf(0.975)
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return centre - half, centre + half


def test_wilson_is_the_score_interval():
    for k, n in [(0, 5), (3, 10), (10, 10)]:
        np.testing.assert_allclose(wilson(k, n), _wilson_formula(k, n), rtol=1e-9)
    assert all(np.isnan(wilson(0, 0)))


def test_summarize_by_hand():
    s = summarize(np.array([1.0, 0.5, 1.0, 0.5]), np.array([10, -1, 30, 20]),
                  np.array([-1, -1, 40, 50]))
    assert s["trials"] == 4
    assert s["final_policy_correctness_mean"] == 0.75
    assert s["final_policy_perfect_rate"] == 0.5
    assert s["discovery_rate"] == 0.75 and s["convergence_rate"] == 0.5
    np.testing.assert_allclose(s["discovery_rate_ci"], _wilson_formula(3, 4), rtol=1e-9)
    np.testing.assert_allclose(s["convergence_rate_ci"], _wilson_formula(2, 4), rtol=1e-9)
    assert s["discovery_transition_median"] == 20.0
    assert s["convergence_transition_median"] == 45.0
    lo, hi = s["final_policy_correctness_ci"]
    assert 0.5 <= lo < 0.75 < hi <= 1.0
    assert isinstance(s["discovery_rate_ci"], list)
    assert set(s) == {"trials", "final_policy_correctness_mean", "final_policy_correctness_ci",
                      "final_policy_perfect_rate", "discovery_rate", "discovery_rate_ci",
                      "discovery_transition_median", "convergence_rate",
                      "convergence_rate_ci", "convergence_transition_median"}


def test_summarize_edges():
    # a discovery at transition 0 counts; nothing converged: no median
    s = summarize([0.999, 1.0], [0, -1], [-1, -1])
    assert s["discovery_rate"] == 0.5 and s["discovery_transition_median"] == 0.0
    assert s["convergence_rate"] == 0.0 and s["convergence_transition_median"] is None
    assert s["final_policy_perfect_rate"] == 0.5
    e = summarize(np.zeros(0), np.zeros(0, int), np.zeros(0, int))
    assert e["trials"] == 0
    assert e["final_policy_correctness_mean"] is None and e["final_policy_perfect_rate"] is None
    assert e["discovery_rate"] is None and e["convergence_rate"] is None
    assert e["discovery_transition_median"] is None


# ------------------------------------------------------------------------------ work


def test_train_command():
    assert train_command("t.yaml", []) == ["dftseq", "train", "t.yaml"]
    assert train_command("t.yaml", ("a=1", "b=2")) == ["dftseq", "train", "t.yaml",
                                                       "--set", "a=1", "--set", "b=2"]


# ---------------------------------------------------------------------------- layout


def _config(**kw) -> dict:
    cfg = {"schema": layout.SCHEMA, "created_utc": "2026-01-01T00:00:00Z",
           "task": {"path": "t.yaml", "name": "t", "sha256": "0"}, "base_overrides": ["a=1"],
           "grid": {"b": ["1", "2"]}, "seeds": {"root": 0, "policy": "p"}, "trials": 1,
           "spec_text": "name: t\n",
           "cells": [{"index": 0, "label": "c000_b=1", "key": "k0", "overrides": ["b=1"]},
                     {"index": 1, "label": "c001_b=2", "key": "k1", "overrides": ["b=2"]}]}
    cfg.update(kw)
    return cfg


def test_config_hash_is_sha256_of_the_defining_fields():
    cfg = _config()
    blob = json.dumps({"base_overrides": ["a=1"], "grid": {"b": ["1", "2"]},
                       "spec_text": "name: t\n"}, sort_keys=True).encode()
    assert layout.config_hash(cfg) == hashlib.sha256(blob).hexdigest()[:8]
    assert layout.config_hash(_config(created_utc="x", trials=9)) == layout.config_hash(cfg)
    for change in ({"spec_text": "name: u\n"}, {"grid": {"b": ["1"]}},
                   {"base_overrides": []}):
        assert layout.config_hash(_config(**change)) != layout.config_hash(cfg)


def test_config_round_trip_and_is_sweep_dir(tmp_path):
    assert not layout.is_sweep_dir(tmp_path)
    cfg = _config(spec_text="name: t\nrun:\n  trials: 2\n")
    layout.write_config(tmp_path, cfg)
    assert layout.is_sweep_dir(tmp_path)
    text = (tmp_path / layout.SWEEP_FILE).read_text()
    assert text.startswith("# dftseq sweep: the base task (verbatim), its overrides, the grid "
                           "and the seeds.\n# Do not edit: resume with `dftseq sweep --resume "
                           "<this directory>`.\n")
    assert "spec_text: |" in text  # a literal block: the task's text readable as written
    assert layout.read_config(tmp_path) == cfg
    (tmp_path / layout.SWEEP_FILE).unlink()
    (tmp_path / layout.SWEEP_FILE).mkdir()
    assert not layout.is_sweep_dir(tmp_path)


def test_long_lines_wrap_at_100_columns(tmp_path):
    layout.write_config(tmp_path, _config(base_overrides=["k=" + "word " * 40]))
    widest = max(len(ln) for ln in (tmp_path / layout.SWEEP_FILE).read_text().splitlines())
    assert 95 < widest <= 110  # ruamel breaks after the first word beyond the width
    assert layout.read_config(tmp_path)["base_overrides"] == ["k=" + "word " * 40]


def test_read_config_refuses_what_is_not_a_sweep(tmp_path):
    with pytest.raises(UserError) as info:
        layout.read_config(tmp_path)
    assert info.value.message == f"{tmp_path}: not a dftseq sweep directory (no sweep.yaml)"
    assert info.value.hint == ("sweep directories are made by "
                               "`dftseq sweep TASK.yaml --grid ...`")
    path = tmp_path / layout.SWEEP_FILE
    for text, message in [
        ("- 1\n", f"{path}: not a dftseq.sweep/1 file"),
        ("schema: dftseq.sweep/2\n", f"{path}: not a dftseq.sweep/1 file"),
        ("a: [1\n", f"{path}: damaged sweep file (while parsing a flow sequence)"),
    ]:
        path.write_text(text)
        with pytest.raises(UserError) as info:
            layout.read_config(tmp_path)
        assert info.value.message == message


@pytest.mark.parametrize("change, problem", [
    ({"extra": 1, "zz": 2}, "unknown key 'extra'"),
    ({"task": "t.yaml"}, "task.path: expected a string"),
    ({"task": {"path": 3}}, "task.path: expected a string"),
    ({"task": {}}, "task.path: expected a string"),
    ({"spec_text": None}, "spec_text: expected the task's text"),
    ({"base_overrides": "a=1"}, "base_overrides: expected a list of strings"),
    ({"base_overrides": ["a=1", 2]}, "base_overrides: expected a list of strings"),
    ({"grid": ["b"]}, "grid: expected a mapping"),
    ({"cells": []}, "cells: expected a list of cells"),
    ({"cells": {"index": 0}}, "cells: expected a list of cells"),
    ({"cells": [None]}, "cells[0]: expected index, label, key and overrides KEY=VALUE"),
], ids=[f"case{i}" for i in range(11)])
def test_config_problems_by_field(tmp_path, change, problem):
    from ruamel.yaml import YAML

    with (tmp_path / layout.SWEEP_FILE).open("w") as fh:
        YAML(typ="safe", pure=True).dump(_config(**change), fh)
    with pytest.raises(UserError) as info:
        layout.read_config(tmp_path)
    assert info.value.message == f"{tmp_path / layout.SWEEP_FILE}: damaged sweep file ({problem})"


@pytest.mark.parametrize("bad", [
    {"index": "0", "label": "l", "key": "k", "overrides": ["b=1"]},
    {"index": 0, "label": 1, "key": "k", "overrides": ["b=1"]},
    {"index": 0, "label": "l", "key": None, "overrides": ["b=1"]},
    {"index": 0, "label": "l", "key": "k", "overrides": "b=1"},
    {"index": 0, "label": "l", "key": "k", "overrides": ["b1"]},
    {"index": 0, "label": "l", "key": "k", "overrides": [1]},
    {"label": "l", "key": "k", "overrides": []},
], ids=[f"case{i}" for i in range(7)])
def test_each_bad_cell_field_is_named(bad):
    good = {"index": 0, "label": "l", "key": "k", "overrides": ["b=1"]}
    assert layout._config_problem(_config(cells=[good])) is None
    assert layout._config_problem(_config(cells=[good, bad])) == (
        "cells[1]: expected index, label, key and overrides KEY=VALUE")


def _run_dir(root: Path, name: str, status: str | None, marker: dict | None = None) -> Path:
    d = root / layout.RUNS / name
    d.mkdir(parents=True)
    if status is not None:
        alive = {"host": {"hostname": socket.gethostname(), "pid": os.getpid()},
                 "heartbeat_utc": M.utc_now()}  # a running run's process: this one
        (d / M.FILENAME).write_text(json.dumps({"schema": M.SCHEMA, "status": status,
                                                **alive}))
    if marker is not None:
        layout.write_marker(d, marker)
    return d


def test_markers(tmp_path):
    assert layout.read_marker(tmp_path) is None
    layout.write_marker(tmp_path, {"key": "k", "index": 3})
    assert json.loads((tmp_path / layout.CELL_FILE).read_text()) == {
        "schema": layout.CELL_SCHEMA, "key": "k", "index": 3}
    assert layout.read_marker(tmp_path) == {"schema": layout.CELL_SCHEMA, "key": "k",
                                            "index": 3}
    for text in ("{", "[1]", json.dumps({"schema": "other", "key": "k"}),
                 json.dumps({"key": "k"})):
        (tmp_path / layout.CELL_FILE).write_text(text)
        assert layout.read_marker(tmp_path) is None
    (tmp_path / layout.CELL_FILE).write_bytes(b"\xff\xfe{")
    assert layout.read_marker(tmp_path) is None


def test_attempts_done_cells_and_set_aside(tmp_path):
    assert layout.attempts(tmp_path) == []
    a = _run_dir(tmp_path, "a", M.COMPLETED, {"key": "k0"})
    b = _run_dir(tmp_path, "b", M.COMPLETED, {"key": "k0"})  # the same cell, later
    c = _run_dir(tmp_path, "c", "failed", {"key": "k1"})
    d = _run_dir(tmp_path, "d", M.COMPLETED, None)  # no marker
    e = _run_dir(tmp_path, "e", None, {"key": "k1"})  # no manifest
    f = _run_dir(tmp_path, "f", M.COMPLETED, {"key": "other"})
    (tmp_path / layout.RUNS / "file.txt").write_text("not a run")
    found = layout.attempts(tmp_path)
    assert [x.path for x in found] == [a, b, c, d, e, f]
    assert [x.status for x in found] == [M.COMPLETED, M.COMPLETED, "failed", M.COMPLETED,
                                         "broken", M.COMPLETED]
    assert found[3].cell is None and found[0].cell["key"] == "k0"
    done = layout.done_cells(tmp_path, {"k0", "k1"})
    assert list(done) == ["k0"] and done["k0"].path == b
    moved = layout.set_aside(tmp_path, keep={b})
    stale = tmp_path / layout.STALE
    assert moved == [stale / n for n in ("a", "c", "d", "e", "f")]
    assert sorted(p.name for p in (tmp_path / layout.RUNS).iterdir()) == ["b", "file.txt"]
    assert (stale / "a" / layout.CELL_FILE).is_file()
    assert layout.set_aside(tmp_path, keep={b}) == []


def test_still_running(tmp_path):
    from dftseq.record import lock

    r = _run_dir(tmp_path, "r", M.RUNNING)
    att = layout.Attempt(r, M.RUNNING, None)
    assert layout.still_running(att)  # no run.lock: trusts the manifest
    assert not layout.still_running(layout.Attempt(r, M.COMPLETED, None))
    (r / lock.FILENAME).write_text("")
    assert not layout.still_running(att)  # a lock file nobody holds
    with lock.RunLock(r):
        assert layout.still_running(att)
        with pytest.raises(UserError) as info:
            layout.set_aside(tmp_path, keep=set())
        assert info.value.message == f"{r}: a cell of this sweep is still running"
        assert info.value.hint == "wait for the other sweep process, or stop it first"
    assert r.is_dir()


def test_results_csv_exact():
    cells = [
        {"index": 0, "label": "c000", "values": {"a": "1", "b": "x"}, "status": "completed",
         "run_dir": "r0", "summary": {
             "trials": 2, "discovery_rate": 0.5, "discovery_rate_ci": [0.1, 0.9],
             "discovery_transition_median": 7.0, "convergence_rate": 0.0,
             "convergence_rate_ci": [0.0, 0.6], "convergence_transition_median": None,
             "final_policy_correctness_mean": 1.0, "final_policy_correctness_ci": [1.0, 1.0],
             "final_policy_perfect_rate": 1.0}},
        {"index": 1, "label": "c001", "values": {"a": "2", "c": "z"}, "status": "failed",
         "run_dir": None},
    ]
    head = ("index,label,a,b,c,status,run_dir,trials,discovery_rate,discovery_rate_ci_lo,"
            "discovery_rate_ci_hi,discovery_transition_median,convergence_rate,"
            "convergence_rate_ci_lo,convergence_rate_ci_hi,convergence_transition_median,"
            "final_policy_correctness_mean,final_policy_correctness_ci_lo,"
            "final_policy_correctness_ci_hi,final_policy_perfect_rate")
    assert layout.results_csv(cells) == (
        head + "\n"
        "0,c000,1,x,,completed,r0,2,0.5,0.1,0.9,7.0,0.0,0.0,0.6,,1.0,1.0,1.0,1.0\n"
        "1,c001,2,,z,failed,,,,,,,,,,,,,,\n")
    assert layout.results_csv([]) == head.replace(",a,b,c", "") + "\n"


def test_write_and_read_results(tmp_path):
    assert layout.read_results(tmp_path) == []
    cells = [{"index": 2, "label": "b", "values": {}, "status": "failed", "run_dir": None},
             {"index": 0, "label": "a", "values": {}, "status": "failed", "run_dir": None}]
    layout.write_results(tmp_path, cells)
    assert json.loads((tmp_path / layout.RESULTS_FILE).read_text()) == {
        "schema": layout.SCHEMA, "cells": [cells[1], cells[0]]}
    assert layout.read_results(tmp_path) == [cells[1], cells[0]]
    assert (tmp_path / layout.CSV_FILE).read_text().splitlines()[1:] == [
        "0,a,failed" + "," * 14, "2,b,failed" + "," * 14]
    (tmp_path / layout.RESULTS_FILE).write_text(json.dumps({"schema": layout.SCHEMA}))
    assert layout.read_results(tmp_path) == []


def test_sweep_lock_writes_owner_and_removes_itself(tmp_path):
    lk = layout.SweepLock(tmp_path)
    assert lk.path == tmp_path / layout.LOCK_FILE
    with lk as held:
        assert held is lk
        owner = json.loads(lk.path.read_text())
        assert owner["hostname"] == socket.gethostname() and owner["pid"] == os.getpid()
        assert set(owner) == {"hostname", "pid", "utc"}
        assert lk.path.read_text().endswith("}\n")
        assert oct(lk.path.stat().st_mode & 0o777) == oct(0o644 & ~_umask())
        with pytest.raises(UserError) as info, layout.SweepLock(tmp_path):
            pass
        assert info.value.message.startswith(f"{tmp_path}: another sweep process is driving "
                                              f"it ({{\"hostname\": ")
        assert info.value.hint == "wait for it to finish, or stop it"
        assert lk.path.is_file()  # the refused second driver left the lock alone
    assert not lk.path.exists()


def _umask() -> int:
    old = os.umask(0)
    os.umask(old)
    return old


def _dead_pid() -> int:
    import subprocess
    import sys

    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


@pytest.mark.parametrize("owner, held", [
    ("not json", False),
    (json.dumps({"hostname": "elsewhere.invalid", "pid": 1}), True),
    (json.dumps({"hostname": socket.gethostname(), "pid": "12"}), False),
    (json.dumps({"hostname": socket.gethostname(), "pid": 0}), False),
    (json.dumps({"hostname": socket.gethostname(), "pid": -1}), False),
    (json.dumps({"hostname": socket.gethostname()}), False),
    (json.dumps({"hostname": socket.gethostname(), "pid": os.getpid()}), True),
    ("dead", False),
], ids=[f"case{i}" for i in range(8)])
def test_sweep_lock_takes_over_only_stale_locks(tmp_path, owner, held):
    if owner == "dead":
        owner = json.dumps({"hostname": socket.gethostname(), "pid": _dead_pid()})
    lk = layout.SweepLock(tmp_path)
    lk.path.write_text(owner)
    assert lk._held_elsewhere() is held
    if held:
        with pytest.raises(UserError), lk:
            pass
        assert lk.path.read_text() == owner
    else:
        with lk:
            assert json.loads(lk.path.read_text())["pid"] == os.getpid()
        assert not lk.path.exists()


def test_sweep_lock_of_a_process_of_another_user_is_held(tmp_path, monkeypatch):
    lk = layout.SweepLock(tmp_path)
    lk.path.write_text(json.dumps({"hostname": socket.gethostname(), "pid": 1}))

    def refuse(pid, sig):
        assert (pid, sig) == (1, 0)
        raise PermissionError

    monkeypatch.setattr(layout.os, "kill", refuse)
    assert lk._held_elsewhere() is True


def test_sweep_lock_that_cannot_be_taken(tmp_path, monkeypatch):
    lk = layout.SweepLock(tmp_path)
    monkeypatch.setattr(layout.SweepLock, "_held_elsewhere", lambda self: False)
    real_open = os.open
    calls = []

    def always_exists(path, flags, mode=0o777):
        calls.append(path)
        if path == lk.path:
            raise FileExistsError(path)
        return real_open(path, flags, mode)

    monkeypatch.setattr(layout.os, "open", always_exists)
    with pytest.raises(UserError) as info, lk:
        pass
    assert info.value.message == f"{lk.path}: cannot take the sweep lock"
    assert calls == [lk.path, lk.path]


def _future(result=None, exc=None) -> Future:
    f: Future = Future()
    if exc is None:
        f.set_result(result)
    else:
        f.set_exception(exc)
    return f


def _job(index=1, **kw) -> CellJob:
    fields = dict(index=index, label=f"c{index:03d}", key=f"k{index}",
                  values=(("learner.alpha", "0.1"),), task_path="t.yaml", task_text="",
                  overrides=(), runs_dir="", argv=())
    fields.update(kw)
    return CellJob(**fields)


def test_cell_result_of_a_lost_worker():
    from dftseq.sweep.runner import cell_result

    assert cell_result(_future({"status": "completed"}), _job()) == {"status": "completed"}
    assert cell_result(_future(exc=RuntimeError("boom")), _job()) == {
        "index": 1, "label": "c001", "key": "k1", "values": {"learner.alpha": "0.1"},
        "status": "failed", "run_dir": None, "error": "worker lost: RuntimeError: boom"}


# ------------------------------------------------------- the driver, in this process

TASK = Path(__file__).resolve().parents[1] / "tasks" / "pick_place.yaml"
SHORT = ["run.transitions=200", "run.checkpoint_every=100"]


class Inline:
    """``open_executor`` on a thread of this process: the cells' code (and a mutant of it)
    runs here; records what the driver asked for."""

    def __init__(self):
        self.asked: list[tuple] = []
        self.stopped = 0

    def __call__(self, n=None, scheduler=None):
        from concurrent.futures import ThreadPoolExecutor
        from contextlib import contextmanager

        from dftseq.run.executors import Workers

        @contextmanager
        def executor():
            self.asked.append((n, scheduler))
            with ThreadPoolExecutor(1) as ex:
                yield Workers(ex, self._stop)
        return executor()

    def _stop(self):
        self.stopped += 1


@pytest.fixture
def inline(monkeypatch):
    from dftseq.sweep import runner

    ex = Inline()
    monkeypatch.setattr(runner, "open_executor", ex)
    warmed: list[int] = []
    monkeypatch.setattr(runner, "warm_kernels", lambda todo: warmed.append(len(todo)))
    ex.warmed = warmed
    return ex


def test_base_overrides_and_jobs(tmp_path):
    from dftseq.sweep.runner import _base_overrides, _jobs

    assert _base_overrides(["a=1"], None, None) == ["a=1"]
    assert _base_overrides([], 3.0, 0) == ["run.trials=3", "run.seed=0"]
    cfg = _config(base_overrides=["a=1"], cells=[
        {"index": 4, "label": "L", "key": "K", "overrides": ["b.c=x=y", "d=2"]}])
    (job,) = _jobs(cfg, tmp_path / "rel", cfg["cells"])
    assert job == CellJob(index=4, label="L", key="K", values=(("b.c", "x=y"), ("d", "2")),
                          task_path="t.yaml", task_text="name: t\n",
                          overrides=("a=1", "b.c=x=y", "d=2"),
                          runs_dir=str((tmp_path / "rel" / "runs").resolve()),
                          argv=("dftseq", "train", "t.yaml", "--set", "a=1", "--set",
                                "b.c=x=y", "--set", "d=2"))


def test_plan_sweep_names_fields_and_refusals(tmp_path):
    from dftseq.spec import load_task
    from dftseq.sweep.runner import SEED_POLICY, open_sweep, plan_sweep

    with pytest.raises(UserError) as info:
        plan_sweep(TASK, [], sweeps_dir=tmp_path)
    assert info.value.message == "a sweep needs at least one --grid KEY=V1,V2,..."
    assert info.value.hint == "for example --grid learner.alpha=0.05,0.1"
    with pytest.raises(UserError) as info:
        plan_sweep(TASK, ["run.seed=1,2"], [" run.seed =4"], sweeps_dir=tmp_path)
    assert info.value.message == ("run.seed is both swept (--grid) and fixed "
                                  "(--set/--trials/--seed)")
    plan = plan_sweep(TASK, ["learner.alpha=0.1,0.2"], ["learner.lambda=0.5"], trials=2,
                      seed=9, sweeps_dir=tmp_path)
    cfg = plan.config
    loaded = load_task(TASK, ["learner.lambda=0.5", "run.trials=2", "run.seed=9"])
    assert plan.path == tmp_path / f"{loaded.spec.name}-{layout.config_hash(cfg)}"
    assert cfg["task"] == {"path": str(TASK), "name": loaded.spec.name,
                           "sha256": loaded.sha256}
    assert cfg["seeds"] == {"root": 9, "policy": SEED_POLICY} and cfg["trials"] == 2
    assert cfg["schema"] == layout.SCHEMA and plan.created
    assert plan.grid_keys == ["learner.alpha"]
    assert [c["index"] for c in cfg["cells"]] == [0, 1]
    assert cfg["cells"][1]["overrides"] == ["learner.alpha=0.2"]
    assert len({c["key"] for c in cfg["cells"]}) == 2
    reopened = open_sweep(plan.path)
    assert reopened.jobs == plan.jobs and not reopened.created
    named = plan_sweep(TASK, ["learner.alpha=0.1,0.2"], sweeps_dir=tmp_path, name="my/sweep")
    assert named.path == tmp_path / "my-sweep"
    with pytest.raises(UserError) as info:
        plan_sweep(TASK, ["learner.alpha=0.1,0.3"], sweeps_dir=tmp_path, name="my/sweep")
    assert info.value.message == (f"{tmp_path / 'my-sweep'} holds a different sweep (other "
                                  "task, overrides or grid)")
    assert info.value.hint == "choose another --name, or `--resume` that directory as it is"
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "x").write_text("")
    with pytest.raises(UserError) as info:
        plan_sweep(TASK, ["learner.alpha=0.1,0.2"], sweeps_dir=tmp_path, name="full")
    assert info.value.message == f"{tmp_path / 'full'} exists and is not a sweep directory"
    (tmp_path / "empty").mkdir()
    assert plan_sweep(TASK, ["learner.alpha=0.1,0.2"], sweeps_dir=tmp_path,
                      name="empty").created
    deep = plan_sweep(TASK, ["learner.alpha=0.1,0.2"], sweeps_dir=tmp_path / "a" / "b")
    assert deep.path.parent == tmp_path / "a" / "b"


def test_a_bad_base_override_keeps_its_set_name(tmp_path):
    from dftseq.errors import SpecError
    from dftseq.sweep.runner import plan_sweep

    with pytest.raises(SpecError) as info:
        plan_sweep(TASK, ["learner.lambda=0.5,7"], sweeps_dir=tmp_path)
    assert info.value.file == "--grid learner.lambda=7"


def test_run_sweep_inline_then_reuse(tmp_path, inline):
    from dftseq.record.reader import read_run
    from dftseq.sweep.runner import plan_sweep, run_sweep

    plan = plan_sweep(TASK, ["learner.alpha=0.1,0.2"], SHORT, trials=2, seed=3,
                      sweeps_dir=tmp_path)
    planned, seen = [], []
    out = run_sweep(plan, workers=1, on_result=seen.append,
                    on_plan=lambda n, d: planned.append((n, d)))
    assert inline.asked == [(1, None)] and inline.warmed == []
    assert planned == [(2, 0)] and [r["index"] for r in out.results] == [0, 1]
    assert out.ran == [0, 1] and out.reused == [] and out.failed == [] and out.wall_s > 0
    assert sorted(r["index"] for r in seen) == [0, 1]
    for r, job in zip(out.results, plan.jobs, strict=True):
        assert r["status"] == "completed" and r["error"] is None and r["key"] == job.key
        assert r["label"] == job.label and r["values"] == {"learner.alpha": job.values[0][1]}
        run = plan.path / layout.RUNS / r["run_dir"]
        assert layout.read_marker(run) == {"schema": layout.CELL_SCHEMA, **r}
        rec = read_run(run)
        assert r["summary"] == summarize(rec.policy_correctness[:, -1],
                                         rec.trials["discovery_transition"],
                                         rec.trials["convergence_transition"])
        assert r["summary"]["trials"] == 2 and r["wall_s"] > 0
    assert layout.read_results(plan.path) == out.results
    again = run_sweep(plan, workers=1, on_plan=lambda n, d: planned.append((n, d)))
    assert planned[-1] == (2, 2) and again.ran == [] and again.reused == [0, 1]
    assert len(inline.asked) == 1  # nothing to run: no executor
    assert again.results == [{**r, "reused": True} for r in out.results]
    assert layout.read_results(plan.path) == again.results  # written with nothing to run
    for r in again.results:  # the reused runs stay where they are
        assert (plan.path / layout.RUNS / r["run_dir"]).is_dir()


def test_workers_and_warm_up(tmp_path, inline, monkeypatch):
    from dftseq.sweep import runner

    plan = runner.plan_sweep(TASK, ["learner.alpha=0.1,0.2,0.3"], SHORT, trials=1,
                             sweeps_dir=tmp_path)
    with pytest.raises(UserError) as info:
        runner.run_sweep(plan, workers=0)
    assert info.value.message == "--workers must be at least 1, got 0"
    assert inline.asked == [] and not plan.path.exists()  # refused: no empty sweep left
    plan = runner.plan_sweep(TASK, ["learner.alpha=0.1,0.2,0.3"], SHORT, trials=1,
                             sweeps_dir=tmp_path)
    monkeypatch.setattr(runner, "default_workers", lambda: 2)
    runner.run_sweep(plan)
    assert inline.asked == [(2, None)] and inline.warmed == [3]


def test_a_refused_sweep_leaves_no_empty_directory(tmp_path, inline, monkeypatch):
    from dftseq.sweep import runner

    plan = runner.plan_sweep(TASK, ["learner.alpha=0.1,0.2"], SHORT, sweeps_dir=tmp_path)
    with pytest.raises(UserError):
        runner.run_sweep(plan, workers=-1)
    assert not plan.path.exists()
    plan = runner.plan_sweep(TASK, ["learner.alpha=0.1,0.2"], SHORT, sweeps_dir=tmp_path)
    reopened = runner.open_sweep(plan.path)
    with pytest.raises(UserError):
        runner.run_sweep(reopened, workers=-1)
    assert plan.path.is_dir()  # not made by this call: kept
    _run_dir(plan.path, "r", M.RUNNING)  # a live cell: refused, and its run is kept
    with pytest.raises(UserError, match="still running"):
        runner.run_sweep(plan, workers=1)
    assert (plan.path / layout.RUNS / "r").is_dir()


def test_warm_kernels_once_per_kind(monkeypatch):
    from dftseq.run import warmup
    from dftseq.sweep import runner

    seen = []
    monkeypatch.setattr(warmup, "warm_up", lambda spec: seen.append(warmup.kind_of(spec)))
    text = TASK.read_text()
    jobs = [_job(i, task_text=text, task_path=str(TASK)) for i in range(3)]
    neural = _job(9, task_text=text, task_path=str(TASK), overrides=("agent=neural",))
    runner.warm_kernels([*jobs, neural, *jobs])
    assert seen == ["transition", "neural"]
    seen.clear()
    monkeypatch.setattr(warmup, "ENTRY", {"transition": "x"})
    runner.warm_kernels([*jobs, neural])
    assert seen == ["transition"]  # every kind seen: stops


def test_an_interrupted_drive_stops_the_pool(tmp_path, inline):
    from dftseq.sweep.runner import plan_sweep, run_sweep

    plan = plan_sweep(TASK, ["learner.alpha=0.1,0.2"], SHORT, trials=1, sweeps_dir=tmp_path)

    def interrupt(result):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(plan, workers=1, on_result=interrupt)
    assert inline.stopped == 1
    assert plan.path.is_dir()


def _fake_outcome(status, error, path):
    from types import SimpleNamespace

    return SimpleNamespace(status=status, error=error, path=path)


def test_run_cell_outcomes(tmp_path, monkeypatch):
    import threading

    import dftseq.run
    from dftseq.sweep import work

    job = _job(2, task_text=TASK.read_text(), task_path=str(TASK), runs_dir=str(tmp_path))
    base = {"index": 2, "label": "c002", "key": "k2", "values": {"learner.alpha": "0.1"}}
    stop = threading.Event()
    monkeypatch.setattr(work, "worker_stop", lambda: stop)
    calls = []

    def fake_train(loaded, runs_dir, name, argv, stop_event, handle_signals):
        calls.append((loaded.overrides, runs_dir, name, argv, stop_event, handle_signals))
        return outcome

    monkeypatch.setattr(dftseq.run, "train", fake_train)
    for status, error, text in [
        ("failed", {"type": "ValueError", "message": "m"}, "ValueError: m"),
        ("interrupted", {"storage": "disk full", "type": "OSError"}, "disk full"),
        ("interrupted", None, None),
    ]:
        run = tmp_path / status
        run.mkdir(exist_ok=True)
        outcome = _fake_outcome(status, error, run)
        r = work.run_cell(job)
        assert r == {**base, "status": status, "run_dir": status, "error": text,
                     "wall_s": r["wall_s"]} and r["wall_s"] >= 0
        assert layout.read_marker(run) is None
    assert calls[0] == ([], str(tmp_path), "c002", [], stop, False)
    stop.set()
    assert work.run_cell(job) == {**base, "status": "cancelled", "run_dir": None,
                                  "wall_s": 0.0, "error": None}
    monkeypatch.setattr(work, "worker_stop", lambda: None)
    bad = _job(2, task_text="name: [", task_path="bad.yaml")
    r = work.run_cell(bad)
    assert r["status"] == "failed" and r["run_dir"] is None
    assert r["error"].startswith("bad.yaml:1:") and "Traceback" in r["traceback"]

    def broken(*a, **k):
        raise RuntimeError("no")

    monkeypatch.setattr(dftseq.run, "train", broken)
    r = work.run_cell(job)
    assert r["error"] == "RuntimeError: no" and r["status"] == "failed"


# --------------------------------------------------------------------------- display


def test_number_formats():
    from dftseq.sweep import display as D

    assert D._fmt(None) == "–" and D._fmt(1.005, 1) == "1.0" and D._fmt(2 / 3) == "0.67"
    assert D._ci(None, [0.1, 0.2]) == "–"
    assert D._ci(0.5, None) == "0.50" and D._ci(0.5, []) == "0.50"
    assert D._ci(0.5, [None, None]) == "0.50"
    assert D._ci(0.5, [0.123, 0.987]) == "0.50 [0.12, 0.99]"
    assert D._int(None) == "–" and D._int(1234.6) == "1,235"


def _cells_of(table) -> list[list[str]]:
    return [list(col.cells) for col in table.columns]


def test_results_table_by_hand():
    from dftseq.sweep.display import results_table

    rows = [
        {"index": 1, "values": {"a.x": "2"}, "status": "failed", "wall_s": 3.25},
        {"index": 0, "values": {"a.x": "1", "b.x": "y"}, "status": "completed", "reused": True,
         "summary": {"discovery_rate": 1.0, "discovery_rate_ci": [0.5, 1.0],
                     "convergence_rate": 0.5, "convergence_rate_ci": [0.1, 0.9],
                     "final_policy_correctness_mean": 0.75,
                     "final_policy_correctness_ci": [0.5, 1.0],
                     "convergence_transition_median": 1500.0}},
        {"index": 2, "status": "running"},
    ]
    t = results_table(rows, ["a.x", "b.x"], "T")
    assert t.title == "T" and results_table([], ["a.x"]).title is None
    assert [c.header for c in t.columns] == [
        "cell", "a.x", "b.x", "status", "discovery [95% CI]", "convergence [95% CI]",
        "final correctness [95% CI]", "median conv.", "wall s"]
    assert [c.justify for c in t.columns] == ["right", "left", "left", "left", "right",
                                              "right", "right", "right", "right"]
    assert _cells_of(t) == [
        ["0", "1", "2"], ["1", "2", "?"], ["y", "?", "?"],
        ["[green]completed (reused)[/]", "[red]failed[/]", "[yellow]running[/]"],
        ["1.00 [0.50, 1.00]", "–", "–"], ["0.50 [0.10, 0.90]", "–", "–"],
        ["0.75 [0.50, 1.00]", "–", "–"], ["1,500", "–", "–"], ["–", "3.2", "–"]]
    assert not t.show_lines
    assert list(results_table([{"index": 0}], [])
                .columns[1].cells) == ["[yellow]?[/]"]


def test_sweep_display_lines_and_live(monkeypatch):
    import io

    from rich.console import Console

    from dftseq.sweep import display as D

    buf = io.StringIO()
    d = D.SweepDisplay(Console(file=buf, width=120), ["a.x"], enabled=False)
    assert not d.enabled and not d.quiet and d.live is None
    d.on_plan(3, 1)
    task = d.progress.tasks[0]
    assert (task.total, task.completed, task.fields["note"]) == (3, 1, "(1 already done)")
    d.on_result({"index": 0, "status": "completed"})
    assert task.completed == 2 and task.fields["note"] == "(1 already done)"
    d.on_result({"index": 4, "status": "failed"})
    assert task.fields["note"] == "[red]1 failed[/]"
    assert buf.getvalue() == "cell 0 completed\ncell 4 failed\n"
    d.on_plan(3, 0)
    assert d.progress.tasks[0].fields["note"] == ""
    q = D.SweepDisplay(Console(file=io.StringIO()), ["a.x"], enabled=True, quiet=True)
    assert not q.enabled and q.quiet
    q.on_plan(1, 0)
    q.on_result({"index": 0, "status": "completed"})
    assert q.live is None and q.console.file.getvalue() == ""
    started = []

    class FakeLive:
        def __init__(self, renderable, console, refresh_per_second):
            started.append(("new", refresh_per_second, console))
            self.shown = renderable

        def start(self):
            started.append("start")

        def update(self, renderable):
            self.shown = renderable

        def stop(self):
            started.append("stop")

    monkeypatch.setattr(D, "Live", FakeLive)
    con = Console(file=io.StringIO())
    v = D.SweepDisplay(con, ["a.x"])
    assert v.enabled
    v.on_plan(20, 0)
    v.on_plan(20, 0)  # one live display only
    assert started == [("new", 4, con), "start"]
    for i in range(D.LIVE_ROWS + 2):
        v.on_result({"index": i, "status": "completed"})
    table = v.live.shown.renderables[1]
    assert table.title == "finished cells"
    assert list(table.columns[0].cells) == [str(i) for i in range(2, D.LIVE_ROWS + 2)]
    assert con.file.getvalue() == ""  # no lines under a live display
    live = v.live
    v.close()
    assert started[-1] == "stop" and v.live is None and live is not None
    v.close()
    assert started.count("stop") == 1


# ------------------------------------------------------------------- the CLI commands


def _cli(*args):
    from typer.testing import CliRunner

    from dftseq.cli.main import app

    return CliRunner().invoke(app, [str(a) for a in args], catch_exceptions=False,
                              env={"COLUMNS": "400"})  # no line of stderr wraps


def test_cli_sweep_runs_reports_and_resumes(tmp_path, inline):
    res = _cli("sweep", TASK, "--grid", "learner.alpha=0.1,0.2", "--trials", "1", "--seed",
               "4", "--transitions", "150", "--set", "run.checkpoint_every=50",
               "--workers", "1", "--sweeps-dir", tmp_path, "--name", "s")
    assert res.exit_code == 0, res.stderr
    path = tmp_path / "s"
    assert res.stdout.splitlines()[-1] == str(path)
    assert "pick_place: 2 cells, 2 run now, 0 reused, " in res.stdout
    assert res.stderr.splitlines() == ["cell 0 completed", "cell 1 completed"]
    cfg = layout.read_config(path)
    assert cfg["base_overrides"] == ["run.checkpoint_every=50", "run.transitions=150",
                                     "run.trials=1", "run.seed=4"]
    again = _cli("--quiet", "sweep", "--resume", path)
    assert again.exit_code == 0, again.stderr
    assert "pick_place: 2 cells, 0 run now, 2 reused, " in again.stdout
    assert "completed (reused)" in again.stdout and again.stderr == ""


def test_cli_sweep_reports_failed_cells(tmp_path, inline, monkeypatch):
    from dftseq.sweep import runner

    def run_cell(job):
        return {"index": job.index, "label": job.label + "[x]", "key": job.key,
                "values": dict(job.values), "status": "failed", "run_dir": None,
                "error": "boom [bold]"}

    monkeypatch.setattr(runner, "run_cell", run_cell)
    res = _cli("sweep", TASK, "--grid", "learner.alpha=0.1,0.2", "--workers", "1",
               "--sweeps-dir", tmp_path)
    assert res.exit_code == 1
    lines = res.stderr.splitlines()
    assert "cell 0 (c000_alpha=0.1[x]) failed: boom [bold]" in lines
    assert "cell 1 (c001_alpha=0.2[x]) failed: boom [bold]" in lines
    assert res.stdout.splitlines()[-1].startswith(str(tmp_path))


def test_cli_sweep_interrupted_says_how_to_resume(tmp_path, inline, monkeypatch):
    from dftseq.sweep import runner

    def run_cell(job):
        raise KeyboardInterrupt

    monkeypatch.setattr(runner, "run_cell", run_cell)
    res = _cli("sweep", TASK, "--grid", "learner.alpha=0.1,0.2", "--workers", "1",
               "--sweeps-dir", tmp_path, "--name", "s")
    assert res.exit_code == 130
    assert res.stderr.splitlines()[-2:] == ["error: interrupted",
                                            f"to finish the sweep: dftseq sweep --resume "
                                            f"{tmp_path / 's'}"]


def test_interrupt_handler_raises_keyboard_interrupt():
    from dftseq.sweep.cli import _interrupt

    with pytest.raises(KeyboardInterrupt):
        _interrupt(2, None)


def test_run_installs_both_handlers_and_restores_them(monkeypatch):
    import signal

    from dftseq.sweep import cli as C
    from dftseq.sweep import runner

    seen = {}

    def run_sweep(plan, workers, scheduler, on_result, on_plan):
        seen["handlers"] = [signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)]
        seen["args"] = (plan, workers, scheduler, on_result, on_plan)
        return "outcome"

    class Display:
        closed = 0

        def on_result(self, r):
            pass

        def on_plan(self, n, d):
            pass

        def close(self):
            self.closed += 1

    monkeypatch.setattr(runner, "run_sweep", run_sweep)
    before = [signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)]
    d = Display()
    assert C._run("plan", 3, "sched", d) == "outcome"
    assert seen["handlers"] == [C._interrupt, C._interrupt]
    assert seen["args"] == ("plan", 3, "sched", d.on_result, d.on_plan)
    assert [signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)] == before
    assert d.closed == 1

    def fail(*a):
        raise KeyboardInterrupt

    monkeypatch.setattr(runner, "run_sweep", fail)
    with pytest.raises(KeyboardInterrupt):
        C._run("plan", 3, None, d)
    assert [signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)] == before
    assert d.closed == 2


@pytest.mark.parametrize("args, lines", [
    (["--resume", "x", "t.yaml"], ["error: --resume takes the sweep as it is: give no TASK, "
                                   "--grid, --set or --transitions"]),
    (["--resume", "x", "--grid", "a=1"], None),
    (["--resume", "x", "--set", "a=1"], None),
    (["--resume", "x", "--transitions", "5"], None),
    ([], ["error: missing TASK.yaml", "hint: dftseq sweep TASK.yaml --grid KEY=V1,V2"]),
], ids=[f"case{i}" for i in range(5)])
def test_cli_sweep_bad_options(tmp_path, args, lines):
    res = _cli("sweep", *args, "--sweeps-dir", tmp_path)
    assert res.exit_code == 2
    want = lines or ["error: --resume takes the sweep as it is: give no TASK, --grid, --set "
                     "or --transitions"]
    assert res.stderr.splitlines() == want
    assert not any(tmp_path.iterdir())


def test_cli_sweep_blames_the_option_the_user_typed(tmp_path):
    res = _cli("sweep", TASK, "--grid", "learner.alpha=0.1,0.2", "--seed", str(2**64),
               "--sweeps-dir", tmp_path)
    assert res.exit_code == 2
    assert res.stderr.startswith(f"error: --seed {2**64}: ")
    res = _cli("sweep", TASK, "--grid", "learner.alpha=0.1,0.2", "--transitions",
               str(10**13), "--sweeps-dir", tmp_path)
    assert res.exit_code == 2 and res.stderr.startswith(f"error: --transitions {10**13}: ")


def test_cli_commands_are_registered_with_their_help():
    import typer

    from dftseq.sweep import cli as C

    app = typer.Typer()
    C.register(app)
    assert [(c.name, c.help, c.callback) for c in app.registered_commands] == [
        ("sweep", C.SWEEP_HELP, C.sweep), ("reproduce", C.REPRODUCE_HELP, C.reproduce)]


@pytest.mark.parametrize("args, lines", [
    (["--level", "x"], ["error: --level 'x': expected one of transition, neural, bullet"]),
    (["--workers", "2"], ["error: --workers and --scheduler apply to --level bullet"]),
    (["--level", "neural", "--scheduler", "tcp://h:1"],
     ["error: --workers and --scheduler apply to --level bullet"]),
    (["--trials", "3"], ["error: --trials applies to --level neural and bullet",
                         "hint: the transition-level report uses the paper's trial counts"]),
    (["--resume", "runs/x"], ["error: --resume applies to --level bullet, without --trials or "
                              "--reset",
                              "hint: the run directory holds its trials, seed and run length"]),
    (["--level", "bullet", "--trials", "3", "--resume", "runs/x"],
     ["error: --resume applies to --level bullet, without --trials or --reset",
      "hint: the run directory holds its trials, seed and run length"]),
    (["--level", "bullet", "--reset", "none", "--resume", "runs/x"],
     ["error: --resume applies to --level bullet, without --trials or --reset",
      "hint: the run directory holds its trials, seed and run length"]),
    (["--reset", "none"], ["error: --reset applies to --level bullet"]),
    (["--level", "bullet", "--reset", "sometimes"],
     ["error: --reset 'sometimes': expected one of scene, robot, none"]),
], ids=[f"case{i}" for i in range(9)])
def test_cli_reproduce_bad_options(args, lines, monkeypatch):
    from dftseq.analysis import report
    from dftseq.analysis import report_levels as RL
    from dftseq.sweep import cli as C

    def ran(*args, **kwargs):  # a refused command runs nothing (and a mutant fails fast)
        raise AssertionError("the command ran")

    for module, name in ((report, "reproduce"), (RL, "reproduce_neural"),
                         (RL, "reproduce_bullet")):
        monkeypatch.setattr(module, name, ran)
    monkeypatch.setattr(C, "scheduler_from",
                        lambda address, *a, **k: ran() if address else None)
    res = _cli("reproduce", *args)
    assert res.exit_code == 2 and res.stderr.splitlines() == lines


def test_cli_reproduce_passes_its_options(tmp_path, monkeypatch):
    from dftseq.analysis import report
    from dftseq.analysis import report_levels as RL
    from dftseq.analysis.style import Output

    calls = []

    def fake(name):
        def run(*args, **kwargs):
            calls.append((name, args, kwargs))
            return tmp_path / name
        return run

    monkeypatch.setattr(report, "reproduce", fake("transition"))
    monkeypatch.setattr(RL, "reproduce_neural", fake("neural"))
    monkeypatch.setattr(RL, "reproduce_bullet", fake("bullet"))
    res = _cli("reproduce", "--quick", "--out", tmp_path / "o", "--seed", "3", "--format",
               "svg", "--dpi", "50", "--runs-dir", tmp_path / "r")
    assert res.exit_code == 0 and res.stdout == f"{tmp_path / 'transition'}\n"
    (name, args, kw), = calls
    assert name == "transition" and args == () and callable(kw.pop("log"))
    assert kw == {"out": tmp_path / "o", "quick": True, "runs_dir": tmp_path / "r",
                  "seed": 3, "output": Output.parse("svg", 50)}
    calls.clear()
    res = _cli("--quiet", "reproduce", "--level", "neural", "--trials", "4")
    assert res.exit_code == 0 and res.stdout == f"{tmp_path / 'neural'}\n"
    assert calls == [("neural", (None, False, Path("runs"), 0, 4, None), {})]
    calls.clear()
    res = _cli("--quiet", "reproduce", "--level", "bullet", "--workers", "2", "--out",
               tmp_path / "b")
    assert res.exit_code == 0 and res.stdout == f"{tmp_path / 'bullet'}\n"
    assert calls == [("bullet", (tmp_path / "b", False, Path("runs"), 0, None, 2, None,
                                 None), {"resume": None, "reset": None})]
    calls.clear()
    res = _cli("--quiet", "reproduce", "--level", "bullet", "--reset", "none")
    assert res.exit_code == 0
    assert calls == [("bullet", (None, False, Path("runs"), 0, None, None, None, None),
                      {"resume": None, "reset": "none"})]
    calls.clear()
    res = _cli("--quiet", "reproduce", "--level", "bullet", "--quick", "--resume",
               tmp_path / "run", "--out", tmp_path / "b")
    assert res.exit_code == 0
    assert calls == [("bullet", (tmp_path / "b", True, Path("runs"), 0, None, None, None,
                                 None), {"resume": tmp_path / "run", "reset": None})]


def test_cli_reproduce_interrupted_exits_130_with_the_command_that_continues(monkeypatch):
    from dftseq.analysis import report_levels as RL
    from dftseq.errors import RunInterrupted

    def stopped(*args, **kwargs):
        raise RunInterrupted("interrupted", hint="continue with `dftseq reproduce --level "
                             "bullet --resume runs/r --out o`")
    monkeypatch.setattr(RL, "reproduce_bullet", stopped)
    res = _cli("reproduce", "--level", "bullet")
    assert res.exit_code == 130
    assert res.stderr.splitlines() == [
        "error: interrupted",
        "hint: continue with `dftseq reproduce --level bullet --resume runs/r --out o`"]


def test_read_config_applies_the_spec_limits(tmp_path):
    """sweep.yaml is read as safely as a task file: flow depth, the node budget with aliases
    expanded, no tags."""
    path = tmp_path / layout.SWEEP_FILE
    aliases = ["a0: &a0 [1,1,1,1,1,1,1,1,1,1]"]
    aliases += [f"a{i}: &a{i} [" + ",".join([f"*a{i - 1}"] * 10) + "]" for i in range(1, 7)]
    for text, message in [
        ("a: " + "[" * 40 + "]" * 40 + "\n", f"{path}: nested deeper than 32 levels"),
        ("\n".join(aliases) + "\n", f"{path}: more than 100,000 values (aliases expanded)"),
        ("schema: !foo x\n", f"{path}: damaged sweep file (could not determine a constructor "
                             "for the tag '!foo')"),
    ]:
        path.write_text(text)
        with pytest.raises(UserError) as info:
            layout.read_config(tmp_path)
        assert info.value.message == message


def test_summary_edges_at_transition_zero_and_of_a_written_run(tmp_path):
    from test_known_record import _make_run

    from dftseq.sweep.summary import summarize_run

    s = summarize([1.0, 1.0], [0, 5], [0, -1])
    assert s["convergence_rate"] == 0.5 and s["convergence_transition_median"] == 0.0
    run = _make_run(tmp_path)  # policy correctness [[0, .25, .5], [.5, .5, .5]]
    assert summarize_run(run) == summarize(np.array([0.5, 0.5]), np.array([20, -1]),
                                           np.array([-1, -1]))
    (tmp_path / "e").mkdir()
    empty = _make_run(tmp_path / "e", checkpoints=0)
    assert summarize_run(empty) == summarize(np.zeros(2), np.array([-1, -1]),
                                             np.array([-1, -1]))


def test_results_csv_of_cells_without_values():
    text = layout.results_csv([{"index": 0, "label": "a", "status": "failed"}])
    assert text.splitlines()[1] == "0,a,failed" + "," * 14


def test_run_cell_times_itself_and_passes_the_overrides(tmp_path, monkeypatch):
    import time

    import dftseq.run
    from dftseq.sweep import work

    monkeypatch.setattr(work, "worker_stop", lambda: None)
    seen = []

    def fake_train(loaded, runs_dir, **kw):
        seen.append(loaded.overrides)
        (tmp_path / "r").mkdir(exist_ok=True)
        return _fake_outcome("interrupted", None, tmp_path / "r")

    monkeypatch.setattr(dftseq.run, "train", fake_train)
    job = _job(1, task_text=TASK.read_text(), task_path=str(TASK), runs_dir=str(tmp_path),
               overrides=("run.trials=1",))
    t0 = time.perf_counter()
    r = work.run_cell(job)
    elapsed = time.perf_counter() - t0
    assert seen == [["run.trials=1"]] and 0 <= r["wall_s"] <= elapsed
    bad = _job(2, task_text="name: [", task_path="bad.yaml")
    t0 = time.perf_counter()
    r = work.run_cell(bad)
    elapsed = time.perf_counter() - t0
    assert 0 <= r["wall_s"] <= elapsed


def test_reproduce_resets_are_the_worlds():
    from dftseq.bullet.resets import MODES
    from dftseq.sweep.cli import RESETS

    assert RESETS == MODES
