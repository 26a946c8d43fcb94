"""Re-open a TCP or serial MAVLink link whose other end went away.

A UDP link needs nothing: datagrams resume when the vehicle (or the relay) does. A TCP
connection closed or reset by the peer (SITL restarted, a telemetry bridge dropped) and
a serial device that vanished (a USB radio unplugged) need a new port. pymavlink's own
``autoreconnect`` makes one, but inside ``recv`` / ``write``: it held our send lock for
5 s per closure (measured against a refused TCP port) and printed "EOF on TCP socket",
"Connection refused sleeping", "Device ... is dead" to stdout. Here the receive thread
of :class:`~gcs_planner.link.connection.VehicleLink` notices the closure
(:func:`watch_for_closure`), drops the dead port (:func:`drop`: sends are lost at once
meanwhile) and tries :func:`new_port` on the same address or device with
:class:`Backoff` until one opens, then :func:`install` puts it in place; the pymavlink
object (its parser, sequence numbers and signing state) is kept.
"""

from __future__ import annotations

import select
import socket
from dataclasses import dataclass
from typing import Any

from gcs_planner.link.dialect import mavlink, mavutil

#: how long one TCP connect may take before it counts as a failed try
CONNECT_TIMEOUT_S = 2.0


class StreamClosed(ConnectionError):
    """The peer closed the stream (EOF) or reset it."""


@dataclass(frozen=True)
class Backoff:
    """Delays between re-open attempts: ``first_s``, times ``factor`` each try, at most ``max_s``."""

    first_s: float = 0.2
    factor: float = 2.0
    max_s: float = 2.0

    def delay(self, attempt: int) -> float:
        """Seconds to wait before try number ``attempt`` (1 is the first retry)."""
        return min(self.max_s, self.first_s * self.factor ** max(attempt - 1, 0))


def reconnectable(conn: Any) -> bool:
    """True for the links this module re-opens (TCP client, TCP server, serial)."""
    return isinstance(conn, (mavutil.mavtcp, mavutil.mavtcpin, mavutil.mavserial))


def watch_for_closure(conn: Any) -> None:
    """Make a closed or reset stream raise :class:`StreamClosed` from ``conn.recv``.

    pymavlink's TCP client calls ``handle_eof`` / ``handle_disconnect`` (which print and
    reconnect in place); its TCP server ignores EOF (``recv`` returns b"" forever, a busy
    loop). Both are replaced on this one object.
    """
    if isinstance(conn, mavutil.mavtcp):
        conn.handle_eof = _raise_eof
        conn.handle_disconnect = _raise_reset
    elif isinstance(conn, mavutil.mavtcpin):
        plain = conn.recv

        def recv(n: int | None = None) -> Any:
            had_client = conn.port is not None
            data = plain(n)
            if had_client and conn.port is None:  # pymavlink closed it on an error
                raise StreamClosed("the TCP client reset the connection")
            if not data and conn.port is not None and _at_eof(conn.port):
                raise StreamClosed("the TCP client closed the connection")
            return data

        conn.recv = recv


def _raise_eof() -> None:
    raise StreamClosed("closed by the peer (EOF)")


def _raise_reset() -> None:
    raise StreamClosed("reset by the peer")


def _at_eof(sock: socket.socket) -> bool:
    """A readable socket that gives no byte has reached EOF (recv returned b"" while readable)."""
    try:
        if not select.select([sock], [], [], 0)[0]:
            return False
        return sock.recv(1, socket.MSG_PEEK) == b""
    except BlockingIOError:
        return False
    except OSError:
        return True


def drop(conn: Any) -> None:
    """Close the dead port so that sends are silently lost until :func:`install`."""
    if isinstance(conn, mavutil.mavserial):
        conn.portdead = True  # pymavlink prints "Device ... is dead" once per death otherwise
    if conn.port is not None:
        try:
            conn.port.close()
        except OSError:
            pass
    if isinstance(conn, (mavutil.mavtcp, mavutil.mavtcpin)):
        conn.port = None  # both drop what is written while there is no port


def new_port(conn: Any) -> Any:
    """One attempt at a new port for ``conn``'s address or device; raises OSError on failure.

    Called without the link's send lock (a connect may take ``CONNECT_TIMEOUT_S``); the
    port is put in place by :func:`install`.
    """
    if isinstance(conn, mavutil.mavtcpin):
        sock, _ = conn.listen.accept()  # a non-blocking listener: BlockingIOError until a client comes
    elif isinstance(conn, mavutil.mavtcp):
        sock = socket.create_connection(conn.destination_addr, timeout=CONNECT_TIMEOUT_S)
    else:
        return _serial_port(conn)
    sock.setblocking(False)
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    mavutil.set_close_on_exec(sock.fileno())
    return sock


def _serial_port(conn: Any) -> Any:
    import serial  # pymavlink imports it lazily too (an optional dependency)

    try:
        port = serial.Serial(conn.device, int(conn.baud), timeout=0, dsrdtr=False, rtscts=False, xonxoff=False)
    except (serial.SerialException, ValueError) as exc:
        raise OSError(str(exc)) from None
    mavutil.set_close_on_exec(port.fileno())
    return port


def install(conn: Any, port: Any) -> None:
    """Put ``port`` (from :func:`new_port`) in place; the parser drops any half frame."""
    conn.port = port
    conn.fd = port.fileno()
    if isinstance(conn, mavutil.mavserial):
        conn.portdead = False
        if getattr(conn, "rtscts", False):
            conn.set_rtscts(True)
    mav = conn.mav
    if hasattr(mav, "buf"):  # bytes of a frame cut by the closure would corrupt the next one
        mav.buf = bytearray()
        mav.buf_index = 0
        mav.expected_length = mavlink.HEADER_LEN_V1 + 2  # the parser's own initial value


def close(conn: Any) -> None:
    """``conn.close()``, also when :func:`drop` left a TCP client without a port."""
    if isinstance(conn, mavutil.mavtcp) and conn.port is None:
        return
    conn.close()
