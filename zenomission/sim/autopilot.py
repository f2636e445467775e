"""The simulator's own ArduPilot (``simulate --autopilot ardupilot``): the planner's lists
flown as ``fly`` commands an ArduPilot vehicle (:mod:`zenomission.link.ardupilot`) and as
the ``sitl --autopilot ardupilot`` stub flies them, over the scenario's link model.

A mission (exploration, sweep, return) goes up with the MAVLink mission protocol (a round
trip per item, a lost exchange costing the vehicle's re-request time: see
:func:`~zenomission.sim.link.mission_transfer_s`), then the ground station sets the
mission's first item, AUTO if needed and the speed, a command each (a round trip, and a
retry after ``COMMAND_RETRY_S`` for each loss); the vehicle flies it from the first of
these that reaches it. The ground station waits for all that (``busy``), and the vehicle
goes on meanwhile with what it was doing: a GUIDED target is followed for
``GUIDED_TIMEOUT_S``, then the vehicle stops.

A steered stretch (approach, circumnavigation) is flown in GUIDED: twice a second of
simulated time, a target on the stretch from the reported position (the nearest point
with the stretch's velocity for a vectored sub, a velocity towards a point ``CARROT_S``
ahead for a boat: :mod:`zenomission.planning.steering`) leaves for the vehicle, half a
round trip away, or is lost. The vehicle never stops between stretches: Zeno's mission manager
charges pause, delete, upload and start for every replacement; an autopilot in GUIDED
takes the next target on the fly.

What the vehicle does with a target is the ``sitl`` stub's ArduPilot: a sub follows the
position and velocity as ArduSub's position controller does
(:meth:`~zenomission.sim.vehicle.Vehicle.guide`), a boat flies a velocity as a point
``GUIDED_AHEAD_S`` of travel ahead; its waypoint navigation is the stub's
(:mod:`zenomission.sim.vehicle`: with ``waypoint_stop`` every AUTO leg ends at rest, as
ArduSub's), steering its velocity over ground against the current (``holds_track``), as
an autopilot's position controller does. There is no arming, mode refusal or pilot here: those are ``fly``'s to meet.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from zenomission.geo import FastFrame
from zenomission.mission import Waypoint
from zenomission.planning.command import CommandStats
from zenomission.planning.steering import (
    CARROT_S,
    LEAD_S,
    TARGET_PERIOD_S,
    point_ahead,
    stretch_done,
)
from zenomission.sim.link import LinkModel, mission_transfer_s
from zenomission.sim.vehicle import Vehicle

#: A GUIDED velocity is flown as a point this far ahead (s of travel); a velocity target
#: not renewed for GUIDED_TIMEOUT_S (s) is dropped and the vehicle stops, as ArduSub's.
GUIDED_AHEAD_S = 3.0
GUIDED_TIMEOUT_S = 3.0
#: A command not acknowledged is sent again after this long (s, or three round trips).
COMMAND_RETRY_S = 1.0
#: The frames: a vectored sub is steered by position and velocity, a boat by velocity.
FRAMES = ("sub", "boat")


class SimAutopilot:
    """An ArduPilot vehicle as the planner's :class:`~zenomission.planning.command.Commander`
    and as the run loop's link (:meth:`next_due`, :meth:`deliver`, :meth:`state`).

    ``here()`` is the reported position (NED m), which the ground station steers from;
    ``now()`` the simulated time (s); ``log(text)`` records what the ground station says.
    """

    def __init__(
        self,
        vehicle: Vehicle,
        fast: FastFrame,
        model: LinkModel,
        rng: np.random.Generator,
        now: Callable[[], float],
        here: Callable[[], tuple[float, float]],
        log: Callable[[str], None],
        frame: str = "sub",
    ) -> None:
        if frame not in FRAMES:
            raise ValueError(f"frame {frame!r}: one of {', '.join(FRAMES)}")
        self.vehicle = vehicle
        vehicle.holds_track = True  # ArduPilot's position controller allows for the current
        self.fast = fast
        self.model = model
        self.rng = rng
        self.now = now
        self.here = here
        self.log = log
        self.posvel = frame == "sub"
        self.stats = CommandStats()
        self.failure: str | None = None
        #: The mode the vehicle is in (as the ground station set it).
        self.mode = "MANUAL"
        self.t_s = 0.0
        self.pending: tuple[Waypoint, ...] | None = None
        self.steer = False
        self.asked_t = 0.0
        self._ready_t = 0.0  # when the ground station is done with the pending list
        self.flying: tuple[Waypoint, ...] = ()
        self.flying_steer = False
        self._stretch: np.ndarray | None = None
        self._steer_done = False
        self._speed = 0.5
        self._depth = 0.0
        self._next_target_t = 0.0
        self._target_until: float | None = None
        self._mission_in = False  # the AUTO mission flown has reached the vehicle
        self._queue: list[tuple[float, int, int, str, Any]] = []
        self._seq = 0
        #: Each list replaces the last: what is still on its way for an earlier one (a
        #: mission whose upload a stretch cut short, its targets) is dropped on arrival.
        self._list = 0

    # --- the Commander interface -------------------------------------------------------------
    @property
    def busy(self) -> bool:
        """True while the ground station is sending a list."""
        return self.pending is not None

    @property
    def completed(self) -> bool:
        """The vehicle has flown the current list to its end."""
        if self.pending is not None or not self.flying:
            return False
        if self.flying_steer:
            return self._steer_done
        v = self.vehicle
        return self._mission_in and v.index >= len(v.mission)

    @property
    def stalled(self) -> bool:
        """False: nobody else commands this vehicle."""
        return False

    def state_name(self) -> str:
        """The vehicle's mode, for the log."""
        return self.mode

    def state(self) -> str:
        """The vehicle's mode (what the navigation status carries)."""
        return self.mode

    def replace(self, waypoints: Sequence[Waypoint], steer: bool = False) -> None:
        """Fly ``waypoints``: steered in GUIDED, or as an AUTO mission."""
        self.pending = tuple(waypoints)
        self.steer = steer
        self.asked_t = self.t_s
        self._ready_t = math.inf  # worked out at the next step

    def replace_cost_s(self) -> float:
        """Vehicle seconds (s) from asking for a stretch to flying it (measured; 0.1 before
        any)."""
        steered = [
            b - a for (a, b), s in zip(self.stats.replacements, self._kinds(), strict=True) if s
        ][-8:]
        return sum(steered) / len(steered) if steered else 0.1

    def notice_s(self) -> float:
        """A GUIDED target is replaced on the fly: ask a replacement's cost (s) ahead."""
        return self.replace_cost_s()

    def lead_m(self, speed_mps: float) -> float:
        """How far ahead (m) the GUIDED target goes."""
        return (LEAD_S if self.posvel else CARROT_S) * speed_mps

    def hold(self) -> None:
        """Stop where the vehicle is (POSHOLD, HOLD)."""
        self.mode = "HOLD"
        self._stretch = None
        self._send(self.t_s, "halt", None)

    def step(self, t_s: float) -> None:
        """Send what is due at ``t_s`` (s): the pending list's commands, the next target."""
        self.t_s = max(self.t_s, t_s)
        if self.pending is not None:
            if self._ready_t == math.inf:
                self._begin(self.pending)
            if self.t_s >= self._ready_t:
                self.stats.replacements.append((self.asked_t, self._ready_t))
                self.stats.upload_times.append((self.asked_t, self.steer))
                self.flying, self.flying_steer = self.pending, self.steer
                self.pending = None
        if self.flying_steer and self._stretch is not None and self.pending is None:
            self._steer_now()

    # --- the link's clock ---------------------------------------------------------------------
    def next_due(self) -> float:
        """Simulated time (s) of the next delivery to the vehicle (inf if none)."""
        return self._queue[0][0] if self._queue else math.inf

    def deliver(self, t_s: float) -> None:
        """Deliver to the vehicle what is due at ``t_s``; drop a GUIDED target not renewed."""
        while self._queue and self._queue[0][0] <= t_s + 1e-12:
            _, _, of_list, kind, payload = heapq.heappop(self._queue)
            v = self.vehicle
            if kind != "halt" and of_list != self._list:
                continue
            if kind == "target":
                wp, until = payload
                v.steer([wp])
                self._target_until = until
            elif kind == "guide":
                *target, until = payload
                v.guide(*target)
                self._target_until = until
            elif kind == "auto":
                v.steer(list(payload), 0, steered=False)
                self._target_until = None
                self._mission_in = True
            else:
                v.halt()
                self._target_until = None
        if self._target_until is not None and t_s > self._target_until:
            self._target_until = None
            self.vehicle.halt()

    # --- inside --------------------------------------------------------------------------------
    def _kinds(self) -> list[bool]:
        return [s for _, s in self.stats.upload_times]

    def _lost(self) -> bool:
        return self.model.loss > 0 and bool(self.rng.random() < self.model.loss)

    def _send(self, t_s: float, kind: str, payload: Any) -> None:
        """Something sent at ``t_s`` (s) that reaches the vehicle half a round trip later."""
        self._seq += 1
        heapq.heappush(
            self._queue, (t_s + self.model.rtt_s / 2, self._seq, self._list, kind, payload)
        )

    def _command_s(self) -> float:
        """Seconds (s) a command takes to be acknowledged, retries included."""
        rtt = self.model.rtt_s
        t_s = rtt
        while self._lost() or self._lost():  # the command or its acknowledgement
            t_s += max(COMMAND_RETRY_S, 3.0 * rtt)
        return t_s

    def _begin(self, waypoints: tuple[Waypoint, ...]) -> None:
        """Work out when the ground station is done with ``waypoints`` and what reaches the
        vehicle when."""
        t = self.t_s
        self._list += 1
        self.stats.uploads += 1
        if self.steer:
            self._stretch = np.asarray(
                [self.here(), *(self.fast.ll2ned(*w.ll) for w in waypoints)], dtype=float
            )
            self._speed = waypoints[0].speed_mps
            self._depth = waypoints[0].depth_m
            self._steer_done = False
            if self.mode != "GUIDED":
                t += self._command_s()
                self.stats.commands += 1
                self.mode = "GUIDED"
                self.log("mode GUIDED")
            self._ready_t = t
            self._next_target_t = t
            return
        self._stretch = None
        # Home, DO_CHANGE_SPEED, the waypoints, the final loiter: as fly uploads them.
        t += mission_transfer_s(len(waypoints) + 3, self.model.rtt_s, self._lost)
        self.log(f"upload {len(waypoints)} waypoints (AUTO mission of {len(waypoints) + 3} items)")
        self._mission_in = False
        # DO_SET_MISSION_CURRENT 1 (in AUTO the vehicle flies the new mission from then),
        # AUTO if it is not, DO_CHANGE_SPEED.
        t += self._command_s()
        self._send(t - self.model.rtt_s, "auto", waypoints)  # acknowledged at t
        if self.mode != "AUTO":
            t += self._command_s()
            self.mode = "AUTO"
            self.log("mode AUTO")
        t += self._command_s()
        self.stats.commands += 3
        self._ready_t = t

    def _steer_now(self) -> None:
        """The stretch's next target, twice a second (see the module docstring)."""
        stretch = self._stretch
        assert stretch is not None
        pos = np.asarray(self.here(), dtype=float)
        if stretch_done(stretch, pos):
            self._steer_done = True
        if self.t_s < self._next_target_t:
            return
        self._next_target_t = self.t_s + TARGET_PERIOD_S
        if self._lost():
            return
        speed = self._speed
        until = self.t_s + self.model.rtt_s / 2 + GUIDED_TIMEOUT_S
        if self.posvel:
            # Half a round trip on its way up, the target is as far on as the vehicle went
            # meanwhile: ArduSub SITL was not slowed by its targets' age (see GUIDED_POS_P).
            ahead = speed * (LEAD_S + self.model.rtt_s / 2)
            target, tangent = point_ahead(stretch, pos, ahead)
            vn, ve = speed * tangent
            guide = (float(target[0]), float(target[1]), float(vn), float(ve), self._depth)
            self._send(self.t_s, "guide", (*guide, until))
            return
        target, _ = point_ahead(stretch, pos, speed * CARROT_S)
        towards = target - pos
        unit = towards / max(float(np.hypot(*towards)), 1e-6)
        # A velocity alone: flown from where the vehicle believes it is.
        aim = pos + speed * unit * GUIDED_AHEAD_S
        lat, lon = self.fast.ned2ll(float(aim[0]), float(aim[1]))
        self._send(self.t_s, "target", (Waypoint(lat, lon, 0.0, speed), until))
