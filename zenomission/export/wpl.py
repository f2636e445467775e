"""QGC WPL 110 (``.waypoints``), in the one form QGroundControl, pymavlink and MAVSDK all read.

``QGC WPL 110`` then 12 TAB-separated fields per line (INDEX CURRENT FRAME COMMAND P1
P2 P3 P4 LAT LON ALT AUTOCONTINUE), LF endings, no comments, no trailing TAB. Item 0 is
home (the launch point, frame 0); item 1 sets the speed (MAV_CMD_DO_CHANGE_SPEED,
p2 = m/s); then one MAV_CMD_NAV_WAYPOINT per waypoint in frame 3 with altitude =
-depth (ArduSub: depth is negative altitude, never positive underwater).
"""

from __future__ import annotations

from zenomission.mission import Mission

HEADER = "QGC WPL 110"
#: Acceptance radius written into each NAV_WAYPOINT (m), the stub's own.
ACCEPT_RADIUS_M = 1.0


def _num(x: float, decimals: int) -> str:
    text = f"{x:.{decimals}f}"
    return "0." + "0" * decimals if text.lstrip("-").strip("0.") == "" else text


def _line(
    index: int,
    current: int,
    frame: int,
    command: int,
    params: tuple[float, ...],
    lat: float,
    lon: float,
    alt: float,
) -> str:
    fields = [str(index), str(current), str(frame), str(command)]
    fields += [_num(p, 8) for p in params]
    fields += [_num(lat, 10), _num(lon, 10), _num(alt, 6), "1"]
    return "\t".join(fields)


def altitude_of(depth_m: float) -> float:
    """MAVLink frame-3 altitude (m) for a depth (m, positive down): ``-depth``, never positive."""
    return -depth_m if depth_m > 0 else 0.0


def render(mission: Mission) -> str:
    """The mission as QGC WPL 110 text (lat/lon deg with 10 decimals, alt m)."""
    from zenomission.link import mavenums as mav  # pymavlink is imported only here

    home_lat, home_lon = mission.home_ll_deg
    lines = [
        HEADER,
        _line(
            0,
            1,
            mav.MAV_FRAME_GLOBAL,
            mav.MAV_CMD_NAV_WAYPOINT,
            (0, 0, 0, 0),
            home_lat,
            home_lon,
            0.0,
        ),
    ]
    lines.append(
        _line(
            1,
            0,
            mav.MAV_FRAME_MISSION,
            mav.MAV_CMD_DO_CHANGE_SPEED,
            (1, mission.speed_mps, -1, 0),
            0.0,
            0.0,
            0.0,
        )
    )
    for i, w in enumerate(mission.waypoints, start=2):
        lines.append(
            _line(
                i,
                0,
                mav.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                mav.MAV_CMD_NAV_WAYPOINT,
                (0, ACCEPT_RADIUS_M, 0, 0),
                w.lat_deg,
                w.lon_deg,
                altitude_of(w.depth_m),
            )
        )
    return "\n".join(lines) + "\n"
