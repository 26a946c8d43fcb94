"""A seeded, lossy UDP relay between a ground station and a vehicle, on 127.0.0.1.

Each direction can drop, duplicate, reorder and delay datagrams (one MAVLink message
each, as pymavlink sends them) with its own probabilities; the same seed gives the
same fault pattern for the same traffic. :meth:`LossyRelay.blackout` drops everything
for a while, to test a link that goes away and comes back. Used by the link tests and
``tools/bench_link.py`` and ``tools/bench_mavsdk.py``; ``tools/lossy_relay.py`` runs it from the command line.
:class:`UdpHub` joins one vehicle and several ground stations (another hand on the
vehicle, a silent recording listener), each leg with its own loss (tools/flight_loss.py).
"""

from __future__ import annotations

import heapq
import random
import select
import socket
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass


@dataclass(frozen=True)
class Impairment:
    """Faults of one direction; probabilities per datagram, delays in seconds."""

    drop: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0  #: hold a datagram back by ``reorder_delay`` so later ones pass it
    delay: float = 0.0
    jitter: float = 0.0
    reorder_delay: float = 0.02

    @classmethod
    def loss(cls, drop: float) -> "Impairment":
        """Only loss, the common case."""
        return cls(drop=drop)


@dataclass
class RelayStats:
    """Datagram counters, per direction ("up" = to the vehicle)."""

    up_in: int = 0
    up_dropped: int = 0
    down_in: int = 0
    down_dropped: int = 0


class LossyRelay:
    """Listens on 127.0.0.1:``port`` for the client and forwards to ``vehicle``."""

    def __init__(
        self,
        vehicle: tuple[str, int],
        up: Impairment = Impairment(),
        down: Impairment = Impairment(),
        seed: int = 0,
        port: int = 0,
        drop_if: Callable[[str, bytes], bool] | None = None,
        vehicle_port: int = 0,
        duplicate_if: Callable[[str, bytes], bool] | None = None,
    ) -> None:
        """``drop_if(direction, datagram)`` ("up" or "down") drops chosen datagrams
        on top of the random faults (tests: lose exactly one request);
        ``duplicate_if`` delivers chosen datagrams twice (a link that repeats one item).

        ``vehicle_port`` binds the vehicle side to that port, for a vehicle that sends
        first (ArduPilot SITL's ``--serial0 udpclient:127.0.0.1:PORT``): the relay then
        answers it wherever it sends from, and ``vehicle`` is only the first guess.
        """
        self.vehicle = vehicle
        self._learn_vehicle = vehicle_port != 0
        self.drop_if, self.duplicate_if = drop_if, duplicate_if
        self.up, self.down = up, down
        self.rng = random.Random(seed)
        self.stats = RelayStats()
        self._client_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._client_sock.bind(("127.0.0.1", port))
        self._vehicle_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._vehicle_sock.bind(("127.0.0.1", vehicle_port))
        self.port = self._client_sock.getsockname()[1]
        self._client_addr: tuple[str, int] | None = None
        self._queue: list[tuple[float, int, socket.socket, bytes, tuple[str, int]]] = []
        self._counter = 0
        self._blackout_until = 0.0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="lossy-relay", daemon=True)

    @property
    def url(self) -> str:
        """The URL a client connects to (the relay listens, as the vehicle behind it)."""
        return f"udpout:127.0.0.1:{self.port}"

    def blackout(self, seconds: float) -> None:
        """Drop every datagram in both directions for ``seconds``."""
        self._blackout_until = time.monotonic() + seconds

    def _schedule(self, direction: str, sock: socket.socket, data: bytes, dest: tuple[str, int]) -> bool:
        imp = self.up if direction == "up" else self.down
        now = time.monotonic()
        if now < self._blackout_until or self.rng.random() < imp.drop:
            return False
        if self.drop_if is not None and self.drop_if(direction, data):
            return False
        copies = 2 if self.rng.random() < imp.duplicate else 1
        if self.duplicate_if is not None and self.duplicate_if(direction, data):
            copies = 2
        for _ in range(copies):
            when = now + imp.delay + self.rng.random() * imp.jitter
            if self.rng.random() < imp.reorder:
                when += imp.reorder_delay
            self._counter += 1
            heapq.heappush(self._queue, (when, self._counter, sock, data, dest))
        return True

    def _flush(self) -> float:
        """Send what is due; return seconds until the next scheduled datagram."""
        now = time.monotonic()
        while self._queue and self._queue[0][0] <= now:
            _, _, sock, data, dest = heapq.heappop(self._queue)
            try:
                sock.sendto(data, dest)
            except OSError:
                pass  # the other end is not up (yet): like a lost datagram
        return self._queue[0][0] - now if self._queue else 0.05

    def _loop(self) -> None:
        socks = [self._client_sock, self._vehicle_sock]
        while not self._stop.is_set():
            ready, _, _ = select.select(socks, [], [], max(0.0, min(self._flush(), 0.05)))
            for sock in ready:
                try:
                    data, addr = sock.recvfrom(65535)
                except OSError:
                    continue
                if sock is self._client_sock:
                    self._client_addr = addr
                    self.stats.up_in += 1
                    if not self._schedule("up", self._vehicle_sock, data, self.vehicle):
                        self.stats.up_dropped += 1
                    continue
                if self._learn_vehicle:
                    self.vehicle = addr
                if self._client_addr is not None:
                    self.stats.down_in += 1
                    if not self._schedule("down", self._client_sock, data, self._client_addr):
                        self.stats.down_dropped += 1
            self._flush()

    def start(self) -> "LossyRelay":
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2)
        self._client_sock.close()
        self._vehicle_sock.close()

    def __enter__(self) -> "LossyRelay":
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()


class HubEndpoint:
    """One ground station's side of a :class:`UdpHub`: its own port, loss and blackouts."""

    def __init__(self, impairment: Impairment, rng: random.Random, fixed: tuple[str, int] | None) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.port = self.sock.getsockname()[1]
        self.impairment = impairment
        self.rng = rng
        self.addr = fixed  #: where the station listens (learnt from what it sends, unless fixed)
        self.stats = RelayStats()
        self._blackout_until = 0.0

    @property
    def url(self) -> str:
        """The URL the station connects with (the hub listens, as the vehicle behind it)."""
        return f"udpout:127.0.0.1:{self.port}"

    def blackout(self, seconds: float) -> None:
        """Drop everything to and from this station for ``seconds``."""
        self._blackout_until = time.monotonic() + seconds

    def passes(self) -> bool:
        """Whether one datagram to or from this station gets through (loss, blackout)."""
        return time.monotonic() >= self._blackout_until and self.rng.random() >= self.impairment.drop


class UdpHub:
    """One vehicle and several ground stations on 127.0.0.1, joined as mavlink-router or
    MAVProxy's outputs join them: what the vehicle sends goes to every station, what a
    station sends goes to the vehicle and to every other station. Each station's leg
    has its own seeded loss and blackouts (drop only; :class:`LossyRelay` for the rest).

    The vehicle sends to ``vehicle_port`` (ArduPilot SITL's ``--serial0 udpclient``) or
    listens at ``vehicle`` (the built-in sim);
    a station connects with its endpoint's :attr:`HubEndpoint.url`, or, with ``fixed``,
    listens (``udpin``) at that address and may stay silent (a recording listener).
    """

    def __init__(self, vehicle_port: int = 0, seed: int = 0, vehicle: tuple[str, int] | None = None) -> None:
        """``vehicle``: the address of a vehicle that listens (the built-in sim); without
        one the hub waits for the vehicle to send to ``vehicle_port`` first."""
        self.seed = seed
        self._vehicle_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._vehicle_sock.bind(("127.0.0.1", vehicle_port))
        self.vehicle: tuple[str, int] | None = vehicle
        self.endpoints: list[HubEndpoint] = []
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="udp-hub", daemon=True)

    def add(self, impairment: Impairment = Impairment(), fixed: tuple[str, int] | None = None) -> HubEndpoint:
        """A new station's endpoint (seeded from the hub's seed and its number)."""
        with self._lock:
            ep = HubEndpoint(impairment, random.Random(self.seed * 1009 + len(self.endpoints)), fixed)
            self.endpoints = [*self.endpoints, ep]
        return ep

    def _loop(self) -> None:
        while not self._stop.is_set():
            endpoints = self.endpoints
            ready, _, _ = select.select([self._vehicle_sock, *(e.sock for e in endpoints)], [], [], 0.05)
            for sock in ready:
                try:
                    data, addr = sock.recvfrom(65535)
                except OSError:
                    continue
                if sock is self._vehicle_sock:
                    self.vehicle = addr
                    for ep in endpoints:
                        self._send_down(ep, data)
                    continue
                source = next(e for e in endpoints if e.sock is sock)
                source.addr = addr  # a station that sends is answered where it sends from
                source.stats.up_in += 1
                if not source.passes():
                    source.stats.up_dropped += 1
                    continue
                if self.vehicle is not None:
                    self._sendto(self._vehicle_sock, data, self.vehicle)
                for ep in endpoints:  # the other stations hear it too
                    if ep is not source:
                        self._send_down(ep, data)

    def _send_down(self, ep: HubEndpoint, data: bytes) -> None:
        if ep.addr is None:
            return
        ep.stats.down_in += 1
        if ep.passes():
            self._sendto(ep.sock, data, ep.addr)
        else:
            ep.stats.down_dropped += 1

    @staticmethod
    def _sendto(sock: socket.socket, data: bytes, dest: tuple[str, int]) -> None:
        try:
            sock.sendto(data, dest)
        except OSError:
            pass  # the other end is not up (yet): like a lost datagram

    def start(self) -> "UdpHub":
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2)
        for sock in (self._vehicle_sock, *(e.sock for e in self.endpoints)):
            sock.close()

    def __enter__(self) -> "UdpHub":
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()
