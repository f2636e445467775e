"""``zenomission ros``: the online planner as a ROS 1 node on Zeno's topics.

Subscribes ``/nav_status`` (marta_msgs/NavStatus), ``zeno/mm/mission_status``
(std_msgs/String), the sensing team's ``percentuale_inquinante`` (std_msgs/Float32) and
the mapping team's ``/virtual_map``, ``/flag_map``, ``/reliable_map``
(nav_msgs/OccupancyGrid). While no map arrives the node builds the maps itself from the
readings and publishes them once a second (so rviz shows them); a map that arrives
replaces the planner's. Publishes ``zeno/mm/upload_mission`` (marta_msgs/WaypointList),
``zeno/mm/start_mission``, ``pause_mission``, ``delete_mission`` (std_msgs/Empty) and
``/posWay`` (std_msgs/Float32MultiArray: the vehicle's Local (a, b) m, then each loaded
waypoint's).

Callbacks only queue what arrives; one loop handles it in order, so the planner never
runs in two threads. With a scenario, the node is also the sensing team's node: it
samples the scenario's field at each navigation message and publishes the reading on
``percentuale_inquinante``. No navigation for ``LINK_LOSS_S`` seconds is logged; the
planner holds (sends nothing) until the vehicle is heard again.
"""

from __future__ import annotations

import math
import queue
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from zenomission.link.session import Session
from zenomission.mission import Waypoint
from zenomission.params import Params
from zenomission.planning.planner import Tracker
from zenomission.ros import topics
from zenomission.ros.bag import Recorder
from zenomission.ros.env import check_master, ensure_ros
from zenomission.ros.messages import marta_msgs
from zenomission.sim.run import RunResult
from zenomission.sim.scenario import Scenario
from zenomission.sim.vehicle import NavStatus

LINK_LOSS_S = 3.0
#: Own maps and /posWay are published at this period (s of wall time).
PUBLISH_PERIOD_S = 1.0


class RosLink:
    """The planner's Link over the mission manager's topics; the state is the last
    ``zeno/mm/mission_status`` heard."""

    def __init__(
        self,
        publish: Callable[[str, Any], None],
        make_list: Callable[[Sequence[Waypoint]], Any],
        empty: Callable[[], Any],
        log: Callable[[str], None],
    ) -> None:
        self.publish = publish
        self.make_list = make_list
        self.empty = empty
        self.log = log
        self.status = "UNKNOWN"
        self.loaded: tuple[Waypoint, ...] = ()

    def state(self) -> str:
        """The mission manager's state as last heard (upper case)."""
        return self.status

    def upload(self, waypoints: Sequence[Waypoint]) -> None:
        """Publish the list on zeno/mm/upload_mission."""
        self.loaded = tuple(waypoints)
        self.publish(topics.UPLOAD, self.make_list(waypoints))

    def start(self) -> None:
        """Publish on zeno/mm/start_mission."""
        self.publish(topics.START, self.empty())

    def pause(self) -> None:
        """Publish on zeno/mm/pause_mission."""
        self.publish(topics.PAUSE, self.empty())

    def delete(self) -> None:
        """Publish on zeno/mm/delete_mission."""
        self.publish(topics.DELETE, self.empty())


def run_node(
    params: Params,
    tracker: Tracker,
    scenario: Scenario | None = None,
    bag_path: Path | None = None,
    master_uri: str | None = None,
    max_time_s: float = 7200.0,
    connect_timeout_s: float = 30.0,
    say: Callable[[str], None] = print,
    stop: Callable[[], bool] = lambda: False,
    force: bool = False,
) -> RunResult:
    """Run the planner node until the mission is done (or ``max_time_s`` of vehicle time).

    Raises :class:`~zenomission.ros.env.RosUnavailable` if ROS is missing or no master
    answers, and :class:`~zenomission.errors.ZenoError` if no vehicle is heard within
    ``connect_timeout_s`` (s).
    """
    ensure_ros()
    import os

    if master_uri:
        os.environ["ROS_MASTER_URI"] = master_uri
    uri = os.environ["ROS_MASTER_URI"]
    check_master(uri)
    mm = marta_msgs()
    import rospy
    from nav_msgs.msg import OccupancyGrid
    from std_msgs.msg import Empty, Float32, Float32MultiArray, String

    rospy.init_node("zenomission_planner", disable_signals=True)
    inbox: queue.Queue[tuple[str, Any, float]] = queue.Queue()
    recorder = Recorder(bag_path, force) if bag_path else None

    me = rospy.get_name()

    def listen(topic: str, kind: Any) -> None:
        def queue_it(message: Any) -> None:
            # The node publishes the maps it builds: its own messages are not news.
            if message._connection_header.get("callerid") != me:
                inbox.put((topic, message, time.monotonic()))

        rospy.Subscriber(topic, kind, queue_it, queue_size=200)

    listen(topics.NAV_STATUS, mm.NavStatus)
    listen(topics.MISSION_STATUS, String)
    if scenario is None:
        listen(topics.READING, Float32)
    for topic in topics.MAPS.values():
        listen(topic, OccupancyGrid)
    kinds = {
        topics.UPLOAD: mm.WaypointList,
        topics.START: Empty,
        topics.PAUSE: Empty,
        topics.DELETE: Empty,
        topics.POS_WAY: Float32MultiArray,
        topics.READING: Float32,
        **{t: OccupancyGrid for t in topics.MAPS.values()},
    }
    pubs = {
        t: rospy.Publisher(t, k, queue_size=50, latch=t in (topics.UPLOAD, topics.POS_WAY))
        for t, k in kinds.items()
        if t != topics.READING or scenario is not None
    }

    def publish(topic: str, message: Any) -> None:
        pubs[topic].publish(message)
        if recorder:
            recorder.write(topic, message)

    session = Session(
        params,
        tracker,
        lambda log: RosLink(publish, lambda w: topics.waypoint_list(mm, w), Empty, log),
        scenario,
        name="ros",
    )
    link = session.link
    assert isinstance(link, RosLink)
    planner = session.planner
    area = params.area
    say(f"ros: node zenomission_planner on {uri}; waiting for {topics.NAV_STATUS}")
    _wait_for_vehicle(inbox, pubs[topics.UPLOAD], connect_timeout_s)
    t0: list[float] = []
    last_nav = time.monotonic()
    next_publish = 0.0
    external_maps = False
    grids: dict[str, Any] = {}
    t_vehicle = 0.0

    def handle(topic: str, message: Any) -> None:
        nonlocal last_nav, external_maps, t_vehicle
        if recorder:
            recorder.write(topic, message)
        if topic == topics.MISSION_STATUS:
            link.status = str(message.data).strip().upper()
        elif topic == topics.NAV_STATUS:
            stamp = message.header.stamp.to_sec()
            if not t0:
                t0.append(stamp)
            t_vehicle = stamp - t0[0]
            speed = math.hypot(message.ned_speed.x, message.ned_speed.y)
            nav = NavStatus(
                t_vehicle,
                message.position.latitude,
                message.position.longitude,
                message.position.depth,
                message.orientation.yaw,
                speed,
                link.status,
                0,
            )
            reading = session.on_nav(nav)
            if reading is not None:  # the virtual sensor's, published as the sensing team did
                publish(topics.READING, Float32(reading))
        elif topic == topics.READING:
            session.on_reading(t_vehicle, float(message.data))
        elif topic in topics.MAPS.values():
            which = next(k for k, v in topics.MAPS.items() if v == topic)
            data = topics.grid_array(message, area.grid_shape)
            if data is None:
                session.log(
                    planner.t_s,
                    f"{topic}: grid of {message.info.height} x "
                    f"{message.info.width} cells, not the work area's {area.grid_shape}: ignored",
                )
                return
            grids[which] = data
            if which == "virtual":
                if not external_maps:
                    external_maps = True
                    session.log(planner.t_s, "maps: using the mapping team's")
                planner.maps.load_grids(data, grids.get("reliable"), grids.get("flag"))

    try:
        while planner.phase != "done" and t_vehicle < max_time_s and not stop():
            try:
                topic, message, heard = inbox.get(timeout=0.05)
            except queue.Empty:
                pass
            else:
                if topic == topics.NAV_STATUS:
                    last_nav = heard
                handle(topic, message)
                while not inbox.empty():
                    topic, message, heard = inbox.get_nowait()
                    if topic == topics.NAV_STATUS:
                        last_nav = heard
                    handle(topic, message)
            session.watch_link(
                time.monotonic() - last_nav, LINK_LOSS_S, "navigation", lambda s: say(f"ros: {s}")
            )
            now = time.monotonic()
            if now >= next_publish and session.nav is not None:
                next_publish = now + PUBLISH_PERIOD_S
                here = (session.nav.lat_deg, session.nav.lon_deg)
                publish(
                    topics.POS_WAY, Float32MultiArray(data=topics.pos_way(area, here, link.loaded))
                )
                if not external_maps:
                    stamp = rospy.Time.now()
                    for which, topic in topics.MAPS.items():
                        grid = topics.occupancy_grid(
                            OccupancyGrid, area, planner.maps.occupancy_grid(which), stamp
                        )
                        publish(topic, grid)
    except KeyboardInterrupt:
        session.log(planner.t_s, "interrupted by the operator: pausing the vehicle")
        say("ros: interrupted: pausing the vehicle")
        link.pause()
        session.result.interrupted = True
    finally:
        if recorder:
            recorder.close()
        rospy.signal_shutdown("zenomission ros: mission over")
    return session.finish(max_time_s)


def _wait_for_vehicle(
    inbox: queue.Queue[tuple[str, Any, float]], upload: Any, timeout_s: float
) -> None:
    """Wait until a navigation status has arrived and the mission manager subscribes to
    uploads (a message published before that would be lost)."""
    from zenomission.errors import ZenoError

    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if upload.get_num_connections() > 0 and any(
            item[0] == topics.NAV_STATUS for item in list(inbox.queue)
        ):
            return
        time.sleep(0.05)
    raise ZenoError(
        f"no vehicle within {timeout_s:g} s: nothing on {topics.NAV_STATUS}, or nobody "
        f"subscribes to {topics.UPLOAD} (is the vehicle's mission manager running?)"
    )
