"""The vehicle's own WaypointList as YAML, loadable with ``rostopic pub -f``.

Layout (the report's marta_msgs/WaypointList)::

    waypoint_list:
    - position: {latitude: 43.7, longitude: 10.47, depth: 0.0}
      speed: 0.5
      control_mode: depth
      altitude: 0.0
"""

from __future__ import annotations

from typing import Any

import yaml

from zenomission.mission import Mission, Waypoint


def _entry(w: Waypoint) -> dict[str, Any]:
    return {
        "position": {"latitude": w.lat_deg, "longitude": w.lon_deg, "depth": w.depth_m},
        "speed": w.speed_mps,
        "control_mode": w.control_mode,
        "altitude": w.altitude_m,
    }


def render(mission: Mission) -> str:
    """The mission's waypoints as WaypointList YAML text (lat/lon deg, depth m, speed m/s)."""
    doc = {"waypoint_list": [_entry(w) for w in mission.waypoints]}
    return yaml.safe_dump(doc, sort_keys=False, default_flow_style=False, allow_unicode=False)
