"""ROS 1: the planner as a node on Zeno's topics, the stub as a ROS vehicle, bags.

The only place that imports rospy (from Debian's packages, see :mod:`.env`); nothing
else in zenomission needs ROS.
"""
