"""Loopback MAVLink 2 sockets for the simulated vehicle: UDP (answer the last peer) or TCP.

``udp:127.0.0.1:PORT`` binds a UDP port and replies to whichever peer sent last, as
pymavlink's ``udpin`` and a real autopilot's telemetry port do. ``tcp:127.0.0.1:PORT``
is a TCP server that talks to every connected client. Port 0 picks a free port
(:attr:`Endpoint.address` tells which). Any non-loopback address is refused.

Each TCP client gets its own parser (MAVLink is a byte stream there); all output goes
through one encoder so the packet sequence and the signing timestamp are shared.
"""

from __future__ import annotations

import ipaddress
import select
import socket
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs_planner.errors import SimError

#: bytes of TCP output a slow client may fall behind by before it is dropped
MAX_PENDING = 1 << 20

#: bytes a batched UDP datagram may hold (several MAVLink packets, as an autopilot's
#: telemetry port sends them; under a 1500-byte Ethernet MTU)
MAX_DATAGRAM = 1200

#: seconds between 2015-01-01 and the Unix epoch; the signing timestamp counts 10 us from it
_SIGNING_EPOCH = 1420070400


@dataclass(frozen=True)
class ListenAddress:
    """A parsed ``--listen`` value."""

    scheme: str  # "udp" or "tcp"
    host: str
    port: int

    def url(self, port: int | None = None) -> str:
        """``scheme:host:port`` (with the bound port when given)."""
        return f"{self.scheme}:{self.host}:{self.port if port is None else port}"


def parse_listen(text: str) -> ListenAddress:
    """Parse ``udp:127.0.0.1:14550`` or ``tcp:127.0.0.1:5760``; loopback only.

    Raises
    ------
    ValueError
        Naming what was expected, for a bad scheme, port, or a non-loopback host.
    """
    parts = text.split(":")
    if len(parts) != 3 or parts[0] not in ("udp", "tcp"):
        raise ValueError(f"expected udp:HOST:PORT or tcp:HOST:PORT, got {text!r}")
    scheme, host, port_text = parts
    try:
        port = int(port_text)
    except ValueError:
        raise ValueError(f"port must be an integer 0..65535, got {port_text!r}") from None
    if not 0 <= port <= 65535:
        raise ValueError(f"port must be an integer 0..65535, got {port}")
    if host == "localhost":
        host = "127.0.0.1"
    try:
        ip = ipaddress.ip_address(host)
        loopback = ip.is_loopback and ip.version == 4
    except ValueError:
        loopback = False
    if not loopback:
        raise ValueError(f"the simulated vehicle listens on 127.0.0.1 only, got host {host!r}")
    return ListenAddress(scheme, host, port)


def signing_timestamp() -> int:
    """MAVLink 2 signing timestamp now: units of 10 us since 2015-01-01 UTC."""
    return int((time.time() - _SIGNING_EPOCH) * 100_000)


def _make_mav(sysid: int, compid: int, key: bytes | None, sign: bool) -> mavlink.MAVLink:
    """A pymavlink codec, with signing set up per the spec when a key is given."""
    mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
    mav.robust_parsing = True
    if key is not None:
        mav.signing.secret_key = key
        mav.signing.link_id = 0
        mav.signing.timestamp = signing_timestamp()
        mav.signing.sign_outgoing = sign
        mav.signing.allow_unsigned_callback = lambda _mav, _msgid: False
    return mav


class _Sink:
    """The encoder's ``file``: forwards packed bytes to the endpoint."""

    def __init__(self, endpoint: "Endpoint") -> None:
        self._endpoint = endpoint

    def write(self, buf: bytes) -> None:
        self._endpoint.write(bytes(buf))


class Endpoint:
    """One listening socket with MAVLink 2 parsing and encoding.

    Parameters
    ----------
    address : ListenAddress
    sysid, compid : int
        Source ids of everything sent.
    signing_key : bytes or None
        32-byte secret: sign outgoing, ignore (and count) unsigned or badly signed input.
    """

    def __init__(self, address: ListenAddress, sysid: int = 1, compid: int = 1,
                 signing_key: bytes | None = None) -> None:
        self._key = signing_key
        self._sysid, self._compid = sysid, compid
        self.mav = _make_mav(sysid, compid, signing_key, sign=True)
        self.mav.file = _Sink(self)
        self._udp_peer: tuple[str, int] | None = None
        self._clients: dict[socket.socket, mavlink.MAVLink] = {}
        self._pending: dict[socket.socket, bytearray] = {}  # TCP output not yet taken
        self._udp_parser = _make_mav(sysid, compid, signing_key, sign=False)
        self.rejected_unsigned = 0
        self.bytes_in = self.bytes_out = 0
        self._closed_rejects = 0
        self._batch: bytearray | None = None  # output held by :meth:`batch`
        self.sock = self._open(address)
        self.address = ListenAddress(address.scheme, address.host, self.sock.getsockname()[1])

    @staticmethod
    def _open(address: ListenAddress) -> socket.socket:
        kind = socket.SOCK_DGRAM if address.scheme == "udp" else socket.SOCK_STREAM
        sock = socket.socket(socket.AF_INET, kind)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            sock.bind((address.host, address.port))
        except OSError as exc:
            sock.close()
            raise SimError(f"cannot listen on {address.url()}: {exc.strerror}") from exc
        if kind == socket.SOCK_STREAM:
            sock.listen(4)
        sock.setblocking(False)
        return sock

    def sync_signing_clock(self) -> None:
        """Keep the outgoing signing timestamp at least the wall clock.

        pymavlink adds one (10 us) per packet sent, far slower than time passes; a
        client joining later with its clock at "now" would reject a timestamp more than
        a minute behind, so the timestamp is pulled up to the wall clock.
        """
        self.mav.signing.timestamp = max(self.mav.signing.timestamp, signing_timestamp())

    @property
    def has_peer(self) -> bool:
        """Whether anyone is there to send to."""
        return self._udp_peer is not None or bool(self._clients)

    def poll(self, timeout_s: float) -> list:
        """Wait up to ``timeout_s`` for input; return the decoded, accepted messages."""
        if self._key is not None:
            self.sync_signing_clock()
        waiting = [c for c, buf in self._pending.items() if buf]
        readable, writable, _ = select.select([self.sock, *self._clients], waiting, [],
                                              max(0.0, timeout_s))
        for client in writable:
            self._flush(client)
        messages: list = []
        for sock in readable:
            if sock is self.sock and self.sock.type == socket.SOCK_STREAM:
                self._accept()
            elif sock is self.sock:
                messages.extend(self._read_udp())
            else:
                messages.extend(self._read_tcp(sock))
        return messages

    def _read_udp(self) -> list:
        messages: list = []
        while True:
            try:
                data, peer = self.sock.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                return messages
            except ConnectionResetError:  # ICMP port unreachable from a gone peer
                continue
            self._udp_peer = peer
            messages.extend(self._decode(self._udp_parser, data))

    def _accept(self) -> None:
        try:
            client, _ = self.sock.accept()
        except (BlockingIOError, InterruptedError):
            return
        client.setblocking(False)
        client.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._clients[client] = _make_mav(self._sysid, self._compid, self._key, sign=False)
        self._pending[client] = bytearray()

    def _read_tcp(self, client: socket.socket) -> list:
        try:
            data = client.recv(65535)
        except (BlockingIOError, InterruptedError):
            return []
        except OSError:
            data = b""
        if not data:
            self._drop(client)
            return []
        return self._decode(self._clients[client], data)

    def _drop(self, client: socket.socket) -> None:
        parser = self._clients.pop(client, None)
        self._pending.pop(client, None)
        if parser is not None:
            self._closed_rejects += parser.signing.reject_count
        client.close()

    def _decode(self, parser: mavlink.MAVLink, data: bytes) -> list:
        self.bytes_in += len(data)
        out = parser.parse_buffer(data) or []
        return [m for m in out if m.get_type() != "BAD_DATA"]

    @property
    def rejected_count(self) -> int:
        """Incoming messages ignored because they were unsigned or wrongly signed."""
        live = sum(p.signing.reject_count for p in self._clients.values())
        return self._udp_parser.signing.reject_count + live + self._closed_rejects

    def hold(self) -> bool:
        """Start holding output (see :meth:`batch`); False when already holding."""
        if self._batch is not None:
            return False
        self._batch = bytearray()
        return True

    def release(self) -> None:
        """Stop holding output and send what was held."""
        held, self._batch = self._batch, None
        if held:
            self._send(bytes(held))

    @contextmanager
    def batch(self) -> Iterator[None]:
        """Hold what is written inside and send it together: one UDP datagram (of at
        most :data:`MAX_DATAGRAM` bytes) or one TCP send for a slice's telemetry instead
        of one per message. Every MAVLink client parses several packets a datagram.
        Nested batches send with the outermost."""
        outer = self.hold()
        try:
            yield
        finally:
            if outer:
                self.release()

    def write(self, buf: bytes) -> None:
        """Send raw bytes to the current peer(s); silently dropped when nobody is there."""
        self.bytes_out += len(buf)
        held = self._batch
        if held is None:
            self._send(buf)
            return
        if held and len(held) + len(buf) > MAX_DATAGRAM:
            self._send(bytes(held))
            held.clear()
        held += buf

    def _send(self, buf: bytes) -> None:
        if self.sock.type == socket.SOCK_DGRAM:
            if self._udp_peer is not None:
                try:
                    self.sock.sendto(buf, self._udp_peer)
                except OSError:
                    pass  # the peer went away; UDP does not care
            return
        for client in list(self._clients):
            self._pending[client] += buf
            self._flush(client)

    def _flush(self, client: socket.socket) -> None:
        """Send what the kernel takes; a client more than MAX_PENDING behind is dropped."""
        buf = self._pending.get(client)
        if not buf:
            return
        try:
            sent = client.send(buf)
        except (BlockingIOError, InterruptedError):
            sent = 0
        except OSError:
            self._drop(client)
            return
        del buf[:sent]
        if len(buf) > MAX_PENDING:
            self._drop(client)

    def close(self) -> None:
        """Close every socket (after a last try to hand over pending TCP output)."""
        for client in list(self._clients):
            self._flush(client)
            self._drop(client)
        self.sock.close()
