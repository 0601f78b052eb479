"""Where a Dask scheduler is and how to reach it: the address, TLS, a bounded handshake.

``--scheduler`` is checked before anything is written (:func:`parse_scheduler`): only
``tcp://HOST:PORT`` and ``tls://HOST:PORT`` (``HOST:PORT`` means ``tcp://``), a port in
1..65535, nothing else in it. TLS goes through ``distributed.security.Security``: the
CA that signed the scheduler's certificate, and this client's certificate and key (or
Dask's own configuration, ``distributed.comm.tls.*``, when none is given).

Before a ``distributed.Client`` is made, :func:`verify_scheduler` connects and asks the
peer who it is (Dask's ``identity`` request), all within the connect timeout: a peer
that is not a Dask scheduler (a web server, a listener that never answers, random
bytes) is a :class:`~dftseq.errors.UserError` ("not a Dask scheduler at ...") instead of
a hang or a failed allocation (``distributed.comm.connect`` waits for the peer's
handshake without a time limit).
"""

from __future__ import annotations

import asyncio
import logging
import math
import socket
import ssl
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING
from urllib.parse import urlsplit

from dftseq.errors import UserError

if TYPE_CHECKING:
    from distributed import Client
    from distributed.security import Security

DEFAULT_TIMEOUT_S = 10.0
SCHEMES = ("tcp", "tls")
_EXAMPLE = "e.g. tcp://head:8786, or tls://head:8786 with --tls-ca/--tls-cert/--tls-key"


@dataclass(frozen=True)
class Scheduler:
    """A checked scheduler address plus the TLS files and the connect timeout."""

    address: str  # tcp://host:port or tls://host:port
    tls_ca: Path | None = None
    tls_cert: Path | None = None
    tls_key: Path | None = None
    timeout_s: float = DEFAULT_TIMEOUT_S

    @property
    def tls(self) -> bool:
        return self.address.startswith("tls://")

    def __str__(self) -> str:
        return self.address


#: what the layers that run work accept as ``scheduler=``: an address or a checked one
SchedulerLike = str | Scheduler


def parse_address(text: str) -> str:
    """``tcp://host:port`` or ``tls://host:port`` from what the user typed; UserError else."""
    raw = text.strip()
    if not raw:
        raise UserError("--scheduler: empty address", hint=_EXAMPLE)
    full = raw if "://" in raw else f"tcp://{raw}"
    try:
        parts = urlsplit(full)
        port = parts.port
    except ValueError as exc:
        raise UserError(f"--scheduler {text}: bad address ({exc})", hint=_EXAMPLE) from None
    if parts.scheme not in SCHEMES:
        raise UserError(f"--scheduler {text}: unsupported protocol {parts.scheme!r}:// "
                        "(dftseq connects over tcp:// or tls://)", hint=_EXAMPLE)
    if not parts.hostname:
        raise UserError(f"--scheduler {text}: no host", hint=_EXAMPLE)
    if port is None or port == 0:
        raise UserError(f"--scheduler {text}: no port (Dask's default is 8786)", hint=_EXAMPLE)
    if parts.path not in ("", "/") or parts.query or parts.fragment or parts.username \
            or parts.password is not None:
        raise UserError(f"--scheduler {text}: unexpected text after host:port", hint=_EXAMPLE)
    host = f"[{parts.hostname}]" if ":" in parts.hostname else parts.hostname
    return f"{parts.scheme}://{host}:{port}"


def _readable(option: str, path: Path | None) -> Path | None:
    if path is None:
        return None
    try:
        with open(path, "rb") as f:
            f.read(1)
    except OSError as exc:
        raise UserError(f"{option} {path}: {exc.strerror or exc}") from None
    return path


def parse_scheduler(address: str | None, tls_ca: Path | None = None,
                    tls_cert: Path | None = None, tls_key: Path | None = None,
                    timeout_s: float = DEFAULT_TIMEOUT_S) -> Scheduler | None:
    """The checked :class:`Scheduler` of the command-line options (``None``: no cluster)."""
    tls_given = [o for o, v in (("--tls-ca", tls_ca), ("--tls-cert", tls_cert),
                                ("--tls-key", tls_key)) if v is not None]
    if address is None:
        if tls_given:
            raise UserError(f"{tls_given[0]} needs --scheduler tls://HOST:PORT")
        return None
    if not (isinstance(timeout_s, int | float) and math.isfinite(timeout_s)
            and 0 < timeout_s <= 3600):
        raise UserError(f"--connect-timeout {timeout_s}: expected seconds in (0, 3600]")
    checked = parse_address(address)
    if tls_given and not checked.startswith("tls://"):
        raise UserError(f"{tls_given[0]} applies to a tls:// scheduler, not {checked}",
                        hint=f"use --scheduler tls://{checked.split('://', 1)[1]}")
    if (tls_cert is None) != (tls_key is None) and not _combined(tls_cert):
        raise UserError("--tls-cert and --tls-key go together (this client's certificate "
                        "and its private key)")
    return Scheduler(checked, _readable("--tls-ca", tls_ca), _readable("--tls-cert", tls_cert),
                     _readable("--tls-key", tls_key), float(timeout_s))


def _combined(cert: Path | None) -> bool:
    """A certificate file that also holds its key (PEM with both) needs no --tls-key."""
    try:
        return cert is not None and b"PRIVATE KEY-----" in Path(cert).read_bytes()
    except OSError:
        return False


def as_scheduler(scheduler: SchedulerLike) -> Scheduler:
    """A :class:`Scheduler` for an address string given by library callers."""
    if isinstance(scheduler, Scheduler):
        return scheduler
    checked = parse_scheduler(scheduler)
    assert checked is not None
    return checked


def security(s: Scheduler) -> Security | None:
    """``distributed.security.Security`` of a tls:// scheduler (None for tcp://)."""
    if not s.tls:
        return None
    from distributed.security import Security

    if s.tls_ca is None and s.tls_cert is None:
        return Security()  # Dask's configuration: distributed.comm.tls.*
    try:
        sec = Security(tls_ca_file=str(s.tls_ca) if s.tls_ca else None,
                       tls_client_cert=str(s.tls_cert) if s.tls_cert else None,
                       tls_client_key=str(s.tls_key) if s.tls_key else None,
                       require_encryption=True)
        # Security reads the files only when asked for a context: a file that is not a
        # certificate (or key) is refused here, not as an internal error later
        sec.get_connection_args("client")
        return sec
    except (OSError, ValueError, ssl.SSLError) as exc:
        raise UserError(f"--tls-ca/--tls-cert/--tls-key: {exc}") from None


class _Unreachable(Exception):
    """The connection itself failed (``__cause__``: why), before any handshake."""


async def _identify(address: str, timeout_s: float, connection_args: dict[str, object]
                    ) -> object:
    """Connect (distributed retries for 0.9 ``timeout_s``), then the handshake and Dask's
    ``identity`` request, which get no time limit from distributed: the caller's does."""
    from distributed.comm import connect
    from distributed.comm.core import FatalCommClosedError

    loop = asyncio.get_running_loop()
    start = loop.time()
    try:
        comm = await connect(address, timeout=0.9 * timeout_s, deserialize=True,
                             **connection_args)
    except (OSError, FatalCommClosedError) as exc:
        raise _Unreachable() from exc
    try:
        left = max(0.01, timeout_s - (loop.time() - start))
        await asyncio.wait_for(comm.write({"op": "identity", "reply": True}), left)
        left = max(0.01, timeout_s - (loop.time() - start))
        return await asyncio.wait_for(comm.read(), left)
    finally:
        comm.abort()


@contextmanager
def _quiet_distributed() -> Iterator[None]:
    """distributed logs a failed connection itself; dftseq reports it in one line."""
    log = logging.getLogger("distributed")
    level = log.level
    log.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        log.setLevel(level)


def verify_scheduler(s: Scheduler, sec: Security | None) -> None:
    """Within about ``s.timeout_s``: connect, ask the peer's identity, check it is a
    scheduler; a :class:`UserError` saying what is wrong otherwise."""
    args = sec.get_connection_args("client") if sec is not None else {}
    where = s.address
    _reachable(s)
    try:
        with _quiet_distributed():
            # the outer limit also bounds a handshake that distributed would wait for
            reply = asyncio.run(asyncio.wait_for(_identify(where, s.timeout_s, args),
                                                 s.timeout_s))
    except _Unreachable as exc:
        raise _unreachable(s, exc.__cause__) from None
    except TimeoutError:
        raise UserError(f"not a Dask scheduler at {where}: no Dask handshake within "
                        f"{s.timeout_s:g} s", hint=_hint(s)) from None
    except ssl.SSLError as exc:
        raise UserError(f"TLS handshake with {where} failed ({_reason(exc)})",
                        hint=_hint(s)) from None
    except Exception as exc:  # garbage from the peer: a decoding error, a MemoryError
        raise UserError(f"not a Dask scheduler at {where} (its answer is not Dask's "
                        f"protocol: {type(exc).__name__})", hint=_hint(s)) from None
    if not (isinstance(reply, dict) and reply.get("type") == "Scheduler"):
        kind = reply.get("type") if isinstance(reply, dict) else type(reply).__name__
        raise UserError(f"not a Dask scheduler at {where} (it is a {kind})", hint=_hint(s))


def _reachable(s: Scheduler) -> None:
    """A plain TCP connection first, so that a refused or unknown address is said plainly
    (distributed's connect retries such failures until its timeout and then reports only
    that it timed out)."""
    host, port = urlsplit(s.address).hostname, urlsplit(s.address).port
    try:
        socket.create_connection((host, port), timeout=s.timeout_s).close()
    except ConnectionRefusedError:
        raise UserError(f"cannot reach the Dask scheduler at {s.address}: connection "
                        "refused", hint="start one with `dask scheduler` and workers with "
                        "`dask worker tcp://HOST:8786`") from None
    except socket.gaierror as exc:
        raise UserError(f"cannot reach the Dask scheduler at {s.address}: unknown host "
                        f"{host} ({exc.strerror})", hint=_hint(s)) from None
    except TimeoutError:
        raise UserError(f"cannot reach the Dask scheduler at {s.address}: no connection "
                        f"within {s.timeout_s:g} s", hint=_hint(s)) from None
    except OSError as exc:
        raise UserError(f"cannot reach the Dask scheduler at {s.address}: "
                        f"{exc.strerror or exc}", hint=_hint(s)) from None


def _causes(exc: BaseException | None) -> Iterator[BaseException]:
    seen = 0
    while exc is not None and seen < 10:
        yield exc
        exc, seen = exc.__cause__ or exc.__context__, seen + 1


def _unreachable(s: Scheduler, exc: BaseException | None) -> UserError:
    """Why the connection to ``s`` could not be made, in one line."""
    chain = list(_causes(exc))
    tls = next((e for e in chain if isinstance(e, ssl.SSLError)), None)
    if tls is not None or (s.tls and any("SSL" in str(e) or "TLS" in str(e) for e in chain)):
        return UserError(f"TLS handshake with {s.address} failed "
                         f"({_reason(tls or chain[-1])})", hint=_hint(s))
    if any(isinstance(e, ConnectionRefusedError) or "refused" in str(e) for e in chain):
        return UserError(f"cannot reach the Dask scheduler at {s.address}: connection "
                         "refused", hint="start one with `dask scheduler` and workers with "
                         "`dask worker tcp://HOST:8786`")
    return UserError(f"cannot reach the Dask scheduler at {s.address} "
                     f"({_reason(chain[-1] if chain else None)})", hint=_hint(s))


def _reason(exc: BaseException | None) -> str:
    text = str(exc).strip().splitlines()[0] if exc is not None and str(exc).strip() else ""
    return (text or type(exc).__name__)[:160]


def _hint(s: Scheduler) -> str:
    if s.tls:
        return ("check the address, and that --tls-ca is the CA of the scheduler's "
                "certificate and --tls-cert/--tls-key a client certificate it accepts")
    return ("check the address and port of `dask scheduler` (a tls:// scheduler needs "
            "--scheduler tls://... with --tls-ca/--tls-cert/--tls-key)")


def verify(scheduler: SchedulerLike) -> Security | None:
    """Check that ``scheduler`` is a Dask scheduler this client may use (commands call it
    before they write anything); its ``Security`` (None for tcp://)."""
    s = as_scheduler(scheduler)
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise UserError("--scheduler needs Dask distributed, which is not installed",
                        hint="pip install 'dftseq[dask]'") from None
    sec = security(s)
    verify_scheduler(s, sec)
    return sec


@contextmanager
def dask_client(scheduler: SchedulerLike) -> Iterator[Client]:
    """A ``distributed.Client`` of a verified scheduler; closed when the context ends."""
    s = as_scheduler(scheduler)
    sec = verify(s)
    from distributed import Client

    try:
        with _quiet_distributed():
            client = Client(s.address, timeout=s.timeout_s, security=sec)
    except (OSError, TimeoutError, ValueError) as exc:
        raise UserError(f"cannot connect to the Dask scheduler at {s.address} "
                        f"({_reason(exc)})", hint=_hint(s)) from None
    try:
        yield client
    finally:
        client.close()
