"""The route as a DJI WPML wayline file (KMZ) for DJI Pilot 2 (M300/M350 RTK, M30/M30T).

A WPML KMZ is a zip with ``wpmz/template.kml`` (the editable template) and
``wpmz/waylines.wpml`` (what the aircraft executes). Element names and values follow
DJI's public WPML reference (Cloud API docs, "DJI WPML": Overview, Common Elements,
template.kml, waylines.wpml; namespace ``http://www.dji.com/wpmz/1.0.2``):

- ``wpml:missionConfig``: ``flyToWaylineMode`` (``safely``: climb to the first
  waypoint's height, then fly level), ``finishAction`` (``goHome`` / ``autoLand`` /
  ``noAction`` / ``gotoFirstWaypoint``), ``exitOnRCLost`` + ``executeRCLostAction``,
  ``takeOffSecurityHeight`` (m), ``globalTransitionalSpeed`` (m/s), ``droneInfo``
  (``droneEnumValue`` / ``droneSubEnumValue``), ``payloadInfo``.
- ``Folder``: ``templateId``, ``waylineId``, ``executeHeightMode`` (waylines:
  ``relativeToStartPoint`` or ``WGS84`` ellipsoid heights), ``autoFlightSpeed``,
  ``distance`` (m), ``duration`` (s); template: ``waylineCoordinateSysParam``
  (``coordinateMode`` WGS84, ``heightMode`` ``EGM96`` / ``relativeToStartPoint``).
- ``Placemark``: ``Point/coordinates`` (lon,lat), ``index``, ``executeHeight``
  (waylines) or ``height``/``ellipsoidHeight`` (template), ``waypointSpeed``,
  ``waypointHeadingParam`` (``waypointHeadingMode`` ``followWayline`` /
  ``smoothTransition``, ``waypointHeadingAngle`` in [-180, 180] deg,
  ``waypointHeadingPathMode``), ``waypointTurnParam`` (``waypointTurnMode``,
  ``waypointTurnDampingDist``), ``useStraightLine``, ``actionGroup`` (``actionGroupId``,
  ``actionGroupStartIndex``/``EndIndex``, ``actionGroupMode`` ``sequence``,
  ``actionTrigger/actionTriggerType`` ``reachPoint``, ``action`` with ``actionId``,
  ``actionActuatorFunc`` ``gimbalRotate`` / ``hover`` / ``takePhoto`` and its
  ``actionActuatorFuncParam``).

A viewpoint whose gimbal pitch the drone's camera cannot reach (:data:`GIMBAL_PITCH`)
is flown without its gimbal and photo actions, and listed by
:func:`unreachable_viewpoints` (``plan --dji`` prints them as warnings).

Every waypoint stops on its point along a straight line (``useStraightLine`` 1,
``toPointAndStopWithDiscontinuityCurvature``): the legs were checked for collisions as
straight segments, and a curved turn would cut their corners. Heights: waylines use
``relativeToStartPoint`` (m above the take-off point, which must be the planned home);
the template states the same heights, or with ``height_mode="egm96"`` the AMSL heights
(the site's altitudes are AMSL) under ``heightMode`` EGM96, and every template point's
``ellipsoidHeight`` is its WGS 84 ellipsoid height (AMSL + the EGM96 geoid height from
:mod:`gcs_planner.geoid`; no grid: a MissionError saying how to get it).

File-level validity (what DJI's importers and the WPML reference require, kept in the
functions below the capture plan: :func:`_xml`, :func:`_mission_config`,
:func:`_template_globals`): the XML declaration says ``encoding="UTF-8"`` (DJI-Cloud-API-Demo's
``WaylineFileServiceImpl.validKmzFile`` compares ``document.getXMLEncoding()`` with
"UTF-8"), ``payloadInfo`` has ``payloadSubEnumValue`` (the importer reads it),
waylines' ``missionConfig`` has ``globalRTHHeight``, the template's Folder has
``payloadParam`` (mount position, ``imageFormat``), ``globalWaypointTurnMode``,
``globalUseStraightLine``, ``globalHeight`` and ``globalWaypointHeadingParam``, every
template point its ``gimbalPitchAngle`` (``gimbalPitchMode`` is ``usePointSetting``), and
``takePhoto`` names its lenses (``payloadLensIndex``, required on M30/M30T) rather than a
global setting. ``waypointHeadingAngle`` is an integer, as the reference types it.
tests/test_wpml_import.py ports the importer's checks and the reference's required-element
tables and runs them on every example.
"""

from __future__ import annotations

import math
import re
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np

from gcs_planner.errors import MissionError
from gcs_planner.fileio import write_atomic
from gcs_planner.geo import wrap_deg
from gcs_planner.geoid import ellipsoid_heights
from gcs_planner.routing.route import Route

KML_NS = "http://www.opengis.net/kml/2.2"
WPML_NS = "http://www.dji.com/wpmz/1.0.2"
TEMPLATE = "wpmz/template.kml"
WAYLINES = "wpmz/waylines.wpml"

#: drone name -> (droneEnumValue, droneSubEnumValue, payloadEnumValue of its usual camera),
#: from DJI's enumeration tables (Product Support page): M300 RTK 60, M350 RTK 89 with a
#: Zenmuse H20 (42); M30 67/0 and M30T 67/1 with their own cameras (52, 53).
DRONES: dict[str, tuple[int, int, int]] = {
    "m300": (60, 0, 42), "m350": (89, 0, 42), "m30": (67, 0, 52), "m30t": (67, 1, 53),
}
#: drone name -> gimbal pitch range (deg) of its usual camera, from DJI's spec sheets:
#: Zenmuse H20/H20T tilt -120 to +30 deg; M30/M30T tilt -120 to +45 deg.
GIMBAL_PITCH: dict[str, tuple[float, float]] = {
    "m300": (-120.0, 30.0), "m350": (-120.0, 30.0), "m30": (-120.0, 45.0), "m30t": (-120.0, 45.0),
}
#: drone name -> the lenses each photo stores (``payloadLensIndex`` / ``imageFormat``):
#: the H20's zoom and wide cameras, the M30's, the M30T's plus its infrared one
LENSES: dict[str, str] = {"m300": "zoom,wide", "m350": "zoom,wide", "m30": "zoom,wide",
                          "m30t": "zoom,wide,ir"}
#: ``wpml:takeOffSecurityHeight`` range (m), DJI WPML reference (template.kml, waylines.wpml)
TAKEOFF_SECURITY_HEIGHT = (2.0, 1500.0)
FINISH_ACTIONS = ("goHome", "autoLand", "noAction", "gotoFirstWaypoint")
HEIGHT_MODES = ("relative", "egm96")
#: the turn mode that flies to the point on a straight line and stops there
STOP_TURN = "toPointAndStopWithDiscontinuityCurvature"
#: a viewpoint photographed on the move: pass the point on the straight leg (useStraightLine 1)
PASS_TURN = "toPointAndPassWithContinuityCurvature"


@dataclass(frozen=True)
class WpmlOptions:
    """How the KMZ is written."""

    drone: str = "m350"  #: a key of :data:`DRONES`
    finish_action: str = "goHome"  #: our ArduPilot/PX4 missions end with RTL too
    height_mode: str = "relative"  #: template heights: "relative" or "egm96" (AMSL)
    created_ms: int | None = None  #: wpml:createTime; None: now (fixed values give stable files)
    #: (label, m/s) of the viewpoints the capture plan passes through (mission.capture): flown
    #: toPointAndPassWithContinuityCurvature at that speed, photo at the point, no hover
    passes: tuple[tuple[str, float], ...] = ()


def route_wpml_kmz(route: Route, options: WpmlOptions = WpmlOptions()) -> bytes:
    """The route as a WPML KMZ (zip bytes), see the module docstring for the fields."""
    if options.drone not in DRONES:
        raise MissionError(f"unknown DJI drone {options.drone!r}, expected one of {', '.join(DRONES)}")
    if options.finish_action not in FINISH_ACTIONS:
        raise MissionError(f"finish action {options.finish_action!r}, expected one of {FINISH_ACTIONS}")
    if options.height_mode not in HEIGHT_MODES:
        raise MissionError(f"height mode {options.height_mode!r}, expected one of {HEIGHT_MODES}")
    if not route.waypoints:
        raise MissionError("the route has no waypoints, expected at least one for a DJI wayline")
    lo, hi = TAKEOFF_SECURITY_HEIGHT
    if not lo <= route.takeoff_alt <= hi:
        raise MissionError(f"take-off height {route.takeoff_alt:g} m, expected {lo:g}-{hi:g} m"
                           " (wpml:takeOffSecurityHeight)")
    points = _points(route)
    created = int(time.time() * 1000) if options.created_ms is None else int(options.created_ms)
    docs = {TEMPLATE: _document(route, points, options, created, template=True),
            WAYLINES: _document(route, points, options, created, template=False)}
    return _zip(docs, created)


def unreachable_viewpoints(route: Route, drone: str) -> tuple[str, ...]:
    """Labels of viewpoints whose gimbal pitch the drone's camera cannot reach.

    The KMZ flies them (the waypoint stays on the checked path) but takes no photo there
    and sets no gimbal angle: a clamped angle would photograph the wrong thing.
    """
    lo, hi = GIMBAL_PITCH[drone]
    return tuple(f"{v.label} (gimbal pitch {v.gimbal_pitch_deg:+.1f} deg, {drone} camera:"
                 f" {lo:+g} to {hi:+g})"
                 for v in route.viewpoints if not lo <= v.gimbal_pitch_deg <= hi)


def write_wpml_kmz(route: Route, path: str | Path, options: WpmlOptions = WpmlOptions()) -> Path:
    """Write :func:`route_wpml_kmz` to ``path`` atomically."""
    return write_atomic(path, route_wpml_kmz(route, options))


@dataclass(frozen=True)
class _Point:
    lat: float
    lon: float
    rel: float  #: m above home
    amsl: float
    ellipsoid: float  #: m above the WGS 84 ellipsoid (AMSL + EGM96 geoid height)
    viewpoint: object | None


def _points(route: Route) -> list[_Point]:
    enu = np.array([w.position for w in route.waypoints], float)
    geo = route.frame.points_to_geodetic(enu)
    home_alt = route.frame.origin.alt
    amsl = home_alt + enu[:, 2]
    ellipsoid = ellipsoid_heights(geo[:, 0], geo[:, 1], amsl)
    return [_Point(float(g[0]), float(g[1]), float(p[2]), float(a), float(e), w.viewpoint)
            for g, p, a, e, w in zip(geo, enu, amsl, ellipsoid, route.waypoints)]


def _sub(parent: ET.Element, tag: str, text: object | None = None) -> ET.Element:
    ns, _, name = tag.partition(":")
    el = ET.SubElement(parent, f"{{{WPML_NS}}}{name}" if name else f"{{{KML_NS}}}{tag}")
    if text is not None:
        el.text = _fmt(text)
    return el


def _fmt(value: object) -> str:
    if isinstance(value, float):
        return f"{value:.10g}" if math.isfinite(value) else "0"
    return str(value)


def _document(route: Route, points: list[_Point], opt: WpmlOptions, created: int,
              template: bool) -> bytes:
    ET.register_namespace("", KML_NS)
    ET.register_namespace("wpml", WPML_NS)
    kml = ET.Element(f"{{{KML_NS}}}kml")
    doc = _sub(kml, "Document")
    if template:
        _sub(doc, "wpml:author", "gcs-planner")
        _sub(doc, "wpml:createTime", created)
        _sub(doc, "wpml:updateTime", created)
    _mission_config(doc, route, opt, template)
    folder = _sub(doc, "Folder")
    _sub(folder, "wpml:templateId", 0)
    if template:
        _template_globals(folder, route, opt)
    else:
        _sub(folder, "wpml:executeHeightMode", "relativeToStartPoint")
        _sub(folder, "wpml:waylineId", 0)
        _sub(folder, "wpml:distance", round(_length(route), 2))
        _sub(folder, "wpml:duration", round(_duration(route), 1))
        _sub(folder, "wpml:autoFlightSpeed", float(route.cruise_speed))
    group = 0
    pitches = _point_gimbal_pitches(points, opt.drone)
    dampings = _turn_dampings(route, {label for label, _ in opt.passes})
    for index, p in enumerate(points):
        group = _placemark(folder, index, p, route, opt, template, group, pitches[index],
                           dampings[index])
    return _xml(kml)


def _xml(kml: ET.Element) -> bytes:
    """The document with the declaration DJI's importer compares: ``encoding="UTF-8"``."""
    body = ET.tostring(kml, encoding="unicode")
    return ('<?xml version="1.0" encoding="UTF-8"?>\n' + body + "\n").encode("utf-8")


def _template_globals(folder: ET.Element, route: Route, opt: WpmlOptions) -> None:
    """The template Folder's settings before its points (waypoint template, DJI WPML).

    The reference requires them even where every point sets its own (``useGlobal*`` 0):
    the payload (mount position 0, the lenses stored), the global turn mode and straight
    line (our stop-at-point legs), height (the take-off height) and heading mode.
    """
    _sub(folder, "wpml:templateType", "waypoint")
    sys_param = _sub(folder, "wpml:waylineCoordinateSysParam")
    _sub(sys_param, "wpml:coordinateMode", "WGS84")
    _sub(sys_param, "wpml:heightMode", "EGM96" if opt.height_mode == "egm96" else "relativeToStartPoint")
    payload = _sub(folder, "wpml:payloadParam")
    _sub(payload, "wpml:payloadPositionIndex", 0)
    _sub(payload, "wpml:imageFormat", LENSES[opt.drone])
    _sub(folder, "wpml:autoFlightSpeed", float(route.cruise_speed))
    _sub(folder, "wpml:globalWaypointTurnMode", STOP_TURN)
    _sub(folder, "wpml:globalUseStraightLine", 1)
    _sub(folder, "wpml:gimbalPitchMode", "usePointSetting")
    _sub(folder, "wpml:globalHeight", float(route.takeoff_alt))
    heading = _sub(folder, "wpml:globalWaypointHeadingParam")
    _sub(heading, "wpml:waypointHeadingMode", "followWayline")
    _sub(heading, "wpml:waypointHeadingPathMode", "followBadArc")


def _point_gimbal_pitches(points: list[_Point], drone: str) -> list[float]:
    """Each point's ``gimbalPitchAngle`` (``usePointSetting``): a viewpoint's own pitch, and
    on the way to a viewpoint the next one's, so the gimbal tilts toward it during the leg.

    Pitches the camera cannot reach are skipped (their viewpoint takes no photo); after the
    last reachable viewpoint the points keep its pitch.
    """
    lo, hi = GIMBAL_PITCH[drone]
    own = [p.viewpoint.gimbal_pitch_deg if p.viewpoint is not None
           and lo <= p.viewpoint.gimbal_pitch_deg <= hi else None for p in points]
    out: list[float] = []
    upcoming: float | None = None
    for pitch in reversed(own):
        upcoming = pitch if pitch is not None else upcoming
        out.append(upcoming)
    out.reverse()
    last = next((x for x in reversed(own) if x is not None), 0.0)
    return [round(float(last if x is None else x), 3) for x in out]


#: m, how far before a passed point the turn starts (``waypointTurnDampingDist``): small,
#: so the curve keeps to the collision-checked straight legs
PASS_DAMPING_M = 0.2


def _turn_dampings(route: Route, passed: set[str]) -> list[float]:
    """Each point's ``waypointTurnDampingDist``: 0 where the aircraft stops on the point
    (not required there); for a passed viewpoint (toPointAndPassWithContinuityCurvature
    with useStraightLine 1, where the reference requires it in (0, segment length] and
    the two turns of a segment within its length) :data:`PASS_DAMPING_M`, at most 0.45 of
    the shorter adjacent segment."""
    pos = np.array([w.position for w in route.waypoints], float).reshape(-1, 3)
    seg = np.linalg.norm(np.diff(pos, axis=0), axis=1)
    out = []
    for i, w in enumerate(route.waypoints):
        if w.viewpoint is None or w.viewpoint.label not in passed:
            out.append(0.0)
            continue
        near = [seg[j] for j in (i - 1, i) if 0 <= j < len(seg) and seg[j] > 0]
        out.append(round(max(min([PASS_DAMPING_M] + [0.45 * d for d in near]), 0.01), 3))
    return out


def _rth_height(route: Route) -> float:
    """``wpml:globalRTHHeight``: the route's highest point (m above the take-off point),
    rounded up: the aircraft climbs there before flying home, above what the route clears."""
    heights = [w.position[2] for w in route.waypoints] + [route.takeoff_alt]
    return float(math.ceil(max(heights)))


def _mission_config(doc: ET.Element, route: Route, opt: WpmlOptions, template: bool) -> None:
    drone, sub, payload = DRONES[opt.drone]
    cfg = _sub(doc, "wpml:missionConfig")
    _sub(cfg, "wpml:flyToWaylineMode", "safely")
    _sub(cfg, "wpml:finishAction", opt.finish_action)
    _sub(cfg, "wpml:exitOnRCLost", "executeLostAction")
    _sub(cfg, "wpml:executeRCLostAction", "goBack")
    _sub(cfg, "wpml:takeOffSecurityHeight", float(route.takeoff_alt))
    _sub(cfg, "wpml:globalTransitionalSpeed", float(route.cruise_speed))
    if not template:  # required in waylines.wpml only
        _sub(cfg, "wpml:globalRTHHeight", _rth_height(route))
    info = _sub(cfg, "wpml:droneInfo")
    _sub(info, "wpml:droneEnumValue", drone)
    _sub(info, "wpml:droneSubEnumValue", sub)
    pay = _sub(cfg, "wpml:payloadInfo")
    _sub(pay, "wpml:payloadEnumValue", payload)
    _sub(pay, "wpml:payloadSubEnumValue", 0)  # the camera's sub-type; DJI's importer reads it
    _sub(pay, "wpml:payloadPositionIndex", 0)


def _placemark(folder: ET.Element, index: int, p: _Point, route: Route, opt: WpmlOptions,
               template: bool, group: int, gimbal_pitch: float, damping: float = 0.0) -> int:
    mark = _sub(folder, "Placemark")
    point = _sub(mark, "Point")
    _sub(point, "coordinates", f"{p.lon:.9f},{p.lat:.9f}")
    _sub(mark, "wpml:index", index)
    if template:
        height = p.amsl if opt.height_mode == "egm96" else p.rel
        _sub(mark, "wpml:ellipsoidHeight", round(p.ellipsoid, 3))
        _sub(mark, "wpml:height", round(height, 3))
        _sub(mark, "wpml:useGlobalHeight", 0)
        _sub(mark, "wpml:useGlobalSpeed", 0)
        _sub(mark, "wpml:useGlobalHeadingParam", 0)
        _sub(mark, "wpml:useGlobalTurnParam", 0)
        _sub(mark, "wpml:gimbalPitchAngle", gimbal_pitch)
    else:
        _sub(mark, "wpml:executeHeight", round(p.rel, 3))
    vp = p.viewpoint
    passing = dict(opt.passes).get(vp.label) if vp is not None else None
    _sub(mark, "wpml:waypointSpeed", float(passing if passing is not None else route.cruise_speed))
    heading = _sub(mark, "wpml:waypointHeadingParam")
    if vp is not None:  # a viewpoint: face its target (also when its photo is skipped)
        _sub(heading, "wpml:waypointHeadingMode", "smoothTransition")
        _sub(heading, "wpml:waypointHeadingAngle", _heading_angle(vp.heading_deg))
    else:
        _sub(heading, "wpml:waypointHeadingMode", "followWayline")
    _sub(heading, "wpml:waypointHeadingPathMode", "followBadArc")  # the shorter way round
    turn = _sub(mark, "wpml:waypointTurnParam")
    _sub(turn, "wpml:waypointTurnMode", STOP_TURN if passing is None else PASS_TURN)
    _sub(turn, "wpml:waypointTurnDampingDist", damping if passing is not None else 0)
    _sub(mark, "wpml:useStraightLine", 1)
    lo, hi = GIMBAL_PITCH[opt.drone]
    if vp is not None and lo <= vp.gimbal_pitch_deg <= hi:
        _actions(mark, index, vp, group, opt.drone, hover=passing is None)
        group += 1
    return group


def _actions(mark: ET.Element, index: int, vp, group: int, drone: str, hover: bool = True) -> None:
    ag = _sub(mark, "wpml:actionGroup")
    _sub(ag, "wpml:actionGroupId", group)
    _sub(ag, "wpml:actionGroupStartIndex", index)
    _sub(ag, "wpml:actionGroupEndIndex", index)
    _sub(ag, "wpml:actionGroupMode", "sequence")
    trigger = _sub(ag, "wpml:actionTrigger")
    _sub(trigger, "wpml:actionTriggerType", "reachPoint")
    action_id = 0

    def action(func: str) -> ET.Element:
        nonlocal action_id
        a = _sub(ag, "wpml:action")
        _sub(a, "wpml:actionId", action_id)
        _sub(a, "wpml:actionActuatorFunc", func)
        action_id += 1
        return _sub(a, "wpml:actionActuatorFuncParam")

    g = action("gimbalRotate")
    for key, value in (("gimbalHeadingYawBase", "north"), ("gimbalRotateMode", "absoluteAngle"),
                       ("gimbalPitchRotateEnable", 1),
                       ("gimbalPitchRotateAngle", round(float(vp.gimbal_pitch_deg), 3)),
                       ("gimbalRollRotateEnable", 0), ("gimbalRollRotateAngle", 0),
                       ("gimbalYawRotateEnable", 0), ("gimbalYawRotateAngle", 0),
                       ("gimbalRotateTimeEnable", 0), ("gimbalRotateTime", 0),
                       ("payloadPositionIndex", 0)):
        _sub(g, f"wpml:{key}", value)
    if vp.hold_s > 0 and hover:
        _sub(action("hover"), "wpml:hoverTime", round(float(vp.hold_s), 3))
    if vp.photo:
        t = action("takePhoto")
        _sub(t, "wpml:payloadPositionIndex", 0)
        _sub(t, "wpml:fileSuffix", _suffix(vp.label))
        _photo_lenses(t, drone)


def _photo_lenses(param: ET.Element, drone: str) -> None:
    """Which lenses a photo stores, named on the action itself (required on M30/M30T; the
    waylines file has no global setting to point at)."""
    _sub(param, "wpml:payloadLensIndex", LENSES[drone])
    _sub(param, "wpml:useGlobalPayloadLensIndex", 0)


def _suffix(label: str) -> str:
    """A viewpoint label as a photo file suffix (letters, digits, ``_`` and ``-`` only)."""
    return re.sub(r"[^A-Za-z0-9_-]+", "_", label).strip("_")


def _heading_angle(heading: float) -> int:
    """``wpml:waypointHeadingAngle``: an integer in [-180, 180] (the reference's type)."""
    return int(round(_signed(heading)))


def _signed(heading: float) -> float:
    """Heading in [0, 360) -> WPML's [-180, 180] (0 = north, clockwise positive)."""
    h = wrap_deg(heading)
    return 180.0 if h == -180.0 else h


def _length(route: Route) -> float:
    p = np.array([w.position for w in route.waypoints], float)
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) if len(p) > 1 else 0.0


def _duration(route: Route) -> float:
    holds = sum(v.hold_s for v in route.viewpoints)
    return _length(route) / max(route.cruise_speed, 1e-6) + holds


def _zip(docs: dict[str, bytes], created_ms: int) -> bytes:
    import io

    stamp = time.gmtime(max(created_ms / 1000.0, 315532800.0))[:6]  # zip dates start in 1980
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, data in docs.items():
            zf.writestr(zipfile.ZipInfo(name, date_time=stamp), data, zipfile.ZIP_DEFLATED)
    return buf.getvalue()


__all__ = ["DRONES", "FINISH_ACTIONS", "GIMBAL_PITCH", "HEIGHT_MODES", "LENSES",
           "TAKEOFF_SECURITY_HEIGHT", "WpmlOptions",
           "route_wpml_kmz", "unreachable_viewpoints", "write_wpml_kmz"]
