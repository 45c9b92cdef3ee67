"""Connecting to an existing Dask scheduler (``quadarm sweep --scheduler ADDRESS``), with a
timeout and a check that a Dask scheduler is what answers.

Trust model: a Dask scheduler runs whatever code its clients submit on its workers, and the
client unpickles what comes back. Connect only to a scheduler you started yourself (or one run
by people you trust) on a network you trust; quadarm's own local cluster listens on 127.0.0.1.
"""

from __future__ import annotations

import socket
import struct
import time
from typing import Any

from quadarm.errors import ConfigError

#: Seconds to wait for a scheduler to answer (the TCP connection, its handshake, the client).
CONNECT_TIMEOUT_S = 5.0
#: A Dask handshake is a few dozen bytes; a first frame larger than this is not one.
_MAX_HANDSHAKE_BYTES = 65536
#: The protocols Dask's communication layer knows (``distributed.comm.registry.backends``).
PROTOCOLS = ("tcp", "tls", "ws", "wss", "ucx", "inproc")


def host_port(address: str) -> tuple[str, int] | None:
    """``tcp://host:port`` or ``host:port`` → ``(host, port)``; ``None`` for another of Dask's
    protocols (``tls://``, ``ws://`` …: not probed). :class:`ConfigError` for an address without
    a port or with a protocol Dask does not know (``http://``: a dashboard's address)."""
    scheme, sep, rest = address.partition("://")
    if not sep:
        scheme, rest = "tcp", address
    if scheme not in PROTOCOLS:
        raise ConfigError(
            f"--scheduler {address!r}: {scheme}:// is not a Dask protocol; valid: "
            f"tcp://HOST:PORT (or {', '.join(p + '://' for p in PROTOCOLS[1:])})"
        )
    if scheme != "tcp":
        return None
    host, colon, port = rest.rpartition(":")
    host = host.strip("[]")
    if not colon or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ConfigError(f"--scheduler {address!r} must be tcp://HOST:PORT (e.g. tcp://host:8786)")
    return host, int(port)


def _read(sock: socket.socket, n: int, deadline: float) -> bytes:
    data = b""
    while len(data) < n:
        sock.settimeout(max(deadline - time.monotonic(), 0.01))
        chunk = sock.recv(n - len(data))
        if not chunk:
            raise ConnectionError("the connection was closed")
        data += chunk
    return data


def check_scheduler(address: str, timeout_s: float = CONNECT_TIMEOUT_S) -> None:
    """Refuse (:class:`ConfigError`, one line) unless something at ``address`` answers with a
    Dask handshake within ``timeout_s``: a closed port, a silent server or another protocol
    (HTTP, SSH …) are refused before a Dask client is made (which could wait for minutes or
    read a foreign reply's first bytes as a frame length)."""
    where = host_port(address)
    if where is None:
        return
    deadline = time.monotonic() + timeout_s
    try:
        with socket.create_connection(where, timeout=timeout_s) as sock:
            header = _read(sock, 8, deadline)
            (size,) = struct.unpack("<Q", header)
            if not 8 < size <= _MAX_HANDSHAKE_BYTES:
                raise ConfigError(f"--scheduler {address!r}: what answers is not a Dask scheduler")
            body = _read(sock, size, deadline)
            if b"pickle-protocol" not in body or b"python" not in body:
                raise ConfigError(f"--scheduler {address!r}: what answers is not a Dask scheduler")
            sock.sendall(header + body)  # our side of the handshake, then a clean close
    except TimeoutError as exc:
        raise ConfigError(
            f"--scheduler {address!r}: no Dask scheduler answered within {timeout_s:g} s"
        ) from exc
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise ConfigError(f"--scheduler {address!r}: cannot connect ({reason})") from exc


def connect(address: str, timeout_s: float = CONNECT_TIMEOUT_S) -> Any:
    """A Dask client on the scheduler at ``address`` (checked by :func:`check_scheduler`);
    :class:`ConfigError` (one line) when it cannot connect within ``timeout_s`` or what answers
    is not a scheduler."""
    from dask.distributed import Client

    check_scheduler(address, timeout_s)
    try:
        client = Client(address, timeout=timeout_s)
    except (OSError, TimeoutError, ValueError) as exc:
        text = " ".join(str(exc).split()) or type(exc).__name__
        raise ConfigError(f"--scheduler {address!r}: cannot connect ({text})") from exc
    try:
        kind = client.scheduler_info().get("type")
    except Exception as exc:
        client.close()
        raise ConfigError(f"--scheduler {address!r}: not a Dask scheduler ({exc})") from exc
    if kind != "Scheduler":
        client.close()
        raise ConfigError(f"--scheduler {address!r}: a Dask {kind}, not a scheduler")
    return client
