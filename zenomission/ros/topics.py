"""The report's topics and their types (Table 1.1), and conversions to and from them.

Topic names are written as the report's nodes wrote them: ``/nav_status`` and
``/posWay`` absolute, the mission manager's ``zeno/mm/...`` and the sensing team's
``percentuale_inquinante`` relative to the node's namespace.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from types import ModuleType
from typing import Any

import numpy as np

from zenomission.area import WorkArea
from zenomission.mission import Waypoint

NAV_STATUS = "/nav_status"
MISSION_STATUS = "zeno/mm/mission_status"
UPLOAD = "zeno/mm/upload_mission"
START = "zeno/mm/start_mission"
PAUSE = "zeno/mm/pause_mission"
DELETE = "zeno/mm/delete_mission"
READING = "percentuale_inquinante"
POS_WAY = "/posWay"
MAPS = {"virtual": "/virtual_map", "flag": "/flag_map", "reliable": "/reliable_map"}
#: The frame the maps are published in (the work area's Local frame).
MAP_FRAME = "zeno_local"


def waypoint_list(msgs: ModuleType, waypoints: Sequence[Waypoint]) -> Any:
    """marta_msgs/WaypointList of waypoints (lat, lon deg; depth m; speed m/s), as the
    report's Listing 2.10 built it."""
    out = msgs.WaypointList()
    for w in waypoints:
        m = msgs.Waypoint()
        m.position.latitude = w.lat_deg
        m.position.longitude = w.lon_deg
        m.position.depth = w.depth_m
        m.speed = w.speed_mps
        m.control_mode = w.control_mode
        m.altitude = w.altitude_m
        out.waypoint_list.append(m)
    return out


def waypoints_of(message: Any) -> list[Waypoint]:
    """The waypoints of a marta_msgs/WaypointList (lat, lon deg; depth m; speed m/s;
    altitude m; names W0, W1, ...)."""
    return [
        Waypoint(
            float(m.position.latitude),
            float(m.position.longitude),
            float(m.position.depth),
            float(m.speed),
            str(m.control_mode),
            float(m.altitude),
            f"W{i}",
        )
        for i, m in enumerate(message.waypoint_list)
    ]


def pos_way(
    area: WorkArea, here_ll_deg: tuple[float, float], waypoints: Sequence[Waypoint]
) -> list[float]:
    """/posWay data: the vehicle's Local (a, b) then each waypoint's, in metres.

    Local metres rather than degrees: a float32 holds a latitude only to about 0.4 m, a
    Local coordinate of a few hundred metres to 0.1 mm.
    """
    pts = [here_ll_deg, *(w.ll for w in waypoints)]
    return [float(x) for p in pts for x in area.to_local(p)]


def occupancy_grid(kind: Any, area: WorkArea, data: list[int], stamp: Any) -> Any:
    """A nav_msgs/OccupancyGrid (``kind``, the message class) of a map in the Local frame:
    row-major, x along b (columns), y along a (rows), cells of the parameter file's size (m)."""
    grid = kind()
    grid.header.stamp = stamp
    grid.header.frame_id = MAP_FRAME
    rows, cols = area.grid_shape
    grid.info.map_load_time = stamp
    grid.info.resolution = float(area.cell_m[0])
    grid.info.width = cols
    grid.info.height = rows
    grid.info.origin.orientation.w = 1.0
    grid.data = data
    return grid


def grid_array(message: Any, shape: tuple[int, int]) -> np.ndarray | None:
    """The OccupancyGrid's data as an array of ``shape`` (rows, columns), or None if its size differs."""
    rows, cols = shape
    if (
        message.info.width != cols
        or message.info.height != rows
        or len(message.data) != rows * cols
    ):
        return None
    return np.asarray(message.data, dtype=float).reshape(rows, cols)


def yaw_quaternion(yaw_rad: float) -> tuple[float, float, float, float]:
    """(w, x, y, z) of a rotation by ``yaw_rad`` about the down axis (roll = pitch = 0)."""
    return math.cos(yaw_rad / 2), 0.0, 0.0, math.sin(yaw_rad / 2)
