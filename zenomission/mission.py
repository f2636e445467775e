"""Waypoint and Mission value types, and the figures every summary shows."""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

from zenomission.area import LatLon
from zenomission.geo import distance_m


@dataclass(frozen=True)
class Waypoint:
    """One waypoint: position (lat, lon deg; depth m, positive down) and how to fly to it.

    ``speed_mps`` is the speed towards it (m/s); ``control_mode`` is "depth" or
    "altitude" (the vehicle's WaypointList convention); ``altitude_m`` is the height
    above the bottom used in altitude mode; ``name`` labels it ("V2", "M01", "T03" ...).
    """

    lat_deg: float
    lon_deg: float
    depth_m: float = 0.0
    speed_mps: float = 0.5
    control_mode: str = "depth"
    altitude_m: float = 0.0
    name: str = ""

    @property
    def ll(self) -> LatLon:
        """(lat, lon) in degrees."""
        return (self.lat_deg, self.lon_deg)


@dataclass(frozen=True)
class Mission:
    """A plan: the waypoints, where the vehicle is launched (MAVLink home) and recovered.

    ``fence_ll_deg`` is the work area (lat, lon), counter-clockwise, not closed.
    ``warnings`` carries what the planner wants the operator to read.
    """

    pattern: str
    waypoints: tuple[Waypoint, ...]
    home_ll_deg: LatLon
    recovery_ll_deg: LatLon
    fence_ll_deg: tuple[LatLon, ...]
    warnings: tuple[str, ...] = field(default=())

    @property
    def speed_mps(self) -> float:
        """Cruise speed (m/s): the first waypoint's (every pattern uses one speed)."""
        return self.waypoints[0].speed_mps if self.waypoints else 0.0

    def leg_lengths_m(self) -> list[float]:
        """Geodesic lengths (m) of the legs between consecutive waypoints."""
        pts = [w.ll for w in self.waypoints]
        return [distance_m(a, b) for a, b in itertools.pairwise(pts)]

    def length_m(self) -> float:
        """Path length (m) from the first to the last waypoint."""
        return float(sum(self.leg_lengths_m()))

    def duration_s(self) -> float:
        """Time (s) to fly the path at each leg's waypoint speed, turns not counted."""
        legs = self.leg_lengths_m()
        return float(sum(d / w.speed_mps for d, w in zip(legs, self.waypoints[1:], strict=True)))
