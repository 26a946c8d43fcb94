"""``gcs-planner fly`` (plan, upload, verify, fly, record) and ``gcs-planner track``."""

from __future__ import annotations

import math
from pathlib import Path

import click

from gcs_planner.cli.choices import Number
from gcs_planner.cli.energy_options import energy_options
from gcs_planner.cli.link_options import link_options, settings_from


def _positive(_ctx: click.Context, _param: click.Parameter, value: float) -> float:
    if not (math.isfinite(value) and value > 0):  # the sim said so only once started: exit 7
        raise click.BadParameter(f"expected a number > 0, got {value:g}")
    return value


@click.command("fly")
@click.argument("target", type=click.Path(exists=True, path_type=Path), metavar="SITE|MISSION_DIR")
@link_options(connect_required=False)
@click.option("--sim", is_flag=True, help="Start the built-in simulated vehicle on a free loopback port.")
@click.option("--speedup", type=float, default=10.0, show_default=True, callback=_positive,
              help="Sim speed-up (with --sim), > 0.")
@click.option("--on-interrupt", type=click.Choice(["rtl", "hold"]), default="rtl", show_default=True,
              help="What Ctrl-C asks the vehicle to do.")
@click.option("--ready-timeout", type=Number(0.0, 86_400.0, min_open=True), default=120.0, show_default=True,
              help="Seconds to wait for GPS, home and a successful arm.")
@click.option("-o", "--output", "out_dir", required=True, type=click.Path(file_okay=False, path_type=Path),
              help="Folder for flight.tlog, telemetry.csv, flight.json, track.json, track.png, report.html.")
@click.option("--no-report", is_flag=True, help="Do not write report.html.")
@click.option("--max-home-offset", type=Number(0.0, 1e6), default=50.0, show_default=True,
              metavar="M", help="Refuse to arm when the vehicle's home or position is farther than "
                                "this from the mission's planned home (metres).")
@click.option("--max-item-range", type=Number(0.0, 1e6), default=10_000.0, show_default=True,
              metavar="M", help="Refuse a mission with an item farther than this from its planned home (metres).")
@click.option("--no-fence", is_flag=True,
              help="Do not enable the fence: FENCE_ENABLE/TYPE/ALT_MAX/ACTION (PX4: GF_ACTION, "
                   "GF_MAX_VER_DIST) are left as the vehicle has them, and shown.")
@click.option("--require-camera", is_flag=True,
              help="Refuse to take off when the vehicle has no camera (or no mount for a mission "
                   "that aims the gimbal) configured; without it a warning is printed.")
@click.option("--take-over", is_flag=True,
              help="Fly even a vehicle that is armed or flying its mission in AUTO (another "
                   "ground station's or pilot's flight); without it fly refuses (exit 5).")
@click.option("--battery-reserve", type=click.FloatRange(0, 100, max_open=True), default=None,
              metavar="PERCENT",
              help="Battery kept unused at landing (% of the pack): refuse to arm unless the "
                   "mission's planned energy (summary.json's energy) plus this fits in what the "
                   "vehicle has left (battery_remaining x BATT_CAPACITY x volts, at most the "
                   "planned pack), and warn when the vehicle's battery failsafe would not act "
                   "before it is crossed. Default: the reserve the mission was planned with "
                   "(uav.battery.reserve, 25 %).")
@energy_options
def fly(target: Path, url: str | None, backend: str, signing_key: Path | None, autopilot: str | None,
        timeout: float, sim: bool, speedup: float, on_interrupt: str, ready_timeout: float,
        out_dir: Path, no_report: bool, max_home_offset: float, max_item_range: float, no_fence: bool,
        require_camera: bool, take_over: bool, battery_reserve: float | None,
        vehicle: Path | None = None, wind=None) -> None:
    """Fly SITE (planned first) or MISSION_DIR on --connect URL or on --sim."""
    from gcs_planner.app.fly import FlyRequest, summary_parts
    from gcs_planner.app.fly import fly as run
    from gcs_planner.autopilot import Autopilot
    from gcs_planner.link.flight import FlightOptions

    if bool(url) == sim:
        raise click.UsageError("give exactly one of --connect URL or --sim")
    from gcs_planner.app.fly import is_mission

    if (vehicle is not None or wind is not None) and is_mission(target):
        raise click.UsageError("--vehicle / --wind plan a SITE; a mission folder's energy was computed "
                               "when it was planned: re-plan it with plan --vehicle / --wind")
    settings = settings_from(url or "", backend, signing_key, autopilot, timeout)
    request = FlyRequest(
        target=target, out_dir=out_dir, settings=settings, sim=sim, speedup=speedup,
        autopilot=Autopilot(autopilot or Autopilot.ARDUPILOT),
        flight=FlightOptions(on_interrupt=on_interrupt, ready_timeout=ready_timeout,
                             max_home_offset=max_home_offset,
                             # one unit inside: a fraction of the pack (the option is a percent)
                             battery_reserve=None if battery_reserve is None else battery_reserve / 100.0),
        report=not no_report, max_item_range=max_item_range, fence=not no_fence,
        require_camera=require_camera, take_over=take_over, vehicle=vehicle, wind=wind,
    )
    result = run(request, click.echo)
    click.echo("; ".join([*summary_parts(result), *_usable(out_dir / 'track.json'), str(out_dir)]))


def _usable(track_json: Path) -> list[str]:
    """["photos usable N / M"] from a flight's track.json ([] when not judged)."""
    import json

    from gcs_planner.analysis.photo_quality import usable_line

    try:
        line = usable_line(json.loads(track_json.read_text(encoding="utf-8")).get("photo_quality"))
    except (OSError, ValueError, AttributeError):
        return []
    return [line] if line else []


@click.command("track")
@click.argument("log", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option("--plan", "plan_dir", required=True, type=click.Path(exists=True, path_type=Path),
              help="The mission folder (or .plan file) that was flown.")
@click.option("-o", "--output", "out_dir", type=click.Path(file_okay=False, path_type=Path),
              help="Where track.json and track.png go (default: next to LOG).")
def track(log: Path, plan_dir: Path, out_dir: Path | None) -> None:
    """Compare a flight's .tlog with its plan: cross-track error, photos, duration."""
    from gcs_planner.app.track import track_line, write_track
    from gcs_planner.cli.outputs import make_folder
    from gcs_planner.mission.formats import read_mission_dir

    from gcs_planner.analysis.photo_quality import usable_line

    report = write_track(log, read_mission_dir(plan_dir), make_folder(out_dir or log.parent, "-o"),
                         plan_dir if plan_dir.is_dir() else None)
    usable = usable_line(report.get("photo_quality"))
    click.echo(f"{track_line(report)}; {usable + '; ' if usable else ''}duration {report['duration_s']:.0f} s")
