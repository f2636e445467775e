"""ArduPilot as it is (ArduSub on a BlueROV2, ArduRover on a boat), flown by ``fly``.

A vehicle is recognised from its HEARTBEAT: autopilot MAV_AUTOPILOT_ARDUPILOTMEGA with
type SUBMARINE is ArduSub; SURFACE_BOAT or GROUND_ROVER is ArduRover. Before a mission
``fly`` asks for the streams it needs (SET_MESSAGE_INTERVAL), waits for a usable
position estimate (EKF_STATUS_REPORT with an absolute horizontal position, GPS_RAW_INT
with a 3D fix), and arms (MAV_CMD_COMPONENT_ARM_DISARM; a refusal is quoted).

:class:`ArduPilotCommander` flies the planner's lists: a mission (exploration, sweep,
return) is uploaded with the mission protocol and flown in AUTO, ending on a
NAV_LOITER_UNLIM at its last point (the vehicle holds there, in AUTO, instead of
changing mode by itself); a steered stretch (approach, circumnavigation) is flown in
GUIDED with SET_POSITION_TARGET_GLOBAL_INT twice a second of the vehicle's time, so
the vehicle never stops: on ArduSub the point of the stretch nearest the vehicle with
the stretch's velocity there (a position alone is flown at a crawl, about 0.15 m/s: the
vehicle keeps planning to stop at it; a position ahead is flown faster than the velocity
says, see ``zenomission.planning.steering``); on ArduRover a velocity towards a point
``CARROT_S`` ahead (Rover refuses DO_CHANGE_SPEED in GUIDED and would drive at its
WP_SPEED). Both stop by themselves if the targets stop coming (3 s). The speed is set
with DO_CHANGE_SPEED once AUTO runs (ArduSub ignores a mission's own). On ArduSub depth
is a negative altitude (frame GLOBAL_RELATIVE_ALT_INT); a boat ignores it.

A mode that someone else sets (a pilot at the sticks, a failsafe) is the pilot taking
over: the commander stops commanding at once and says so (:attr:`failure`); it never
fights the pilot.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from zenomission.errors import ZenoError
from zenomission.geo import FastFrame
from zenomission.link.gcs import GroundLink, LinkError
from zenomission.link.mav import MISSION, Item, mavlink, mission_items
from zenomission.mission import Mission, Waypoint
from zenomission.params import Params
from zenomission.planning.command import CommandStats
from zenomission.planning.steering import (
    CARROT_S,
    LEAD_S,
    TARGET_PERIOD_S,
    point_ahead,
    stretch_done,
)

#: Target type masks: position and velocity (ignore acceleration, yaw, yaw rate), and
#: velocity only (ignore position too).
POSITION_VELOCITY = 0b110111000000
VELOCITY_ONLY = 0b110111000111
#: EKF_STATUS_REPORT flags of a usable horizontal position.
EKF_READY = mavlink.EKF_POS_HORIZ_ABS | mavlink.EKF_PRED_POS_HORIZ_ABS
#: After fly sets a mode, a different mode reported within this many seconds (wall) is
#: the old one still in flight, not a pilot.
MODE_GRACE_S = 3.0


@dataclass(frozen=True)
class Flavour:
    """What differs between ArduSub and ArduRover: name, mode numbers, the hold mode, and
    whether depth is flown."""

    name: str
    modes: dict[str, int]
    hold: str
    underwater: bool
    #: Steered by position and velocity (a vectored ROV), or by velocity alone (a boat).
    posvel: bool

    def mode_name(self, number: int) -> str:
        """The mode's name (``MODE 42`` for one this table does not know)."""
        return next((k for k, v in self.modes.items() if v == number), f"MODE {number}")


ARDUSUB = Flavour(
    "ArduSub",
    {
        "STABILIZE": 0,
        "ACRO": 1,
        "ALT_HOLD": 2,
        "AUTO": 3,
        "GUIDED": 4,
        "CIRCLE": 7,
        "SURFACE": 9,
        "POSHOLD": 16,
        "MANUAL": 19,
        "MOTOR_DETECT": 20,
        "SURFTRAK": 21,
    },
    "POSHOLD",
    True,
    True,
)
ARDUROVER = Flavour(
    "ArduRover",
    {
        "MANUAL": 0,
        "ACRO": 1,
        "STEERING": 3,
        "HOLD": 4,
        "LOITER": 5,
        "FOLLOW": 6,
        "SIMPLE": 7,
        "DOCK": 8,
        "CIRCLE": 9,
        "AUTO": 10,
        "RTL": 11,
        "SMART_RTL": 12,
        "GUIDED": 15,
        "INITIALISING": 16,
    },
    "HOLD",
    False,
    False,
)


def flavour_of(heartbeat: Any) -> Flavour | None:
    """ArduSub or ArduRover from a HEARTBEAT, or None if it is not an ArduPilot vehicle we fly."""
    if heartbeat is None or heartbeat.autopilot != mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA:
        return None
    if heartbeat.type == mavlink.MAV_TYPE_SUBMARINE:
        return ARDUSUB
    if heartbeat.type in (mavlink.MAV_TYPE_SURFACE_BOAT, mavlink.MAV_TYPE_GROUND_ROVER):
        return ARDUROVER
    return None


class ArduPilot:
    """One ArduPilot vehicle over a :class:`GroundLink`: streams, readiness, arming, modes.

    Feed it every message (:meth:`on_message`); ``say`` tells the operator what is going on.
    """

    def __init__(self, ground: GroundLink, flavour: Flavour, say: Callable[[str], None]) -> None:
        self.ground = ground
        self.flavour = flavour
        self.say = say
        self.mode: int | None = None
        self.armed = False
        self.ekf_flags = 0
        self.gps_fix = 0
        #: The horizontal accuracy (m) the vehicle claims for its GPS (GPS_RAW_INT h_acc),
        #: None until it says (0 in the message: unknown).
        self.h_acc_m: float | None = None
        self.mission_current = -1
        self.reached: set[int] = set()
        #: After a new mission, MISSION_CURRENT still in flight belongs to the old one: the
        #: new one counts from the first report of its start (item 1 or 2).
        self.restarting = False
        self.mission_count = 0

    @property
    def mode_name(self) -> str:
        """The vehicle's mode as last heard."""
        return self.flavour.mode_name(self.mode) if self.mode is not None else "UNKNOWN"

    def on_message(self, msg: Any) -> None:
        """Book-keep what the vehicle says about itself."""
        kind = msg.get_type()
        if kind == "HEARTBEAT" and msg.type != mavlink.MAV_TYPE_GCS:
            self.mode = msg.custom_mode
            self.armed = bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        elif kind == "EKF_STATUS_REPORT":
            self.ekf_flags = msg.flags
        elif kind == "GPS_RAW_INT":
            self.gps_fix = msg.fix_type
            h_acc = getattr(msg, "h_acc", 0)
            if h_acc:
                self.h_acc_m = h_acc / 1000.0
        elif kind == "MISSION_CURRENT":
            # total: the items on the vehicle, without the home slot on ArduPilot (MAVLink
            # says either may be), 0 if not supported.
            total = getattr(msg, "total", 0)
            ours = total in (0, self.mission_count, self.mission_count - 1)
            if self.restarting and (msg.seq > 2 or not ours):
                return
            self.restarting = False
            self.mission_current = msg.seq
        elif kind == "MISSION_ITEM_REACHED" and not self.restarting:
            self.reached.add(msg.seq)

    def new_mission(self, count: int) -> None:
        """A mission of ``count`` items was just uploaded: forget the old one's progress."""
        self.mission_count = count
        self.reached.clear()
        self.mission_current = -1
        self.restarting = True

    def request_streams(self) -> None:
        """Ask for the messages the planner needs, at rates in the vehicle's time."""
        for msg_id, hz in (
            (mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 10),
            (mavlink.MAVLINK_MSG_ID_ATTITUDE, 10),
            (mavlink.MAVLINK_MSG_ID_EKF_STATUS_REPORT, 1),
            (mavlink.MAVLINK_MSG_ID_GPS_RAW_INT, 1),
            (mavlink.MAVLINK_MSG_ID_MISSION_CURRENT, 2),
            (mavlink.MAVLINK_MSG_ID_SYS_STATUS, 1),
        ):
            try:
                self.ground.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1e6 / hz)
            except LinkError as exc:
                self.say(f"fly: the vehicle did not set a stream rate ({exc}); using its defaults")

    def ready(self) -> str | None:
        """None when the position estimate is usable, else what is still missing."""
        missing = []
        if self.ekf_flags & EKF_READY != EKF_READY:
            missing.append(f"an EKF position (EKF_STATUS_REPORT flags {self.ekf_flags:#06x})")
        if self.gps_fix < 3:
            missing.append(f"a 3D GPS fix (fix_type {self.gps_fix})")
        return " and ".join(missing) or None

    def wait_ready(self, timeout_s: float, pump: Callable[[float], None]) -> None:
        """Wait (at most ``timeout_s`` s of wall time) for a usable position estimate, saying
        what it waits for every ten seconds; ``pump(s)`` reads messages for ``s`` seconds."""
        deadline = time.monotonic() + timeout_s
        next_say = 0.0
        while (missing := self.ready()) is not None:
            now = time.monotonic()
            if now > deadline:
                raise ZenoError(
                    f"{self.flavour.name}: no usable position after {timeout_s:g} s: waiting for {missing}"
                )
            if now >= next_say:
                self.say(f"fly: {self.flavour.name}: waiting for {missing}")
                next_say = now + 10.0
            pump(0.2)

    def arm(self) -> None:
        """Arm; a refusal is a :class:`LinkError` quoting the vehicle."""
        if self.armed:
            return
        self.ground.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        self.armed = True

    def disarm(self) -> None:
        """Disarm (the vehicle must be holding)."""
        self.ground.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0)
        self.armed = False

    def set_mode(self, name: str) -> None:
        """Switch to mode ``name`` (MAV_CMD_DO_SET_MODE, custom mode)."""
        self.ground.command(
            mavlink.MAV_CMD_DO_SET_MODE,
            mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
            self.flavour.modes[name],
        )
        self.mode = self.flavour.modes[name]


def accuracy_warning(params: Params, vehicle: str, h_acc_m: float | None) -> str | None:
    """A warning when the vehicle claims its position less well (``h_acc_m``, m) than the
    clearance the parameters keep from the border (``border_clearance`` +
    ``nav_uncertainty_m``); None when it does not, or claims nothing."""
    if h_acc_m is None or h_acc_m <= params.clearance_m + 1e-9:
        return None
    more = math.ceil(10 * (h_acc_m - params.border_clearance_m)) / 10
    return (
        f"{params.source}: nav_uncertainty_m: {vehicle} claims its horizontal position to "
        f"{h_acc_m:.1f} m (GPS_RAW_INT h_acc), more than the {params.clearance_m:g} m kept "
        f"from the border: the vehicle may leave the area (nav_uncertainty_m: {more:g} or more)"
    )


class ArduPilotCommander:
    """The :class:`~zenomission.planning.command.Commander` of an ArduPilot vehicle."""

    def __init__(
        self,
        vehicle: ArduPilot,
        fast: FastFrame,
        home_ll_deg: Callable[[], tuple[float, float]],
        here: Callable[[], tuple[float, float] | None],
        log: Callable[[str], None],
    ) -> None:
        self.vehicle = vehicle
        self.ground = vehicle.ground
        self.fast = fast
        self.home_ll_deg = home_ll_deg
        self.here = here
        self.log = log
        self.stats = CommandStats()
        self.failure: str | None = None
        self.pending: tuple[Waypoint, ...] | None = None
        self.steer = False
        self.flying: tuple[Waypoint, ...] = ()
        self.flying_steer = False
        self.asked_t = 0.0
        self.t_s = 0.0
        self._mode_set_wall = 0.0
        self._expected: str | None = None
        self._loiter_seq = -1
        self._stretch: np.ndarray | None = None  # (k, 2) NED of the steered stretch
        self._next_target_t = 0.0
        self._steer_done = False
        self._kinds: list[bool] = []  # steered or not, for each replacement
        self._speed = 0.5
        self._depth = 0.0

    # --- the Commander interface -------------------------------------------------------------
    @property
    def busy(self) -> bool:
        """True while a list is on its way."""
        return self.pending is not None

    @property
    def completed(self) -> bool:
        """The vehicle has flown the current list to its end."""
        if self.pending is not None or not self.flying or self.failure:
            return False
        if self.flying_steer:
            return self._steer_done
        return (
            self.vehicle.mission_current >= self._loiter_seq
            or (self._loiter_seq - 1) in self.vehicle.reached
        )

    @property
    def stalled(self) -> bool:
        """False: an autopilot taken out of AUTO or GUIDED is the link's to handle (it says
        why in :attr:`failure`), not a list to re-plan from where the vehicle stands."""
        return False

    def state_name(self) -> str:
        """The vehicle's mode, for the log."""
        return self.vehicle.mode_name

    def replace(self, waypoints: Sequence[Waypoint], steer: bool = False) -> None:
        """Fly ``waypoints``: steered in GUIDED, or as an AUTO mission."""
        self.pending = tuple(waypoints)
        self.steer = steer
        self.asked_t = self.t_s

    def replace_cost_s(self) -> float:
        """Vehicle seconds (s) from asking for a list to flying it."""
        steered = [
            b - a for (a, b), s in zip(self.stats.replacements, self._kinds, strict=True) if s
        ][-8:]
        return sum(steered) / len(steered) if steered else 0.1

    def notice_s(self) -> float:
        """A GUIDED target is replaced on the fly: ask a replacement's cost (s) ahead."""
        return self.replace_cost_s()

    def lead_m(self, speed_mps: float) -> float:
        """How far ahead (m) the GUIDED target goes."""
        return (LEAD_S if self.vehicle.flavour.posvel else CARROT_S) * speed_mps

    def step(self, t_s: float) -> None:
        """Send what is due at vehicle time ``t_s`` (s)."""
        self.t_s = max(self.t_s, t_s)
        if self.failure is not None:
            return
        self._watch_mode()
        if self.failure is not None:
            return
        if self.pending is not None:
            try:
                if self.steer:
                    self._start_stretch(self.pending)
                else:
                    self._start_mission(self.pending)
            except LinkError as exc:
                self.log(f"refused: {exc}")
                self.stats.refusals += 1
                if self.stats.refusals >= 5 and not self.stats.replacements:
                    self.failure = f"the vehicle refuses to fly: {exc}"
                return
            self.stats.replacements.append((self.asked_t, self.t_s))
            self._kinds.append(self.steer)
            self.flying, self.flying_steer = self.pending, self.steer
            self.pending = None
        if self.flying_steer and self._stretch is not None:
            self._steer()

    # --- the pilot -------------------------------------------------------------------------------
    def _watch_mode(self) -> None:
        if self._expected is None or self.vehicle.mode is None:
            return
        expected = self.vehicle.flavour.modes[self._expected]
        if (
            self.vehicle.mode != expected
            and time.monotonic() - self._mode_set_wall
            > MODE_GRACE_S / max(1.0, self.ground.rate) + 3 * self.ground.srtt_wall_s
        ):
            self.failure = (
                f"the pilot took over: the vehicle is in {self.vehicle.mode_name}, "
                f"not the {self._expected} fly set; fly stopped commanding"
            )
            self.log(self.failure)

    def _set_mode(self, name: str) -> None:
        if self.vehicle.mode == self.vehicle.flavour.modes[name] and self._expected == name:
            return
        self.vehicle.set_mode(name)
        self._expected = name
        self._mode_set_wall = time.monotonic()
        self.stats.commands += 1
        self.log(f"mode {name}")

    def hold(self) -> None:
        """Stop where the vehicle is: the hold mode (POSHOLD on Sub, HOLD on Rover)."""
        self._set_mode(self.vehicle.flavour.hold)

    # --- missions (AUTO) ------------------------------------------------------------------------
    def _items(self, waypoints: Sequence[Waypoint]) -> list[Item]:
        """The mission as ``mission_items`` writes it (home, speed, waypoints), then a LOITER_UNLIM at the
        last waypoint so that the vehicle holds there; a boat flies every waypoint at 0 m."""
        if not self.vehicle.flavour.underwater:
            waypoints = [replace(w, depth_m=0.0) for w in waypoints]
        last = waypoints[-1]
        mission = Mission("fly", tuple(waypoints), self.home_ll_deg(), last.ll, ())
        items = mission_items(mission)
        items.append(
            Item(
                len(items),
                mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                mavlink.MAV_CMD_NAV_LOITER_UNLIM,
                0,
                1,
                0,
                0,
                0,
                0,
                round(last.lat_deg * 1e7),
                round(last.lon_deg * 1e7),
                items[-1].z,  # the last waypoint's altitude
            )
        )
        return items

    def _start_mission(self, waypoints: Sequence[Waypoint]) -> None:
        items = self._items(waypoints)
        self.ground.upload_items(items, MISSION)
        self.stats.uploads += 1
        self.stats.upload_times.append((self.t_s, False))
        self.log(f"upload {len(waypoints)} waypoints (AUTO mission of {len(items)} items)")
        self._loiter_seq = len(items) - 1
        self.vehicle.new_mission(len(items))
        self.ground.command(mavlink.MAV_CMD_DO_SET_MISSION_CURRENT, 1)
        self._stretch = None
        if self._expected != "AUTO" or self.vehicle.mode != self.vehicle.flavour.modes["AUTO"]:
            self._set_mode("AUTO")
        self._speed = waypoints[0].speed_mps
        try:
            self.ground.command(mavlink.MAV_CMD_DO_CHANGE_SPEED, 1, self._speed, -1)
        except LinkError as exc:
            self.log(f"the vehicle keeps its own AUTO speed ({exc})")

    # --- stretches (GUIDED) ----------------------------------------------------------------------
    def _start_stretch(self, waypoints: Sequence[Waypoint]) -> None:
        pts = [self.fast.ll2ned(*w.ll) for w in waypoints]
        here = self.here()
        if here is not None:
            pts = [self.fast.ll2ned(*here), *pts]
        self._stretch = np.asarray(pts, dtype=float)
        self._speed = waypoints[0].speed_mps
        self._depth = waypoints[0].depth_m
        self._steer_done = False
        self.stats.upload_times.append((self.t_s, True))
        self.stats.uploads += 1
        if self._expected != "GUIDED" or self.vehicle.mode != self.vehicle.flavour.modes["GUIDED"]:
            self._set_mode("GUIDED")
        self._next_target_t = 0.0
        self._steer(force=True)

    def _steer(self, force: bool = False) -> None:
        """Send the stretch's target, twice a second (see the module docstring)."""
        here = self.here()
        stretch = self._stretch
        if here is None or stretch is None:
            return
        pos = np.asarray(self.fast.ll2ned(*here))
        if stretch_done(stretch, pos):
            self._steer_done = True
        if not force and self.t_s < self._next_target_t:
            return
        msg_bytes = 65
        if not force and not self.ground.uplink.room(msg_bytes):
            return  # over the uplink budget: the next target will do
        self._next_target_t = self.t_s + TARGET_PERIOD_S
        flavour = self.vehicle.flavour
        if flavour.posvel:
            target, tangent = point_ahead(stretch, pos, self._speed * LEAD_S)
            vn, ve = self._speed * tangent
            mask = POSITION_VELOCITY
        else:
            target, _ = point_ahead(stretch, pos, self._speed * CARROT_S)
            towards = target - pos
            dist = max(float(np.hypot(*towards)), 1e-6)
            vn, ve = self._speed * towards / dist
            mask = VELOCITY_ONLY
        lat, lon = self.fast.ned2ll(float(target[0]), float(target[1]))
        alt = -self._depth if flavour.underwater else 0.0
        ts, tc = self.ground.target
        self.ground.conn.mav.set_position_target_global_int_send(
            0,
            ts,
            tc,
            mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            mask,
            round(lat * 1e7),
            round(lon * 1e7),
            alt,
            float(vn),
            float(ve),
            0,
            0,
            0,
            0,
            0,
            0,
        )
