"""MAVLink connections: URL parsing, heartbeat, autopilot detection, signing, tlog.

A :class:`VehicleLink` owns one pymavlink connection and two threads: a receiver that
records every message to the ``.tlog`` and hands it to whoever waits for it
(:meth:`VehicleLink.subscribe`), and a 1 Hz GCS heartbeat. Sending is serialised by a
lock, so the mission client, the flight controller and the telemetry recorder can share
one link.

URLs are pymavlink's (and MAVProxy's) device strings, with their meaning::

    udpin:HOST:PORT    we LISTEN on HOST:PORT; the vehicle sends to it (ArduPilot SITL
                       --serial0 udpclient, PX4 SITL to 14540, MAVProxy --out to 14550)
    udp:HOST:PORT      the same as udpin: (pymavlink's udp: listens)
    udpout:HOST:PORT   we SEND to HOST:PORT, where the vehicle listens (the built-in sim,
                       mavlink-router's UDP servers); it answers the address we send from
    tcp:HOST:PORT      TCP client (ArduPilot SITL serves tcp:127.0.0.1:5760)
    tcpin:HOST:PORT    TCP server: we listen, the vehicle connects
    DEVICE[,BAUD]      serial port, e.g. /dev/ttyACM0,57600 or COM3,57600 (default 115200);
                       serial:DEVICE:BAUD is accepted too
"""

from __future__ import annotations

import os
import queue
import select
import struct
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gcs_planner.autopilot import Autopilot
from gcs_planner.errors import LinkError
from gcs_planner.link.dialect import mavlink, mavutil
from gcs_planner.link import reconnect
from gcs_planner.signing_key import read_signing_key
from gcs_planner.tlog import GCS_SYSTEM_ID, is_vehicle_heartbeat

GCS_COMPONENT_ID = mavlink.MAV_COMP_ID_MISSIONPLANNER


NETWORK_SCHEMES = ("udpin", "udpout", "tcp", "tcpin")
DEFAULT_BAUD = 115200  #: pymavlink's default


def device_string(url: str) -> tuple[str, int]:
    """Turn a connection string into a pymavlink device string and baud rate.

    ``udp:`` listens, as in pymavlink (``udpin:``); ``udpout:`` sends; serial ports are
    ``DEVICE[,BAUD]`` as MAVProxy's ``--master`` takes them.

    >>> device_string("udp:127.0.0.1:14550")
    ('udpin:127.0.0.1:14550', 115200)
    >>> device_string("/dev/ttyACM0,57600")
    ('/dev/ttyACM0', 57600)
    """
    if _is_serial(url):
        return _serial(url)
    scheme, _, rest = url.partition(":")
    if scheme in (*NETWORK_SCHEMES, "udp"):
        host, _, port = rest.rpartition(":")
        if not host or not port.isdigit():
            raise LinkError(f"connection URL {url!r}: expected {scheme}:HOST:PORT")
        if int(port) > 65535:  # the socket raised OverflowError: a traceback, exit 1
            raise LinkError(f"connection URL {url!r}: port {int(port)}, expected 0-65535")
        return f"{'udpin' if scheme == 'udp' else scheme}:{rest}", DEFAULT_BAUD
    if not rest:
        raise LinkError(f"connection URL {url!r}: expected SCHEME:HOST:PORT (udpin, udpout, udp, tcp, tcpin) "
                        f"or a serial DEVICE[,BAUD], e.g. udpin:127.0.0.1:14550")
    raise LinkError(f"connection URL {url!r}: unknown scheme {scheme!r} (udpin, udpout, udp, tcp, tcpin, "
                    f"or a serial DEVICE[,BAUD])")


def _is_serial(url: str) -> bool:
    return url.startswith(("/", "serial:")) or url.upper().startswith("COM")


def _serial(url: str) -> tuple[str, int]:
    if url.startswith("serial:"):  # the older serial:DEVICE:BAUD form
        device, _, baud = url.removeprefix("serial:").rpartition(":")
    else:
        device, _, baud = url.partition(",")
    if not device or (baud and not baud.isdigit()):
        raise LinkError(f"connection URL {url!r}: expected a serial DEVICE[,BAUD], e.g. /dev/ttyACM0,57600")
    return device, int(baud) if baud else DEFAULT_BAUD


def no_heartbeat_hint(url: str) -> str:
    """What to try when nothing answers on ``url`` (the other UDP direction, mostly)."""
    scheme, _, rest = url.partition(":")
    if scheme in ("udp", "udpin"):
        return f"is the vehicle sending to this port? for a vehicle that listens use udpout:{rest}"
    if scheme == "udpout":
        return f"is the vehicle listening on {rest}? for a vehicle that sends to us use udpin:{rest}"
    if scheme in ("tcp", "tcpin"):
        return "is it running, right port?"
    return "right device and baud rate?"


def load_signing_key(path: str | os.PathLike[str]) -> bytes:
    """Read a MAVLink 2 signing key (see :func:`gcs_planner.signing_key.read_signing_key`)."""

    try:
        return read_signing_key(path)
    except ValueError as exc:
        raise LinkError(str(exc)) from None


@dataclass(frozen=True)
class LinkOptions:
    """How to open a link (all optional)."""

    signing_key: bytes | None = None
    link_id: int = 0  #: MAVLink 2 signing link id (0-255), one per physical link
    heartbeat_timeout: float = 10.0  #: s to wait for the vehicle's first HEARTBEAT
    tlog: Path | None = None  #: record every message here (pymavlink tlog format)
    autopilot: Autopilot | None = None  #: override the detected flavour
    source_system: int = GCS_SYSTEM_ID
    source_component: int = GCS_COMPONENT_ID
    heartbeat_hz: float = 1.0
    #: re-open a TCP or serial link that closed, with these delays between tries
    reopen: reconnect.Backoff = reconnect.Backoff()


class Subscription:
    """A queue of received messages of some types; use as a context manager.

    With a ``callback``, each message is first offered to it on the receive thread
    (for replies that must go out at once); it returns True to consume the message,
    False to queue it as usual.
    """

    def __init__(
        self, link: "VehicleLink", types: frozenset[str], callback: Callable[[Any], bool] | None = None
    ) -> None:
        self.types = types
        self.queue: queue.Queue[Any] = queue.Queue()
        self.callback = callback
        self._link = link

    def offer(self, msg: Any) -> None:
        """Called by the receive thread for each matching message."""
        if self.callback is None or not self.callback(msg):
            self.queue.put(msg)

    def get(self, timeout: float) -> Any | None:
        """The next message, or None after ``timeout`` seconds."""
        try:
            return self.queue.get(timeout=max(timeout, 0.0))
        except queue.Empty:
            return None

    def close(self) -> None:
        self._link._unsubscribe(self)

    def __enter__(self) -> "Subscription":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class TlogWriter:
    """Append messages as pymavlink's .tlog does: 8-byte big-endian usec + raw bytes.

    Buffered (an unbuffered write is one syscall per message, on the path that answers
    the vehicle); :meth:`flush_if_due` pushes the buffer to the OS at least every
    ``flush_s`` seconds, so a dropped link or a killed process loses at most that much.
    """

    def __init__(self, path: Path, flush_s: float = 0.5) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        self.flush_s = flush_s
        self._fh = open(path, "ab", buffering=1 << 16)
        self._lock = threading.Lock()
        self._flushed = time.monotonic()

    def write(self, raw: bytes, when: float | None = None) -> None:
        usec = int((time.time() if when is None else when) * 1e6)
        with self._lock:
            if not self._fh.closed:
                self._fh.write(_USEC.pack(usec) + raw)

    def flush_if_due(self, now: float) -> None:
        """Flush when the last flush is ``flush_s`` old (called by the receive loop)."""
        if now - self._flushed >= self.flush_s:
            self.flush()

    def flush(self) -> None:
        with self._lock:
            if not self._fh.closed:
                self._fh.flush()
            self._flushed = time.monotonic()

    def close(self) -> None:
        with self._lock:
            self._fh.close()


_USEC = struct.Struct(">Q")
#: how long the receive loop blocks for data before it looks at its stop flag
RX_POLL_S = 0.02


def _open_connection(url: str, options: LinkOptions) -> Any:
    """pymavlink's connection for ``url``. A TCP peer that refuses (SITL still starting)
    is tried again with ``options.reopen`` until ``options.heartbeat_timeout``
    (pymavlink's own retries print "... sleeping" to stdout and wait 1 s each); a missing
    serial device is said at once (a wrong name is likelier than a radio on its way)."""
    device, baud = device_string(url)
    start = time.monotonic()
    deadline = start + options.heartbeat_timeout
    tries = 0
    while True:
        try:
            return mavutil.mavlink_connection(
                device, baud=baud, source_system=options.source_system,
                source_component=options.source_component,
                autoreconnect=False,  # we re-open it ourselves (reconnect.py), without blocking
                retries=0,  # one connect attempt
            )
        except (OSError, ValueError) as exc:
            tries += 1
            wait = options.reopen.delay(tries)
            retry = device.startswith("tcp:") and isinstance(exc, (ConnectionRefusedError, TimeoutError))
            if not retry or time.monotonic() + wait > deadline:
                suffix = f" (tried {tries} times in {time.monotonic() - start:.0f} s)" if tries > 1 else ""
                raise LinkError(f"cannot open {url}: {exc}{suffix}") from exc
            time.sleep(wait)


class VehicleLink:
    """One MAVLink link to one vehicle. Open with :func:`connect`."""

    def __init__(self, url: str, options: LinkOptions) -> None:
        self.url = url
        self.options = options
        self._conn = _open_connection(url, options)
        self._reopens = reconnect.reconnectable(self._conn)
        if self._reopens:
            reconnect.watch_for_closure(self._conn)
        self.mav = self._conn.mav
        self._conn.WIRE_PROTOCOL_VERSION = "2.0"
        self.mav.WIRE_PROTOCOL_VERSION = "2.0"
        self._send_lock = threading.Lock()
        self._subs: tuple[Subscription, ...] = ()
        self._subs_lock = threading.Lock()
        self._latest: dict[str, Any] = {}
        self._stop = threading.Event()
        self.tlog = TlogWriter(options.tlog) if options.tlog else None
        self.target_system = 0
        self.target_component = 0
        self.autopilot = Autopilot.GENERIC
        self.vehicle_type = 0
        self.bad_signatures = 0
        self.signed_seen = False
        self.last_heartbeat = 0.0
        self.received = 0
        self.seq_received = 0  #: messages from the vehicle counted by :meth:`_count_seq`
        self.seq_lost = 0  #: messages from the vehicle missing from its sequence numbers
        self._seq_last: dict[tuple[int, int], int] = {}
        #: called (receive thread) with every message from another system, and every
        #: heartbeat that is not the vehicle's own: another ground station's traffic
        self.on_foreign: Callable[[Any], None] | None = None
        self.reconnects = 0  #: times a closed TCP / serial link was re-opened
        self._down_since: float | None = None
        self._reopen_tries = 0
        self._next_reopen = 0.0
        self._notes: queue.SimpleQueue[str] = queue.SimpleQueue()
        if options.signing_key is not None:
            self._conn.setup_signing(options.signing_key, sign_outgoing=True, link_id=options.link_id)
        self._rx = threading.Thread(target=self._receive_loop, name="mavlink-rx", daemon=True)
        self._hb = threading.Thread(target=self._heartbeat_loop, name="mavlink-hb", daemon=True)
        self._rx.start()
        self._hb.start()

    # ----------------------------------------------------------------- threads
    def _receive_loop(self) -> None:
        udp = isinstance(self._conn, mavutil.mavudp)
        while not self._stop.is_set():
            try:
                if udp:
                    self._receive_datagrams()
                else:
                    self._receive_stream()
            except (OSError, ValueError):
                time.sleep(0.05)
            if self.tlog is not None:
                self.tlog.flush_if_due(time.monotonic())

    def _receive_datagrams(self) -> None:
        """UDP: block in select, read one datagram, parse it whole with pymavlink.

        pymavlink's recv_msg costs a failing recvfrom (an exception) per message before
        the select; here a datagram costs one select and one recvfrom.
        """
        if not select.select([self._conn.port], [], [], RX_POLL_S)[0]:
            return
        data = self._conn.recv()  # keeps udpin's client list; "" if nothing after all
        if not data:
            return
        with self._send_lock:  # the parser shares signing state with the sender
            msgs = self.mav.parse_buffer(data)
        for msg in msgs or ():
            self._dispatch(msg)

    def _receive_stream(self) -> None:
        """TCP / serial: pymavlink's own framing, select between bursts; a closed or
        vanished port is re-opened (:meth:`_try_reopen`)."""
        if self._down_since is not None:
            self._try_reopen()
            return
        try:
            with self._send_lock:
                msg = self._conn.recv_msg()
        except OSError as exc:  # EOF, a reset, a serial device gone (SerialException)
            if not self._reopens:
                raise
            self._lost(exc)
            return
        if msg is None:
            self._conn.select(RX_POLL_S)
        else:
            self._dispatch(msg)

    def _lost(self, exc: OSError) -> None:
        with self._send_lock:
            reconnect.drop(self._conn)
        self._down_since = time.monotonic()
        self._reopen_tries = 0
        self._next_reopen = self._down_since + self.options.reopen.delay(1)
        self._notes.put(f"{self.url}: {exc or type(exc).__name__}; re-opening it until it answers")

    def _try_reopen(self) -> None:
        """One re-open attempt when its back-off delay is over (sends are lost meanwhile)."""
        wait = self._next_reopen - time.monotonic()
        if wait > 0:
            self._stop.wait(min(wait, 0.1))
            return
        self._reopen_tries += 1
        try:
            port = reconnect.new_port(self._conn)
        except OSError:
            self._next_reopen = time.monotonic() + self.options.reopen.delay(self._reopen_tries + 1)
            return
        with self._send_lock:
            reconnect.install(self._conn, port)
        assert self._down_since is not None
        gap = time.monotonic() - self._down_since
        self._down_since = None
        self.reconnects += 1
        self._notes.put(f"{self.url}: re-opened after {gap:.1f} s ({self._reopen_tries} tries)")

    def _dispatch(self, msg: Any) -> None:
        mtype = msg.get_type()
        if mtype == "BAD_DATA":
            if "signature" in str(getattr(msg, "reason", "")).lower():
                self.bad_signatures += 1
            return
        self.received += 1
        raw = msg.get_msgbuf()
        if self.tlog is not None:
            self.tlog.write(raw)
        if len(raw) > 2 and raw[0] == 0xFD and raw[2] & 0x01:  # MAVLink 2 incompat flag SIGNED
            self.signed_seen = True
        src = msg.get_srcSystem()
        if src == self.target_system:
            self._count_seq(src, msg.get_srcComponent(), msg.get_seq())
        if mtype == "HEARTBEAT":
            self._on_heartbeat(msg)
            ours = src == self.target_system and msg.get_srcComponent() == self.target_component
            if not ours and (watch := self.on_foreign) is not None:
                watch(msg)
            if ours:  # a GCS's, a camera's or a gimbal's heartbeat is not the vehicle's state
                self._latest[mtype] = msg
        elif self.target_system and src != self.target_system:
            if (watch := self.on_foreign) is not None:
                watch(msg)  # another ground station on a shared link (issue 29)
            return  # another system on a shared bus
        else:
            self._latest[mtype] = msg
        for sub in self._subs:  # a tuple, replaced (not mutated) under _subs_lock
            if mtype in sub.types:
                sub.offer(msg)

    def _count_seq(self, system: int, component: int, seq: int) -> None:
        """Count messages lost on the way from the vehicle by the gaps in their MAVLink
        sequence numbers (one counter per sending component)."""
        key = (system, component)
        last = self._seq_last.get(key)
        self._seq_last[key] = seq
        self.seq_received += 1
        if last is not None:
            gap = (seq - last - 1) % 256
            if gap < 128:  # a larger "gap" is a re-ordered or repeated message
                self.seq_lost += gap

    def loss_counts(self) -> tuple[int, int]:
        """(messages received, messages lost) from the vehicle so far, by sequence gaps."""
        return self.seq_received, self.seq_lost

    def _on_heartbeat(self, msg: Any) -> None:
        if not is_vehicle_heartbeat(msg):
            return
        if not self.target_system:
            self.target_system = msg.get_srcSystem()
            self.target_component = msg.get_srcComponent()
            self.autopilot = self.options.autopilot or Autopilot.from_heartbeat(msg.autopilot)
            self.vehicle_type = msg.type
        if msg.get_srcSystem() == self.target_system:
            self.last_heartbeat = time.monotonic()

    def _heartbeat_loop(self) -> None:
        period = 1.0 / self.options.heartbeat_hz
        while True:  # the first one at once: a listening vehicle learns our address
            self.send(
                self.mav.heartbeat_encode(
                    mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, mavlink.MAV_STATE_ACTIVE
                )
            )
            if self._stop.wait(period):
                return

    # ------------------------------------------------------------------ public
    def send(self, msg: Any) -> None:
        """Send one message (built with ``link.mav.<name>_encode``), signed if a key is set."""
        with self._send_lock:
            try:
                self.mav.send(msg)
            except OSError:
                return  # a dead socket shows up as silence; callers time out
        if self.tlog is not None:
            self.tlog.write(msg.get_msgbuf())

    def subscribe(self, types: Iterable[str], callback: Callable[[Any], bool] | None = None) -> Subscription:
        """Start queueing received messages of ``types`` (names such as "MISSION_ACK")."""
        sub = Subscription(self, frozenset(types), callback)
        with self._subs_lock:
            self._subs = (*self._subs, sub)
        return sub

    def _unsubscribe(self, sub: Subscription) -> None:
        with self._subs_lock:
            self._subs = tuple(s for s in self._subs if s is not sub)

    def latest(self, mtype: str) -> Any | None:
        """The last message of a type received from the vehicle, or None."""
        return self._latest.get(mtype)

    @property
    def is_down(self) -> bool:
        """True while a closed TCP / serial link is being re-opened."""
        return self._down_since is not None

    def take_notes(self) -> list[str]:
        """What happened to the connection since the last call (closed, re-opened), in words."""
        notes = []
        while True:
            try:
                notes.append(self._notes.get_nowait())
            except queue.Empty:
                return notes

    def heartbeat_age(self) -> float:
        """Seconds since the vehicle's last HEARTBEAT (inf before the first)."""
        return time.monotonic() - self.last_heartbeat if self.last_heartbeat else float("inf")

    def wait_heartbeat(self, timeout: float) -> None:
        """Block until the vehicle's first HEARTBEAT; raise LinkError after ``timeout`` s."""
        deadline = time.monotonic() + timeout
        while not self.target_system:
            if time.monotonic() > deadline:
                raise LinkError(self._no_heartbeat_message(timeout))
            time.sleep(0.01)

    def _no_heartbeat_message(self, timeout: float) -> str:
        if self.bad_signatures:
            return (
                f"{self.url}: the vehicle does not answer signed traffic: {self.bad_signatures} "
                "packets failed the signature check (wrong --signing-key?)"
            )
        return f"no HEARTBEAT from a vehicle within {timeout:g} s on {self.url}; {no_heartbeat_hint(self.url)}"

    def close(self) -> None:
        """Stop the threads and close the socket and the tlog. Idempotent."""
        if self._stop.is_set():
            return
        self._stop.set()
        for thread in (self._rx, self._hb):
            if thread.is_alive():
                thread.join(timeout=2.0)
        reconnect.close(self._conn)
        if self.tlog is not None:
            self.tlog.close()

    def __enter__(self) -> "VehicleLink":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def connect(url: str, options: LinkOptions | None = None) -> VehicleLink:
    """Open ``url``, wait for the vehicle's HEARTBEAT and detect its autopilot.

    Raises
    ------
    LinkError
        The URL is malformed, the port cannot be opened, or no vehicle heartbeat came
        within ``options.heartbeat_timeout`` (the message says if signing is the cause).
    """
    options = options or LinkOptions()
    link = VehicleLink(url, options)
    try:
        link.wait_heartbeat(options.heartbeat_timeout)
    except BaseException:
        link.close()
        raise
    return link
