"""A test node standing in for the mapping team: publishes a /virtual_map (latched) of the
work area's grid, 20 percent everywhere inside, until stopped.

Usage: python map_node.py PARAMS
"""

from __future__ import annotations

import sys
import time

from zenomission.params import load_params
from zenomission.ros.env import ensure_ros

ensure_ros()
import rospy  # noqa: E402
from nav_msgs.msg import OccupancyGrid  # noqa: E402

from zenomission.perception.maps import Maps  # noqa: E402
from zenomission.ros import topics  # noqa: E402

params = load_params(sys.argv[1]).params
assert params is not None
maps = Maps(params.area, params.radius_m)
data = [20 if inside else -1 for inside in maps.inside.ravel(order="C")]
rospy.init_node("mapping_team", disable_signals=True)
pub = rospy.Publisher(topics.MAPS["virtual"], OccupancyGrid, queue_size=1, latch=True)
pub.publish(topics.occupancy_grid(OccupancyGrid, params.area, data, rospy.Time.now()))
try:
    while not rospy.is_shutdown():
        time.sleep(0.1)
except KeyboardInterrupt:
    pass
