"""Known answers for :mod:`dftseq.run.cluster` (the Dask path, TLS included) in this process,
without a real cluster: the address and TLS option checks, the messages of each failure,
and the handshake against local peers that are not schedulers (bounded by short timeouts).
"""

from __future__ import annotations

import socket
import ssl
import threading
import types
from contextlib import contextmanager, suppress
from pathlib import Path

import pytest

from dftseq.errors import UserError
from dftseq.run import cluster as C

pytest.importorskip("distributed", reason="needs dftseq[dask]")

HINT_TCP = ("check the address and port of `dask scheduler` (a tls:// scheduler needs "
            "--scheduler tls://... with --tls-ca/--tls-cert/--tls-key)")
HINT_TLS = ("check the address, and that --tls-ca is the CA of the scheduler's certificate "
            "and --tls-cert/--tls-key a client certificate it accepts")
HINT_START = "start one with `dask scheduler` and workers with `dask worker tcp://HOST:8786`"
EXAMPLE = "e.g. tcp://head:8786, or tls://head:8786 with --tls-ca/--tls-cert/--tls-key"


def _refused(fn, *args, **kw) -> UserError:
    with pytest.raises(UserError) as info:
        fn(*args, **kw)
    return info.value


# ------------------------------------------------------------------------ addresses
@pytest.mark.parametrize(("typed", "address"), [
    ("head:8786", "tcp://head:8786"), (" tcp://h:1 ", "tcp://h:1"), ("tls://h:65535",
                                                                    "tls://h:65535"),
    ("tcp://[::1]:8786", "tcp://[::1]:8786"), ("tcp://h:8786/", "tcp://h:8786"),
    ("TCP://Head:1", "tcp://head:1"),
])
def test_parse_address_normalises(typed, address):
    assert C.parse_address(typed) == address


@pytest.mark.parametrize(("typed", "message"), [
    ("", "--scheduler: empty address"),
    ("   ", "--scheduler: empty address"),
    ("tcp://h:99999", "--scheduler tcp://h:99999: bad address (Port out of range 0-65535)"),
    ("udp://h:1", "--scheduler udp://h:1: unsupported protocol 'udp':// (dftseq connects "
                  "over tcp:// or tls://)"),
    ("tcp://:1", "--scheduler tcp://:1: no host"),
    ("tcp://h", "--scheduler tcp://h: no port (Dask's default is 8786)"),
    ("tcp://h:0", "--scheduler tcp://h:0: no port (Dask's default is 8786)"),
    ("tcp://h:1/x", "--scheduler tcp://h:1/x: unexpected text after host:port"),
    ("tcp://h:1?q", "--scheduler tcp://h:1?q: unexpected text after host:port"),
    ("tcp://h:1#f", "--scheduler tcp://h:1#f: unexpected text after host:port"),
    ("tcp://u@h:1", "--scheduler tcp://u@h:1: unexpected text after host:port"),
    ("tcp://:@h:1", "--scheduler tcp://:@h:1: unexpected text after host:port"),
])
def test_parse_address_refuses_with_the_example(typed, message):
    e = _refused(C.parse_address, typed)
    assert str(e) == message and e.hint == EXAMPLE


def test_parse_scheduler_without_an_address(tmp_path):
    assert C.parse_scheduler(None) is None
    for opt, kw in (("--tls-ca", {"tls_ca": tmp_path}), ("--tls-cert", {"tls_cert": tmp_path}),
                    ("--tls-key", {"tls_key": tmp_path})):
        e = _refused(C.parse_scheduler, None, **kw)
        assert str(e) == f"{opt} needs --scheduler tls://HOST:PORT"
    e = _refused(C.parse_scheduler, None, tls_cert=tmp_path, tls_key=tmp_path)
    assert str(e) == "--tls-cert needs --scheduler tls://HOST:PORT"


@pytest.mark.parametrize("t", [0, -1, float("nan"), float("inf"), 3600.5, "5", None])
def test_parse_scheduler_refuses_a_bad_timeout(t):
    e = _refused(C.parse_scheduler, "h:1", timeout_s=t)
    assert str(e) == f"--connect-timeout {t}: expected seconds in (0, 3600]"


def test_parse_scheduler_by_hand(tmp_path):
    s = C.parse_scheduler("h:1")
    assert s == C.Scheduler("tcp://h:1", None, None, None, 10.0) and not s.tls
    assert C.DEFAULT_TIMEOUT_S == 10.0
    assert str(s) == "tcp://h:1"
    assert C.parse_scheduler("h:1", timeout_s=3600).timeout_s == 3600.0
    s = C.parse_scheduler("h:1", timeout_s=2)
    assert s.timeout_s == 2.0 and isinstance(s.timeout_s, float)
    ca, cert, key = (tmp_path / n for n in ("ca.pem", "c.pem", "k.pem"))
    for p in (ca, cert, key):
        p.write_text("x")
    s = C.parse_scheduler("tls://h:2", ca, cert, key, 1.5)
    assert s == C.Scheduler("tls://h:2", ca, cert, key, 1.5) and s.tls
    e = _refused(C.parse_scheduler, "tcp://h:2", ca)
    assert str(e) == "--tls-ca applies to a tls:// scheduler, not tcp://h:2"
    assert e.hint == "use --scheduler tls://h:2"
    e = _refused(C.parse_scheduler, "h:2", None, cert, key)
    assert str(e) == "--tls-cert applies to a tls:// scheduler, not tcp://h:2"
    e = _refused(C.parse_scheduler, "tls://h:2", ca, cert, None)
    assert str(e) == ("--tls-cert and --tls-key go together (this client's certificate and "
                      "its private key)")
    e = _refused(C.parse_scheduler, "tls://h:2", ca, None, key)
    assert str(e).startswith("--tls-cert and --tls-key go together")
    # a certificate that holds its key needs no --tls-key
    both = tmp_path / "both.pem"
    both.write_bytes(b"-----BEGIN CERTIFICATE-----\n-----BEGIN PRIVATE KEY-----\n")
    assert C.parse_scheduler("tls://h:2", ca, both).tls_key is None
    assert C.parse_scheduler("tls://h:2").tls_ca is None


def test_tls_files_must_be_readable(tmp_path):
    missing = tmp_path / "none.pem"
    e = _refused(C.parse_scheduler, "tls://h:1", missing)
    assert str(e) == f"--tls-ca {missing}: No such file or directory"
    (tmp_path / "ok.pem").write_text("x")
    e = _refused(C.parse_scheduler, "tls://h:1", tmp_path / "ok.pem", missing, tmp_path / "ok.pem")
    assert str(e) == f"--tls-cert {missing}: No such file or directory"
    e = _refused(C.parse_scheduler, "tls://h:1", None, tmp_path / "ok.pem", missing)
    assert str(e) == f"--tls-key {missing}: No such file or directory"
    e = _refused(C._readable, "--x", tmp_path)  # a directory
    assert str(e) == f"--x {tmp_path}: Is a directory"
    assert C._readable("--x", None) is None


def test_combined_certificate(tmp_path):
    p = tmp_path / "c.pem"
    p.write_bytes(b"...RSA PRIVATE KEY-----...")
    assert C._combined(p) is True
    p.write_bytes(b"-----BEGIN CERTIFICATE-----")
    assert C._combined(p) is False
    assert C._combined(None) is False
    assert C._combined(tmp_path / "missing") is False


def test_as_scheduler():
    s = C.Scheduler("tcp://a:1")
    assert C.as_scheduler(s) is s
    assert C.as_scheduler("b:2") == C.Scheduler("tcp://b:2")
    with pytest.raises(UserError):
        C.as_scheduler("udp://x:1")


# ------------------------------------------------------------------------ TLS objects
@pytest.fixture(scope="module")
def pems(tmp_path_factory):
    from distributed.security import Security

    sec = Security.temporary()
    d = tmp_path_factory.mktemp("pems")
    (d / "ca.pem").write_text(sec.tls_ca_file)
    (d / "cert.pem").write_text(sec.tls_client_cert)
    (d / "key.pem").write_text(sec.tls_client_key)
    return d


def test_security_of_each_kind(pems, tmp_path):
    assert C.security(C.Scheduler("tcp://h:1", pems / "ca.pem")) is None
    default = C.security(C.Scheduler("tls://h:1"))
    assert default is not None and not default.require_encryption
    sec = C.security(C.Scheduler("tls://h:1", pems / "ca.pem", pems / "cert.pem",
                                 pems / "key.pem"))
    assert sec.require_encryption
    assert sec.tls_ca_file == str(pems / "ca.pem")
    assert sec.tls_client_cert == str(pems / "cert.pem")
    assert sec.tls_client_key == str(pems / "key.pem")
    only_ca = C.security(C.Scheduler("tls://h:1", pems / "ca.pem"))
    assert only_ca.tls_ca_file == str(pems / "ca.pem") and only_ca.tls_client_cert is None
    assert only_ca.tls_client_key is None and only_ca.require_encryption
    only_cert = C.security(C.Scheduler("tls://h:1", None, pems / "cert.pem", pems / "key.pem"))
    assert only_cert.tls_ca_file is None and only_cert.tls_client_cert == str(pems / "cert.pem")
    args = sec.get_connection_args("client")
    assert isinstance(args["ssl_context"], ssl.SSLContext)


def test_security_refuses_files_that_are_not_certificates(tmp_path, pems):
    bad = tmp_path / "bad.pem"
    bad.write_text("not a certificate")
    # found when the scheduler is checked, before any connection (was an internal error)
    for files in ((bad, pems / "cert.pem", pems / "key.pem"),
                  (pems / "ca.pem", bad, pems / "key.pem"),
                  (pems / "ca.pem", pems / "cert.pem", bad)):
        with pytest.raises(UserError) as info:
            C.security(C.Scheduler("tls://h:1", *files))
        assert str(info.value).startswith("--tls-ca/--tls-cert/--tls-key: ")
        assert info.value.__cause__ is None


# ------------------------------------------------------------------------ messages
def test_reason_and_hints():
    assert C._reason(None) == "NoneType"
    assert C._reason(ValueError("")) == "ValueError"
    assert C._reason(ValueError("  first\nsecond")) == "first"
    assert C._reason(ValueError("x" * 300)) == "x" * 160
    assert C._hint(C.Scheduler("tcp://h:1")) == HINT_TCP
    assert C._hint(C.Scheduler("tls://h:1")) == HINT_TLS


def test_causes_follow_the_chain_and_stop():
    a = ValueError("a")
    b = KeyError("b")
    c = OSError("c")
    b.__cause__ = a
    c.__context__ = b
    assert list(C._causes(c)) == [c, b, a]
    assert list(C._causes(None)) == []
    loop = ValueError("loop")
    loop.__cause__ = loop
    assert len(list(C._causes(loop))) == 10


def test_unreachable_messages():
    tcp, tls = C.Scheduler("tcp://h:1"), C.Scheduler("tls://h:1")
    e = C._unreachable(tls, ssl.SSLError(1, "[SSL] certificate verify failed"))
    assert str(e).startswith("TLS handshake with tls://h:1 failed (") and e.hint == HINT_TLS
    wrapped = OSError("outer")
    wrapped.__cause__ = ssl.SSLError("inner bad cert")
    e = C._unreachable(tcp, wrapped)
    assert str(e).startswith("TLS handshake with tcp://h:1 failed (")
    assert "inner bad cert" in str(e)
    e = C._unreachable(tls, OSError("the TLS layer said no"))
    assert str(e) == "TLS handshake with tls://h:1 failed (the TLS layer said no)"
    e = C._unreachable(tls, OSError("SSL: wrong version"))
    assert str(e) == "TLS handshake with tls://h:1 failed (SSL: wrong version)"
    e = C._unreachable(tcp, OSError("SSL: only named"))  # tcp: text alone is not TLS
    assert str(e) == "cannot reach the Dask scheduler at tcp://h:1 (SSL: only named)"
    assert e.hint == HINT_TCP
    e = C._unreachable(tcp, ConnectionRefusedError("no"))
    assert str(e) == "cannot reach the Dask scheduler at tcp://h:1: connection refused"
    assert e.hint == HINT_START
    e = C._unreachable(tcp, OSError("Connection refused by peer"))
    assert str(e).endswith(": connection refused")
    e = C._unreachable(tcp, None)
    assert str(e) == "cannot reach the Dask scheduler at tcp://h:1 (NoneType)"
    outer = OSError("outer")
    outer.__cause__ = TimeoutError("deepest")
    e = C._unreachable(tcp, outer)
    assert str(e) == "cannot reach the Dask scheduler at tcp://h:1 (deepest)"


# ------------------------------------------------------------------------ local peers
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextmanager
def _peer(answer: bytes | None):
    """A local listener: sends ``answer`` to each client (None: says nothing) and keeps the
    connection until the test ends."""
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(4)
    conns, done = [], threading.Event()

    def serve():
        srv.settimeout(0.05)
        while not done.is_set():
            try:
                c, _ = srv.accept()
            except OSError:
                continue
            conns.append(c)
            if answer is not None:
                with suppress(OSError):
                    c.sendall(answer)

    t = threading.Thread(target=serve, daemon=True)
    t.start()
    try:
        yield srv.getsockname()[1]
    finally:
        done.set()
        t.join(5)
        for c in conns:
            c.close()
        srv.close()


def test_a_refused_port_is_said_plainly():
    port = _free_port()
    s = C.Scheduler(f"tcp://127.0.0.1:{port}", timeout_s=2.0)
    e = _refused(C.verify_scheduler, s, None)
    assert str(e) == (f"cannot reach the Dask scheduler at tcp://127.0.0.1:{port}: connection "
                      "refused")
    assert e.hint == HINT_START
    e = _refused(C.verify, f"127.0.0.1:{port}")
    assert str(e).endswith("connection refused")


def test_reachable_names_each_failure(monkeypatch):
    s = C.Scheduler("tcp://nohost.invalid:1", timeout_s=1.5)

    def raising(exc):
        def connect(addr, timeout):
            assert addr == ("nohost.invalid", 1) and timeout == 1.5
            raise exc
        return connect

    monkeypatch.setattr(C.socket, "create_connection",
                        raising(socket.gaierror(-2, "Name or service not known")))
    e = _refused(C._reachable, s)
    assert str(e) == ("cannot reach the Dask scheduler at tcp://nohost.invalid:1: unknown "
                      "host nohost.invalid (Name or service not known)")
    assert e.hint == HINT_TCP
    monkeypatch.setattr(C.socket, "create_connection", raising(TimeoutError()))
    e = _refused(C._reachable, s)
    assert str(e) == ("cannot reach the Dask scheduler at tcp://nohost.invalid:1: no "
                      "connection within 1.5 s")
    assert e.hint == HINT_TCP
    monkeypatch.setattr(C.socket, "create_connection", raising(OSError(113, "No route")))
    e = _refused(C._reachable, s)
    assert str(e) == "cannot reach the Dask scheduler at tcp://nohost.invalid:1: No route"
    monkeypatch.setattr(C.socket, "create_connection", raising(OSError("bare")))
    e = _refused(C._reachable, s)
    assert str(e) == "cannot reach the Dask scheduler at tcp://nohost.invalid:1: bare"
    closed = []

    class Sock:
        def close(self):
            closed.append(1)

    monkeypatch.setattr(C.socket, "create_connection", lambda addr, timeout: Sock())
    C._reachable(s)
    assert closed == [1]


def test_a_silent_peer_is_not_a_scheduler_within_the_timeout():
    with _peer(None) as port:
        s = C.Scheduler(f"tcp://127.0.0.1:{port}", timeout_s=0.5)
        e = _refused(C.verify_scheduler, s, None)
    assert str(e) == (f"not a Dask scheduler at tcp://127.0.0.1:{port}: no Dask handshake "
                      "within 0.5 s")
    assert e.hint == HINT_TCP


def test_a_peer_that_answers_garbage_is_not_a_scheduler():
    with _peer(b"HTTP/1.0 200 OK\r\n\r\n" + bytes(range(256)) * 8) as port:
        s = C.Scheduler(f"tcp://127.0.0.1:{port}", timeout_s=2.0)
        e = _refused(C.verify_scheduler, s, None)
    assert str(e).startswith(f"not a Dask scheduler at tcp://127.0.0.1:{port}")
    assert e.hint == HINT_TCP


def test_a_plain_peer_of_a_tls_address_fails_the_handshake(pems):
    sec = C.security(C.Scheduler("tls://h:1", pems / "ca.pem", pems / "cert.pem",
                                 pems / "key.pem"))
    with _peer(b"not tls at all" * 10) as port:
        s = C.Scheduler(f"tls://127.0.0.1:{port}", pems / "ca.pem", pems / "cert.pem",
                        pems / "key.pem", timeout_s=2.0)
        e = _refused(C.verify_scheduler, s, sec)
    assert f"tls://127.0.0.1:{port}" in str(e) and str(e).startswith(("TLS handshake",
                                                                      "not a Dask scheduler"))
    assert e.hint == HINT_TLS


def test_identity_replies_other_than_a_schedulers(monkeypatch):
    s = C.Scheduler("tcp://127.0.0.1:9", timeout_s=1.0)
    monkeypatch.setattr(C, "_reachable", lambda s: None)

    def answering(reply):
        async def identify(address, timeout_s, args):
            assert (address, timeout_s, args) == ("tcp://127.0.0.1:9", 1.0, {})
            return reply
        return identify

    monkeypatch.setattr(C, "_identify", answering({"type": "Worker"}))
    e = _refused(C.verify_scheduler, s, None)
    assert str(e) == "not a Dask scheduler at tcp://127.0.0.1:9 (it is a Worker)"
    assert e.hint == HINT_TCP
    monkeypatch.setattr(C, "_identify", answering([1, 2]))
    e = _refused(C.verify_scheduler, s, None)
    assert str(e) == "not a Dask scheduler at tcp://127.0.0.1:9 (it is a list)"
    monkeypatch.setattr(C, "_identify", answering({"type": "Scheduler", "id": "x"}))
    C.verify_scheduler(s, None)  # accepted

    async def garbage(*a):
        raise MemoryError()

    monkeypatch.setattr(C, "_identify", garbage)
    e = _refused(C.verify_scheduler, s, None)
    assert str(e) == ("not a Dask scheduler at tcp://127.0.0.1:9 (its answer is not Dask's "
                      "protocol: MemoryError)")

    async def tls_fails(*a):
        raise ssl.SSLError(1, "bad handshake")

    monkeypatch.setattr(C, "_identify", tls_fails)
    e = _refused(C.verify_scheduler, s, None)
    assert str(e).startswith("TLS handshake with tcp://127.0.0.1:9 failed (")

    async def unreachable(*a):
        raise C._Unreachable() from ConnectionRefusedError("refused")

    monkeypatch.setattr(C, "_identify", unreachable)
    e = _refused(C.verify_scheduler, s, None)
    assert str(e) == "cannot reach the Dask scheduler at tcp://127.0.0.1:9: connection refused"


def test_quiet_distributed_restores_the_level():
    import logging

    log = logging.getLogger("distributed")
    old = log.level
    log.setLevel(logging.INFO)
    try:
        with C._quiet_distributed():
            assert log.level == logging.CRITICAL
        assert log.level == logging.INFO
    finally:
        log.setLevel(old)


def test_verify_without_distributed(monkeypatch):
    import builtins

    real = builtins.__import__

    def no_dask(name, *a, **k):
        if name == "distributed":
            raise ImportError(name)
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_dask)
    e = _refused(C.verify, "h:1")
    assert str(e) == "--scheduler needs Dask distributed, which is not installed"
    assert e.hint == "pip install 'dftseq[dask]'"


def test_verify_returns_the_security(monkeypatch, pems):
    seen = []
    monkeypatch.setattr(C, "verify_scheduler", lambda s, sec: seen.append((s, sec)))
    assert C.verify("h:1") is None and seen[-1] == (C.Scheduler("tcp://h:1"), None)
    s = C.Scheduler("tls://h:1", pems / "ca.pem", pems / "cert.pem", pems / "key.pem")
    sec = C.verify(s)
    assert sec is seen[-1][1] and sec.require_encryption


def test_dask_client_says_why_it_cannot_connect_and_closes(monkeypatch):
    import distributed

    monkeypatch.setattr(C, "verify", lambda s: "SEC")
    made = []

    class Client:
        def __init__(self, address, timeout, security):
            made.append((address, timeout, security))
            if address.endswith(":2"):
                raise OSError("first line\nsecond")
            self.closed = False

        def close(self):
            self.closed = True

    monkeypatch.setattr(distributed, "Client", Client)
    with C.dask_client(C.Scheduler("tcp://h:1", timeout_s=4.0)) as client:
        assert made == [("tcp://h:1", 4.0, "SEC")] and not client.closed
    assert client.closed
    e = _refused(lambda: C.dask_client("h:2").__enter__())
    assert str(e) == "cannot connect to the Dask scheduler at tcp://h:2 (first line)"
    assert e.hint == HINT_TCP


def test_scheduler_paths_are_paths(tmp_path):
    s = C.Scheduler("tls://h:1", Path("a"))
    assert s.tls_ca == Path("a") and s.tls_cert is None and s.timeout_s == 10.0
    assert C.SCHEMES == ("tcp", "tls")


# ------------------------------------------------------------------------ the handshake
class _Comm:
    def __init__(self, log, reply):
        self.log, self.reply = log, reply

    async def write(self, msg):
        self.log.append(("write", msg))

    async def read(self):
        self.log.append("read")
        return self.reply

    def abort(self):
        self.log.append("abort")


def _identify_with(monkeypatch, connect, timeout_s):
    import asyncio

    import distributed.comm

    waits = []

    async def wait_for(aw, left):
        waits.append(left)
        return await aw

    monkeypatch.setattr(distributed.comm, "connect", connect)
    monkeypatch.setattr(C, "asyncio", types.SimpleNamespace(
        get_running_loop=asyncio.get_running_loop, wait_for=wait_for, run=asyncio.run))
    out = asyncio.run(C._identify("tcp://h:1", timeout_s, {"ssl_context": "CTX"}))
    return out, waits


def test_identify_asks_for_the_identity_within_what_is_left(monkeypatch):
    log, seen = [], {}

    async def connect(address, **kw):
        seen.update(kw, address=address)
        return _Comm(log, {"type": "Scheduler"})

    out, waits = _identify_with(monkeypatch, connect, 4.0)
    assert out == {"type": "Scheduler"}
    assert seen == {"address": "tcp://h:1", "timeout": 0.9 * 4.0, "deserialize": True,
                    "ssl_context": "CTX"}
    assert log == [("write", {"op": "identity", "reply": True}), "read", "abort"]
    assert len(waits) == 2 and all(3.0 < w <= 4.0 for w in waits)
    _, waits = _identify_with(monkeypatch, connect, 0.001)
    assert waits == [0.01, 0.01]  # never less than 10 ms


def test_identify_aborts_the_connection_when_reading_fails(monkeypatch):
    log = []

    class Broken(_Comm):
        async def read(self):
            raise EOFError("closed")

    async def connect(address, **kw):
        return Broken(log, None)

    with pytest.raises(EOFError):
        _identify_with(monkeypatch, connect, 1.0)
    assert log[-1] == "abort"


@pytest.mark.parametrize("exc", ["os", "fatal"])
def test_identify_tells_a_failed_connection_apart(monkeypatch, exc):
    from distributed.comm.core import FatalCommClosedError

    cause = OSError("no route") if exc == "os" else FatalCommClosedError("tls refused")

    async def connect(address, **kw):
        raise cause

    with pytest.raises(C._Unreachable) as info:
        _identify_with(monkeypatch, connect, 1.0)
    assert info.value.__cause__ is cause
