"""What the ``upload`` / ``download`` / ``clear`` / ``fly`` commands do, as library calls.

Opening a transport (native or MAVSDK), sending a whole :class:`Mission` (mission,
fence, rally; each verified), starting the built-in sim as a subprocess, and the fly
sequence with its outputs (flight.tlog, telemetry.csv, track.json, track.png).
"""

from __future__ import annotations

import contextlib
import json
import select
import signal
import subprocess
import sys
import tempfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

from gcs_planner.errors import LinkError, MissionError, SimError
from gcs_planner.geo import GeoPoint
from gcs_planner.link.connection import Autopilot, LinkOptions, connect, load_signing_key
from gcs_planner.link.mission_client import MissionClient
from gcs_planner.link.results import TransferReport
from gcs_planner.link.verify import MissionTransport, upload_verified
from gcs_planner.mission.items import MissionType
from gcs_planner.mission.model import Mission

Echo = Callable[[str], None]


@dataclass(frozen=True)
class LinkSettings:
    """Command-line link options, shared by every command."""

    url: str
    backend: str = "native"  #: "native" or "mavsdk"
    signing_key: Path | None = None
    autopilot: Autopilot | None = None  #: override the detected flavour
    heartbeat_timeout: float = 15.0

    def options(self, tlog: Path | None = None) -> LinkOptions:
        key = load_signing_key(self.signing_key) if self.signing_key else None
        return LinkOptions(signing_key=key, tlog=tlog, autopilot=self.autopilot,
                           heartbeat_timeout=self.heartbeat_timeout)


@contextlib.contextmanager
def open_transport(settings: LinkSettings) -> Iterator[MissionTransport]:
    """A connected mission transport for ``settings.backend``; closed on exit."""
    if settings.backend == "mavsdk":
        if settings.signing_key:
            raise LinkError("--backend mavsdk cannot sign MAVLink 2 traffic; use --backend native")
        from gcs_planner.link.mavsdk_backend import MavsdkMissionTransport

        with MavsdkMissionTransport(settings.url, settings.heartbeat_timeout, settings.autopilot) as transport:
            yield transport
        return
    with connect(settings.url, settings.options()) as link:
        yield MissionClient(link)


def read_mission_dir(path: Path) -> Mission:
    """The mission.plan of a planned-mission folder (or a .plan / .waypoints file)."""
    from gcs_planner.mission.formats import read_plan, read_waypoints

    from gcs_planner.outdir import check_complete

    path = Path(path)
    if path.is_dir():
        check_complete(path)
    plan = path / "mission.plan" if path.is_dir() else path
    if not plan.is_file():
        raise MissionError(f"{path}: expected a mission folder with mission.plan, or a .plan file")
    if plan.suffix == ".waypoints":
        return read_waypoints(plan, "ardupilot")
    return read_plan(plan)


def check_flavour(mission: Mission, autopilot: Autopilot) -> None:
    """A mission encoded for one firmware must not go to the other (seq 0 home differs)."""
    if autopilot is Autopilot.GENERIC:
        return
    if mission.flavour.value != autopilot.value:
        raise MissionError(f"the mission is encoded for {mission.flavour.value} but the vehicle runs "
                           f"{autopilot.value}: plan it again with --autopilot {autopilot.value}")


def upload_mission(transport: MissionTransport, mission: Mission, echo: Echo,
                   clear_on_failure: bool | None = None) -> list[TransferReport]:
    """Upload and verify the mission, fence and rally lists (empty lists are skipped)."""
    autopilot = transport.autopilot  # type: ignore[attr-defined]
    check_flavour(mission, autopilot)
    reports = []
    for kind, items in ((MissionType.MISSION, mission.items), (MissionType.FENCE, mission.fence),
                        (MissionType.RALLY, mission.rally)):
        if not items:
            continue
        report = upload_verified(transport, items, autopilot, kind, clear_on_failure)
        echo(f"{kind.name.lower()}: {report.summary()}")
        reports.append(report)
    return reports


# ------------------------------------------------------------------ the sim
@dataclass
class SimProcess:
    """A ``gcs-planner sim`` child process on a free loopback port."""

    proc: subprocess.Popen
    url: str
    ready_line: str

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


@contextlib.contextmanager
def run_sim(home: GeoPoint, personality: str, speedup: float, signing_key: Path | None,
            timeout: float = 30.0) -> Iterator[SimProcess]:
    """Start the built-in simulated vehicle and stop it on exit (also on errors)."""
    args = [sys.executable, "-c", "from gcs_planner.cli import main; main()", "sim", "--listen", "udp:127.0.0.1:0",
            "--home", f"{home.lat},{home.lon},{home.alt}", "--speedup", f"{speedup:g}",
            "--personality", personality]
    if signing_key:
        args += ["--signing-key", str(signing_key)]
    err = tempfile.TemporaryFile()
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=err, text=True)
    sim = None
    try:
        line = _ready_line(proc, timeout)
        port = next(w for w in line.split() if w.startswith("udp:")).rsplit(":", 1)[1].rstrip(",)")
        sim = SimProcess(proc, f"udpout:127.0.0.1:{int(port)}", line)  # the sim listens
        yield sim
    except (StopIteration, ValueError) as exc:
        raise SimError(f"cannot parse the sim's ready line ({exc})") from exc
    finally:
        (sim or SimProcess(proc, "", "")).stop()
        err.seek(0)
        tail = err.read().decode(errors="replace").strip().splitlines()[-1:]
        err.close()
        if sim is None and tail:
            raise SimError(f"the simulated vehicle failed to start: {tail[0]}")


def _ready_line(proc: subprocess.Popen, timeout: float) -> str:
    assert proc.stdout is not None
    ready, _, _ = select.select([proc.stdout], [], [], timeout)
    line = proc.stdout.readline() if ready else ""
    if "listening" not in line:
        raise SimError(f"the simulated vehicle did not report ready within {timeout:g} s")
    return line.strip()


def atomic_write_text(path: Path, text: str) -> None:
    """Write a text file atomically (temp file in the same folder, then rename)."""
    from gcs_planner.fileio import write_atomic

    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(path, text)


def write_track(tlog: Path, mission: Mission, out_dir: Path) -> dict:
    """track.json and track.png from a flight's .tlog."""
    from gcs_planner.analysis.track_plot import plot_track
    from gcs_planner.analysis.tracking import track_report
    from gcs_planner.link.telemetry import read_track

    track = read_track(tlog, mission.home)
    report = track_report(mission, track).to_dict()
    atomic_write_text(out_dir / "track.json", json.dumps(report, indent=2) + "\n")
    plot_track(mission, track, out_dir / "track.png")
    return report
