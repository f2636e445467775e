"""QGroundControl ``.plan`` JSON: mission, geofence (the work area) and rally point (recovery).

Keys are those QGroundControl's loader enforces: ``fileType "Plan"``, ``version 1``,
``groundStation`` and all three of ``mission`` (version 2), ``geoFence`` (version 2,
the work area as one inclusion polygon, [lat, lon]) and ``rallyPoints`` (version 2,
[lat, lon, alt]). Items are SimpleItems with exactly 7 params (NaN -> null).
"""

from __future__ import annotations

import json
import math
from typing import Any

from zenomission.export.wpl import ACCEPT_RADIUS_M, altitude_of
from zenomission.mission import Mission


def _params(values: list[float]) -> list[float | None]:
    return [None if isinstance(v, float) and math.isnan(v) else v for v in values]


def render(mission: Mission) -> str:
    """The mission as QGroundControl ``.plan`` JSON text."""
    from zenomission.link import mavenums as mav  # pymavlink is imported only here

    items: list[dict[str, Any]] = [
        {
            "autoContinue": True,
            "command": mav.MAV_CMD_DO_CHANGE_SPEED,
            "doJumpId": 1,
            "frame": mav.MAV_FRAME_MISSION,
            "params": _params([1, mission.speed_mps, -1, 0, 0, 0, 0]),
            "type": "SimpleItem",
        }
    ]
    for i, w in enumerate(mission.waypoints, start=2):
        alt = altitude_of(w.depth_m)
        items.append(
            {
                "AMSLAltAboveTerrain": None,
                "Altitude": alt,
                "AltitudeMode": 1,
                "autoContinue": True,
                "command": mav.MAV_CMD_NAV_WAYPOINT,
                "doJumpId": i,
                "frame": mav.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                "params": _params([0, ACCEPT_RADIUS_M, 0, math.nan, w.lat_deg, w.lon_deg, alt]),
                "type": "SimpleItem",
            }
        )
    doc = {
        "fileType": "Plan",
        "geoFence": {
            "circles": [],
            "polygons": [
                {
                    "inclusion": True,
                    "polygon": [[lat, lon] for lat, lon in mission.fence_ll_deg],
                    "version": 1,
                }
            ]
            if mission.fence_ll_deg
            else [],
            "version": 2,
        },
        "groundStation": "zenomission",
        "mission": {
            "cruiseSpeed": mission.speed_mps,
            "firmwareType": mav.MAV_AUTOPILOT_ARDUPILOTMEGA,
            "hoverSpeed": mission.speed_mps,
            "items": items,
            "plannedHomePosition": [mission.home_ll_deg[0], mission.home_ll_deg[1], 0],
            "vehicleType": mav.MAV_TYPE_SUBMARINE,
            "version": 2,
        },
        "rallyPoints": {
            "points": [[mission.recovery_ll_deg[0], mission.recovery_ll_deg[1], 0]],
            "version": 2,
        },
        "version": 1,
    }
    return json.dumps(doc, indent=4) + "\n"
