"""The built-in vehicle's end-of-mission and photo messages, as the real firmware sends them.

Measured on ArduCopter V4.7 SITL (shared/sitl/README.md): MISSION_CURRENT carries
``total`` = items - 1 and ``mission_state`` NOT_STARTED (2) before the start, ACTIVE (3)
while flying and, after the last item, seq 0 with COMPLETE (5); MISSION_ITEM_REACHED comes
for NAV_WAYPOINT, RTL and the DO items except DO_DIGICAM_CONTROL, never for NAV_TAKEOFF;
photos are confirmed with CAMERA_FEEDBACK, not CAMERA_IMAGE_CAPTURED. The PX4 personality
keeps CAMERA_IMAGE_CAPTURED.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as C
from sim_helpers import DEFAULT_HOME, start_sim

from gcs_planner.link.connection import LinkOptions, connect
from gcs_planner.link.flight import FlightOptions, FlightOutcome, MissionFlight
from gcs_planner.link.params import ParamClient
from gcs_planner.link.transfer.client import MissionClient
from gcs_planner.link.transport import upload_mission
from gcs_planner.mission.samples import sample_mission
from gcs_planner.sim.autopilot import SimCopter, SimConfig


def _fly(tmp_path: Path, personality: str):  # noqa: ANN202
    mission = sample_mission(personality)
    tlog = tmp_path / "flight.tlog"
    with start_sim(personality, speedup=30) as sim, connect(sim.url, LinkOptions(tlog=tlog)) as link:
        # the closing RTL landed as a user would shorten it (no 5 s loiter over home, the
        # last 10 m at 1.5 m/s): 133 s of vehicle time -> 115; no message here depends on it
        for name, value in (("RTL_LOIT_TIME", 0), ("LAND_SPEED", 150)) if personality == "ardupilot" else ():
            ParamClient(link).set(name, value)
        upload_mission(MissionClient(link), mission, lambda _: None)
        result = MissionFlight(link, mission, FlightOptions(), lambda _: None).fly()
        # the vehicle goes on reporting after it disarmed: keep listening a little
        with link.subscribe(("MISSION_CURRENT",)) as sub:
            for _ in range(3):
                sub.get(2.0)
    assert result.outcome is FlightOutcome.COMPLETED
    log = mavutil.mavlink_connection(str(tlog), dialect="ardupilotmega")
    msgs = []
    while (m := log.recv_match(type=["MISSION_CURRENT", "MISSION_ITEM_REACHED", "CAMERA_FEEDBACK",
                                     "CAMERA_IMAGE_CAPTURED", "HEARTBEAT", "MISSION_ACK"])) is not None:
        if m.get_srcSystem() == 1:
            msgs.append(m)
    log.close()
    return mission, msgs


def test_ardupilot_personality_sends_what_arducopter_sends(tmp_path: Path) -> None:
    mission, msgs = _fly(tmp_path, "ardupilot")
    total = len(mission.items) - 1
    # The upload is not atomic (MISSION_COUNT truncates, items are stored as they come, as
    # ArduPilot's MissionItemProtocol does), so a MISSION_CURRENT sent during a slow upload
    # carries the items stored so far: never more than the mission, never going down. From
    # the vehicle's closing MISSION_ACK on, it carries the whole mission.
    acks = [i for i, m in enumerate(msgs) if m.get_type() == "MISSION_ACK"
            and m.type == C.MAV_MISSION_ACCEPTED and m.mission_type == C.MAV_MISSION_TYPE_MISSION]
    assert acks, "the vehicle never acknowledged the upload"
    during = [m.total for m in msgs[:acks[0]] if m.get_type() == "MISSION_CURRENT"
              and m.mission_state != C.MISSION_STATE_NO_MISSION]
    assert during == sorted(during) and all(t <= total for t in during)
    current = [m for m in msgs[acks[0]:] if m.get_type() == "MISSION_CURRENT"
               and m.mission_state != C.MISSION_STATE_NO_MISSION]
    assert current and all(m.total == total for m in current)  # before the upload: 0, NO_MISSION
    states = [m.mission_state for m in current]
    first_active = states.index(C.MISSION_STATE_ACTIVE)
    assert set(states[:first_active]) <= {C.MISSION_STATE_NOT_STARTED}
    assert C.MISSION_STATE_NOT_STARTED in states[:first_active]
    complete = [m for m in current if m.mission_state == C.MISSION_STATE_COMPLETE]
    assert complete and all(m.seq == 0 for m in complete)
    assert states[-1] == C.MISSION_STATE_COMPLETE  # and it stays so after the disarm
    # the last ACTIVE report comes before the first COMPLETE one, never after
    assert max(i for i, s in enumerate(states) if s == C.MISSION_STATE_ACTIVE) < states.index(5)

    reached = {m.seq for m in msgs if m.get_type() == "MISSION_ITEM_REACHED"}
    commands = {seq: it.command for seq, it in enumerate(mission.items)}
    silent = {s for s, c in commands.items() if c in (C.MAV_CMD_NAV_TAKEOFF, C.MAV_CMD_DO_DIGICAM_CONTROL)}
    assert silent and not reached & silent
    # one MISSION_ITEM_REACHED slot per tick: a transit waypoint whose next DO item is done
    # in the same tick is not reported; the viewpoints (held) always are
    viewpoints = {p.nav_seq for p in mission.photo_points}
    assert len(viewpoints) == 4 and viewpoints <= reached
    rtl = max(commands)
    assert commands[rtl] == C.MAV_CMD_NAV_RETURN_TO_LAUNCH and rtl in reached

    kinds = [m.get_type() for m in msgs]
    assert "CAMERA_IMAGE_CAPTURED" not in kinds
    feedback = [m for m in msgs if m.get_type() == "CAMERA_FEEDBACK"]
    assert [m.img_idx for m in feedback] == [1, 2, 3, 4]  # as ArduCopter 4.7: from 1
    assert all(m.completed_captures == 0 for m in feedback)  # no feedback pin
    assert all(m.flags == C.CAMERA_FEEDBACK_PHOTO and abs(m.alt_msl - m.alt_rel - DEFAULT_HOME.alt) < 0.5
               for m in feedback)


# The PX4 personality's photo messages (CAMERA_IMAGE_CAPTURED, no CAMERA_FEEDBACK) are
# checked on the tlog of test_link_flight.py::test_cli_fly_sim_px4_writes_logs_and_track,
# the same sample mission flown on it: one flight fewer.


@pytest.mark.parametrize("cam_type, photos", [(1.0, 1), (0.0, 0)])
def test_no_photo_without_a_camera_configured(cam_type: float, photos: int) -> None:
    ap = SimCopter(DEFAULT_HOME, SimConfig(), seed=0)
    assert ap.get_param("CAM1_TYPE") == 1.0  # the built-in vehicle has a camera by default
    assert ap.set_param("CAM1_TYPE", cam_type)
    ap.payload.take_photo()
    assert len(ap.photos) == photos


def test_roi_keeps_the_mount_pointed_until_new_angles() -> None:
    """The mount tracks an ROI as the vehicle moves (ArduPilot's GPS point mode), so an ROI
    set after DO_MOUNT_CONTROL (the mission order) aims the camera; new angles end it."""
    import math

    from gcs_planner.geo import LocalFrame
    from gcs_planner.mission import builders as b

    ap = SimCopter(DEFAULT_HOME, SimConfig(), seed=0)
    target = LocalFrame(DEFAULT_HOME).to_geodetic((0.0, 40.0, 0.0))
    lat, lon = target.lat, target.lon
    assert ap.do_command(b.do_mount_control(-10.0))
    assert ap.do_command(b.do_set_roi_location(lat, lon, 0.0))
    here = ap.body.position
    want = math.degrees(math.atan2(-here[2], 40.0 - here[1]))
    assert ap.gimbal.pitch_target == pytest.approx(want, abs=0.5)
    ap.gimbal.follow((0.0, 30.0, 10.0))  # closer and higher: the mount pitches further down
    assert ap.gimbal.pitch_target == pytest.approx(-45.0, abs=0.5)
    assert ap.do_command(b.do_mount_control(-10.0))
    ap.gimbal.follow((0.0, 0.0, 10.0))
    assert ap.gimbal.pitch_target == -10.0 and ap.gimbal.roi is None


def test_attitude_is_in_mavlinks_frd_convention() -> None:
    """ATTITUDE as ArduCopter sends it: yawspeed positive clockwise seen from above (the
    sign of the yaw's change), pitch positive nose up (a quad pitches nose down to speed
    up forwards). The flown photo judgement reads yawspeed: with the FLU rate sent as it
    was, a vehicle turning with its target was judged to smear twice as much."""
    import math

    from pymavlink.dialects.v20 import ardupilotmega as mav

    from gcs_planner.geo import LocalFrame
    from gcs_planner.mission import builders as b
    from gcs_planner.sim.autopilot import FlightMode
    from gcs_planner.sim.personality import get_personality
    from gcs_planner.sim.telemetry import ENCODERS, TelemetryContext

    ctx = TelemetryContext(mav.MAVLink(None), get_personality("ardupilot"), 0.0)
    ap = SimCopter(DEFAULT_HOME, SimConfig(), seed=0)
    ap.advance(SimConfig().ekf_ready_after_s + 0.5)
    ap.set_mode(FlightMode.GUIDED)
    assert ap.arm() == (True, "")
    ap.takeoff(5.0)
    ap.advance(6.0)
    assert ap.do_command(b.condition_yaw(90.0, 30.0, 1, True))  # 90 deg clockwise
    turning = []
    for _ in range(20):
        before = ap.state.heading_deg
        ap.advance(0.1)
        msg = ENCODERS["ATTITUDE"](ctx, ap.state)
        turning.append(((ap.state.heading_deg - before + 180.0) % 360.0 - 180.0, msg.yawspeed))
    assert all(dh * rate > 0.0 for dh, rate in turning if abs(dh) > 0.1)
    assert sum(abs(dh) > 0.1 for dh, _ in turning) >= 10
    north = LocalFrame(DEFAULT_HOME).to_geodetic((0.0, 60.0, 5.0))
    assert ap.guided_goto(north.lat, north.lon, 5.0)[0]
    pitches = []
    for _ in range(10):
        ap.advance(0.1)
        pitches.append(ENCODERS["ATTITUDE"](ctx, ap.state).pitch)
    assert min(pitches) < -math.radians(2.0)  # nose down while it speeds up
