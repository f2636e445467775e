"""A test node that talks to the vehicle the way the report's planner did (Listings 2.9-2.11
and 1.10-1.14): build a WaypointList field by field, publish it on zeno/mm/upload_mission,
wait for READY, publish zeno/mm/start_mission, and wait for COMPLETED.

Usage: python report_node.py LAT,LON [LAT,LON ...]; prints the final position as JSON.
Exits 1 if the vehicle does not complete within 120 s.
"""

from __future__ import annotations

import json
import sys
import time
from typing import Any

from zenomission.ros.env import ensure_ros
from zenomission.ros.messages import marta_msgs

ensure_ros()
mm = marta_msgs()
import rospy  # noqa: E402
from std_msgs.msg import Empty, String  # noqa: E402

points = [tuple(float(x) for x in arg.split(",")) for arg in sys.argv[1:]]
rospy.init_node("report_planner", disable_signals=True)
status: list[str] = []
last_nav: list[Any] = []
rospy.Subscriber("zeno/mm/mission_status", String, lambda m: status.append(m.data))
rospy.Subscriber("/nav_status", mm.NavStatus, lambda m: last_nav.append(m))
pubUploadMission = rospy.Publisher("zeno/mm/upload_mission", mm.WaypointList, queue_size=10)
pubStartMission = rospy.Publisher("zeno/mm/start_mission", Empty, queue_size=10)

wp_list = []
for lat, lon in points:
    wp = mm.Waypoint()
    wp.position.latitude = lat
    wp.position.longitude = lon
    wp.position.depth = 0.0
    wp.speed = 0.5
    wp.control_mode = "depth"
    wp.altitude = 0.0
    wp_list.append(wp)
msg = mm.WaypointList()
msg.waypoint_list = wp_list

deadline = time.monotonic() + 120
while pubUploadMission.get_num_connections() == 0 or pubStartMission.get_num_connections() == 0:
    if time.monotonic() > deadline:
        sys.exit("no mission manager subscribes")
    time.sleep(0.05)


def wait_for(state: str) -> None:
    while not status or status[-1] != state:
        if time.monotonic() > deadline:
            sys.exit(f"vehicle never {state} (last {status[-1:]})")
        time.sleep(0.02)


wait_for("IDLE")
pubUploadMission.publish(msg)
wait_for("READY")
pubStartMission.publish(Empty())
wait_for("COMPLETED")
nav = last_nav[-1]
print(json.dumps({"lat": nav.position.latitude, "lon": nav.position.longitude, "states": status}))
rospy.signal_shutdown("done")
