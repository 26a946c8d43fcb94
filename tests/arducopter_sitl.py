"""The real ArduCopter SITL of ``../shared/sitl`` as a test fixture.

A test that needs the real firmware asks for the ``arducopter`` fixture (a factory):
``vehicle = arducopter(home=(lat, lon, alt), speedup=10, params=["camera.parm"])``
starts one detached SITL that sends MAVLink 2 to ``vehicle.url``
(``udpin:127.0.0.1:PORT``: the test's client listens) and stops it when the test ends.
The binary is found at ``$ARDUCOPTER_SITL`` or ``../shared/sitl/arducopter`` beside the
repository; without one the test is skipped and says where it looked.

Several vehicles may run at once (pytest-xdist, several developers on one machine): each
gets its own ``SITL_INSTANCE`` (its RC-input and TCP ports move with it) and its own GCS
port, both chosen by probing that the ports are free.
"""

from __future__ import annotations

import os
import random
import shutil
import signal
import socket
import subprocess
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED_SITL = REPO.parent / "shared" / "sitl"
#: one record per running vehicle: ``<sitl pid>`` holding "<owner pid> <workdir>". SITL
#: runs detached (setsid), so a test run killed before its teardown would leave it flying
#: and its working folder (50-70 MB of logs) behind; the next run reaps both.
REGISTRY = Path(tempfile.gettempdir()) / "gcs-planner-sitl"
#: set to keep the working folders (dataflash logs, arducopter.log) after the test
KEEP_ENV = "GCS_KEEP_SITL"
#: BATT_CAPACITY of uav.battery's default pack, loaded before a test's own parameter files
UAV_BATTERY_PARM = REPO / "tests" / "data" / "sitl" / "uav-battery.parm"


def sitl_dir() -> Path | None:
    """The folder holding ``arducopter`` and ``start-arducopter``, or None."""
    env = os.environ.get("ARDUCOPTER_SITL")
    if env:
        path = Path(env)
        return path.parent if path.is_file() else path
    return SHARED_SITL if (SHARED_SITL / "arducopter").is_file() else None


def missing_reason() -> str | None:
    """Why the real firmware cannot be run here, or None when it can."""
    folder = sitl_dir()
    if folder is None:
        return (f"no ArduCopter SITL binary: set ARDUCOPTER_SITL or put it at "
                f"{SHARED_SITL / 'arducopter'}")
    for name in ("arducopter", "start-arducopter"):
        if not os.access(folder / name, os.X_OK):
            return f"{folder / name} is missing or not executable"
    return None


def _udp_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def _tcp_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def _instance_free(inst: int) -> bool:
    # SITL binds TCP 5760+10i.. (serial ports), UDP 5501+10i (RC in) and 9002+10i (physics).
    base = 10 * inst
    return (all(_tcp_free(5760 + base + k) for k in range(3))
            and _udp_free(5501 + base) and _udp_free(9002 + base))


def _pick_instance_and_port() -> tuple[int, int]:
    rng = random.Random(os.getpid() ^ time.monotonic_ns())
    for inst in rng.sample(range(1, 61), 60):
        if not _instance_free(inst):
            continue
        for _ in range(20):
            port = rng.randrange(20000, 60000)
            if _udp_free(port):
                return inst, port
    raise RuntimeError("no free SITL instance (1..60) with free ports on 127.0.0.1")


@dataclass(frozen=True)
class SitlVehicle:
    """One running ArduCopter SITL.

    Attributes
    ----------
    pid : int
        The arducopter process (kill it to stop the vehicle).
    port : int
        The UDP port on 127.0.0.1 the vehicle sends to; the client listens there.
    instance : int
        Its ``SITL_INSTANCE``.
    workdir : Path
        eeprom.bin, ``logs/*.BIN`` (dataflash) and ``arducopter.log``.
    home : tuple of float
        (lat, lon, alt AMSL) it boots at.
    speedup : float
        Vehicle seconds per wall second.
    """

    pid: int
    port: int
    instance: int
    workdir: Path
    home: tuple[float, float, float]
    speedup: float

    @property
    def url(self) -> str:
        """Our connection string for it (the GCS listens)."""
        return f"udpin:127.0.0.1:{self.port}"

    def alive(self) -> bool:
        """True while the arducopter process runs."""
        try:
            os.kill(self.pid, 0)
        except OSError:
            return False
        return True

    def stop(self, timeout: float = 5.0, keep_workdir: bool = True) -> None:
        """Stop the vehicle (SIGTERM, then SIGKILL) and wait for it to go.

        ``keep_workdir=False`` also removes its working folder (unless ``$GCS_KEEP_SITL``
        is set) and its registry record.
        """
        _kill(self.pid, timeout)
        if not keep_workdir:
            _forget(self.pid, self.workdir)

    def dataflash_logs(self) -> list[Path]:
        """The dataflash logs written so far, oldest first."""
        return sorted((self.workdir / "logs").glob("*.BIN"))


def _kill(pid: int, timeout: float = 5.0) -> None:
    for sig in (signal.SIGTERM, signal.SIGKILL):
        try:
            os.kill(pid, sig)
        except ProcessLookupError:
            return
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            try:
                os.kill(pid, 0)
            except OSError:
                return
            time.sleep(0.05)


def _forget(pid: int, workdir: Path | None) -> None:
    if workdir is not None and not os.environ.get(KEEP_ENV) and workdir.name.startswith("arducopter-I"):
        shutil.rmtree(workdir, ignore_errors=True)
    (REGISTRY / str(pid)).unlink(missing_ok=True)


def _is_arducopter(pid: int) -> bool:
    try:
        return b"arducopter" in Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return False


def _owner_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def reap_orphans() -> list[int]:
    """Stop the vehicles whose test run died without stopping them; their pids.

    A record whose owner process is gone is an orphan: its SITL (if that pid is still an
    arducopter, not a recycled pid) is killed and its working folder removed.
    """
    reaped: list[int] = []
    if not REGISTRY.is_dir():
        return reaped
    for record in REGISTRY.iterdir():
        try:
            owner_text, _, workdir = record.read_text().partition(" ")
            pid, owner = int(record.name), int(owner_text)
        except (OSError, ValueError):
            record.unlink(missing_ok=True)
            continue
        if _owner_alive(owner):
            continue
        if _is_arducopter(pid):
            _kill(pid)
            reaped.append(pid)
        _forget(pid, Path(workdir.strip()) if workdir.strip() else None)
    return reaped

def start_sitl(home: tuple[float, float, float], speedup: float = 10.0,
               params: Sequence[str | Path] = ()) -> SitlVehicle:
    """Start one ArduCopter SITL with the shared start script.

    Parameters
    ----------
    home : tuple of float
        (lat, lon, alt AMSL) of the boot position.
    speedup : float
        SITL ``--speedup``.
    params : sequence of str or Path
        Extra parameter files: a bare name is looked up beside the binary
        (``camera.parm``), anything else is a path. ``UAV_BATTERY_PARM`` comes first
        (BATT_CAPACITY 17620 mAh: the default ``uav.battery`` pack); later files override it.
    """
    reason = missing_reason()
    if reason:
        raise RuntimeError(reason)
    folder = sitl_dir()
    assert folder is not None
    files = [str(p if Path(p).is_absolute() or os.sep in str(p) else folder / p) for p in params]
    files.insert(0, str(UAV_BATTERY_PARM))  # fly's energy check needs a pack the missions fit
    inst, port = _pick_instance_and_port()
    env = dict(os.environ, SITL_INSTANCE=str(inst))
    out = subprocess.run(
        [str(folder / "start-arducopter"), repr(home[0]), repr(home[1]), repr(home[2]),
         repr(speedup), str(port), *files],
        env=env, capture_output=True, text=True, timeout=30, check=False,
    )
    workdir = next((line.split(":", 1)[1].strip() for line in out.stderr.splitlines()
                    if line.startswith("arducopter working folder:")), "")
    if out.returncode != 0 or not out.stdout.strip().isdigit():
        raise RuntimeError(f"start-arducopter failed ({out.returncode}): {out.stderr.strip()}")
    pid = int(out.stdout.strip())
    REGISTRY.mkdir(exist_ok=True)
    (REGISTRY / str(pid)).write_text(f"{os.getpid()} {workdir}")
    return SitlVehicle(pid=pid, port=port, instance=inst, workdir=Path(workdir), home=home,
                       speedup=speedup)


@pytest.fixture
def arducopter() -> Iterator[Callable[..., SitlVehicle]]:
    """A factory of real ArduCopter SITL vehicles, all stopped when the test ends.

    Skips the test, with the reason, when no binary is found.
    """
    reason = missing_reason()
    if reason:
        pytest.skip(reason)
    reap_orphans()
    started: list[SitlVehicle] = []

    def make(home: tuple[float, float, float] = (28.2, 112.9, 86.0), speedup: float = 10.0,
             params: Sequence[str | Path] = ()) -> SitlVehicle:
        vehicle = start_sitl(home, speedup, params)
        started.append(vehicle)
        return vehicle

    try:
        yield make
    finally:
        for vehicle in started:
            vehicle.stop(keep_workdir=False)
