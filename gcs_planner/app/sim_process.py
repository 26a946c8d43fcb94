"""The built-in simulated vehicle as a child process (``gcs-planner sim`` on a free loopback port)."""

from __future__ import annotations

import contextlib
import select
import signal
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from gcs_planner.errors import SimError
from gcs_planner.geo import GeoPoint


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
