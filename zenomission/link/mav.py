"""pymavlink set-up shared by the vehicle side (sitl) and the ground side (fly, upload).

MAVLink 2 is forced (MAVProxy's wp module refuses MAVLink 1). Mission items are kept as
plain :class:`Item` tuples; positions are degrees x 1e7 on the wire (MISSION_ITEM_INT).
"""

from __future__ import annotations

import os
from typing import Any, NamedTuple

os.environ.setdefault("MAVLINK20", "1")

from pymavlink import mavutil

if not str(mavutil.mavlink.WIRE_PROTOCOL_VERSION).startswith("2"):
    # pymavlink was imported before this module (by a caller's own mavwp, say): its
    # dialect is MAVLink 1 while MAVLINK20 now says 2; load the MAVLink 2 one for all.
    mavutil.set_dialect(mavutil.current_dialect)

mavlink = mavutil.mavlink

MISSION = mavlink.MAV_MISSION_TYPE_MISSION
FENCE = mavlink.MAV_MISSION_TYPE_FENCE
RALLY = mavlink.MAV_MISSION_TYPE_RALLY
MISSION_TYPES = (MISSION, FENCE, RALLY)
TYPE_NAMES = {MISSION: "MISSION", FENCE: "FENCE", RALLY: "RALLY"}

#: The mission manager's states as the HEARTBEAT custom_mode of zenomission's stub, chosen
#: among ArduSub's modes so that ground stations show sensible names: IDLE = MANUAL (19),
#: READY = ALT_HOLD (2), RUNNING = AUTO (3), PAUSED = POSHOLD (16), COMPLETED = GUIDED (4).
CUSTOM_MODES = {"IDLE": 19, "READY": 2, "RUNNING": 3, "PAUSED": 16, "COMPLETED": 4}
STATE_OF_MODE = {v: k for k, v in CUSTOM_MODES.items()}


class Item(NamedTuple):
    """One mission item as MISSION_ITEM_INT carries it (x, y in degrees x 1e7; z in metres)."""

    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int
    y: int
    z: float
    mission_type: int = MISSION


def connect(url: str, source_system: int, source_component: int) -> Any:
    """A pymavlink connection (udpin:/udpout:/tcp: URL) speaking MAVLink 2."""
    conn = mavutil.mavlink_connection(
        url, source_system=source_system, source_component=source_component, dialect="ardupilotmega"
    )
    conn.mav.WIRE_PROTOCOL_VERSION = "2.0"
    return conn


def item_from_msg(msg: Any) -> Item:
    """An Item from MISSION_ITEM_INT, or from the legacy float MISSION_ITEM."""
    x, y = msg.x, msg.y
    if msg.get_type() == "MISSION_ITEM":
        x, y = round(msg.x * 1e7), round(msg.y * 1e7)
    return Item(
        msg.seq,
        msg.frame,
        msg.command,
        msg.current,
        msg.autocontinue,
        msg.param1,
        msg.param2,
        msg.param3,
        msg.param4,
        int(x),
        int(y),
        float(msg.z),
        getattr(msg, "mission_type", MISSION),
    )


def send_item(conn: Any, target_system: int, target_component: int, item: Item) -> None:
    """Send one MISSION_ITEM_INT."""
    conn.mav.mission_item_int_send(
        target_system,
        target_component,
        item.seq,
        item.frame,
        item.command,
        item.current,
        item.autocontinue,
        item.param1,
        item.param2,
        item.param3,
        item.param4,
        item.x,
        item.y,
        item.z,
        item.mission_type,
    )


def mission_items(mission: Any) -> list[Item]:
    """Items of a :class:`~zenomission.mission.Mission`: home, DO_CHANGE_SPEED, NAV_WAYPOINTs
    in frame 6 (GLOBAL_RELATIVE_ALT_INT) with z = -depth, as the .waypoints export."""
    from zenomission.export.wpl import ACCEPT_RADIUS_M, altitude_of

    home = mission.home_ll_deg
    items = [
        Item(
            0,
            mavlink.MAV_FRAME_GLOBAL_INT,
            mavlink.MAV_CMD_NAV_WAYPOINT,
            0,
            1,
            0,
            0,
            0,
            0,
            round(home[0] * 1e7),
            round(home[1] * 1e7),
            0.0,
        )
    ]
    items.append(
        Item(
            1,
            mavlink.MAV_FRAME_MISSION,
            mavlink.MAV_CMD_DO_CHANGE_SPEED,
            0,
            1,
            1,
            mission.speed_mps,
            -1,
            0,
            0,
            0,
            0.0,
        )
    )
    for k, w in enumerate(mission.waypoints, start=2):
        items.append(
            Item(
                k,
                mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                mavlink.MAV_CMD_NAV_WAYPOINT,
                0,
                1,
                0,
                ACCEPT_RADIUS_M,
                0,
                0,
                round(w.lat_deg * 1e7),
                round(w.lon_deg * 1e7),
                altitude_of(w.depth_m),
            )
        )
    return items


def fence_items(fence_ll_deg: Any) -> list[Item]:
    """An inclusion polygon as FENCE items (MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION)."""
    n = len(fence_ll_deg)
    return [
        Item(
            k,
            mavlink.MAV_FRAME_GLOBAL_INT,
            mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
            0,
            1,
            n,
            0,
            0,
            0,
            round(lat * 1e7),
            round(lon * 1e7),
            0.0,
            FENCE,
        )
        for k, (lat, lon) in enumerate(fence_ll_deg)
    ]


def rally_items(points_ll_deg: Any) -> list[Item]:
    """Rally points as RALLY items (MAV_CMD_NAV_RALLY_POINT)."""
    return [
        Item(
            k,
            mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            mavlink.MAV_CMD_NAV_RALLY_POINT,
            0,
            1,
            0,
            0,
            0,
            0,
            round(lat * 1e7),
            round(lon * 1e7),
            0.0,
            RALLY,
        )
        for k, (lat, lon) in enumerate(points_ll_deg)
    ]


def waypoints_of(items: list[Item]) -> list[Any]:
    """The stub's waypoints from MISSION items: NAV_WAYPOINTs after home, speed from DO_CHANGE_SPEED."""
    from zenomission.mission import Waypoint

    speed = 0.5
    out: list[Any] = []
    for it in items[1:]:
        if it.command == mavlink.MAV_CMD_DO_CHANGE_SPEED and it.param2 > 0:
            speed = it.param2
        elif it.command == mavlink.MAV_CMD_NAV_WAYPOINT:
            out.append(
                Waypoint(
                    it.x / 1e7,
                    it.y / 1e7,
                    -it.z if it.z < 0 else 0.0,
                    speed,
                    "depth",
                    0.0,
                    f"W{len(out) + 1:02d}",
                )
            )
    return out
