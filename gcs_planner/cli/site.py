"""``gcs-planner validate``: check a site or scenario file and summarise it."""

from __future__ import annotations

import click

from gcs_planner.config import Site, load_config
from gcs_planner.config.summary import (
    format_scenario_summary,
    format_site_summary,
    summarize_site,
)


@click.command()
@click.argument("path", metavar="SITE")
@click.option("--no-scene", is_flag=True, help="Check the file only; do not build the 3-D scene.")
def validate(path: str, no_scene: bool) -> None:
    """Check a site (or local scenario) YAML file and print a one-screen summary.

    A file with a top-level `scenario:` or `bounds:` key is a local ENU scenario;
    anything else is a site. Exit code 0 if valid, 2 on any error in the file.
    """
    from gcs_planner.scene.build import (  # fcl: import on use
        build_scene,
        scene_from_scenario,
    )

    config = load_config(path)
    if isinstance(config, Site):
        scene = None if no_scene else build_scene(config)
        click.echo(format_site_summary(summarize_site(config, scene)))
    else:
        scene = None if no_scene else scene_from_scenario(config)
        click.echo(format_scenario_summary(config, scene))
    click.echo("valid")
