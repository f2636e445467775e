"""What a vehicle reports to the planner: a message between the two, not part of any stub."""

from __future__ import annotations

from typing import NamedTuple


class NavStatus(NamedTuple):
    """What the vehicle reports at 10 Hz: time (s), lat, lon (deg), depth (m), yaw (rad from
    north, as the report's NavStatus), speed (m/s over ground), the mission manager's
    state (or the autopilot's mode), the active waypoint, and the course over ground (rad
    from north) when known: a vectored ROV moves sideways without turning, so its yaw
    says nothing of where it goes.

    A NamedTuple rather than a frozen dataclass: one is built per navigation message.
    """

    t_s: float
    lat_deg: float
    lon_deg: float
    depth_m: float
    yaw_rad: float
    speed_mps: float
    state: str
    wp_index: int
    #: NED north, east (m) at the work area's origin, when the sender knows them (the
    #: in-process stub does; a MAVLink vehicle does not): saves a conversion per message.
    ned_m: tuple[float, float] | None = None
    course_rad: float | None = None
