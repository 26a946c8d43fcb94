"""Stream peers that can be cut and restored, for the TCP / serial reconnection tests.

- :class:`PtyVehicle`: a vehicle at the far end of a pseudo-terminal pair, reached by a
  symlink (as udev's /dev/serial/by-id names a USB radio); :meth:`~PtyVehicle.unplug`
  closes the pair and removes the name, :meth:`~PtyVehicle.plug` makes a new pair.
- :class:`TcpVehicle`: a TCP server on 127.0.0.1 that sends heartbeats; :meth:`cut`
  closes the client and the listener (connections refused), :meth:`restore` listens on
  the same port again.
- :class:`TcpUdpBridge`: a telemetry bridge, TCP server on 127.0.0.1 in front of a
  vehicle that sends UDP (the real ArduCopter SITL): it sits on the port the vehicle
  sends to; :meth:`cut` drops the TCP client and refuses new ones until :meth:`restore`.

Each records the MAVLink messages the ground station sent (:attr:`received`).
"""

from __future__ import annotations

import os
import select
import socket
import threading
import time
import tty
from collections.abc import Callable
from pathlib import Path
from typing import Any

from gcs_planner.link.dialect import mavlink


def _heartbeat_frame(mav: Any) -> bytes:
    return mav.heartbeat_encode(mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
                                mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4, mavlink.MAV_STATE_ACTIVE).pack(mav)


class _Recorder:
    """Parses what the ground station sends; one parser per connection."""

    def __init__(self) -> None:
        self.received: list[Any] = []
        self._parser = mavlink.MAVLink(None)
        self._parser.robust_parsing = True

    def new_connection(self) -> None:
        self._parser = mavlink.MAVLink(None)
        self._parser.robust_parsing = True

    def feed(self, data: bytes) -> None:
        for msg in self._parser.parse_buffer(data) or ():
            if msg.get_type() != "BAD_DATA":
                self.received.append(msg)

    def count(self, mtype: str, since: int = 0) -> int:
        return sum(1 for m in self.received[since:] if m.get_type() == mtype)


class PtyVehicle(_Recorder):
    """20 Hz heartbeats into a pseudo-terminal reached through ``path`` (a symlink)."""

    def __init__(self, path: Path) -> None:
        super().__init__()
        self.path = path
        self._mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
        self._lock = threading.Lock()
        self._fds: tuple[int, int] | None = None
        self._stop = threading.Event()
        self.plug()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def plug(self) -> None:
        master, slave = os.openpty()
        tty.setraw(slave)  # no line discipline: bytes pass as they are
        with self._lock:
            self._fds = (master, slave)
            self.new_connection()
        os.symlink(os.ttyname(slave), self.path)

    def unplug(self) -> None:
        with self._lock:
            fds, self._fds = self._fds, None
        self.path.unlink(missing_ok=True)
        for fd in fds or ():
            os.close(fd)

    def _run(self) -> None:
        next_hb = 0.0
        while not self._stop.is_set():
            with self._lock:
                master = self._fds[0] if self._fds else None
                if master is not None and time.monotonic() >= next_hb:
                    next_hb = time.monotonic() + 0.05
                    try:
                        os.write(master, _heartbeat_frame(self._mav))
                    except OSError:
                        pass
            if master is None:
                time.sleep(0.02)
                continue
            try:
                ready = select.select([master], [], [], 0.02)[0]
                data = os.read(master, 4096) if ready else b""
            except OSError:  # EIO while nobody has the terminal open, EBADF once unplugged
                time.sleep(0.02)
                continue
            with self._lock:
                self.feed(data)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(2.0)
        self.unplug()


class _TcpServer(_Recorder):
    """A TCP server on 127.0.0.1 for one client at a time, cut and restored on demand."""

    def __init__(self, port: int = 0) -> None:
        super().__init__()
        self._listener: socket.socket | None = None
        self._client: socket.socket | None = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self.port = port
        self.restore()

    def _start(self) -> None:
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        raise NotImplementedError

    def _accept(self, listener: socket.socket) -> None:
        conn, _ = listener.accept()
        with self._lock:
            self._client = conn
            self.new_connection()

    def _read(self, client: socket.socket) -> bytes:
        """The client's bytes; b"" (and the client forgotten) when it closed."""
        data = client.recv(65536)
        if not data:
            with self._lock:
                self._client = None
            client.close()
        return data

    def close(self) -> None:
        self._stop.set()
        self._thread.join(2.0)
        self.cut()

    @property
    def url(self) -> str:
        return f"tcp:127.0.0.1:{self.port}"

    def restore(self) -> None:
        """Listen again on the same port."""
        sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(("127.0.0.1", self.port))
        sock.listen(1)
        self.port = sock.getsockname()[1]
        with self._lock:
            self._listener = sock

    def cut(self, reset: bool = False) -> None:
        """Close the client (an RST with ``reset``, else a FIN) and stop listening."""
        with self._lock:
            client, listener = self._client, self._listener
            self._client = self._listener = None
        if client is not None:
            if reset:
                client.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, b"\x01\x00\x00\x00\x00\x00\x00\x00")
            client.close()
        if listener is not None:
            listener.close()


class TcpVehicle(_TcpServer):
    """A TCP server on 127.0.0.1 that sends 20 Hz heartbeats to its one client."""

    def __init__(self, port: int = 0) -> None:
        self._mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
        self.accepted = 0
        super().__init__(port)
        self._start()

    def _run(self) -> None:
        next_hb = 0.0
        while not self._stop.is_set():
            with self._lock:
                listener, client = self._listener, self._client
            watch = [s for s in (listener, client) if s is not None]
            if not watch:
                time.sleep(0.02)
                continue
            try:
                ready = select.select(watch, [], [], 0.02)[0]
                if listener is not None and listener in ready and client is None:
                    self._accept(listener)
                    self.accepted += 1
                    continue
                if client is not None and client in ready:
                    data = self._read(client)
                    if not data:
                        continue
                    self.feed(data)
                if client is not None and time.monotonic() >= next_hb:
                    next_hb = time.monotonic() + 0.05
                    client.sendall(_heartbeat_frame(self._mav))
            except OSError:
                time.sleep(0.02)


class TcpUdpBridge(_TcpServer):
    """TCP server on 127.0.0.1 in front of a vehicle that sends UDP to ``vehicle_port``."""

    def __init__(self, vehicle_port: int = 0, vehicle: tuple[str, int] | None = None) -> None:
        """``vehicle_port``: the port a vehicle sends to (SITL's udpclient); or ``vehicle``:
        the address of a vehicle that listens (the built-in sim), told of us by our traffic."""
        self._udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._udp.bind(("127.0.0.1", vehicle_port))
        self._vehicle: tuple[str, int] | None = vehicle
        #: called with the messages received so far; True cuts the bridge at once
        self.cut_when: Callable[[list[Any]], bool] | None = None
        super().__init__()
        self._start()

    def _run(self) -> None:
        while not self._stop.is_set():
            with self._lock:
                listener, client = self._listener, self._client
            watch = [s for s in (self._udp, listener, client) if s is not None]
            try:
                ready = select.select(watch, [], [], 0.05)[0]
                if self._udp in ready:
                    data, self._vehicle = self._udp.recvfrom(65536)
                    if client is not None:
                        client.sendall(data)  # the vehicle's telemetry, lost while cut
                if listener is not None and listener in ready and client is None:
                    self._accept(listener)
                if client is not None and client in ready:
                    data = self._read(client)
                    if data and self._vehicle is not None:
                        self.feed(data)
                        when = self.cut_when
                        if when is not None and when(self.received):
                            self.cut_when = None
                            self.cut()  # this chunk never reaches the vehicle
                            continue
                        self._udp.sendto(data, self._vehicle)  # ArduPilot's UDP port parses a stream
            except OSError:
                time.sleep(0.02)

    def close(self) -> None:
        super().close()
        self._udp.close()
