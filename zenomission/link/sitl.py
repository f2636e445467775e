"""``zenomission sitl``: the closed-loop vehicle stub served over MAVLink 2.

The same stub as ``simulate`` (vehicle, sensor on the scenario's field), on a clock
running ``speedup`` times faster than the wall, with one of two personalities:

* ``zeno`` (default): Zeno's mission manager mapped onto MAVLink. An upload -> READY,
  MISSION_START -> RUNNING, DO_PAUSE_CONTINUE 0/1 -> PAUSED/RUNNING, MISSION_CLEAR_ALL
  -> IDLE. The HEARTBEAT (autopilot GENERIC: this is not ArduPilot) carries the state in
  custom_mode (``CUSTOM_MODES`` in mav.py); a HEARTBEAT also goes out on every change.
  The clock starts at the first command (upload, clear or COMMAND_LONG).
* ``ardupilot``: enough of ArduSub (``--frame sub``) or ArduRover on a boat (``--frame
  boat``) to test a ground station without the real binaries: a position estimate that
  becomes usable after ``EKF_READY_S`` (EKF_STATUS_REPORT, GPS_RAW_INT), arming
  (refused before that, with a STATUSTEXT), modes (MANUAL, AUTO, GUIDED, the hold mode),
  AUTO missions (item 0 home, NAV_WAYPOINT, DO_CHANGE_SPEED, NAV_LOITER_UNLIM),
  GUIDED targets (SET_POSITION_TARGET_GLOBAL_INT), and a pilot who takes over at a given
  time (``pilot_at_s``). Its clock starts when a ground station is first heard.

The mission protocol follows mavlink.io for MISSION, FENCE and RALLY. A repeated
COMMAND_LONG (confirmation > 0) that finds the vehicle already where the command leads
is acknowledged as accepted: its first copy arrived, its acknowledgement was lost.

The link can be impaired in each direction (``latency_s``, ``jitter_s``, ``loss``: in
simulated seconds, seeded from the scenario), in order as a telemetry radio delivers.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from shapely.geometry import Point, Polygon

from zenomission.errors import CommandRefused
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
from zenomission.mission import Waypoint
from zenomission.params import Params
from zenomission.sim.autopilot import GUIDED_AHEAD_S, GUIDED_TIMEOUT_S
from zenomission.sim.clock import StubClock
from zenomission.sim.scenario import Scenario, nav_error_claim_m
from zenomission.sim.vehicle import State

#: The vehicle re-requests a mission item after this long (s of the vehicle's time), then
#: RETRY_S, and never sooner than WALL_RETRY_S of wall time (a ground station answers in
#: its own time, whatever the speed-up) or 1.5 round trips of the impaired link.
FIRST_RETRY_S = 1.5
RETRY_S = 0.5
WALL_RETRY_S = 0.1
#: An upload with no new item for this long (s of wall time) is cancelled, as ArduPilot's.
UPLOAD_TIMEOUT_S = 8.0
#: The ArduPilot stub's position estimate becomes usable this long after its start (s).
EKF_READY_S = 8.0
#: What a good GPS receiver claims in the open (m), the ArduPilot stub's h_acc at least.
GOOD_GPS_M = 0.3


@dataclass(frozen=True)
class StubOptions:
    """How the stub is served: personality (``zeno`` or ``ardupilot``), frame (``sub`` or
    ``boat``), speed-up, system id, the link's impairment in each direction (s, s,
    probability), and test options: the fraction of incoming mission messages dropped,
    the vehicle clock at start (s: a vehicle that booted long ago), a vehicle that
    refuses every command, and the simulated time a pilot takes over (ardupilot)."""

    autopilot: str = "zeno"
    frame: str = "sub"
    speedup: float = 1.0
    sysid: int = 1
    latency_s: float = 0.0
    jitter_s: float = 0.0
    loss: float = 0.0
    drop_mission: float = 0.0
    boot_s: float = 0.0
    refuse_all: bool = False
    pilot_at_s: float | None = None


class Impairment:
    """One direction of a link: each message is lost with probability ``loss``, else
    delivered ``latency + U(0, jitter)`` later, never before the one sent before it."""

    def __init__(self, latency_s: float, jitter_s: float, loss: float, rng: np.random.Generator):
        self.latency_s = latency_s
        self.jitter_s = jitter_s
        self.loss = loss
        self.rng = rng
        self.queue: deque[tuple[float, Any]] = deque()
        self._last = 0.0

    @property
    def active(self) -> bool:
        """True if this direction delays or loses anything."""
        return self.latency_s > 0 or self.jitter_s > 0 or self.loss > 0

    def admit(self, t_s: float, item: Any) -> None:
        """``item`` sent at link time ``t_s`` (s)."""
        if self.loss > 0 and self.rng.random() < self.loss:
            return
        jitter = self.rng.uniform(0.0, self.jitter_s) if self.jitter_s > 0 else 0.0
        self._last = max(self._last, t_s + self.latency_s + jitter)
        self.queue.append((self._last, item))

    def due(self, t_s: float) -> list[Any]:
        """Items whose time has come at link time ``t_s`` (s), in order."""
        out = []
        while self.queue and self.queue[0][0] <= t_s:
            out.append(self.queue.popleft()[1])
        return out


class _ImpairedWriter:
    """Stands in for a pymavlink connection's writer: outgoing bytes go through an Impairment."""

    def __init__(self, conn: Any, impairment: Impairment, now: Callable[[], float]) -> None:
        self.conn = conn
        self.impairment = impairment
        self.now = now

    def write(self, buf: bytes) -> None:
        self.impairment.admit(self.now(), bytes(buf))

    def pump(self) -> None:
        for buf in self.impairment.due(self.now()):
            self.conn.write(buf)


@dataclass
class Upload:
    """An upload in progress (mavlink.io: the vehicle requests each item in turn)."""

    mission_type: int
    count: int
    sender: tuple[int, int]
    items: list[Item] = field(default_factory=list)
    last_request: float = 0.0
    progress_at: float = field(default_factory=time.monotonic)


class SitlVehicle:
    """The stub as a MAVLink vehicle with Zeno's mission manager; call :meth:`run` (or
    :meth:`step` from a test). :class:`ArduPilotSitl` is the ArduPilot personality."""

    autopilot_id = mavlink.MAV_AUTOPILOT_GENERIC
    vehicle_type = mavlink.MAV_TYPE_SUBMARINE

    def __init__(
        self,
        params: Params,
        scenario: Scenario,
        url: str = "udpin:127.0.0.1:14550",
        options: StubOptions | None = None,
        log: Callable[[str], None] = print,
    ) -> None:
        self.options = opts = options or StubOptions()
        self.params = params
        self.world = StubClock(params, scenario)
        self.fast = self.world.fast
        self.home = self.world.home_ll_deg
        self.vehicle = self.world.vehicle
        self.vehicle.on_reached = self._reached
        self.vehicle.on_state = lambda old, new: self._state_changed()
        self.drop_rng = np.random.default_rng([scenario.seed, 99])
        self.conn = connect(url, opts.sysid, 1)
        self.speedup = opts.speedup
        self.log = log
        self.stores: dict[int, list[Item]] = {t: [] for t in MISSION_TYPES}
        self.upload: Upload | None = None
        self.fence: Polygon | None = None
        self._wall_start = time.monotonic()
        self.down = Impairment(
            opts.latency_s, opts.jitter_s, opts.loss, np.random.default_rng([scenario.seed, 101])
        )
        self.up = Impairment(
            opts.latency_s, opts.jitter_s, opts.loss, np.random.default_rng([scenario.seed, 102])
        )
        self._writer: _ImpairedWriter | None = None
        if self.down.active:
            self._writer = _ImpairedWriter(self.conn, self.down, self.link_now)
            self.conn.mav.file = self._writer
        #: The simulated clock starts at the first command from a ground station, so that a
        #: rehearsal does not depend on how long the operator took to connect.
        self.wall0: float | None = None
        self.peer_seen = False
        self.last_heartbeat = -1.0
        self.held_by_fence = False
        self.been_inside = False

    # --- clocks -----------------------------------------------------------------------------------
    def link_now(self) -> float:
        """The link's clock (s, simulated: wall time since start x speedup)."""
        return (time.monotonic() - self._wall_start) * self.speedup

    def _boot_ms(self) -> int:
        return int((self.world.t_s + self.options.boot_s) * 1000)

    def _retry_s(self, first: bool) -> float:
        """Wall seconds before re-requesting a mission item (see FIRST_RETRY_S)."""
        base = (FIRST_RETRY_S if first else RETRY_S) / self.speedup
        rtt = 2.0 * (self.options.latency_s + self.options.jitter_s) / self.speedup
        return max(base, 1.5 * rtt, WALL_RETRY_S)

    # --- outgoing ---------------------------------------------------------------------------
    def custom_mode(self) -> int:
        """The HEARTBEAT's custom_mode: the mission manager's state."""
        return CUSTOM_MODES[self.vehicle.state_name]

    def armed(self) -> bool:
        """True while the vehicle drives its thrusters."""
        return self.vehicle.state_name == "RUNNING"

    def heartbeat(self) -> None:
        """HEARTBEAT: the vehicle type, the autopilot, custom_mode, armed flag, status."""
        armed = self.armed()
        base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (
            mavlink.MAV_MODE_FLAG_SAFETY_ARMED if armed else 0
        )
        status = mavlink.MAV_STATE_ACTIVE if armed else mavlink.MAV_STATE_STANDBY
        self.conn.mav.heartbeat_send(
            self.vehicle_type, self.autopilot_id, base, self.custom_mode(), status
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
        """GLOBAL_POSITION_INT and ATTITUDE of the current state (and SIMSTATE, the true
        position, when the navigation the stub reports is not it)."""
        v = self.vehicle
        lat, lon = self.fast.ned2ll(*self.world.reported_ne_m)
        vn, ve = v.ground_velocity_ne_mps()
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
        if self.world.reported_ne_m != (v.n, v.e):
            # Where the vehicle really is, as ArduPilot's SITL says it (SIMSTATE): for the
            # ground station's log and score, never for its planner.
            tlat, tlon = self.fast.ned2ll(v.n, v.e)
            self.conn.mav.simstate_send(
                0.0, 0.0, v.yaw, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, round(tlat * 1e7), round(tlon * 1e7)
            )

    # --- incoming ---------------------------------------------------------------------------
    def _ack(self, msg: Any, result: int, mission_type: int) -> None:
        self.conn.mav.mission_ack_send(
            msg.get_srcSystem(), msg.get_srcComponent(), result, mission_type
        )

    def _request(self, up: Upload, seq: int) -> None:
        self.conn.mav.mission_request_int_send(up.sender[0], up.sender[1], seq, up.mission_type)
        up.last_request = time.monotonic()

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
            if self.options.drop_mission and self.drop_rng.random() < self.options.drop_mission:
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

    def _refusing(self, msg: Any, what: str, mission_type: int | None = None) -> bool:
        """The test option that refuses everything: say so and refuse ``msg``."""
        if not self.options.refuse_all:
            return False
        self.status(f"{what} refused: vehicle locked by its operator")
        if mission_type is None:
            self.conn.mav.command_ack_send(msg.command, mavlink.MAV_RESULT_DENIED)
        else:
            self._ack(msg, mavlink.MAV_MISSION_DENIED, mission_type)
        return True

    def _may_upload(self, mission_type: int, count: int) -> str | None:
        """Why an upload of ``count`` items cannot begin now (None if it can)."""
        if mission_type == MISSION and count > 0 and self.vehicle.state is not State.IDLE:
            return f"upload refused in {self.vehicle.state_name}: pause and clear first"
        return None

    def _begin_upload(self, msg: Any) -> None:
        t = getattr(msg, "mission_type", MISSION)
        if self._refusing(msg, "upload", t):
            return
        problem = self._may_upload(t, msg.count)
        if problem:
            self.status(problem)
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
            # As ArduPilot answers an item when no upload is in progress (a repeat of the
            # last one, whose acceptance was lost).
            self._ack(msg, mavlink.MAV_MISSION_ERROR, getattr(msg, "mission_type", MISSION))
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
        up.progress_at = time.monotonic()
        if len(up.items) == up.count:
            self._commit(up.mission_type, up.items, msg)
            self.upload = None
        else:
            self._request(up, len(up.items))

    def _check(self, item: Item, mission_type: int) -> int | None:
        """The MISSION_RESULT for an item the vehicle cannot fly, or None."""
        if (
            mission_type != MISSION
            or item.seq == 0
            or item.command
            not in (
                mavlink.MAV_CMD_NAV_WAYPOINT,
                mavlink.MAV_CMD_NAV_LOITER_UNLIM,
            )
        ):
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

    def _load(self, items: list[Item]) -> str | None:
        """Hand a new MISSION to the vehicle; the reason if it refuses."""
        try:
            # Zeno's manager cannot tell a steered stretch from a mission: every list is
            # flown through (a vehicle that stops at waypoints is --autopilot ardupilot's).
            self.vehicle.upload(waypoints_of(items), steered=True)
        except CommandRefused as exc:
            return str(exc)
        return None

    def _commit(self, mission_type: int, items: list[Item], msg: Any) -> None:
        if mission_type == MISSION and items:
            problem = self._load(items)
            if problem:
                self.status(problem)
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
        if self._refusing(msg, "clear", t):
            return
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
        if self._refusing(
            msg,
            mavlink.enums["MAV_CMD"][msg.command].name
            if msg.command in mavlink.enums["MAV_CMD"]
            else "command",
        ):
            return
        result = self.run_command(msg)
        self.conn.mav.command_ack_send(msg.command, result)

    def run_command(self, msg: Any) -> int:
        """Carry out a COMMAND_LONG; returns the MAV_RESULT."""
        cmd = msg.command
        v = self.vehicle
        # A repeat whose first copy already took effect (its acknowledgement was lost).
        repeat = msg.confirmation > 0
        try:
            if cmd == mavlink.MAV_CMD_MISSION_START:
                if repeat and v.state in (State.RUNNING, State.COMPLETED):
                    return mavlink.MAV_RESULT_ACCEPTED
                self.held_by_fence = False
                v.start()
            elif cmd == mavlink.MAV_CMD_DO_PAUSE_CONTINUE:
                if int(msg.param1) == 0:
                    if repeat and v.state is State.PAUSED:
                        return mavlink.MAV_RESULT_ACCEPTED
                    v.pause()
                else:
                    if repeat and v.state in (State.RUNNING, State.COMPLETED):
                        return mavlink.MAV_RESULT_ACCEPTED
                    self.held_by_fence = False
                    v.start()
            elif cmd == mavlink.MAV_CMD_DO_SET_MODE:
                pass  # Zeno's manager has one mode
            elif cmd == mavlink.MAV_CMD_GET_HOME_POSITION:
                self.home_position()
            elif cmd == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL:
                pass  # the stub's streams have fixed rates
            else:
                return mavlink.MAV_RESULT_UNSUPPORTED
        except CommandRefused as exc:
            self.status(str(exc))
            self.heartbeat()  # the state it stays in, so the ground station can act on it
            return mavlink.MAV_RESULT_DENIED
        return mavlink.MAV_RESULT_ACCEPTED

    def home_position(self) -> None:
        """HOME_POSITION: the launch point."""
        self.conn.mav.home_position_send(
            round(self.home[0] * 1e7), round(self.home[1] * 1e7), 0, 0, 0, 0, [1, 0, 0, 0], 0, 0, 0
        )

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

    def starts_clock(self, msg: Any) -> bool:
        """True if ``msg`` starts the simulated clock (a command)."""
        return msg.get_type() in ("MISSION_COUNT", "COMMAND_LONG", "MISSION_CLEAR_ALL")

    def tick(self) -> None:
        """Once per loop, after the clock advanced (the ArduPilot stub's pilot, streams)."""

    def periodic(self) -> None:
        """Once a second: HEARTBEAT, MISSION_CURRENT, SYS_STATUS."""
        self.heartbeat()
        self.mission_current()
        self.conn.mav.sys_status_send(0, 0, 0, 500, 16000, -1, -1, 0, 0, 0, 0, 0, 0)

    def _incoming(self) -> list[Any]:
        msgs = []
        while (msg := self.conn.recv_match(blocking=False)) is not None:
            if msg.get_type() != "BAD_DATA":
                msgs.append(msg)
        if not self.up.active:
            return msgs
        now = self.link_now()
        for msg in msgs:
            self.up.admit(now, msg)
        return self.up.due(now)

    def step(self) -> None:
        """One turn of the loop: messages, upload time-outs, the clock, heartbeats."""
        for msg in self._incoming():
            self.peer_seen = True
            if self.wall0 is None and self.starts_clock(msg):
                self.wall0 = time.monotonic()
            self.handle(msg)
        now = time.monotonic()
        up = self.upload
        if up is not None and now - up.last_request > self._retry_s(not up.items):
            if now - up.progress_at > UPLOAD_TIMEOUT_S:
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
            self.tick()
        if self._writer is not None:
            self._writer.pump()
        if not self.peer_seen:
            return  # nobody to talk to yet (a udpin link learns its peer from the first message)
        if self.wall0 is None and now - self.last_heartbeat >= 1.0 / max(1.0, self.speedup):
            self.telemetry()  # waiting at t = 0: say where the vehicle is
        if now - self.last_heartbeat >= 1.0 / max(1.0, self.speedup):
            self.last_heartbeat = now
            self.periodic()

    def run(self, until: Callable[[], bool] = lambda: False) -> None:
        """Serve until ``until()`` is true (or Ctrl-C)."""
        while not until():
            self.step()
            time.sleep(0.002)


#: Mode numbers of the ArduPilot stub, by frame (ArduSub's, ArduRover's).
AP_MODES = {
    "sub": {"MANUAL": 19, "ALT_HOLD": 2, "AUTO": 3, "GUIDED": 4, "HOLD": 16},
    "boat": {"MANUAL": 0, "HOLD": 4, "AUTO": 10, "GUIDED": 15},
}


class ArduPilotSitl(SitlVehicle):
    """The stub with ArduPilot's personality (see the module docstring)."""

    autopilot_id = mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA

    def __init__(
        self,
        params: Params,
        scenario: Scenario,
        url: str = "udpin:127.0.0.1:14550",
        options: StubOptions | None = None,
        log: Callable[[str], None] = print,
    ) -> None:
        super().__init__(params, scenario, url, options, log)
        frame = self.options.frame
        self.modes = AP_MODES[frame]
        # The accuracy the GPS claims (mm): the scenario's navigation error over an hour,
        # at least what a good receiver claims in the open.
        self.h_acc_mm = round(1000 * max(GOOD_GPS_M, nav_error_claim_m(scenario, 3600.0)))
        self.vehicle_type = (
            mavlink.MAV_TYPE_SUBMARINE if frame == "sub" else mavlink.MAV_TYPE_SURFACE_BOAT
        )
        self.mode = "MANUAL"
        self.is_armed = False
        self.speed_mps = params.speed_mps
        self.current = 1
        self._seqs: list[int] = []
        self._target_until: float | None = None
        self.vehicle.halt()
        self.vehicle.holds_track = True  # its position controller allows for the current
        self.pilot_done = False
        self._last_status = -1.0

    def starts_clock(self, msg: Any) -> bool:
        """An autopilot's clock runs from boot: here from the first message heard."""
        return True

    def custom_mode(self) -> int:
        """The mode's number."""
        return self.modes[self.mode]

    def armed(self) -> bool:
        """The arming state."""
        return self.is_armed

    def ekf_ready(self) -> bool:
        """True once the position estimate is usable."""
        return self.world.t_s >= EKF_READY_S

    # --- what flies ---------------------------------------------------------------------------
    def _route(self) -> list[tuple[int, Waypoint]]:
        """The mission's NAV items (waypoints and the final loiter) as (item seq, waypoint),
        with the speed of the DO_CHANGE_SPEED before each."""
        speed = self.speed_mps
        out: list[tuple[int, Waypoint]] = []
        for it in self.stores[MISSION][1:]:
            if it.command == mavlink.MAV_CMD_DO_CHANGE_SPEED and it.param2 > 0:
                speed = it.param2
            elif it.command in (mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_LOITER_UNLIM):
                depth = -it.z if it.z < 0 else 0.0
                out.append(
                    (
                        it.seq,
                        Waypoint(it.x / 1e7, it.y / 1e7, depth, speed, "depth", 0.0, f"I{it.seq}"),
                    )
                )
        return out

    def _fly_auto(self) -> None:
        route = self._route()
        self._seqs = [seq for seq, _ in route]
        start = next((k for k, seq in enumerate(self._seqs) if seq >= self.current), None)
        if start is None:
            self.vehicle.halt()
            return
        self.current = self._seqs[start]
        self.vehicle.steer([w for _, w in route], start, steered=False)

    def _set_mode(self, name: str) -> int:
        if name not in self.modes:
            return mavlink.MAV_RESULT_DENIED
        if name in ("AUTO", "GUIDED") and not self.ekf_ready():
            self.status(f"Mode change to {name} failed: requires position")
            return mavlink.MAV_RESULT_FAILED
        self.mode = name
        if name == "AUTO":
            if not self.is_armed:
                self.vehicle.halt()
            else:
                self._fly_auto()
        else:
            self.vehicle.halt()  # GUIDED waits for a target; HOLD and MANUAL stand
        self.heartbeat()
        return mavlink.MAV_RESULT_ACCEPTED

    def _reached(self, index: int) -> None:
        if self.mode != "AUTO" or index >= len(self._seqs):
            return  # a GUIDED target reached: the vehicle holds there
        seq = self._seqs[index]
        self.conn.mav.mission_item_reached_send(seq)
        if index + 1 < len(self._seqs):
            self.current = self._seqs[index + 1]
        self.mission_current()

    def mission_current(self) -> None:
        """MISSION_CURRENT: the item flown in AUTO."""
        total = len(self.stores[MISSION])
        self.conn.mav.mission_current_send(min(self.current, max(total - 1, 0)), total)

    # --- incoming -----------------------------------------------------------------------------
    def _may_upload(self, mission_type: int, count: int) -> str | None:
        return None  # ArduPilot takes a new mission in any mode

    def _load(self, items: list[Item]) -> str | None:
        self.current = 1
        return None

    def _commit(self, mission_type: int, items: list[Item], msg: Any) -> None:
        super()._commit(mission_type, items, msg)
        if mission_type == MISSION:
            self.status("Flight plan received", severity=6)
            if self.mode == "AUTO" and self.is_armed:
                self._fly_auto()

    def _clear(self, msg: Any) -> None:
        t = getattr(msg, "mission_type", MISSION)
        if self._refusing(msg, "clear", t):
            return
        for k in MISSION_TYPES if t == mavlink.MAV_MISSION_TYPE_ALL else (t,):
            self.stores[k] = []
            if k == FENCE:
                self.fence = None
        self._ack(msg, mavlink.MAV_MISSION_ACCEPTED, t)

    def handle(self, msg: Any) -> None:
        """One incoming message; GUIDED targets besides the rest."""
        if msg.get_type() == "SET_POSITION_TARGET_GLOBAL_INT":
            self._target(msg)
            return
        super().handle(msg)

    def _target(self, msg: Any) -> None:
        """A GUIDED target: a position (flown to, then held), a position and a velocity
        (followed as ArduSub's position controller does: :meth:`Vehicle.guide`), or a
        velocity alone (flown along, a point GUIDED_AHEAD_S ahead at a time); a moving
        target stops being followed GUIDED_TIMEOUT_S after the last one, as ArduPilot's."""
        if self.mode != "GUIDED" or not self.is_armed:
            return  # ArduPilot ignores targets outside GUIDED
        depth = -msg.alt if (self.options.frame == "sub" and msg.alt < 0) else 0.0
        mask = msg.type_mask
        use_pos = not mask & 0b111
        use_vel = not mask & 0b111000
        v = self.vehicle
        if use_pos:
            n, e = self.fast.ll2ned(msg.lat_int / 1e7, msg.lon_int / 1e7)
        else:
            n, e = v.n, v.e
        if use_pos and use_vel:  # followed as ArduSub's position controller does
            v.guide(n, e, msg.vx, msg.vy, depth)
            self._target_until = self.world.t_s + GUIDED_TIMEOUT_S
            return
        speed = self.speed_mps
        if use_vel:
            speed = math.hypot(msg.vx, msg.vy) or speed
            n, e = n + msg.vx * GUIDED_AHEAD_S, e + msg.vy * GUIDED_AHEAD_S
            self._target_until = self.world.t_s + GUIDED_TIMEOUT_S
        else:
            self._target_until = None
        lat, lon = self.fast.ned2ll(n, e)
        self.vehicle.steer([Waypoint(lat, lon, depth, speed)])

    def run_command(self, msg: Any) -> int:
        """ArduPilot's answers: arming, modes, missions, speed."""
        cmd = msg.command
        if cmd == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            if int(msg.param1) == 1:
                if not self.ekf_ready():
                    self.status("PreArm: EKF3 waiting for GPS config data", severity=3)
                    return mavlink.MAV_RESULT_FAILED
                self.is_armed = True
                self.status("Arming motors", severity=6)
            else:
                self.is_armed = False
                self.vehicle.halt()
                self.status("Disarming motors", severity=6)
            self.heartbeat()
            return mavlink.MAV_RESULT_ACCEPTED
        if cmd == mavlink.MAV_CMD_DO_SET_MODE:
            name = next((k for k, v in self.modes.items() if v == int(msg.param2)), None)
            return self._set_mode(name) if name else mavlink.MAV_RESULT_DENIED
        if cmd == mavlink.MAV_CMD_MISSION_START:
            if not self.is_armed:
                self.status("Mission start: not armed", severity=3)
                return mavlink.MAV_RESULT_FAILED
            self.current = 1
            return self._set_mode("AUTO")
        if cmd == mavlink.MAV_CMD_DO_SET_MISSION_CURRENT:
            self.current = max(1, int(msg.param1))
            if self.mode == "AUTO" and self.is_armed:
                self._fly_auto()
            self.mission_current()
            return mavlink.MAV_RESULT_ACCEPTED
        if cmd == mavlink.MAV_CMD_DO_CHANGE_SPEED:
            if msg.param2 > 0:
                self.speed_mps = float(msg.param2)
            return mavlink.MAV_RESULT_ACCEPTED
        if cmd in (mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,):
            return mavlink.MAV_RESULT_ACCEPTED
        if cmd == mavlink.MAV_CMD_GET_HOME_POSITION:
            self.home_position()
            return mavlink.MAV_RESULT_ACCEPTED
        return mavlink.MAV_RESULT_UNSUPPORTED

    # --- the clock ------------------------------------------------------------------------------
    def tick(self) -> None:
        """The pilot who takes over (test option), a GUIDED velocity that was not renewed,
        and the estimate's status once a second."""
        if self._target_until is not None and self.world.t_s > self._target_until:
            self._target_until = None
            if self.mode == "GUIDED":
                self.vehicle.halt()
        at = self.options.pilot_at_s
        if at is not None and not self.pilot_done and self.world.t_s >= at:
            self.pilot_done = True
            self.mode = "MANUAL"
            self.vehicle.halt()
            self.status("pilot: MANUAL (RC input)", severity=4)
            self.heartbeat()
        if self.world.t_s - self._last_status >= 1.0:
            self._last_status = self.world.t_s
            ready = self.ekf_ready()
            self.conn.mav.ekf_status_report_send(0x33F if ready else 0, 0, 0, 0, 0, 0)
            self.conn.mav.gps_raw_int_send(
                self._boot_ms() * 1000,
                6 if ready else 0,
                0,
                0,
                0,
                65535,
                65535,
                0,
                65535,
                10,
                h_acc=self.h_acc_mm if ready else 0,
            )

    def _fence_check(self) -> None:
        pass  # ArduPilot's fence is its own parameters' business, not the mission's


def serve_stub(
    params: Params,
    scenario: Scenario,
    url: str,
    options: StubOptions,
    log: Callable[[str], None] = print,
) -> SitlVehicle:
    """The stub of the options' personality, ready to :meth:`~SitlVehicle.run`."""
    cls = ArduPilotSitl if options.autopilot == "ardupilot" else SitlVehicle
    return cls(params, scenario, url, options, log)
