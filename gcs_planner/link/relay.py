"""A seeded, lossy UDP relay between a ground station and a vehicle, on 127.0.0.1.

Each direction can drop, duplicate, reorder and delay datagrams (one MAVLink message
each, as pymavlink sends them) with its own probabilities; the same seed gives the
same fault pattern for the same traffic. :meth:`LossyRelay.blackout` drops everything
for a while, to test a link that goes away and comes back. Used by the link tests and
``tools/bench_link.py``; ``tools/lossy_relay.py`` runs it from the command line.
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
    ) -> None:
        """``drop_if(direction, datagram)`` ("up" or "down") drops chosen datagrams
        on top of the random faults (tests: lose exactly one request).

        ``vehicle_port`` binds the vehicle side to that port, for a vehicle that sends
        first (ArduPilot SITL's ``--serial0 udpclient:127.0.0.1:PORT``): the relay then
        answers it wherever it sends from, and ``vehicle`` is only the first guess.
        """
        self.vehicle = vehicle
        self._learn_vehicle = vehicle_port != 0
        self.drop_if = drop_if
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
