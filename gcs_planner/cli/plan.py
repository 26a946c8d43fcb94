"""``gcs-planner plan SITE -o DIR``: plan the inspection mission and write its files."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import click

from gcs_planner.autopilot import Autopilot
from gcs_planner.cli.choices import SEED, PlannerChoice
from gcs_planner.cli.energy_options import energy_options
from gcs_planner.mission.items import MISSION_CAPACITY

if TYPE_CHECKING:
    from gcs_planner.config import Site

#: items an ArduCopter stores without an SD card (the real ArduCopter 4.7 SITL's 650)
TYPICAL_CAPACITY = MISSION_CAPACITY[Autopilot.ARDUPILOT]


@click.command("plan")
@click.argument("site_file", metavar="SITE", type=click.Path(dir_okay=False))
@click.option("-o", "--output", "out_dir", required=True, type=click.Path(file_okay=False),
              help="Output folder: replaced whole (old or new, never half); a non-empty folder "
                   "that is not a gcs-planner output is refused unless --force.")
@click.option("--autopilot", type=click.Choice(["ardupilot", "px4"]), default="ardupilot",
              show_default=True, help="Mission flavour.")
@click.option("--planner", "planner", type=PlannerChoice(), default=None,
              help="Planner preset, docs/planning.md (default: the site's planner.name).")
@click.option("--seed", type=SEED, default=None, help="Random seed (default: planner.seed).")
@click.option("--no-progress", is_flag=True, help="No progress bars on stderr.")
@click.option("--no-report", is_flag=True, help="Do not write report.html.")
@click.option("--dji", "dji", type=click.Choice(["m300", "m350", "m30", "m30t"]), default=None,
              help="Also write mission.kmz (DJI WPML waylines for DJI Pilot 2) for this drone.")
@click.option("--sorties", is_flag=True,
              help="Split the towers into sorties that each fit uav.battery with its reserve;"
                   " writes DIR/sortie-NN/ and DIR/sorties.json.")
@click.option("--max-items", type=click.IntRange(min=10), default=TYPICAL_CAPACITY,
              show_default=True, help="With --sorties: mission items one sortie may hold.")
@click.option("--force", is_flag=True,
              help="Write our files into a non-empty folder that is not ours (only our files).")
@energy_options
def plan(site_file: str, out_dir: str, autopilot: str, planner: str | None,
         seed: int | None, no_progress: bool, no_report: bool, dji: str | None,
         sorties: bool, max_items: int, force: bool, vehicle: Path | None = None, wind=None) -> None:
    """Plan SITE's inspection route and write mission.plan, .waypoints, .geojson,
    summary.json, scene.json (what reports draw) and report.html (and mission.kmz with --dji).

    Exits 0 only if every leg passed the dense re-check; 3 when planning failed
    (nothing is written), 2 for a bad site file or option.
    """
    from gcs_planner.config import load_site
    from gcs_planner.config.profile import with_command_line
    from gcs_planner.outdir import check_writable, folder_lock

    site = with_command_line(load_site(site_file), vehicle, wind)
    check_writable(Path(out_dir), force=force)  # refuse before minutes of planning
    with folder_lock(Path(out_dir)):  # a second plan into the same folder: a clear error
        _plan_into(site, out_dir, autopilot, planner, seed, no_progress, no_report, force,
                   dji, sorties, max_items)


def _plan_into(site: "Site", out_dir: str, autopilot: str, planner: str | None, seed: int | None,
               no_progress: bool, no_report: bool, force: bool, dji: str | None, sorties: bool,
               max_items: int) -> None:
    from gcs_planner.app.plan import plan_site, write_plan_outputs
    from gcs_planner.wording import count

    if planner is not None:
        _check_planner(planner, site.planner)
    if sorties:
        _plan_sorties(site, out_dir, autopilot, planner, seed, no_progress, no_report, dji, max_items,
                      force)
        return
    output = plan_site(site, autopilot=autopilot, planner=planner, seed=seed,
                       progress=not no_progress)
    for warning in output.warnings:
        click.echo(f"warning: {warning}", err=True)
    if dji is not None:
        from gcs_planner.mission.wpml import unreachable_viewpoints

        skipped = unreachable_viewpoints(output.route, dji)
        if skipped:
            click.echo(f"warning: mission.kmz: {len(skipped)} viewpoint(s) flown without a photo,"
                       f" out of the gimbal's range: {'; '.join(skipped[:3])}"
                       f"{' ...' if len(skipped) > 3 else ''}", err=True)

    def report(stage: Path) -> None:
        from gcs_planner.report import write_report

        if not no_progress:  # figures and the 3-D view take seconds: say so
            click.echo(f"writing {Path(out_dir) / 'report.html'} ...", err=True)
        from gcs_planner.wording import display_path

        # the page names the folder the user gave, not the staging folder it is written in
        write_report(stage, stage / "report.html", site=site, mission_label=display_path(out_dir))

    path = write_plan_outputs(output, out_dir, dji_kmz=_dji_options(dji), force=force,
                              finish=None if no_report else report, lock=False)
    s = output.summary
    click.echo(
        f"{path}: {count(s['viewpoints_planned'], 'viewpoint')} on {count(len(s['towers']), 'tower')}, "
        f"{count(s['legs'], 'leg')} ({s['legs_planned']} planned), {s['total_length_m']:.0f} m, "
        f"~{s['estimated_flight_time_s'] / 60:.1f} min, min clearance "
        f"{s['min_clearance_m']} m{' to the ' + s['min_clearance_to'] if s.get('min_clearance_to') else ''}"
    )
    click.echo(f"terrain: {site.terrain.description()}")


def _plan_sorties(site, out_dir: str, autopilot: str, planner: str | None, seed: int | None,
                  no_progress: bool, no_report: bool, dji: str | None, max_items: int,
                  force: bool) -> None:
    """``plan --sorties``: battery-sized sorties, each a complete mission folder."""
    from gcs_planner.app.sortie_output import write_sorties
    from gcs_planner.app.sorties import plan_sorties, sortie_summary
    from gcs_planner.wording import towers_span

    echo = (lambda _m: None) if no_progress else (lambda m: click.echo(m, err=True))
    planned = plan_sorties(site, autopilot=autopilot, planner=planner, seed=seed,
                           max_items=max_items, echo=echo)
    for s in planned:
        warnings = list(s.output.warnings)
        if dji is not None:
            from gcs_planner.mission.wpml import unreachable_viewpoints

            skipped = unreachable_viewpoints(s.output.route, dji)
            if skipped:
                warnings.append(f"mission.kmz: {len(skipped)} viewpoint(s) flown without a photo,"
                                f" out of the gimbal's range: {skipped[0]}{' ...' if len(skipped) > 1 else ''}")
        for warning in warnings:
            click.echo(f"warning: sortie {s.index}: {warning}", err=True)
    path = write_sorties(planned, out_dir, dji_kmz=_dji_options(dji), report=not no_report,
                         force=force, lock=False)  # plan holds the folder's lock
    for s in planned:
        r = sortie_summary(s)
        click.echo(f"{path / r['folder']}: {towers_span(r['towers'][0], r['towers'][-1])}, "
                   f"{r['time_s'] / 60:.1f} min, {r['energy_wh']:.0f} of {r['usable_wh']:.0f} Wh "
                   f"(margin {100 * r['margin']:.0f} %), {r['items']} items, from {r['takeoff']['from']}")


def _dji_options(drone: str | None):
    """The WPML options for ``--dji DRONE`` (None: no KMZ)."""
    if drone is None:
        return None
    from gcs_planner.mission.wpml import WpmlOptions

    return WpmlOptions(drone=drone)

def _check_planner(name: str, params=None) -> None:  # noqa: ANN001 - PlannerParams
    """Unknown planner names, and a site's settings the named planner does not have, are
    a usage error (exit 2), listing the known names or the planner's settings."""
    from gcs_planner.config.planner_section import choose_planner
    from gcs_planner.config.schema import Where

    choose_planner(name, params, Where(None, "--planner"))  # no file: the command line
