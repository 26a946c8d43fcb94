"""Viewpoints: standoff along view rays, camera angles, moving out of obstacles, dropping."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs_planner.config import InspectionParams
from gcs_planner.planning.boxworld import BoxWorld
from gcs_planner.routing.viewpoints import (
    PlacementRules,
    camera_angles,
    select_targets,
    standoff_for,
    tower_viewpoints,
)
from gcs_planner.towers.model import Target, TowerModel
from gcs_planner.types import FreeSpace


def _model() -> TowerModel:
    targets = (
        Target("whole", "whole", (0.0, 0.0, 20.0), ((0.0, 1.0, 0.0),), extent=40.0),
        Target("insulator_A_ahead", "insulator", (2.0, 6.0, 30.0), ((1.0, 0.0, 0.0),)),
        Target("insulator_A_back", "insulator", (-2.0, 6.0, 30.0), ((-1.0, 0.0, 0.0),)),
        Target("base", "base", (0.0, 0.0, 1.0), ((0.0, -0.6, 0.8),)),
    )
    return TowerModel("test", 40.0, (), (), targets)


def _placed(origin=(100.0, 50.0, 0.0), heading_deg=90.0):
    """to_world for a tower whose x axis points along ``heading_deg`` (cw from north)."""
    yaw = math.radians(90.0 - heading_deg)
    rot = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]])
    return lambda pts: np.asarray(pts, float) @ rot.T + np.asarray(origin, float)


def _rules(checker=None, clearance=2.0, pitch_range=(-90.0, 20.0)) -> PlacementRules:
    return PlacementRules(checker or FreeSpace(), 0.3, lambda x, y: 0.0, clearance, pitch_range)


def test_camera_at_standoff_along_the_rotated_view_ray():
    params = InspectionParams(standoff=5.0, targets=("insulator",))
    tv = tower_viewpoints("T1", _model(), _placed(), 90.0, params, _rules())
    by_name = {v.target: v for v in tv.viewpoints}
    assert set(by_name) == {"insulator_A_ahead", "insulator_A_back"}  # both sides of a tension tower
    ahead = by_name["insulator_A_ahead"]
    # heading 90 (east): tower x -> east, y (left) -> north
    np.testing.assert_allclose(ahead.target_point, (102.0, 56.0, 30.0), atol=1e-9)
    np.testing.assert_allclose(ahead.position, (107.0, 56.0, 30.0), atol=1e-9)
    assert ahead.heading_deg == pytest.approx(270.0)  # looks back west at the target
    assert ahead.gimbal_pitch_deg == pytest.approx(0.0)
    assert ahead.standoff == pytest.approx(5.0)
    assert by_name["insulator_A_back"].heading_deg == pytest.approx(90.0)


def test_whole_tower_standoff_fits_the_vertical_field_of_view():
    whole = _model().targets[0]
    d = standoff_for(whole, InspectionParams(standoff=5.0))
    # the tower (40 m) must fit 70 degrees: half-height / distance <= tan(35 deg)
    assert 20.0 / d <= math.tan(math.radians(35.0)) + 1e-12
    assert d > 5.0
    assert standoff_for(_model().targets[1], InspectionParams(standoff=7.0)) == 7.0


def test_kind_filter_and_empty_filter_means_all():
    m = _model()
    assert len(select_targets(m, ())) == 4
    assert [t.name for t in select_targets(m, ("base",))] == ["base"]


def test_pitch_negative_when_looking_down_and_vertical_view_keeps_tower_heading():
    heading, pitch = camera_angles(np.array([0.0, -4.0, 14.0]), np.array([0.0, 0.0, 10.0]), 33.0)
    assert heading == pytest.approx(0.0)
    assert pitch == pytest.approx(-45.0)
    heading, pitch = camera_angles(np.array([1.0, 1.0, 20.0]), np.array([1.0, 1.0, 10.0]), 33.0)
    assert (heading, pitch) == (pytest.approx(33.0), pytest.approx(-90.0))


def test_viewpoint_in_an_obstacle_moves_out_along_its_ray():
    # a box around the wanted camera point of insulator_A_ahead (east of the target)
    box = BoxWorld([(np.array([105.0, 54.0, 28.0]), np.array([108.0, 58.0, 32.0]))])
    params = InspectionParams(standoff=5.0, targets=("insulator",))
    tv = tower_viewpoints("T1", _model(), _placed(), 90.0, params, _rules(box))
    ahead = next(v for v in tv.viewpoints if v.target == "insulator_A_ahead")
    assert box.point_free(np.array(ahead.position), 0.3)
    assert ahead.position[0] > 108.3 - 1e-9 and ahead.position[0] <= 108.3 + 0.25
    assert ahead.position[1:] == (56.0, 30.0)
    assert any("insulator_A_ahead" in m for m in tv.moved)


def test_viewpoint_below_ground_clearance_is_moved_up_its_ray():
    params = InspectionParams(standoff=2.0, targets=("base",))
    tv = tower_viewpoints("T1", _model(), _placed(), 90.0, params, _rules(clearance=3.0))
    (vp,) = tv.viewpoints
    assert vp.position[2] >= 3.0 - 1e-9
    assert vp.standoff > 2.0


def test_unreachable_viewpoint_is_dropped_with_a_named_warning():
    wall = BoxWorld([(np.array([102.5, 40.0, 0.0]), np.array([130.0, 70.0, 60.0]))])
    params = InspectionParams(standoff=5.0, targets=("insulator",))
    tv = tower_viewpoints("T3", _model(), _placed(), 90.0, params, _rules(wall))
    assert [v.target for v in tv.viewpoints] == ["insulator_A_back"]
    assert tv.dropped == ("T3/insulator_A_ahead: no free point within 15 m with gimbal pitch "
                          "in -90..+20 deg, even looking down from up to 60 deg higher",)


def test_a_low_target_is_seen_from_a_raised_ray_when_level_is_too_low():
    from gcs_planner.routing.viewpoints import PlacementRules, place_camera
    from gcs_planner.types import FreeSpace

    rules = PlacementRules(FreeSpace(), 0.3, lambda x, y: 0.0, 4.0)  # 4 m above ground at least
    plate = np.array([0.0, 0.0, 2.5])
    cam, raised = place_camera(plate, np.array([1.0, 0.0, 0.0]), 5.0, rules)
    assert raised == 15.0 and cam[2] >= 4.0
    d = cam - plate
    assert np.degrees(np.arctan2(d[2], d[0])) == pytest.approx(15.0)  # on the raised ray
    high = PlacementRules(FreeSpace(), 0.3, lambda x, y: 0.0, 1.0)
    cam, raised = place_camera(plate, np.array([1.0, 0.0, 0.0]), 5.0, high)
    assert raised == 0.0 and np.allclose(cam, [5.0, 0.0, 2.5])  # level when level is allowed


def _looking_up_model() -> TowerModel:
    """A cross-arm underside seen from below: the view ray points 53 deg down from it."""
    down = (0.0, math.cos(math.radians(53.0)), -math.sin(math.radians(53.0)))
    return TowerModel("up", 40.0, (), (), (
        Target("arm_under", "crossarm", (0.0, 0.0, 30.0), (down,)),
        Target("straight_up", "crossarm", (0.0, 0.0, 30.0), ((0.0, 0.0, -1.0),)),))


@pytest.mark.parametrize("limit", [20.0, 30.0])
def test_viewpoints_respect_the_gimbal_look_up_limit_by_moving_not_clamping(limit):
    params = InspectionParams(standoff=5.0, targets=("crossarm",))
    tv = tower_viewpoints("T1", _looking_up_model(), _placed(), 90.0, params,
                          _rules(pitch_range=(-90.0, limit)))
    (vp,) = tv.viewpoints
    assert vp.target == "arm_under"
    # the stored pitch is the real geometry from the new position (no clamp) and in range
    heading, pitch = camera_angles(np.array(vp.position), np.array(vp.target_point), 90.0)
    assert pitch == pytest.approx(vp.gimbal_pitch_deg, abs=1e-4)  # position in micrometres
    assert limit - 0.01 <= vp.gimbal_pitch_deg <= limit
    assert vp.standoff == pytest.approx(5.0)
    assert vp.position[2] > 30.0 - 5.0 * math.sin(math.radians(53.0)) + 1.0  # raised
    assert any("arm_under" in m and "gimbal range" in m for m in tv.moved)
    # straight up cannot be turned into range: reported, with the range in the reason
    assert len(tv.dropped) == 1 and "T1/straight_up" in tv.dropped[0]
    assert f"-90..+{limit:g} deg" in tv.dropped[0]


def test_without_a_limit_the_look_up_viewpoint_stays_where_the_model_puts_it():
    params = InspectionParams(standoff=5.0, targets=("crossarm",))
    tv = tower_viewpoints("T1", _looking_up_model(), _placed(), 90.0, params,
                          _rules(pitch_range=(-90.0, 90.0)))
    by = {v.target: v for v in tv.viewpoints}
    assert by["arm_under"].gimbal_pitch_deg == pytest.approx(53.0)
    assert by["straight_up"].gimbal_pitch_deg == pytest.approx(90.0)


def test_a_gimbal_that_cannot_look_straight_down_lowers_the_ray():
    params = InspectionParams(standoff=5.0, targets=("base",))
    tv = tower_viewpoints("T1", _model(), _placed(), 90.0, params,
                          _rules(clearance=0.0, pitch_range=(-45.0, 20.0)))
    (vp,) = tv.viewpoints  # base: ray 53 deg up from the target (pitch -53)
    assert -45.0 <= vp.gimbal_pitch_deg <= -44.99
