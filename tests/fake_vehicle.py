"""A scripted mission-protocol vehicle for fault-injection tests (QGC MockLink style).

Only the vehicle side of the mission protocol (plus a heartbeat and MISSION_CURRENT):
it stores lists, answers downloads and clears, and misbehaves on purpose as told by a
:class:`Fault`. It is not a simulator; the built-in sim (gcs_planner/sim) is that.
Binds 127.0.0.1 on a free UDP port; use :func:`fake_vehicle` as a context manager.
"""

from __future__ import annotations

import contextlib
import enum
import os
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

if mavutil.mavlink.WIRE_PROTOCOL_VERSION != "2.0":  # imported earlier without MAVLINK20
    mavutil.set_dialect(mavutil.current_dialect)
mavlink = mavutil.mavlink


class Fault(enum.Enum):
    """QGroundControl MockLink's mission failure modes, plus a few of ours."""

    NONE = "none"
    # upload (vehicle receives)
    COUNT_NO_RESPONSE = "count_no_response"  # never answers MISSION_COUNT
    COUNT_FIRST_RESPONSE = "count_first_response"  # ignores only the first COUNT
    REQUEST0_NO_RESPONSE = "request0_no_response"  # item 0 never asked for
    REQUEST1_NO_RESPONSE = "request1_no_response"  # falls silent after item 0 (ignores items too)
    REQUEST0_BAD_SEQ = "request0_bad_seq"  # asks for an item beyond the count
    REQUEST1_BAD_SEQ = "request1_bad_seq"
    REQUEST0_ERROR_ACK = "request0_error_ack"  # error ACK instead of asking for item 0
    REQUEST1_ERROR_ACK = "request1_error_ack"
    FINAL_ACK_NO_RESPONSE = "final_ack_no_response"  # never sends the final ACK
    FINAL_ACK_ERROR = "final_ack_error"  # refuses the last item: ERROR, the item not stored
    FINAL_ACK_EARLY = "final_ack_early"  # ACCEPTED before asking for every item
    OUT_OF_ORDER = "out_of_order"  # asks 0, 2, 1, 1, 3, ... (shuffled, duplicates)
    # download (vehicle sends)
    REQUEST_LIST_NO_RESPONSE = "request_list_no_response"
    READ_ITEM0_NO_RESPONSE = "read_item0_no_response"
    READ_ITEM1_NO_RESPONSE = "read_item1_no_response"
    READ_ITEM0_BAD_SEQ = "read_item0_bad_seq"
    READ_ITEM0_ERROR_ACK = "read_item0_error_ack"
    READ_ITEM1_ERROR_ACK = "read_item1_error_ack"
    # idle
    IDLE_NOISE = "idle_noise"  # unexpected ACK and request before any transfer


@dataclass
class VehicleConfig:
    """How the fake behaves."""

    autopilot: str = "ardupilot"  # "ardupilot": legacy MISSION_REQUEST, stores items as they come
    fault: Fault = Fault.NONE
    commit_on_ack: bool = False  # PX4-like: the new list replaces the old only when complete
    rerequest_s: float = 0.1  # re-ask for an item after this much silence
    heartbeat_s: float = 0.05  # fast, so a test connects at once
    signing_key: bytes | None = None
    home: tuple[int, int, float] = (473977420, 85455940, 488.0)
    arm_refusals: int = 0  # refuse this many arm commands ("Arm: Need Position Estimate")
    battery_pct: int | None = None  # SYS_STATUS.battery_remaining to report (None: no SYS_STATUS)
    position: bool = True  # send GLOBAL_POSITION_INT (at home) with each heartbeat


@dataclass
class _Transfer:
    count: int
    mission_type: int
    items: dict[int, Any] = field(default_factory=dict)
    order: list[int] = field(default_factory=list)  # the seqs to ask for, in order
    step: int = 0
    last_request: float = 0.0


class FakeVehicle:
    """The server; started by :func:`fake_vehicle`."""

    def __init__(self, config: VehicleConfig) -> None:
        self.config = config
        self.conn = mavutil.mavlink_connection("udpin:127.0.0.1:0", source_system=1, source_component=1)
        self.port = self.conn.port.getsockname()[1]
        if config.signing_key:
            self.conn.setup_signing(config.signing_key, sign_outgoing=True, link_id=1)
        self.lists: dict[int, list[Any]] = {0: [], 1: [], 2: []}
        self.transfer: _Transfer | None = None
        self.counts_seen = 0
        self.reading: dict[int, int] = {}  # PX4 download: mission_type -> seq it expects next
        self.current = 0
        self.gcs = (255, 190)  # who to address: the last ground station that spoke
        self.arm_refused = 0
        self.commands: list[int] = []  # COMMAND_LONG commands received, in order
        self.received: list[str] = []
        self.requests_in: list[int] = []  # seqs of download requests, in arrival order
        self.rerequests = 0  # upload requests repeated on the timer
        self.acks_sent: list[int] = []  # MISSION_ACK results sent
        self._t0 = time.monotonic()
        self.params = {"FENCE_ENABLE": 0.0, "FENCE_TYPE": 7.0, "FENCE_ALT_MAX": 100.0,
                       "FENCE_ACTION": 1.0, "FENCE_MARGIN": 2.0}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True)

    @property
    def url(self) -> str:
        return f"udpout:127.0.0.1:{self.port}"  # the fake listens: we send to it

    # ----------------------------------------------------------------- loop
    def _loop(self) -> None:
        next_hb = 0.0
        noise_sent = False
        while not self._stop.is_set():
            now = time.monotonic()
            if now >= next_hb:
                self._heartbeat()
                next_hb = now + self.config.heartbeat_s
                if self.config.fault is Fault.IDLE_NOISE and self.conn.clients and not noise_sent:
                    self.send(self.conn.mav.mission_ack_encode(*self.gcs, 0, 0))
                    self.send(self.conn.mav.mission_request_encode(*self.gcs, 3, 0))
                    noise_sent = True
            msg = self.conn.recv_msg()
            if msg is None:
                self._maybe_rerequest(now)
                self.conn.select(0.01)
                continue
            if msg.get_type() != "BAD_DATA":
                self.received.append(msg.get_type())
                if msg.get_type() != "HEARTBEAT":
                    self.gcs = (msg.get_srcSystem(), msg.get_srcComponent())
                self._handle(msg)

    def send(self, msg: Any) -> None:
        if msg.get_type() == "MISSION_ACK":
            self.acks_sent.append(msg.type)
        self.conn.mav.send(msg)

    def _heartbeat(self) -> None:
        autopilot = mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA if self.config.autopilot == "ardupilot" else mavlink.MAV_AUTOPILOT_PX4
        self.send(self.conn.mav.heartbeat_encode(mavlink.MAV_TYPE_QUADROTOR, autopilot, 0, 0, mavlink.MAV_STATE_STANDBY))
        self.send(self.conn.mav.mission_current_encode(self.current))
        lat, lon, alt = self.config.home
        self.send(self.conn.mav.gps_raw_int_encode(0, 3, lat, lon, int(alt * 1000), 80, 120, 0, 0, 12))
        self.send(self.conn.mav.home_position_encode(lat, lon, int(alt * 1000), 0, 0, 0, [1, 0, 0, 0], 0, 0, 0))
        if self.config.position:  # on the ground at home
            self.send(self.conn.mav.global_position_int_encode(
                int((time.monotonic() - self._t0) * 1000) & 0xFFFFFFFF, lat, lon, int(alt * 1000), 0, 0, 0, 0, 0))
        if self.config.battery_pct is not None:
            self.send(self.conn.mav.sys_status_encode(0, 0, 0, 0, 12600, 0, self.config.battery_pct,
                                                      0, 0, 0, 0, 0, 0))
        self.send(self.conn.mav.statustext_encode(mavlink.MAV_SEVERITY_CRITICAL, b"PreArm: Need Position Estimate")
                  if self.arm_refused < self.config.arm_refusals else self.conn.mav.system_time_encode(0, 0))

    def _on_command(self, msg: Any) -> None:
        """Arming (refused ``arm_refusals`` times, with ArduPilot's reason) and mode changes."""
        result = mavlink.MAV_RESULT_ACCEPTED
        self.commands.append(msg.command)
        if msg.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM and msg.param1 == 1:
            if self.arm_refused < self.config.arm_refusals:
                self.arm_refused += 1
                self.send(self.conn.mav.statustext_encode(mavlink.MAV_SEVERITY_CRITICAL, b"Arm: Need Position Estimate"))
                result = mavlink.MAV_RESULT_FAILED
        elif msg.command not in (mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,
                                 mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAV_CMD_COMPONENT_ARM_DISARM):
            result = mavlink.MAV_RESULT_UNSUPPORTED
        self.send(self.conn.mav.command_ack_encode(msg.command, result, 0, 0, *self.gcs))

    def _on_param(self, msg: Any) -> None:
        """The fence parameters (ArduCopter's defaults), read and set; others unknown (silent)."""
        name = msg.param_id.rstrip("\x00") if isinstance(msg.param_id, str) else msg.param_id.decode().rstrip("\x00")
        if name not in self.params:
            return  # ArduPilot stays silent about a name it does not have
        if msg.get_type() == "PARAM_SET":
            self.params[name] = float(msg.param_value)
        self.send(self.conn.mav.param_value_encode(name.encode(), self.params[name],
                                                   mavlink.MAV_PARAM_TYPE_REAL32, len(self.params), 0))

    def _handle(self, msg: Any) -> None:
        handler = {
            "MISSION_COUNT": self._on_count,
            "MISSION_ITEM_INT": self._on_item,
            "MISSION_ITEM": self._on_item,
            "MISSION_REQUEST_LIST": self._on_request_list,
            "MISSION_REQUEST_INT": self._on_request,
            "MISSION_REQUEST": self._on_request,
            "MISSION_CLEAR_ALL": self._on_clear,
            "MISSION_SET_CURRENT": self._on_set_current,
            "COMMAND_LONG": self._on_command,
            "PARAM_REQUEST_READ": self._on_param,
            "PARAM_SET": self._on_param,
        }.get(msg.get_type())
        if handler is not None:
            handler(msg)

    # -------------------------------------------------------------- upload
    def _on_count(self, msg: Any) -> None:
        fault = self.config.fault
        self.counts_seen += 1
        if fault is Fault.COUNT_NO_RESPONSE or (fault is Fault.COUNT_FIRST_RESPONSE and self.counts_seen == 1):
            return
        # like ArduPilot, every MISSION_COUNT (re)starts the transfer from item 0
        if not self.config.commit_on_ack:
            self.lists[msg.mission_type] = []  # ArduPilot: COUNT truncates at once
        order = list(range(msg.count))
        if fault is Fault.OUT_OF_ORDER and msg.count >= 3:
            order = [0, 2, 1, 1] + list(range(3, msg.count)) + [msg.count - 1]
        self.transfer = _Transfer(msg.count, msg.mission_type, order=order)
        if msg.count == 0:
            self._finish()
            return
        self._request_next()

    def _request_next(self) -> None:
        t = self.transfer
        assert t is not None
        if t.step >= len(t.order):
            self._finish()
            return
        seq = t.order[t.step]
        fault = self.config.fault
        t.last_request = time.monotonic()
        if (fault is Fault.REQUEST0_NO_RESPONSE and seq == 0) or (fault is Fault.REQUEST1_NO_RESPONSE and seq == 1):
            return
        if (fault is Fault.REQUEST0_ERROR_ACK and seq == 0) or (fault is Fault.REQUEST1_ERROR_ACK and seq == 1):
            self.send(self.conn.mav.mission_ack_encode(*self.gcs, mavlink.MAV_MISSION_ERROR, t.mission_type))
            self.transfer = None
            return
        if fault is Fault.FINAL_ACK_EARLY and seq == t.count - 1 and t.count > 1:
            self.send(self.conn.mav.mission_ack_encode(*self.gcs, 0, t.mission_type))
            self.transfer = None
            return
        if (fault is Fault.REQUEST0_BAD_SEQ and seq == 0) or (fault is Fault.REQUEST1_BAD_SEQ and seq == 1):
            seq = t.count + 7
        if self.config.autopilot == "ardupilot":
            self.send(self.conn.mav.mission_request_encode(*self.gcs, seq, t.mission_type))
        else:
            self.send(self.conn.mav.mission_request_int_encode(*self.gcs, seq, t.mission_type))

    def _maybe_rerequest(self, now: float) -> None:
        t = self.transfer
        if t is not None and t.step < len(t.order) and now - t.last_request > self.config.rerequest_s:
            self.rerequests += 1
            self._request_next()

    def _on_item(self, msg: Any) -> None:
        t = self.transfer
        if t is None or msg.mission_type != t.mission_type:
            self._item_while_idle(msg)
            return
        if self.config.fault is Fault.REQUEST1_NO_RESPONSE and t.step >= 1:
            return  # fallen silent
        if t.step >= len(t.order) or msg.seq != t.order[t.step]:
            # a duplicate, late or early item: the pending request stays and is repeated
            # only on the timer. ArduPilot says INVALID_SEQUENCE and goes on
            # (MissionItemProtocol::handle_mission_item); PX4 ignores it silently
            # (MavlinkMissionManager::handle_mission_item_both)
            if self.config.autopilot == "ardupilot":
                self.send(self.conn.mav.mission_ack_encode(*self.gcs, mavlink.MAV_MISSION_INVALID_SEQUENCE, t.mission_type))
            return
        t.items[msg.seq] = msg
        if not self.config.commit_on_ack:
            self.lists[t.mission_type] = [t.items[i] for i in sorted(t.items)]
        t.step += 1
        self._request_next()

    def _item_while_idle(self, msg: Any) -> None:
        """An item with no upload running: typically the client re-sent its last item
        because our final ACK was lost. PX4 ACKs that item again (handle_mission_item_both,
        IDLE state); ArduPilot answers any item while not receiving with ERROR
        (GCS_MAVLINK::handle_mission_item)."""
        last = len(self.lists[msg.mission_type]) - 1
        if self.config.autopilot != "ardupilot" and self.lists[msg.mission_type] and msg.seq == last:
            self._final_ack(msg.mission_type)
        elif self.config.autopilot == "ardupilot":
            self.send(self.conn.mav.mission_ack_encode(*self.gcs, mavlink.MAV_MISSION_ERROR, msg.mission_type))

    def _finish(self) -> None:
        t = self.transfer
        assert t is not None
        self.transfer = None
        fault = self.config.fault
        if fault is Fault.FINAL_ACK_ERROR:
            # the last item refused: ArduPilot keeps the ones stored before it (it stores
            # as they arrive), PX4 (commit on ACK) its old list
            if not self.config.commit_on_ack:
                self.lists[t.mission_type] = [t.items[i] for i in sorted(t.items)][:-1]
        elif not (self.config.commit_on_ack and fault is Fault.FINAL_ACK_NO_RESPONSE):
            self.lists[t.mission_type] = [t.items[i] for i in sorted(t.items)]
        self._final_ack(t.mission_type)

    def _final_ack(self, mission_type: int) -> None:
        fault = self.config.fault
        if fault is Fault.FINAL_ACK_NO_RESPONSE:
            return
        result = mavlink.MAV_MISSION_ERROR if fault is Fault.FINAL_ACK_ERROR else mavlink.MAV_MISSION_ACCEPTED
        self.send(self.conn.mav.mission_ack_encode(*self.gcs, result, mission_type))

    # ------------------------------------------------------------ download
    def _on_request_list(self, msg: Any) -> None:
        if self.config.fault is Fault.REQUEST_LIST_NO_RESPONSE:
            return
        self.reading[msg.mission_type] = 0
        self.send(self.conn.mav.mission_count_encode(*self.gcs, len(self._readable(msg.mission_type)), msg.mission_type))

    def _px4_order_ok(self, msg: Any) -> bool:
        """PX4 serves a download strictly in order: the item it expects or the one before
        (a re-request); anything else ends it with MAV_MISSION_ERROR
        (MavlinkMissionManager::handle_mission_request_both)."""
        expected = self.reading.get(msg.mission_type)
        if expected is None:
            return False  # no download running: PX4 ignores the request silently
        if msg.seq == expected:
            self.reading[msg.mission_type] = expected + 1
            return True
        if msg.seq == expected - 1:
            return True
        del self.reading[msg.mission_type]
        self.send(self.conn.mav.mission_ack_encode(*self.gcs, mavlink.MAV_MISSION_ERROR, msg.mission_type))
        return False

    def _readable(self, mission_type: int) -> list[Any]:
        """What a download sees: ArduPilot always reports its home as item 0."""
        items = self.lists[mission_type]
        if self.config.autopilot == "ardupilot" and mission_type == 0 and not items:
            home = self.config.home
            return [self.conn.mav.mission_item_int_encode(*self.gcs, 0, 0, 16, 0, 1, 0, 0, 0, 0, home[0], home[1], home[2], 0)]
        return items

    def _on_request(self, msg: Any) -> None:
        fault, seq = self.config.fault, msg.seq
        self.requests_in.append(seq)
        items = self._readable(msg.mission_type)
        if self.config.autopilot != "ardupilot" and not self._px4_order_ok(msg):
            return
        if (fault is Fault.READ_ITEM0_NO_RESPONSE and seq == 0) or (fault is Fault.READ_ITEM1_NO_RESPONSE and seq == 1):
            return
        if (fault is Fault.READ_ITEM0_ERROR_ACK and seq == 0) or (fault is Fault.READ_ITEM1_ERROR_ACK and seq == 1):
            self.send(self.conn.mav.mission_ack_encode(*self.gcs, mavlink.MAV_MISSION_ERROR, msg.mission_type))
            return
        if seq >= len(items):
            self.send(self.conn.mav.mission_ack_encode(*self.gcs, mavlink.MAV_MISSION_INVALID_SEQUENCE, msg.mission_type))
            return
        it = items[seq]
        out_seq = seq + 5 if fault is Fault.READ_ITEM0_BAD_SEQ and seq == 0 else seq
        x, y = (it.x, it.y) if it.get_type() == "MISSION_ITEM_INT" else (int(it.x * 1e7), int(it.y * 1e7))
        if self.config.autopilot == "ardupilot" and seq == 0 and msg.mission_type == 0:
            x, y = self.config.home[0], self.config.home[1]  # seq 0 reads back as home
        param2 = 0.0 if self.config.autopilot == "ardupilot" and it.command == 16 else it.param2
        self.send(
            self.conn.mav.mission_item_int_encode(
                *self.gcs, out_seq, it.frame, it.command, 0, 1, it.param1, param2, it.param3,
                it.param4, x, y, it.z, msg.mission_type,
            )
        )

    def _on_clear(self, msg: Any) -> None:
        self.lists[msg.mission_type] = []
        self.transfer = None
        self.send(self.conn.mav.mission_ack_encode(*self.gcs, 0, msg.mission_type))

    def _on_set_current(self, msg: Any) -> None:
        self.current = msg.seq
        self.send(self.conn.mav.mission_current_encode(self.current))

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2)
        self.conn.close()


@contextlib.contextmanager
def fake_vehicle(config: VehicleConfig | None = None) -> Iterator[FakeVehicle]:
    """Run a :class:`FakeVehicle` on 127.0.0.1 for the duration of the block."""
    vehicle = FakeVehicle(config or VehicleConfig())
    vehicle.start()
    try:
        yield vehicle
    finally:
        vehicle.stop()


def main() -> None:
    """``python tests/fake_vehicle.py [--autopilot px4] [--fault NAME]``: serve until killed.

    Prints ``READY udpout:127.0.0.1:PORT`` once listening (for benchmarks in another process).
    """
    import argparse
    import signal
    import sys

    parser = argparse.ArgumentParser()
    parser.add_argument("--autopilot", default="ardupilot", choices=("ardupilot", "px4"))
    parser.add_argument("--fault", default="none", choices=[f.value for f in Fault])
    args = parser.parse_args()
    with fake_vehicle(VehicleConfig(autopilot=args.autopilot, fault=Fault(args.fault))) as vehicle:
        print(f"READY {vehicle.url}", flush=True)
        stop = threading.Event()
        signal.signal(signal.SIGTERM, lambda *_: stop.set())
        try:
            stop.wait()
        except KeyboardInterrupt:
            pass
        sys.stdout.flush()


if __name__ == "__main__":
    main()
