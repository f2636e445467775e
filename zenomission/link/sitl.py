"""``zenomission sitl``: the closed-loop vehicle stub served over MAVLink 2.

The same stub as ``simulate`` (mission-manager state machine, unicycle, sensor on the
scenario's field), on a clock running ``speedup`` times faster than the wall, from the first command
(upload, clear or COMMAND_LONG) of a ground station. The
mission protocol follows mavlink.io for MISSION, FENCE and RALLY; mission-manager
commands map onto it: an upload -> READY, MISSION_START -> RUNNING, DO_PAUSE_CONTINUE
0/1 -> PAUSED/RUNNING, MISSION_CLEAR_ALL -> IDLE. The HEARTBEAT's custom_mode is the
state (see ``CUSTOM_MODES`` in mav.py: RUNNING shows as AUTO, PAUSED as POSHOLD); a
HEARTBEAT also goes out on every change of state.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from shapely.geometry import Point, Polygon

from zenomission.link.mav import (
    CUSTOM_MODES,
    FENCE,
    MISSION,
    MISSION_TYPES,
    TYPE_NAMES,
    Item,
    connect,
    item_from_msg,
    mavlink,
    send_item,
    waypoints_of,
)
from zenomission.params import Params
from zenomission.sim.clock import StubClock
from zenomission.sim.scenario import Scenario
from zenomission.sim.vehicle import CommandRefused, State

FIRST_RETRY_S = 1.5
RETRY_S = 0.25
MAX_TRIES = 5


@dataclass
class Upload:
    """An upload in progress (mavlink.io: the vehicle requests each item in turn)."""

    mission_type: int
    count: int
    sender: tuple[int, int]
    items: list[Item] = field(default_factory=list)
    tries: int = 0
    last_request: float = 0.0


class SitlVehicle:
    """The stub as a MAVLink vehicle; call :meth:`run` (or :meth:`step` from a test)."""

    def __init__(
        self,
        params: Params,
        scenario: Scenario,
        url: str = "udpin:127.0.0.1:14550",
        speedup: float = 1.0,
        sysid: int = 1,
        drop_mission_fraction: float = 0.0,
        log: Callable[[str], None] = print,
    ) -> None:
        self.params = params
        self.world = StubClock(params, scenario)
        self.fast = self.world.fast
        self.home = self.world.home_ll_deg
        self.vehicle = self.world.vehicle
        self.vehicle.on_reached = self._reached
        self.vehicle.on_state = lambda old, new: self._state_changed()
        self.drop_rng = np.random.default_rng([scenario.seed, 99])
        self.conn = connect(url, sysid, 1)
        self.speedup = speedup
        self.drop = drop_mission_fraction
        self.log = log
        self.stores: dict[int, list[Item]] = {t: [] for t in MISSION_TYPES}
        self.upload: Upload | None = None
        self.fence: Polygon | None = None
        #: The simulated clock starts at the first command from a ground station, so that a
        #: rehearsal does not depend on how long the operator took to connect.
        self.wall0: float | None = None
        self.peer_seen = False
        self.last_heartbeat = -1.0
        self.last_current = -1.0
        self.held_by_fence = False
        self.been_inside = False

    # --- outgoing ---------------------------------------------------------------------------
    def _boot_ms(self) -> int:
        return int(self.world.t_s * 1000)

    def heartbeat(self) -> None:
        """HEARTBEAT: submarine, ArduPilot-style, custom_mode = the mission manager's state."""
        state = self.vehicle.state_name
        base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (
            mavlink.MAV_MODE_FLAG_SAFETY_ARMED if state == "RUNNING" else 0
        )
        status = mavlink.MAV_STATE_ACTIVE if state == "RUNNING" else mavlink.MAV_STATE_STANDBY
        self.conn.mav.heartbeat_send(
            mavlink.MAV_TYPE_SUBMARINE,
            mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
            base,
            CUSTOM_MODES[state],
            status,
        )

    def status(self, text: str, severity: int = 4) -> None:
        """STATUSTEXT (warning by default) and the same line on the console."""
        self.conn.mav.statustext_send(severity, text[:50].encode())
        self.log(f"t={self.world.t_s:.1f}s {text}")

    def _state_changed(self) -> None:
        self.heartbeat()
        self.mission_current()

    def mission_current(self) -> None:
        """MISSION_CURRENT: the mission item the vehicle flies to (waypoint index + 2)."""
        total = len(self.stores[MISSION])
        seq = self.vehicle.index + 2 if self.vehicle.mission else 0
        self.conn.mav.mission_current_send(min(seq, max(total - 1, 0)), total)

    def _reached(self, index: int) -> None:
        self.conn.mav.mission_item_reached_send(index + 2)
        self.mission_current()

    def telemetry(self) -> None:
        """GLOBAL_POSITION_INT and ATTITUDE of the current state."""
        v = self.vehicle
        lat, lon = self.fast.ned2ll(v.n, v.e)
        vn, ve = v.speed * math.cos(v.yaw), v.speed * math.sin(v.yaw)
        hdg = int(math.degrees(v.yaw) % 360 * 100)
        self.conn.mav.global_position_int_send(
            self._boot_ms(),
            round(lat * 1e7),
            round(lon * 1e7),
            int(-v.depth * 1000),
            int(-v.depth * 1000),
            int(vn * 100),
            int(ve * 100),
            0,
            hdg,
        )
        self.conn.mav.attitude_send(self._boot_ms(), 0.0, 0.0, v.yaw, 0.0, 0.0, 0.0)

    # --- incoming ---------------------------------------------------------------------------
    def _ack(self, msg: Any, result: int, mission_type: int) -> None:
        self.conn.mav.mission_ack_send(
            msg.get_srcSystem(), msg.get_srcComponent(), result, mission_type
        )

    def _request(self, up: Upload, seq: int) -> None:
        self.conn.mav.mission_request_int_send(up.sender[0], up.sender[1], seq, up.mission_type)
        up.last_request = time.monotonic()
        up.tries += 1

    def handle(self, msg: Any) -> None:
        """One incoming message."""
        kind = msg.get_type()
        if kind in (
            "MISSION_COUNT",
            "MISSION_ITEM_INT",
            "MISSION_ITEM",
            "MISSION_REQUEST_LIST",
            "MISSION_REQUEST_INT",
            "MISSION_REQUEST",
            "MISSION_CLEAR_ALL",
        ):
            if getattr(msg, "target_system", 1) not in (0, self.conn.source_system):
                return
            if self.drop and self.drop_rng.random() < self.drop:
                return  # the test option: lose this mission message
        if kind == "MISSION_COUNT":
            self._begin_upload(msg)
        elif kind in ("MISSION_ITEM_INT", "MISSION_ITEM"):
            self._item(msg)
        elif kind == "MISSION_REQUEST_LIST":
            t = getattr(msg, "mission_type", MISSION)
            self.conn.mav.mission_count_send(
                msg.get_srcSystem(), msg.get_srcComponent(), len(self.stores[t]), t
            )
        elif kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            t = getattr(msg, "mission_type", MISSION)
            store = self.stores[t]
            if 0 <= msg.seq < len(store):
                send_item(
                    self.conn,
                    msg.get_srcSystem(),
                    msg.get_srcComponent(),
                    store[msg.seq]._replace(mission_type=t),
                )
            else:
                self._ack(msg, mavlink.MAV_MISSION_INVALID_SEQUENCE, t)
        elif kind == "MISSION_CLEAR_ALL":
            self._clear(msg)
        elif kind == "COMMAND_LONG":
            self._command(msg)

    def _begin_upload(self, msg: Any) -> None:
        t = getattr(msg, "mission_type", MISSION)
        if t == MISSION and msg.count > 0 and self.vehicle.state is not State.IDLE:
            self.status(f"upload refused in {self.vehicle.state_name}: pause and clear first")
            self._ack(msg, mavlink.MAV_MISSION_DENIED, t)
            return
        if msg.count == 0:
            self._commit(t, [], msg)
            return
        self.upload = Upload(t, msg.count, (msg.get_srcSystem(), msg.get_srcComponent()))
        self._request(self.upload, 0)

    def _item(self, msg: Any) -> None:
        up = self.upload
        if up is None:
            return
        item = item_from_msg(msg)
        if item.seq != len(up.items):
            return  # out of order: dropped, the pending request is repeated on timeout
        problem = self._check(item, up.mission_type)
        if problem is not None:
            self.status(f"item {item.seq} refused")
            self._ack(msg, problem, up.mission_type)
            self.upload = None
            return
        up.items.append(item._replace(mission_type=up.mission_type))
        up.tries = 0
        if len(up.items) == up.count:
            self._commit(up.mission_type, up.items, msg)
            self.upload = None
        else:
            self._request(up, len(up.items))

    def _check(self, item: Item, mission_type: int) -> int | None:
        """The MISSION_RESULT for an item the vehicle cannot fly, or None."""
        if mission_type != MISSION or item.command != mavlink.MAV_CMD_NAV_WAYPOINT or item.seq == 0:
            return None
        if (
            item.frame
            in (mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
            and item.z > 0
        ):
            return mavlink.MAV_MISSION_INVALID_PARAM7  # a positive altitude is above the surface
        if self.fence is not None and not self.fence.buffer(1e-9).covers(
            Point(item.y / 1e7, item.x / 1e7)
        ):
            return mavlink.MAV_MISSION_INVALID_PARAM5_X  # outside the uploaded fence
        return None

    def _commit(self, mission_type: int, items: list[Item], msg: Any) -> None:
        if mission_type == MISSION and items:
            try:
                self.vehicle.upload(waypoints_of(items))
            except CommandRefused as exc:
                self.status(str(exc))
                self._ack(msg, mavlink.MAV_MISSION_DENIED, mission_type)
                return
        self.stores[mission_type] = list(items)
        if mission_type == FENCE:
            self.fence = (
                Polygon([(it.y / 1e7, it.x / 1e7) for it in items]) if len(items) >= 3 else None
            )
        self._ack(msg, mavlink.MAV_MISSION_ACCEPTED, mission_type)
        self.log(f"t={self.world.t_s:.1f}s {TYPE_NAMES[mission_type]} uploaded: {len(items)} items")
        if mission_type == MISSION:
            self.mission_current()

    def _clear(self, msg: Any) -> None:
        t = getattr(msg, "mission_type", MISSION)
        if t in (MISSION, mavlink.MAV_MISSION_TYPE_ALL) and self.vehicle.state is not State.IDLE:
            try:
                self.vehicle.delete()
            except CommandRefused as exc:
                self.status(str(exc))
                self._ack(msg, mavlink.MAV_MISSION_DENIED, t)
                return
        for k in MISSION_TYPES if t == mavlink.MAV_MISSION_TYPE_ALL else (t,):
            self.stores[k] = []
            if k == FENCE:
                self.fence = None
        self._ack(msg, mavlink.MAV_MISSION_ACCEPTED, t)

    def _command(self, msg: Any) -> None:
        cmd = msg.command
        result = mavlink.MAV_RESULT_ACCEPTED
        try:
            if cmd == mavlink.MAV_CMD_MISSION_START:
                self.held_by_fence = False
                self.vehicle.start()
            elif cmd == mavlink.MAV_CMD_DO_PAUSE_CONTINUE:
                if int(msg.param1) == 0:
                    self.vehicle.pause()
                else:
                    self.held_by_fence = False
                    self.vehicle.start()
            elif cmd == mavlink.MAV_CMD_DO_SET_MODE:
                pass  # the stub has one mode: its mission manager
            elif cmd == mavlink.MAV_CMD_GET_HOME_POSITION:
                self.conn.mav.home_position_send(
                    round(self.home[0] * 1e7),
                    round(self.home[1] * 1e7),
                    0,
                    0,
                    0,
                    0,
                    [1, 0, 0, 0],
                    0,
                    0,
                    0,
                )
            else:
                result = mavlink.MAV_RESULT_UNSUPPORTED
        except CommandRefused as exc:
            self.status(str(exc))
            result = mavlink.MAV_RESULT_DENIED
        self.conn.mav.command_ack_send(cmd, result)

    # --- the clock -------------------------------------------------------------------------------
    def _nav(self) -> None:
        self.telemetry()
        self._fence_check()

    def _reading(self, c_pct: float) -> None:
        self.conn.mav.named_value_float_send(self._boot_ms(), b"POLLUT", c_pct)

    def _fence_check(self) -> None:
        if self.fence is None or self.vehicle.state is not State.RUNNING:
            return
        lat, lon = self.fast.ned2ll(self.vehicle.n, self.vehicle.e)
        inside = self.fence.buffer(1e-7).covers(Point(lon, lat))
        if inside:
            self.been_inside = True  # launched from the shore: enforced once inside
        elif self.been_inside:
            self.vehicle.pause()
            self.held_by_fence = True
            self.status("left the fence: holding (PAUSED)", severity=2)

    def step(self) -> None:
        """One turn of the loop: messages, upload time-outs, the clock, heartbeats."""
        while (msg := self.conn.recv_match(blocking=False)) is not None:
            if msg.get_type() != "BAD_DATA":
                self.peer_seen = True
                if self.wall0 is None and msg.get_type() in (
                    "MISSION_COUNT",
                    "COMMAND_LONG",
                    "MISSION_CLEAR_ALL",
                ):
                    self.wall0 = time.monotonic()
                self.handle(msg)
        now = time.monotonic()
        up = self.upload
        if up is not None and now - up.last_request > (FIRST_RETRY_S if not up.items else RETRY_S):
            if up.tries >= MAX_TRIES:
                self.conn.mav.mission_ack_send(
                    up.sender[0],
                    up.sender[1],
                    mavlink.MAV_MISSION_OPERATION_CANCELLED,
                    up.mission_type,
                )
                self.status(
                    f"{TYPE_NAMES[up.mission_type]} upload cancelled: no answer, old mission kept"
                )
                self.upload = None
            else:
                self._request(up, len(up.items))
        if self.wall0 is not None:  # the clock has not started before the first command
            self.world.advance_to((now - self.wall0) * self.speedup, self._nav, self._reading)
        if not self.peer_seen:
            return  # nobody to talk to yet (a udpin link learns its peer from the first message)
        if self.wall0 is None and now - self.last_heartbeat >= 1.0:
            self.telemetry()  # waiting at t = 0: say where the vehicle is
        if now - self.last_heartbeat >= 1.0:
            self.last_heartbeat = now
            self.heartbeat()
            self.mission_current()
            self.conn.mav.sys_status_send(0, 0, 0, 500, 16000, -1, -1, 0, 0, 0, 0, 0, 0)

    def run(self, until: Callable[[], bool] = lambda: False) -> None:
        """Serve until ``until()`` is true (or Ctrl-C)."""
        while not until():
            self.step()
            time.sleep(0.002)
