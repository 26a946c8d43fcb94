"""Click options shared by the link commands (upload, download, clear, fly)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import click

from gcs_planner.autopilot import PLANNED_NAMES
from gcs_planner.cli.choices import Number

F = Callable[..., Any]


def link_options(connect_required: bool = True) -> Callable[[F], F]:
    """--connect, --backend, --signing-key, --autopilot, --timeout."""

    def decorate(fn: F) -> F:
        options = [
            click.option("--connect", "url", required=connect_required, metavar="URL",
                         help="pymavlink's meaning: udpin:HOST:PORT or udp:HOST:PORT (we listen; "
                              "the vehicle sends here), udpout:HOST:PORT (the vehicle listens; the "
                              "built-in sim), tcp:HOST:PORT (we connect), tcpin:HOST:PORT (we listen), "
                              "or a serial DEVICE[,BAUD] such as /dev/ttyACM0,57600."),
            click.option("--backend", type=click.Choice(["native", "mavsdk"]), default="native",
                         show_default=True, help="Mission transfer implementation."),
            click.option("--signing-key", type=click.Path(dir_okay=False, path_type=Path),
                         help="MAVLink 2 signing key file (32 raw bytes or 64 hex digits)."),
            click.option("--autopilot", type=click.Choice(PLANNED_NAMES), default=None,
                         help="Override the flavour detected from the HEARTBEAT."),
            click.option("--timeout", type=Number(0.0, 3600.0, min_open=True), default=15.0, show_default=True,
                         help="Seconds to wait for the vehicle's HEARTBEAT."),
        ]
        for option in reversed(options):
            fn = option(fn)
        return fn

    return decorate


def settings_from(url: str, backend: str, signing_key: Path | None, autopilot: str | None,
                  timeout: float):  # noqa: ANN201 - lazy import keeps --help fast
    from gcs_planner.autopilot import Autopilot
    from gcs_planner.link.transport import LinkSettings

    return LinkSettings(url=url, backend=backend, signing_key=signing_key,
                        autopilot=Autopilot(autopilot) if autopilot else None,
                        heartbeat_timeout=timeout)
