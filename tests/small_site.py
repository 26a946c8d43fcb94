"""A single-tower site that plans in about a second, for tests that need a real plan
folder (or a plan running) but are not about the mission in it: output folders, locks,
signals, staging.

It is ``configs/sites/single-tower.yaml`` inspected for one target kind
(``hanger_tower``: 12 viewpoints, 14 legs of which 8 go through the layered RRT, so the
seeded planner still runs) instead of every kind (48 viewpoints, 50 legs, about 6 s of
CPU per plan, mostly the capture order; this one about 1.5 s, the report 2 s more),
taking off where that site's default home puts the vehicle (10 m from T1), so the plan
prints no home warning.
"""

from __future__ import annotations

from pathlib import Path

SMALL_SITE = """\
# configs/sites/single-tower.yaml, one target kind (tests/small_site.py)
name: single-jg3-small
home: {lat: 28.2011362, lon: 112.9385280, alt: 86.0}
towers:
  - {id: T1, type: JG3, height: 36.0, lat: 28.2012000, lon: 112.9386000, ground_alt: 86.0, heading: 60.0}
inspection:
  targets: [hanger_tower]
"""


def small_site(folder: Path, name: str = "small-site.yaml") -> Path:
    """Write the small site into ``folder`` (made if missing) and return its path."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(SMALL_SITE)
    return path
