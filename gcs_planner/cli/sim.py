"""``gcs-planner sim``: run the built-in simulated vehicle as a MAVLink 2 server."""

from __future__ import annotations

import signal
import sys
from pathlib import Path

import click

from gcs_planner.errors import ConfigError
from gcs_planner.geo import GeoPoint


def parse_home(text: str) -> GeoPoint:
    """``LAT,LON,ALT`` (degrees, degrees, m AMSL) -> GeoPoint, range-checked."""
    parts = text.split(",")
    try:
        lat, lon, alt = (float(p) for p in parts)
    except ValueError:
        raise ConfigError(None, "--home", f"expected LAT,LON,ALT in degrees and metres, "
                                          f"got {text!r}") from None
    if not -90.0 <= lat <= 90.0:
        raise ConfigError(None, "--home", f"-90 <= latitude <= 90, got {lat}")
    if not -180.0 <= lon <= 180.0:
        raise ConfigError(None, "--home", f"-180 <= longitude <= 180, got {lon}")
    return GeoPoint(lat, lon, alt)


#: where ``sim`` boots without --home (PX4's and ArduPilot's SITL default area, Zurich)
DEFAULT_SIM_HOME = GeoPoint(47.397742, 8.545594, 488.0)


def resolve_home(text: str | None) -> GeoPoint:
    """--home as ``LAT,LON,ALT``, or the planned home of a mission folder / .plan /
    .waypoints / site YAML, so the vehicle boots where the mission will be flown."""
    if text is None:
        return DEFAULT_SIM_HOME
    path = Path(text)
    if not path.exists():
        return parse_home(text)
    if path.suffix in (".yaml", ".yml"):
        from gcs_planner.config import load_site

        return load_site(path).home
    from gcs_planner.mission.formats import read_mission_dir

    return read_mission_dir(path).home


@click.command("sim")
@click.option("--listen", default="udp:127.0.0.1:14550", show_default=True,
              help="udp:127.0.0.1:PORT (replies to the last sender) or tcp:127.0.0.1:PORT; "
                   "port 0 picks a free port. Loopback only.")
@click.option("--home", default=None, metavar="LAT,LON,ALT|MISSION|SITE",
              help="Take-off point: LAT,LON,ALT (deg, deg, m AMSL), or a mission folder, .plan, "
                   ".waypoints or site YAML whose planned home to use. Default 47.397742,8.545594,488 "
                   "(Zurich), said on stderr: `fly` refuses a mission planned elsewhere.")
@click.option("--speedup", type=float, default=1.0, show_default=True,
              help="Sim seconds per wall second.")
@click.option("--personality", type=click.Choice(["ardupilot", "px4"]), default="ardupilot",
              show_default=True)
@click.option("--wind", "wind", type=float, default=0.0, show_default=True,
              help="Gust strength, m/s (seeded zero-mean gusts, horizontal sigma SPEED/2).")
@click.option("--signing-key", type=click.Path(dir_okay=False, path_type=Path),
              help="MAVLink 2 signing secret: a file of 32 raw bytes or 64 hex characters.")
@click.option("--log", "log_dir", type=click.Path(file_okay=False, path_type=Path),
              help="Write photos.json and stats.json here on exit.")
@click.option("--seed", type=int, default=0, show_default=True)
@click.option("--sysid", type=click.IntRange(1, 255), default=1, show_default=True)
def sim(listen: str, home: str | None, speedup: float, personality: str, wind: float,
        signing_key: Path | None, log_dir: Path | None, seed: int, sysid: int) -> None:
    """Run the simulated quadrotor (ArduCopter or PX4 personality) until SIGINT/SIGTERM."""
    from gcs_planner.sim.runner import RunnerConfig, SimRunner, load_signing_key

    config = RunnerConfig(
        listen=listen, home=resolve_home(home), speedup=speedup, personality=personality,
        wind_speed=wind, signing_key=load_signing_key(signing_key) if signing_key else None,
        log_dir=log_dir, seed=seed, sysid=sysid)
    runner = SimRunner(config)

    def _stop(signum, frame) -> None:  # noqa: ARG001 - signal handler signature
        runner.stop_event.set()

    signal.signal(signal.SIGINT, _stop)
    signal.signal(signal.SIGTERM, _stop)
    if home is None:
        where = f"{DEFAULT_SIM_HOME.lat},{DEFAULT_SIM_HOME.lon},{DEFAULT_SIM_HOME.alt:g}"
        click.echo(f"sim: no --home: booting at the default {where}; give --home MISSION_DIR "
                   "(or LAT,LON,ALT) to fly a mission planned elsewhere", err=True)
    click.echo(runner.ready_line())
    sys.stdout.flush()
    runner.run()
