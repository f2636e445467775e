"""A safety guard between the planner and any commander: no waypoint outside the work area.

Whatever asked for a list (a tracker, the faithful ``seed`` one included, the return,
a replayed mission), every waypoint goes through :class:`Guard` on its way to the
vehicle. One outside the work area (shrunk by the guard's ``inset_m``, 0 by default; by
more than ``TOLERANCE_M``) is moved to the nearest point ``INSIDE_M`` inside that border,
and the guard logs it once per list:
``guard: waypoint outside the area, clamped (...)``. Depth, speed and mode are kept. One
on the border (within ``TOLERANCE_M``) is moved ``INSIDE_M`` in without a log: flown
along, the border line itself leaks out by its rounding.

A waypoint inside the area can still carry the vehicle out of it: one on the border at a
sharp corner, or a reversal at the border (the faithful tracker's), is overshot by about
the vehicle's turning radius. Given the vehicle's state and model, the guard flies each
list with the stubs' vehicle model first; if that flight comes nearer the border than
``MODEL_MARGIN_M`` plus a step's travel (a waypoint counts as reached at the first step
within its radius, so the model's turn for the next leg may start up to a step away from
the vehicle's) less ``MODEL_TOLERANCE_M`` (1 cm: the model does not know the water
exactly) on the turn onto the list from where the vehicle is (a U-turn at speed near
the border), the first leg is flown slower (``TURN_SLOWDOWNS``), or, for a vehicle
standing at the border facing out, after a first waypoint straight inwards; otherwise,
or if that is not enough, the waypoints near the border are moved that much further in
(and logged: ``guard: flown as asked, the vehicle would leave the area by X m: ...``),
up to ``MODEL_TRIES`` times. The vehicle flies a list where it believes it is, so with
``nav_m`` (m, part of the navigation uncertainty the planner is told) the model's flight
must stay that far inside the area. The guard sits in the command path, not in a
tracker, so that no tracker can bypass it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Final

import numpy as np
from shapely.geometry import Point

from zenomission.area import WorkArea
from zenomission.estimate import STEP_S, VehicleModel, excursion_leg_m, well_inside
from zenomission.mission import Waypoint
from zenomission.planning.command import Commander, Wrapped
from zenomission.route import into

#: A waypoint this far (m) outside the border or less counts as on it (rounding).
TOLERANCE_M: Final = 0.01
#: A clamped waypoint goes this far (m) inside the border, not onto it.
INSIDE_M: Final = 0.1
#: A list the vehicle model flies within this (m) of the area passes as it is.
MODEL_TOLERANCE_M: Final = 0.01
MODEL_MARGIN_M: Final = 0.02
MODEL_TRIES: Final = 4
#: An excursion that comes from the turn onto a new list (no waypoint near the border)
#: is flown with the first leg at these fractions of its speed, the first that stays in,
#: never slower than MIN_TURN_SPEED_MPS (m/s).
TURN_SLOWDOWNS: Final = (0.5, 0.25)
MIN_TURN_SPEED_MPS: Final = 0.2
#: A vehicle standing outside the area is sent this far (m) beyond its acceptance radius
#: back inside (see Guard._back_in_first).
BACK_IN_M: Final = 0.5
#: While the water's velocity is not yet measured, the model also flies the first
#: UNKNOWN_CURRENT_HORIZON_S (s) of a list in a current of the strongest magnitude expected
#: from each of UNKNOWN_CURRENT_DIRECTIONS directions, and the worst counts: a vehicle
#: heading for each waypoint is set sideways off a leg along the border before the planner
#: knows to allow for it (the seed tracker on the bench's reach current_2: 60 s at 0.14 m
#: outside on its first leg).
UNKNOWN_CURRENT_HORIZON_S: Final = 120.0
UNKNOWN_CURRENT_DIRECTIONS: Final = 8

#: The vehicle's state for the model: (position Local m, heading rad from the a axis
#: towards b, speed m/s, the water's velocity Local m/s).
VehicleState = tuple[tuple[float, float], float, float, tuple[float, float]]


def clamp_into_area(
    waypoints: Sequence[Waypoint], area: WorkArea, inset_m: float = 0.0
) -> tuple[tuple[Waypoint, ...], list[tuple[int, float]]]:
    """``waypoints`` with every one outside ``area`` shrunk by ``inset_m`` (m) moved
    ``INSIDE_M`` (m) inside that, and the (index, metres outside it) of those moved."""
    zone = area.inner(inset_m) if inset_m > 0 else area.polygon
    inside = area.inner(inset_m + INSIDE_M)
    edges = area.inner_edges(inset_m)
    out: list[Waypoint] = []
    moved: list[tuple[int, float]] = []
    for i, (wp, local) in enumerate(
        zip(waypoints, area.to_local_many([w.ll for w in waypoints]), strict=True)
    ):
        if well_inside(edges, local[0], local[1], TOLERANCE_M):
            out.append(wp)  # well inside: what GEOS would say, without asking it
            continue
        p = np.array(local)
        q = Point(p)
        outside_m = float(zone.distance(q))
        if outside_m <= TOLERANCE_M:
            if outside_m > 0 or zone.boundary.distance(q) <= TOLERANCE_M:
                # On the border (the faithful tracker's return runs along it): moved in
                # all the same, unlogged, or the vehicle flies the border line itself and
                # is out by its rounding.
                lat, lon = area.to_geodetic(into(inside, p))
                wp = replace(wp, lat_deg=lat, lon_deg=lon)
            out.append(wp)
            continue
        lat, lon = area.to_geodetic(into(inside, p))
        out.append(replace(wp, lat_deg=lat, lon_deg=lon))
        moved.append((i, outside_m))
    return tuple(out), moved


class Guard(Wrapped):
    """A :class:`~zenomission.planning.command.Commander` that clamps every list into the
    work area before the commander it wraps sends it; everything else is the wrapped one's."""

    def __init__(
        self,
        inner: Commander,
        area: WorkArea,
        log: Callable[[str], None],
        state: Callable[[], VehicleState | None] | None = None,
        model: VehicleModel | None = None,
        inset_m: float = 0.0,
        nav_m: float = 0.0,
        unknown_current_mps: Callable[[], float] | None = None,
    ) -> None:
        super().__init__(inner)
        self.area = area
        #: Waypoints are kept this far (m) inside the border (the planner keeps its own
        #: clearance; the recovery point, often on the shore, must stay reachable).
        self.inset_m = inset_m
        self.log = log
        self.state = state
        self.model = model
        #: The model flies a list where the vehicle believes it is: it must stay this far
        #: (m, the vehicle's own navigation error) inside the area.
        self.nav_m = nav_m
        #: The strongest current (m/s) to allow for while it is not measured (0 once it is).
        self.unknown_current_mps = unknown_current_mps
        #: Waypoints clamped so far.
        self.clamped = 0
        #: Whether the vehicle has been inside the area at a replacement (a launch from
        #: the shore starts outside).
        self.been_inside = False

    def replace(self, waypoints: Sequence[Waypoint], steer: bool = False) -> None:
        """Clamp ``waypoints`` into the area (and further in where the vehicle model flying
        them leaves it), log any clamped, and pass them on."""
        safe, moved = clamp_into_area(waypoints, self.area, self.inset_m)
        if moved:
            self.clamped += len(moved)
            worst = max(m for _, m in moved)
            self.log(
                f"guard: waypoint outside the area, clamped ({len(moved)} of {len(safe)}, "
                f"up to {worst:.2f} m outside)"
            )
        self.inner.replace(self._kept_in(self._back_in_first(safe), steer), steer)

    def _back_in_reach_m(self) -> float:
        """How far (m) a waypoint sent to bring the vehicle in lies from it: BACK_IN_M past
        its acceptance radius (nearer, it would count as reached where it stands)."""
        return (self.model or VehicleModel()).accept_radius_m + BACK_IN_M

    def _back_in_first(self, waypoints: tuple[Waypoint, ...]) -> tuple[Waypoint, ...]:
        """``waypoints`` with the first moved BACK_IN_M past the vehicle's acceptance radius
        inside the area when the vehicle, having been inside, is now on its border (within
        TOLERANCE_M) or outside it and would
        reach that waypoint where it stands: a list of waypoints all within reach (a
        tracker that re-sends the same turn at the border) would leave it standing
        outside for good. A launch from outside the area is not touched."""
        state = self.state() if self.state is not None else None
        if state is None or not waypoints:
            return waypoints
        pos = state[0]
        edges = self.area.inner_edges(0.0)
        deep = well_inside(edges, pos[0], pos[1], TOLERANCE_M)
        inside_m = 0.0 if deep else self.area.distance_to_border_m(*pos)
        if deep or inside_m > TOLERANCE_M:
            self.been_inside = True
            return waypoints
        # On the border too: each list it reaches where it stands creeps it a little further
        # the way it faces (the faithful tracker's turns re-sent at the border).
        reach = self._back_in_reach_m()
        first = np.asarray(self.area.to_local(waypoints[0].ll), dtype=float)
        here = np.asarray(pos, dtype=float)
        if not self.been_inside or float(np.hypot(*(first - here))) > reach:
            return waypoints
        zone = self.area.inner(self.inset_m + INSIDE_M)
        inward = into(zone, here) - here
        depth = float(np.hypot(*inward))
        q = into(zone, here + inward / depth * max(reach, depth))
        lat, lon = self.area.to_geodetic(q)
        where = f"{-inside_m:.2f} m outside the area" if inside_m < 0 else "on the border"
        self.log(
            f"guard: the vehicle is {where} and would stand there: its first waypoint moved back inside"
        )
        return (replace(waypoints[0], lat_deg=lat, lon_deg=lon), *waypoints[1:])

    def _excursion_m(
        self, waypoints: Sequence[Waypoint], state: VehicleState, steer: bool
    ) -> float:
        """How far (m) the model flying ``waypoints`` from ``state`` (a steered stretch, or
        a mission) leaves the area."""
        return self._excursion_leg(waypoints, state, steer)[0]

    def _excursion_leg(
        self, waypoints: Sequence[Waypoint], state: VehicleState, steer: bool
    ) -> tuple[float, int]:
        """:meth:`_excursion_m` (m) and the index of the waypoint the model was flying to
        when farthest out; the worst of the currents not yet measured too (see
        UNKNOWN_CURRENT_HORIZON_S)."""
        pos, yaw, speed, current = state
        pts = self.area.to_local_many([w.ll for w in waypoints])
        speeds = [w.speed_mps for w in waypoints]
        # Within MODEL_TOLERANCE_M of the area shrunk by MODEL_MARGIN_M: inside the area by
        # a centimetre, for what the model does not know (the current as estimated). A
        # waypoint is reached at the first step within its radius: where the turn for the
        # next one starts is known to a step's travel, and so is that leg's line.
        inset = self.nav_m + MODEL_MARGIN_M + STEP_S * max(speeds)

        def flown(water_mps: tuple[float, float], max_s: float) -> tuple[float, int]:
            return excursion_leg_m(
                pts,
                pos,
                yaw,
                self.area,
                speeds,
                self.model,
                max_s=max_s,
                current_mps=water_mps,
                start_speed_mps=speed,
                steered=steer,
                inset_m=inset,
            )

        worst = flown(current, 4 * 3600.0)
        unknown = self.unknown_current_mps() if self.unknown_current_mps is not None else 0.0
        if unknown > 0.0 and current == (0.0, 0.0):
            for k in range(UNKNOWN_CURRENT_DIRECTIONS):
                ang = 2.0 * math.pi * k / UNKNOWN_CURRENT_DIRECTIONS
                water = (unknown * math.cos(ang), unknown * math.sin(ang))
                worst = max(worst, flown(water, UNKNOWN_CURRENT_HORIZON_S))
        return worst

    def _kept_in(self, waypoints: tuple[Waypoint, ...], steer: bool) -> tuple[Waypoint, ...]:
        """``waypoints`` with those near the border moved in until the vehicle model flying
        them stays in the area (see the module docstring)."""
        state = self.state() if self.state is not None else None
        if state is None or not waypoints:
            return waypoints
        out, leg = self._excursion_leg(waypoints, state, steer)
        if out <= MODEL_TOLERANCE_M:
            return waypoints
        if leg == 0:
            # Out on the turn onto the list from where the vehicle is (a U-turn at speed
            # near the border): taken slower it is tighter, and the waypoints stay put
            # (moving the list's border waypoints in would end the way home metres short).
            for factor in TURN_SLOWDOWNS:
                speed = max(MIN_TURN_SPEED_MPS, factor * waypoints[0].speed_mps)
                slowed = (replace(waypoints[0], speed_mps=speed), *waypoints[1:])
                if self._excursion_m(slowed, state, steer) <= MODEL_TOLERANCE_M:
                    self.log(
                        f"guard: flown as asked, the vehicle would leave the area by {out:.2f} m"
                        f" on the turn onto the list: its first leg slowed to {speed:.2g} m/s"
                    )
                    return slowed
            turned = self._turned_in_first(waypoints, state, steer)
            if turned is not None:
                self.log(
                    f"guard: flown as asked, the vehicle would leave the area by {out:.2f} m"
                    " on the turn onto the list: it first turns inwards where it stands"
                )
                return turned
        first = out
        kept, out, inset = self._moved_in(waypoints, state, steer, out)
        changed = sum(a != b for a, b in zip(kept, waypoints, strict=True))
        self.clamped += changed
        what = (
            f"{changed} waypoint(s) moved up to {inset + INSIDE_M:.1f} m inside the border"
            if changed
            else ""
        )
        if out > MODEL_TOLERANCE_M:
            # What is left comes from the turn onto the list from where the vehicle is:
            # taken slower, it is tighter.
            for factor in TURN_SLOWDOWNS:
                speed = max(MIN_TURN_SPEED_MPS, factor * kept[0].speed_mps)
                slowed = (replace(kept[0], speed_mps=speed), *kept[1:])
                if self._excursion_m(slowed, state, steer) <= MODEL_TOLERANCE_M:
                    kept = slowed
                    what += f"{', and' if what else ''} its first leg slowed to {speed:.2g} m/s"
                    break
            else:
                turned = self._turned_in_first(kept, state, steer)
                if turned is not None:
                    kept = turned
                    what += f"{', and' if what else ''} it first turns inwards where it stands"
                else:
                    what += (
                        f"{'; still' if what else ''} turning onto the list from where it is"
                        + ("" if changed else " (no waypoint near the border)")
                    )
        self.log(
            f"guard: flown as asked, the vehicle would leave the area by {first:.2f} m: {what}"
        )
        return kept

    def _moved_in(
        self,
        waypoints: tuple[Waypoint, ...],
        state: VehicleState,
        steer: bool,
        out_m: float,
        before: tuple[Waypoint, ...] = (),
    ) -> tuple[tuple[Waypoint, ...], float, float]:
        """``waypoints`` with those near the border moved further in, up to MODEL_TRIES
        times, until the model flying them (after ``before``, left as they are) stays in;
        with how far (m) it still leaves the area (``out_m`` as flown before) and the inset
        (m) they were last moved to."""
        kept = waypoints
        # The waypoints nearest the border are moved in first, however far in they are
        # (a corner 2 m in is overshot by a 4 m turning radius).
        border = self.area.polygon.exterior
        nearest = min(
            border.distance(Point(p)) for p in self.area.to_local_many([w.ll for w in waypoints])
        )
        inset = max(self.inset_m, nearest)
        for _ in range(MODEL_TRIES):
            inset += out_m + INSIDE_M
            moved_in, moved = clamp_into_area(waypoints, self.area, inset)
            if not moved:
                break  # nothing that near the border: the excursion is the turn onto it
            kept = moved_in
            out_m = self._excursion_m((*before, *kept), state, steer)
            if out_m <= MODEL_TOLERANCE_M:
                break
        return kept, out_m, inset

    def _turned_in_first(
        self, waypoints: tuple[Waypoint, ...], state: VehicleState, steer: bool
    ) -> tuple[Waypoint, ...] | None:
        """``waypoints`` after a first one straight in from the border, BACK_IN_M past the
        acceptance radius (at the first leg's speed, else at MIN_TURN_SPEED_MPS), if the
        model flying that stays in (the list's own waypoints moved in if it leaves the area
        further on); else None. A vehicle standing at the border facing out turns on the
        spot while its waypoint is behind it, and sets off along the border, not across it:
        a waypoint off to one side would have it set off outwards."""
        reach = self._back_in_reach_m()
        here = np.asarray(state[0], dtype=float)
        zone = self.area.inner(self.inset_m + INSIDE_M + reach)
        if zone.is_empty or zone.covers(Point(here)):
            return None
        lat, lon = self.area.to_geodetic(into(zone, here))
        for speed in (waypoints[0].speed_mps, MIN_TURN_SPEED_MPS):
            turn = replace(waypoints[0], lat_deg=lat, lon_deg=lon, speed_mps=speed)
            candidate = (turn, *waypoints)
            out, leg = self._excursion_leg(candidate, state, steer)
            if out <= MODEL_TOLERANCE_M:
                return candidate
            if leg > 0:  # in by the turn, out at a corner of the list further on
                rest, out, _ = self._moved_in(waypoints, state, steer, out, before=(turn,))
                if out <= MODEL_TOLERANCE_M:
                    return (turn, *rest)
        return None
