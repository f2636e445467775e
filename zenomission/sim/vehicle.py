"""The vehicle stub: the mission manager's state machine and a unicycle that flies waypoints.

Mission manager (the report's, exactly)::

    IDLE -upload-> READY -start-> RUNNING -pause-> PAUSED -delete-> IDLE
    RUNNING -> COMPLETED after the last waypoint;  COMPLETED -delete-> IDLE
    PAUSED -start-> RUNNING (resumes at the same waypoint)

Any other command in a state raises :class:`CommandRefused` (and the refusal is logged
by whoever catches it); nothing is silently accepted.

Motion: a unicycle in NED metres. The heading turns towards the active waypoint at a
rate ``k_heading * error`` bounded by ``max_turn_rate_dps`` (Zeno turns on the spot
slowly: 20 deg/s); the speed target is the waypoint's speed times ``max(0, cos(error))``
(so the vehicle turns on the spot when the waypoint is behind it) and the speed follows
it with acceleration bounded by ``max_accel_mps2``. A waypoint is reached within
``accept_radius_m`` (1 m). Depth follows the waypoint's depth at ``vertical_speed_mps``.

Water that moves (``current_ne_mps``, m/s north, east) sets the vehicle: its velocity
over ground is its velocity through the water plus the current, in every state (the
stub has no station keeping: a paused vehicle drifts).

A vehicle whose model has ``stop_at_waypoints`` (ArduSub in AUTO: its waypoint navigation
plans every leg of a mission to end at rest) flies a mission as an autopilot that holds
its track over ground: heading so that its velocity over ground points at the waypoint,
the current allowed for, and braking at ``max_accel_mps2`` to reach it, within
``STOP_RADIUS_M``, at rest; a steered list (an autopilot's GUIDED targets) is flown
through as Zeno flies. A GUIDED position-and-velocity target (:meth:`Vehicle.guide`, a
vectored ArduSub) is followed as ArduSub's position controller does: the velocity over
ground is the target's plus ``GUIDED_POS_P`` x the position error, turned at the
acceleration limit in any direction (a vectored frame need not head where it goes).
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Final

import numpy as np
from mypy_extensions import mypyc_attr

from zenomission.errors import CommandRefused
from zenomission.geo import FloatArray
from zenomission.mission import Waypoint


class State(enum.Enum):
    """Mission-manager states, with the names the vehicle publishes."""

    IDLE = "IDLE"
    READY = "READY"
    RUNNING = "RUNNING"
    PAUSED = "PAUSED"
    COMPLETED = "COMPLETED"


#: command -> {state it is legal in: state it leads to}
TRANSITIONS: Final[dict[str, dict[State, State]]] = {
    "upload": {State.IDLE: State.READY},
    "start": {State.READY: State.RUNNING, State.PAUSED: State.RUNNING},
    "pause": {State.RUNNING: State.PAUSED},
    "delete": {State.PAUSED: State.IDLE, State.COMPLETED: State.IDLE},
}


_PI: Final = math.pi
_TWO_PI: Final = 2 * math.pi

#: A vehicle that stops at its waypoints reaches one within this (m), at this speed (m/s).
STOP_RADIUS_M: Final = 0.3
CREEP_MPS: Final = 0.05
#: A GUIDED target's position error is closed at this rate (1/s), the vehicle going at
#: most GUIDED_OVERSPEED x the target's speed. Measured, not ArduSub's PSC_POSXY_P (2.5,
#: under its input shaping): targets 0.3 s and 1 s of travel ahead took ArduSub SITL round
#: a patch at 0.64 and 0.83 m/s for 0.5 commanded (0.55 with none): 0.6 m/s per m ahead.
GUIDED_POS_P: Final = 0.6
GUIDED_OVERSPEED: Final = 2.0
#: ... at this multiple of the vehicle's acceleration (ArduSub SITL turned at up to
#: 0.43 m/s2 going round a patch in GUIDED, where its AUTO legs brake at 0.2).
GUIDED_ACCEL_FACTOR: Final = 2.0


@dataclass(frozen=True)
class VehicleModel:
    """Motion limits of the stub (defaults: Zeno on the surface)."""

    max_turn_rate_dps: float = 20.0
    k_heading: float = 1.5  # 1/s: turn-rate command per radian of heading error
    max_accel_mps2: float = 0.25
    accept_radius_m: float = 1.0
    vertical_speed_mps: float = 0.2
    #: Comes to rest at every waypoint of a list that is not steered (ArduSub's AUTO).
    stop_at_waypoints: bool = False

    def wander_bound_m(self, speed_mps: float, step_s: float) -> float:
        """How far (m) the vehicle can stray, in still water, from the line through where
        it starts and the waypoints it flies, moving at up to ``speed_mps`` (m/s) in steps
        of ``step_s`` (s): two turning radii at the turn rate (a U-turn onto a leg), the
        braking distance, the acceptance radius (a leg is started from anywhere within it
        of its waypoint) and two steps' travel, with a quarter more and 0.2 m for what the
        sum leaves out. Random flights stray at most about two thirds of the sum
        (tests/test_sim_vehicle.py)."""
        turn_m = speed_mps / math.radians(self.max_turn_rate_dps)
        brake_m = speed_mps * speed_mps / (2.0 * self.max_accel_mps2)
        step_m = 2.0 * speed_mps * step_s
        return 1.25 * (2.0 * turn_m + brake_m + self.accept_radius_m + step_m) + 0.2


def wrap_pi(angle_rad: float) -> float:
    """Angle wrapped to [-pi, pi)."""
    return (angle_rad + _PI) % _TWO_PI - _PI


#: A heading this close (rad) to the waypoint's is flown as a straight line by the
#: planner's model flights (see :meth:`Vehicle.straight_steps`).
STRAIGHT_ERR_RAD: Final = 1e-11


# Tests and users make vehicles that refuse or misbehave by subclassing it (see setup.py).
@mypyc_attr(allow_interpreted_subclasses=True)
class Vehicle:
    """The stub: mission manager + unicycle in NED metres at the work area's origin.

    Waypoints arrive as :class:`Waypoint` (lat, lon) and are converted once, at upload,
    with ``to_ned``. ``on_reached(index)`` is called when a waypoint is reached.
    """

    def __init__(
        self,
        to_ned: Callable[[float, float], tuple[float, float]],
        n_m: float,
        e_m: float,
        yaw_rad: float = 0.0,
        model: VehicleModel | None = None,
    ) -> None:
        self.to_ned = to_ned
        self.model = model or VehicleModel()
        self._rmax = math.radians(self.model.max_turn_rate_dps)
        self.n, self.e, self.yaw, self.speed, self.depth = n_m, e_m, yaw_rad, 0.0, 0.0
        self.state = State.IDLE
        self.state_name = self.state.value
        self.mission: list[tuple[float, float, Waypoint]] = []
        self.index = 0
        #: Whether the list flown now is reached at rest, waypoint by waypoint.
        self.stopping = False
        self.on_reached: Callable[[int], None] | None = None
        self.on_state: Callable[[State, State], None] | None = None
        #: The water's current (m/s north, east).
        self.current_ne_mps: tuple[float, float] = (0.0, 0.0)
        #: The error (m north, east) of the vehicle's own navigation: it steers for its
        #: waypoints as if it were this far from where it is, as an autopilot steers by
        #: its own estimate (a GPS offset moves its whole track with it).
        self.nav_dn_m = 0.0
        self.nav_de_m = 0.0
        #: Steers its velocity over ground, the current allowed for, as an autopilot's
        #: position controller does (ArduPilot in AUTO and GUIDED); Zeno heads through the
        #: water and is set by it.
        self.holds_track = False
        #: A GUIDED position-and-velocity target (ArduSub's vectored frame): where the
        #: target is (NED m, as the vehicle's navigation has it; it moves on with the
        #: velocity), its velocity (m/s north, east), the depth (m); None when not guided.
        self.guided: list[float] | None = None

    # --- the mission manager ------------------------------------------------------
    def _go(self, command: str) -> None:
        legal = TRANSITIONS[command]
        if self.state not in legal:
            raise CommandRefused(command, self.state)
        old, self.state = self.state, legal[self.state]
        self.state_name = self.state.value
        if self.on_state:
            self.on_state(old, self.state)

    def upload(self, waypoints: Sequence[Waypoint], steered: bool = False) -> None:
        """IDLE -> READY with a new mission (refused if empty or in another state); a
        ``steered`` one is flown through even by a vehicle that stops at waypoints."""
        if not waypoints:
            raise CommandRefused("upload of an empty mission", self.state)
        if self.state is not State.IDLE:
            raise CommandRefused("upload", self.state)
        self.mission = [(*self.to_ned(w.lat_deg, w.lon_deg), w) for w in waypoints]
        self.index = 0
        self.stopping = self.model.stop_at_waypoints and not steered
        self._go("upload")

    def start(self) -> None:
        """READY -> RUNNING, or PAUSED -> RUNNING (resume)."""
        self._go("start")

    def pause(self) -> None:
        """RUNNING -> PAUSED: hold position."""
        self._go("pause")

    def delete(self) -> None:
        """PAUSED or COMPLETED -> IDLE: drop the mission."""
        self._go("delete")
        self.mission = []
        self.index = 0

    # --- an autopilot's own control (the ArduPilot stub), besides the mission manager ---
    def steer(self, waypoints: Sequence[Waypoint], index: int = 0, steered: bool = True) -> None:
        """Fly ``waypoints`` from ``index`` on, whatever the manager's state (an autopilot in
        GUIDED, or with ``steered`` False in AUTO); the vehicle holds at the last one (state
        COMPLETED)."""
        self.mission = [(*self.to_ned(w.lat_deg, w.lon_deg), w) for w in waypoints]
        self.index = index
        self.guided = None
        self.stopping = self.model.stop_at_waypoints and not steered
        old, self.state = (
            self.state,
            State.RUNNING if index < len(self.mission) else State.COMPLETED,
        )
        self.state_name = self.state.value
        if self.on_state and old is not self.state:
            self.on_state(old, self.state)

    def halt(self) -> None:
        """Stop flying (an autopilot's hold or manual mode): slow down and stand."""
        self.mission = []
        self.index = 0
        self.guided = None
        old, self.state = self.state, State.COMPLETED
        self.state_name = self.state.value
        if self.on_state and old is not self.state:
            self.on_state(old, self.state)

    def guide(self, n_m: float, e_m: float, vn_mps: float, ve_mps: float, depth_m: float) -> None:
        """Follow a GUIDED position (NED m, in the vehicle's own navigation) moving at a
        velocity (m/s north, east) at ``depth_m``, as ArduSub's position controller in its
        vectored frame does (see :meth:`_guided_velocity`), until told otherwise (state
        RUNNING)."""
        self.mission = []
        self.index = 0
        self.stopping = False
        self.guided = [n_m, e_m, vn_mps, ve_mps, depth_m]
        old, self.state = self.state, State.RUNNING
        self.state_name = self.state.value
        if self.on_state and old is not self.state:
            self.on_state(old, self.state)

    def _guided_velocity(self, dt_s: float) -> tuple[float, float]:
        """The velocity through the water (m/s north, east) after ``dt_s`` (s) of a vectored
        vehicle following its GUIDED target: over ground, the target's velocity plus
        GUIDED_POS_P x the position error (no more than a stop at the acceleration limit
        would close: ArduPilot's square-root controller), at most GUIDED_OVERSPEED x the
        target's speed; the velocity over ground turns towards that at the acceleration
        limit, in any direction (it need not head where it goes), the current allowed for."""
        g = self.guided
        assert g is not None
        g[0] += g[2] * dt_s
        g[1] += g[3] * dt_s
        dn, de = g[0] - self.nav_dn_m - self.n, g[1] - self.nav_de_m - self.e
        d = math.hypot(dn, de)
        a = GUIDED_ACCEL_FACTOR * self.model.max_accel_mps2
        wn, we = g[2], g[3]
        if d > 1e-9:
            pull = min(GUIDED_POS_P * d, math.sqrt(2.0 * a * d))
            wn += pull * dn / d
            we += pull * de / d
        cap = GUIDED_OVERSPEED * max(math.hypot(g[2], g[3]), CREEP_MPS)
        size = math.hypot(wn, we)
        if size > cap:
            wn, we = wn * cap / size, we * cap / size
        cn, ce = self.current_ne_mps
        gn, ge = self.ground_velocity_ne_mps()
        # The thrust allows for the current, so the velocity over ground is what is steered.
        bn, be = wn - gn, we - ge
        step = math.hypot(bn, be)
        if step > a * dt_s:
            bn, be = bn * a * dt_s / step, be * a * dt_s / step
        return gn + bn - cn, ge + be - ce

    def ground_velocity_ne_mps(self) -> tuple[float, float]:
        """Velocity over ground (m/s north, east): through the water plus the current."""
        return (
            self.speed * math.cos(self.yaw) + self.current_ne_mps[0],
            self.speed * math.sin(self.yaw) + self.current_ne_mps[1],
        )

    # --- motion ---------------------------------------------------------------------
    def _to_rest_at(self, tn: float, te: float, speed_mps: float) -> tuple[float, float]:
        """Heading error (rad) and speed through the water (m/s) of an autopilot that holds
        its track over ground (ArduSub's position controller): its velocity over ground
        heads for the waypoint (NED m) at ``speed_mps``, braking at the acceleration limit
        to reach it (within STOP_RADIUS_M) at a creep, the current allowed for; never so
        fast that the waypoint lies inside a turning circle (it would orbit it)."""
        bn, be = tn - self.n, te - self.e
        d = math.hypot(bn, be)
        if d < 1e-9:  # on it: reached after this step
            return 0.0, 0.0
        over = d - STOP_RADIUS_M if d > STOP_RADIUS_M else 0.0
        ground = math.sqrt(2.0 * self.model.max_accel_mps2 * over + CREEP_MPS * CREEP_MPS)
        ground = speed_mps if speed_mps < ground else ground
        cn, ce = self.current_ne_mps
        wn, we = ground * bn / d - cn, ground * be / d - ce
        err = (math.atan2(we, wn) - self.yaw + _PI) % _TWO_PI - _PI
        c = math.cos(err)
        speed = math.hypot(wn, we) * c if c > 0 else 0.0
        side = abs(math.sin(err))
        if side > 1e-9:
            speed = min(speed, self._rmax * d / (2.0 * side))
        return err, speed

    def _over_ground(self, tn: float, te: float, speed_mps: float) -> tuple[float, float]:
        """Heading error (rad) and speed through the water (m/s) of an autopilot whose
        velocity over ground heads for the waypoint (NED m) at ``speed_mps``, the current
        allowed for (no braking: see :meth:`_to_rest_at` for a vehicle that stops)."""
        bn, be = tn - self.n, te - self.e
        d = math.hypot(bn, be)
        if d < 1e-9:
            return 0.0, 0.0
        cn, ce = self.current_ne_mps
        wn, we = speed_mps * bn / d - cn, speed_mps * be / d - ce
        err = (math.atan2(we, wn) - self.yaw + _PI) % _TWO_PI - _PI
        c = math.cos(err)
        return err, (math.hypot(wn, we) * c if c > 0 else 0.0)

    def _towards_depth(self, depth_m: float, dt_s: float) -> None:
        """Depth (m) ``dt_s`` (s) closer to ``depth_m`` at the vertical speed."""
        dz = depth_m - self.depth
        step = self.model.vertical_speed_mps * dt_s
        self.depth += step if dz > step else (-step if dz < -step else dz)

    def _advance_guided(self, dt_s: float) -> None:
        """One step of :meth:`advance` following a GUIDED target (see :meth:`guide`)."""
        g = self.guided
        assert g is not None
        vn, ve = self._guided_velocity(dt_s)
        speed = math.hypot(vn, ve)
        if speed > 1e-9:
            self.yaw = math.atan2(ve, vn)  # the stub's yaw is its course through the water
        self.speed = speed
        cn, ce = self.current_ne_mps
        self.n += (vn + cn) * dt_s
        self.e += (ve + ce) * dt_s
        self._towards_depth(g[4], dt_s)

    def straight_steps(self, dt_s: float) -> int:
        """How many steps of ``dt_s`` (s) :meth:`cruise` may fly at once: 0 unless the
        vehicle runs a leg of its list in still water at the waypoint's speed and depth,
        not stopping, heading within STRAIGHT_ERR_RAD of the waypoint; never within two
        steps of the waypoint's acceptance radius (it is reached step by step)."""
        if (
            self.guided is not None
            or self.state is not State.RUNNING
            or self.stopping
            or self.index >= len(self.mission)
            or self.current_ne_mps[0]
            or self.current_ne_mps[1]
        ):
            return 0
        tn, te, wp = self.mission[self.index]
        tn -= self.nav_dn_m
        te -= self.nav_de_m
        if self.speed <= 0 or self.speed != wp.speed_mps or wp.depth_m != self.depth:
            return 0
        err = (math.atan2(te - self.e, tn - self.n) - self.yaw + _PI) % _TWO_PI - _PI
        if abs(err) > STRAIGHT_ERR_RAD:
            return 0
        step_m = self.speed * dt_s
        left_m = math.hypot(tn - self.n, te - self.e) - self.model.accept_radius_m - 2 * step_m
        return max(0, int(left_m / step_m))

    def cruise(self, steps: int, dt_s: float) -> tuple[FloatArray, FloatArray]:
        """Fly ``steps`` steps of ``dt_s`` (s) at once, as a straight line at the heading and
        speed held (no more than :meth:`straight_steps` allows: then :meth:`advance` would
        have turned by under STRAIGHT_ERR_RAD in all: about 1e-9 m off in 100 m). Returns the
        positions (NED m, north and east arrays) after each step."""
        if steps <= 0:
            return np.empty(0), np.empty(0)
        k = np.arange(1, steps + 1) * (self.speed * dt_s)
        n = self.n + k * math.cos(self.yaw)
        e = self.e + k * math.sin(self.yaw)
        self.n, self.e = float(n[-1]), float(e[-1])
        return n, e

    def advance(self, dt_s: float) -> None:
        """Integrate the motion over ``dt_s`` seconds (call with small steps, <= 0.1 s)."""
        # Run for every step of every flight (the simulation's and the planner's model
        # flights): locals, no attribute looked up twice.
        m = self.model
        if self.guided is not None:
            self._advance_guided(dt_s)
            return
        target_speed = 0.0
        turn = 0.0
        index = self.index
        mission = self.mission
        running = self.state is State.RUNNING and index < len(mission)
        n, e, yaw, speed = self.n, self.e, self.yaw, self.speed
        if running:
            tn, te, wp = mission[index]
            # Where the waypoint is for a vehicle that thinks it is nav_d* from the truth.
            tn -= self.nav_dn_m
            te -= self.nav_de_m
            if self.stopping:
                err, target_speed = self._to_rest_at(tn, te, wp.speed_mps)
            elif self.holds_track and (self.current_ne_mps[0] or self.current_ne_mps[1]):
                err, target_speed = self._over_ground(tn, te, wp.speed_mps)
            else:
                err = math.atan2(te - e, tn - n) - yaw
                err = (err + _PI) % _TWO_PI - _PI
                c = math.cos(err)
                target_speed = wp.speed_mps * c if c > 0 else 0.0
            rmax = self._rmax
            turn = m.k_heading * err
            turn = rmax if turn > rmax else (-rmax if turn < -rmax else turn)
            if wp.depth_m != self.depth:
                self._towards_depth(wp.depth_m, dt_s)
        dv = target_speed - speed
        amax = m.max_accel_mps2 * dt_s
        speed += amax if dv > amax else (-amax if dv < -amax else dv)
        if turn:
            yaw = (yaw + turn * dt_s + _PI) % _TWO_PI - _PI
        if speed:
            n += speed * math.cos(yaw) * dt_s
            e += speed * math.sin(yaw) * dt_s
        cn, ce = self.current_ne_mps
        if cn or ce:
            n += cn * dt_s
            e += ce * dt_s
        self.n, self.e, self.yaw, self.speed = n, e, yaw, speed
        if running:
            dn, de = tn - n, te - e
            accept = STOP_RADIUS_M if self.stopping else m.accept_radius_m
            if dn * dn + de * de <= accept * accept:
                self.index = index + 1
                if self.on_reached:
                    self.on_reached(index)
                if self.index >= len(self.mission):
                    old, self.state = self.state, State.COMPLETED
                    self.state_name = self.state.value
                    if self.on_state:
                        self.on_state(old, self.state)
