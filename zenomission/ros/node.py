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

from zenomission.errors import ZenoError, interruption
from zenomission.link.session import Session
from zenomission.mission import Waypoint
from zenomission.nav import NavStatus
from zenomission.params import Params
from zenomission.planning.planner import Tracker
from zenomission.planning.sequencer import Sequencer
from zenomission.record import LogWriter, RunResult
from zenomission.ros import topics
from zenomission.ros.bag import Recorder
from zenomission.ros.env import start_node
from zenomission.ros.messages import marta_msgs
from zenomission.sim.scenario import Scenario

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
    ) -> None:
        self.publish = publish
        self.make_list = make_list
        self.empty = empty
        self.status = "UNKNOWN"
        #: The waypoints last uploaded and not deleted (for /posWay).
        self.loaded: tuple[Waypoint, ...] = ()

    def state(self) -> str:
        """The mission manager's state as last heard (upper case)."""
        return self.status

    def upload(self, waypoints: Sequence[Waypoint], steered: bool = False) -> None:
        """Publish the list on zeno/mm/upload_mission (Zeno flies a steered stretch as any
        list: ``steered`` changes nothing)."""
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
        self.loaded = ()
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
    writer: LogWriter | None = None,
) -> RunResult:
    """Run the planner node until the mission is done, or ``max_time_s`` seconds of mission
    time (wall time while the vehicle is silent) have passed and the vehicle was sent home;
    returns the run (records as simulate's, written as the run goes with ``writer``).

    Raises :class:`~zenomission.ros.env.RosUnavailable` if ROS is missing or no master
    answers at ``master_uri`` (default $ROS_MASTER_URI), and
    :class:`~zenomission.errors.ZenoError` if no vehicle is heard within
    ``connect_timeout_s`` seconds. The bag, if asked for, is complete when this returns,
    also after Ctrl-C; a run that never started leaves none.
    """
    if abs(params.area.cell_m[0] - params.area.cell_m[1]) > 1e-9:
        raise ZenoError(
            f"dimensioni_celle {list(params.area.cell_m)}: nav_msgs/OccupancyGrid needs square cells"
        )
    uri = start_node("zenomission_planner", master_uri)
    node = _PlannerNode(params, tracker, scenario, say, writer)
    try:
        node.wait_for_vehicle(connect_timeout_s)
        if bag_path:
            node.recorder = Recorder(bag_path, force)
        say(f"ros: node zenomission_planner on {uri}: vehicle heard")
        node.planner.set_budget(max_time_s, f"--max-time {max_time_s:g} s")
        node.run(max_time_s, stop)
    except KeyboardInterrupt as exc:
        node.session.result.interrupted = interruption(exc)
        node.session.log(node.planner.t_s, "interrupted by the operator: pausing the vehicle")
        say("ros: interrupted: pausing the vehicle")
        node.link.pause()
    finally:
        node.close()
    return node.session.finish(max_time_s)


class _PlannerNode:
    """The subscriptions, publishers and loop of ``run_node`` (rospy initialised)."""

    def __init__(
        self,
        params: Params,
        tracker: Tracker,
        scenario: Scenario | None,
        say: Callable[[str], None],
        writer: LogWriter | None = None,
    ) -> None:
        import rospy
        from nav_msgs.msg import OccupancyGrid
        from std_msgs.msg import Empty, Float32, Float32MultiArray, String

        self.rospy = rospy
        self.grid_kind, self.float_kind, self.array_kind = OccupancyGrid, Float32, Float32MultiArray
        self.say = say
        self.area = params.area
        self.recorder: Recorder | None = None
        self.inbox: queue.Queue[tuple[str, Any, float]] = queue.Queue()
        self.me = rospy.get_name()
        mm = marta_msgs()
        self._listen(topics.NAV_STATUS, mm.NavStatus)
        self._listen(topics.MISSION_STATUS, String)
        if scenario is None:
            self._listen(topics.READING, Float32)
        for topic in topics.MAPS.values():
            self._listen(topic, OccupancyGrid)
        kinds = {
            topics.UPLOAD: mm.WaypointList,
            topics.START: Empty,
            topics.PAUSE: Empty,
            topics.DELETE: Empty,
            topics.POS_WAY: Float32MultiArray,
            **{t: OccupancyGrid for t in topics.MAPS.values()},
        }
        if scenario is not None:
            kinds[topics.READING] = Float32
        latched = (topics.UPLOAD, topics.POS_WAY)
        self.pubs = {
            t: rospy.Publisher(t, k, queue_size=50, latch=t in latched) for t, k in kinds.items()
        }
        self.session = Session(
            params,
            tracker,
            lambda log: Sequencer(
                RosLink(self.publish, lambda w: topics.waypoint_list(mm, w), Empty), log
            ),
            scenario,
            name="ros",
            writer=writer,
        )
        commander = self.session.commander
        assert isinstance(commander, Sequencer) and isinstance(commander.link, RosLink)
        self.link = commander.link
        self.planner = self.session.planner
        #: The vehicle's clock (s) at the last navigation message.
        self.stamp_s = 0.0
        self.last_nav = time.monotonic()
        self.external_maps = False
        self.grids: dict[str, Any] = {}

    def _listen(self, topic: str, kind: Any) -> None:
        def queue_it(message: Any) -> None:
            # The node publishes the maps it builds: its own messages are not news.
            if message._connection_header.get("callerid") != self.me:
                self.inbox.put((topic, message, time.monotonic()))

        self.rospy.Subscriber(topic, kind, queue_it, queue_size=200)

    def publish(self, topic: str, message: Any) -> None:
        """Publish, and record in the bag."""
        self.pubs[topic].publish(message)
        if self.recorder:
            self.recorder.write(topic, message)

    def wait_for_vehicle(self, timeout_s: float) -> None:
        """Wait (at most ``timeout_s`` s) until a navigation status has arrived and the
        mission manager subscribes to uploads (a message published before that is lost)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            with self.inbox.mutex:  # rospy's threads put into it meanwhile
                heard = any(item[0] == topics.NAV_STATUS for item in self.inbox.queue)
            if heard and self.pubs[topics.UPLOAD].get_num_connections() > 0:
                return
            time.sleep(0.05)
        raise ZenoError(
            f"no vehicle within {timeout_s:g} s: nothing on {topics.NAV_STATUS}, or nobody "
            f"subscribes to {topics.UPLOAD} (is the vehicle's mission manager running?)"
        )

    def run(self, max_time_s: float, stop: Callable[[], bool]) -> None:
        """Handle what arrives, in order, until done, ``max_time_s`` (s of mission time: the
        vehicle is then sent home), the commander gives up, or ``stop()``."""
        next_publish = 0.0
        session = self.session
        while self.planner.phase != "done" and not stop():
            try:
                item = self.inbox.get(timeout=0.05)
            except queue.Empty:
                pass
            else:
                while True:
                    # Decide on the newest position only: older ones queued are recorded.
                    self.planner.deciding = self.inbox.empty()
                    self.handle(*item)
                    if self.inbox.empty():
                        break
                    item = self.inbox.get_nowait()
                self.planner.deciding = True
            session.flush()
            if session.commander.failure is not None:
                session.result.stopped = session.commander.failure
                self.say(f"ros: {session.commander.failure}")
                return
            if session.elapsed_s() >= max_time_s:
                silent = " (the vehicle is silent)" if session.link_lost else ""
                session.send_home(
                    f"--max-time {max_time_s:g} s reached{silent}", lambda t: self.say(f"ros: {t}")
                )
                return
            self.session.watch_link(
                time.monotonic() - self.last_nav,
                LINK_LOSS_S,
                "navigation",
                lambda text: self.say(f"ros: {text}"),
            )
            now = time.monotonic()
            if now >= next_publish and self.session.nav is not None:
                next_publish = now + PUBLISH_PERIOD_S
                self.publish_display()

    def handle(self, topic: str, message: Any, heard: float) -> None:
        """One message (``heard`` at this monotonic time, s)."""
        if self.recorder:
            self.recorder.write(topic, message)
        if topic == topics.MISSION_STATUS:
            self.link.status = str(message.data).strip().upper()
        elif topic == topics.NAV_STATUS:
            self.last_nav = heard
            self.stamp_s = message.header.stamp.to_sec()
            vn, ve = message.ned_speed.x, message.ned_speed.y
            speed = math.hypot(vn, ve)
            nav = NavStatus(
                self.stamp_s,
                message.position.latitude,
                message.position.longitude,
                message.position.depth,
                message.orientation.yaw,
                speed,
                self.link.status,
                0,  # NavStatus does not say which waypoint is current
                course_rad=math.atan2(ve, vn) if speed > 0 else None,
            )
            reading = self.session.on_nav(nav)
            if reading is not None:  # the virtual sensor's, published as the sensing team did
                self.publish(topics.READING, self.float_kind(reading))
        elif topic == topics.READING:
            self.session.on_reading(self.stamp_s, float(message.data))
        elif topic in topics.MAPS.values():
            self._map(topic, message)

    def _map(self, topic: str, message: Any) -> None:
        which = next(k for k, v in topics.MAPS.items() if v == topic)
        data = topics.grid_array(message, self.area.grid_shape)
        if data is None:
            self.session.log(
                self.planner.t_s,
                f"{topic}: grid of {message.info.height} x {message.info.width} cells, "
                f"not the work area's {self.area.grid_shape}: ignored",
            )
            return
        self.grids[which] = data
        if which == "virtual":
            if not self.external_maps:
                self.external_maps = True
                self.session.log(self.planner.t_s, "maps: using the mapping team's")
            self.planner.maps.load_grids(data, self.grids.get("reliable"), self.grids.get("flag"))

    def publish_display(self) -> None:
        """/posWay, and the maps while the node builds them itself."""
        nav = self.session.nav
        assert nav is not None
        here = (nav.lat_deg, nav.lon_deg)
        self.publish(
            topics.POS_WAY,
            self.array_kind(data=topics.pos_way(self.area, here, self.link.loaded)),
        )
        if self.external_maps:
            return
        stamp = self.rospy.Time.now()
        for which, topic in topics.MAPS.items():
            data = self.planner.maps.occupancy_grid(which)
            self.publish(topic, topics.occupancy_grid(self.grid_kind, self.area, data, stamp))

    def close(self) -> None:
        """Finish the bag (if any) and shut the node down; the run's log is kept whatever
        happens to the bag."""
        try:
            if self.recorder:
                self.recorder.close()
        except (ZenoError, OSError) as exc:
            self.say(f"ros: the bag was not kept: {exc}")
        finally:
            self.rospy.signal_shutdown("zenomission ros: over")
