"""``zenomission sitl --ros``: the vehicle stub on Zeno's ROS topics.

The mission manager's state machine (IDLE/READY/RUNNING/PAUSED/COMPLETED) is driven by
``zeno/mm/upload_mission`` (marta_msgs/WaypointList) and ``zeno/mm/start_mission``,
``pause_mission``, ``delete_mission`` (std_msgs/Empty); a command the state does not
allow is refused and said on the console (as the real manager ignores it). The stub
publishes ``/nav_status`` (marta_msgs/NavStatus) at 10 Hz and the sensing team's
``percentuale_inquinante`` (std_msgs/Float32, percent) at the sensor's frequency, both
in simulated time, and ``zeno/mm/mission_status`` (std_msgs/String, latched) on every
change and once a second. The simulated clock runs ``speedup`` times the wall clock from
the first command, as ``sitl`` does; header stamps are the node's start time plus it.
"""

from __future__ import annotations

import queue
import time
from collections.abc import Callable
from typing import Any

from zenomission.errors import CommandRefused
from zenomission.params import Params
from zenomission.ros import topics
from zenomission.ros.env import start_node
from zenomission.ros.messages import marta_msgs
from zenomission.sim.clock import StubClock
from zenomission.sim.scenario import Scenario


def serve(
    params: Params,
    scenario: Scenario,
    speedup: float = 1.0,
    master_uri: str | None = None,
    log: Callable[[str], None] = print,
    until: Callable[[], bool] = lambda: False,
) -> None:
    """Serve the stub, its clock at ``speedup`` simulated seconds per wall second, on the
    master at ``master_uri`` (default $ROS_MASTER_URI), until ``until()`` is true or Ctrl-C
    (KeyboardInterrupt propagates). Raises :class:`~zenomission.ros.env.RosUnavailable`."""
    uri = start_node("zeno_stub", master_uri)
    mm = marta_msgs()
    import rospy
    from std_msgs.msg import Empty, Float32, String

    world = StubClock(params, scenario)
    vehicle = world.vehicle
    inbox: queue.Queue[tuple[str, Any]] = queue.Queue()
    for topic, kind in (
        (topics.UPLOAD, mm.WaypointList),
        (topics.START, Empty),
        (topics.PAUSE, Empty),
        (topics.DELETE, Empty),
    ):
        rospy.Subscriber(topic, kind, lambda m, t=topic: inbox.put((t, m)), queue_size=50)
    nav_pub = rospy.Publisher(topics.NAV_STATUS, mm.NavStatus, queue_size=200)
    reading_pub = rospy.Publisher(topics.READING, Float32, queue_size=200)
    status_pub = rospy.Publisher(topics.MISSION_STATUS, String, queue_size=10, latch=True)
    epoch = rospy.Time.now().to_sec()
    nav = mm.NavStatus()
    nav.initialized = True
    nav.gps_status = 1
    nav.header.frame_id = "world"

    def publish_nav() -> None:
        lat, lon = world.fast.ned2ll(*world.reported_ne_m)
        nav.header.stamp = rospy.Time.from_sec(epoch + world.t_s)
        nav.header.seq += 1
        nav.position.latitude, nav.position.longitude = lat, lon
        nav.position.depth = vehicle.depth
        nav.orientation.yaw = vehicle.yaw
        q = topics.yaw_quaternion(vehicle.yaw)
        nav.quaternion.w, nav.quaternion.x, nav.quaternion.y, nav.quaternion.z = q
        nav.ned_speed.x, nav.ned_speed.y = vehicle.ground_velocity_ne_mps()
        nav_pub.publish(nav)

    def publish_status() -> None:
        status_pub.publish(String(vehicle.state_name))

    vehicle.on_state = lambda old, new: publish_status()
    vehicle.on_reached = lambda i: log(f"t={world.t_s:.1f}s reached waypoint {i}")
    commands: dict[str, Callable[[Any], None]] = {
        # Zeno's manager cannot tell a steered stretch from a mission: flown through.
        topics.UPLOAD: lambda m: vehicle.upload(topics.waypoints_of(m), steered=True),
        topics.START: lambda m: vehicle.start(),
        topics.PAUSE: lambda m: vehicle.pause(),
        topics.DELETE: lambda m: vehicle.delete(),
    }
    wall0: float | None = None
    last_status = 0.0
    last_waiting_nav = 0.0
    publish_status()
    log(f"sitl --ros: {topics.NAV_STATUS} and {topics.MISSION_STATUS} on {uri}")
    while not until() and not rospy.is_shutdown():
        try:
            topic, message = inbox.get(timeout=0.002)
        except queue.Empty:
            pass
        else:
            if wall0 is None:
                wall0 = time.monotonic()
            try:
                commands[topic](message)
                log(f"t={world.t_s:.1f}s {topic.rsplit('/', 1)[-1]}: {vehicle.state_name}")
            except CommandRefused as exc:
                log(f"t={world.t_s:.1f}s refused: {exc}")
        now = time.monotonic()
        if wall0 is None:
            # Waiting at t = 0: say where the vehicle is, as often as sitl's MAVLink stub
            # (a planner measuring its launch offset counts these fixes).
            if now - last_waiting_nav >= 1.0 / max(1.0, speedup):
                last_waiting_nav = now
                publish_nav()
        else:
            world.advance_to(
                (now - wall0) * speedup, publish_nav, lambda c: reading_pub.publish(Float32(c))
            )
        if now - last_status >= 1.0:
            last_status = now
            publish_status()
    rospy.signal_shutdown("zenomission sitl --ros: stopped")
