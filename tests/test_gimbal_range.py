"""The single tower's viewpoints within the gimbal range of ``uav`` (issue 15 item 4).

Before: 24 of its 48 photo points asked for pitch above +20 deg (up to +53 deg), which
ArduPilot's default MNT1_PITCH_MAX (20) cannot reach.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from gcs_planner.app import plan as pipeline
from gcs_planner.config import load_site
from gcs_planner.errors import ConfigError
from gcs_planner.routing.site_scene import site_view
from gcs_planner.routing.viewpoints import camera_angles

SITE = Path(__file__).resolve().parents[1] / "configs" / "sites" / "single-tower.yaml"


def _viewpoints(site):
    per = pipeline.all_viewpoints(site, site_view(site), False)
    return [v for t in per for v in t.viewpoints], per


def test_default_range_moves_the_look_up_viewpoints_and_keeps_every_target():
    site = load_site(SITE)
    assert (site.uav.gimbal_pitch_min, site.uav.gimbal_pitch_max) == (-90.0, 20.0)
    vps, per = _viewpoints(site)
    unlimited, _ = _viewpoints(replace(site, uav=replace(site.uav, gimbal_pitch_max=90.0)))
    assert sum(v.gimbal_pitch_deg > 20.0 for v in unlimited) == 24  # what the issue saw
    assert len(vps) == len(unlimited) == 48 and not any(t.dropped for t in per)
    for v in vps:
        _, pitch = camera_angles(np.array(v.position), np.array(v.target_point), 0.0)
        assert -90.0 <= v.gimbal_pitch_deg <= 20.0, v.label
        assert pitch == pytest.approx(v.gimbal_pitch_deg, abs=1e-4), v.label  # not clamped
    assert sum("gimbal range" in m for t in per for m in t.moved) == 24


def test_gimbal_range_in_yaml_is_validated(tmp_path):
    text = SITE.read_text() + "uav:\n  gimbal_pitch_min: 10\n  gimbal_pitch_max: 5\n"
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_site(bad)
    assert (info.value.file, info.value.key) == (str(bad), "uav.gimbal_pitch_max") and "min < max" in info.value.detail
    bad.write_text(SITE.read_text() + "uav:\n  gimbal_pitch_max: 120\n")
    with pytest.raises(ConfigError) as info:
        load_site(bad)
    assert info.value.key == "uav.gimbal_pitch_max"
