"""Dask schedulers: whether a working one answers at an address, before anything waits on it.

:func:`check_scheduler_address` reads an address (``tcp://host:port``); :func:`connect_client`
connects a :class:`dask.distributed.Client` after :func:`check_scheduler` has made sure that a
Dask *scheduler* answers there within the timeout: a raw socket probe first (no Dask import:
a silent port, an HTTP server, the dashboard or a closed port fail within
:data:`CONNECT_TIMEOUT`), then Dask's ``identity`` call (a worker or nanny is refused).
Everything else raises :class:`SchedulerUnreachable` naming the address and why.
:mod:`thesislib.executor` uses it and re-exports the public names.
"""

from __future__ import annotations

import socket
import struct
import time

__all__ = [
    "CONNECT_TIMEOUT",
    "WORKER_TIMEOUT",
    "SCHEDULER_ENV",
    "SchedulerUnreachable",
    "NoWorkers",
    "check_scheduler_address",
    "check_scheduler",
    "connect_client",
]

CONNECT_TIMEOUT = 5.0
"""Seconds to wait for a scheduler before :class:`SchedulerUnreachable`."""

WORKER_TIMEOUT = 60.0
"""Seconds a scheduler without workers is given to get one, once tasks are submitted, before
:class:`NoWorkers`: 4x the 14-17 s that a ``dask worker`` started together with its
``dask scheduler`` took to register on the project's 2-core machine under load (measured twice,
the scheduler itself answering after 9-11 s)."""

SCHEDULER_ENV = "THESIS_SCHEDULER"


class SchedulerUnreachable(ConnectionError):
    """No working Dask scheduler at the given address: nothing answered within the connection
    timeout, the port is closed, or what answers is no Dask scheduler (the message says
    which)."""


class NoWorkers(SchedulerUnreachable):
    """A Dask scheduler answered but no worker joined it within :data:`WORKER_TIMEOUT`."""


def _unreachable(address: str, why: str) -> SchedulerUnreachable:
    return SchedulerUnreachable(
        f"no working Dask scheduler at {address!r}: {why}; start one (`dask scheduler` and "
        f"`dask worker {address}`) or check the address (--scheduler / ${SCHEDULER_ENV})"
    )


def check_scheduler_address(address, name: str = "scheduler") -> str:
    """``address`` as ``tcp://host:port`` (``host:port`` is read as TCP), else a ``TypeError`` /
    ``ValueError`` naming ``name``, the value and the form expected."""
    if not isinstance(address, str):
        raise TypeError(
            f"{name} must be an address string 'tcp://host:port', got {address!r} "
            f"({type(address).__name__})"
        )
    text = address.strip()
    scheme, sep, rest = text.partition("://")
    if not sep:
        scheme, rest = "tcp", text
    host, colon, port = rest.rpartition(":")
    host = host.strip("[]")
    ok = scheme == "tcp" and colon and host and port.isdigit() and 0 < int(port) < 65536
    if not ok or any(c.isspace() or c in "/?#" for c in host):
        raise ValueError(
            f"{name} {address!r} is not a Dask scheduler address: give 'tcp://host:port' "
            "(e.g. tcp://127.0.0.1:8786; only TCP schedulers are supported)"
        )
    return f"tcp://{rest}"


def _recv(sock: socket.socket, n: int, deadline: float) -> bytes:
    buf = b""
    while len(buf) < n:
        sock.settimeout(max(deadline - time.monotonic(), 0.001))
        part = sock.recv(min(n - len(buf), 1 << 16))
        if not part:
            raise ConnectionResetError("the connection was closed")
        buf += part
    return buf


def _probe(address: str, timeout: float) -> None:
    """Raise :class:`SchedulerUnreachable` unless a Dask server greets at ``address`` within
    ``timeout``: a Dask server sends its handshake first (an 8-byte length, then frames); an
    HTTP server or the dashboard sends nothing, other services send bytes that are no frame."""
    rest = address.removeprefix("tcp://")
    host, _, port = rest.rpartition(":")
    deadline = time.monotonic() + timeout
    try:
        sock = socket.create_connection((host.strip("[]"), int(port)), timeout=timeout)
    except TimeoutError:
        raise _unreachable(address, f"nothing answered within {timeout:g} s") from None
    except OSError as err:
        raise _unreachable(address, f"cannot connect ({err.strerror or err})") from None
    with sock:
        try:
            (n,) = struct.unpack("Q", _recv(sock, 8, deadline))
            if not 16 <= n <= 1 << 20:
                raise _unreachable(
                    address, "what answers there is not a Dask scheduler (its first bytes are no "
                    "Dask handshake)"
                )  # fmt: skip
            body = _recv(sock, n, deadline)
            (n_frames,) = struct.unpack_from("Q", body)
            if not 1 <= n_frames <= 64 or 8 * (1 + n_frames) > n:
                raise _unreachable(address, "what answers there sends no Dask handshake")
            # answer with the same handshake (a peer of the same versions), so that the
            # scheduler does not log a connection "closed before handshake completed"
            sock.sendall(struct.pack("Q", n) + body)
        except TimeoutError:
            raise _unreachable(
                address,
                f"it accepts connections but sent no Dask handshake within {timeout:g} s (an "
                "HTTP server, such as the dashboard's port, or another service)",
            ) from None
        except OSError as err:
            raise _unreachable(address, f"the connection failed ({err})") from None


def _identity(address: str, timeout: float) -> dict:
    """The server's ``identity`` (type Scheduler / Worker / Nanny), asked within ``timeout`` (in
    a thread of its own, so that a running event loop, e.g. Jupyter's, does not matter)."""
    import asyncio
    import concurrent.futures

    from distributed.core import rpc

    async def ask():
        r = rpc(address, timeout=timeout)
        try:
            return await asyncio.wait_for(r.identity(), timeout)
        finally:
            await r.close_rpc()

    pool = concurrent.futures.ThreadPoolExecutor(1)
    try:
        return pool.submit(asyncio.run, ask()).result(timeout=timeout + 1.0)
    except Exception as err:  # a timeout, a closed connection
        raise _unreachable(address, f"it did not answer as a Dask scheduler ({err!r})") from None
    finally:
        pool.shutdown(wait=False)


def check_scheduler(address: str, timeout: float, deadline: float) -> None:
    """Raise :class:`SchedulerUnreachable` unless a Dask scheduler answers at ``address``
    (:func:`_probe`, then :func:`_identity`) by ``deadline`` (``time.monotonic()``)."""
    _probe(address, timeout)  # no Dask import yet: a wrong address fails within the timeout
    # importing distributed takes seconds on a loaded machine; a working scheduler gets at least
    # one second to answer whatever that left
    kind = _identity(address, max(deadline - time.monotonic(), 1.0)).get("type")
    if kind != "Scheduler":
        what = f"a Dask {kind.lower()}" if isinstance(kind, str) else "another Dask server"
        raise _unreachable(address, f"it is {what}, not a scheduler")


def connect_client(address: str, timeout: float):
    """A :class:`dask.distributed.Client` of the scheduler at ``address`` (checked first),
    set as the default client, within ``timeout`` seconds in all."""
    deadline = time.monotonic() + timeout
    check_scheduler(address, timeout, deadline)
    from distributed import Client

    left = max(deadline - time.monotonic(), 1.0)
    try:
        return Client(address, timeout=f"{left}s", set_as_default=True)
    except (OSError, TimeoutError) as err:
        raise _unreachable(
            address, f"the client could not connect within {timeout:g} s ({err})"
        ) from err
