"""Reaching Debian's ROS 1 (rospy, genpy, rosbag) from zenomission's own interpreter.

Debian packages ROS 1 for its system Python (``/usr/lib/python3/dist-packages``). Putting
that whole folder on ``sys.path`` would also shadow zenomission's own dependencies, so a
cache folder holds links to the ROS modules only (:data:`ROS_MODULES`), and that folder
goes on the path. The marta_msgs classes are generated there too, with genpy, from the
``.msg`` files shipped in ``zenomission/ros/msg`` (see :mod:`zenomission.ros.messages`).

Defaults keep ROS on loopback: ``ROS_MASTER_URI`` http://127.0.0.1:11311 and
``ROS_IP`` 127.0.0.1 unless the environment says otherwise (a node that advertises a
host name that does not resolve is never reached by its subscribers).
"""

from __future__ import annotations

import importlib.util
import os
import sys
import xmlrpc.client
from pathlib import Path
from typing import Any

from zenomission.errors import ZenoError

#: Where Debian's ROS Python modules live (first match wins).
DIST_PACKAGES = (Path("/usr/lib/python3/dist-packages"),)
#: What zenomission needs of them: the client library, message generation, bags, and
#: what those import in turn.
ROS_MODULES = (
    "rospy",
    "rosgraph",
    "roslib",
    "rospkg",
    "catkin",
    "catkin_pkg",
    "genpy",
    "genmsg",
    "std_msgs",
    "geometry_msgs",
    "nav_msgs",
    "actionlib_msgs",
    "rosgraph_msgs",
    "roscpp",
    "rosbag",
    "roslz4",
    "Cryptodome",
    "gnupg.py",
    "netifaces",
)
DEFAULT_MASTER_URI = "http://127.0.0.1:11311"
#: The Debian packages that provide the above (for the error message).
DEBIAN_PACKAGES = (
    "python3-rospy python3-genpy python3-genmsg python3-std-msgs python3-nav-msgs "
    "python3-geometry-msgs python3-rosbag python3-roslaunch python3-rostopic "
    "ros-std-msgs ros-geometry-msgs"
)


class RosUnavailable(ZenoError):
    """ROS 1 is not installed here, or no master answers."""


def cache_dir() -> Path:
    """zenomission's cache folder: $ZENOMISSION_CACHE, else $XDG_CACHE_HOME/zenomission,
    else ~/.cache/zenomission."""
    if os.environ.get("ZENOMISSION_CACHE"):
        return Path(os.environ["ZENOMISSION_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "zenomission"


def dist_packages() -> Path | None:
    """The folder holding Debian's rospy, or None if ROS 1 is not installed."""
    for folder in DIST_PACKAGES:
        if (folder / "rospy" / "__init__.py").exists():
            return folder
    return None


def _linked_modules(source: Path) -> Path:
    """A cache folder with links to ``ROS_MODULES`` in ``source`` (made once, mended if stale)."""
    folder = cache_dir() / "ros-python"
    folder.mkdir(parents=True, exist_ok=True)
    for name in ROS_MODULES:
        matches = sorted(source.glob(name)) or sorted(source.glob(f"{name}.cpython-*.so"))
        for target in matches:
            link = folder / target.name
            if link.is_symlink() and link.resolve() == target.resolve():
                continue
            tmp = folder / f".{target.name}.tmp{os.getpid()}"
            tmp.unlink(missing_ok=True)
            tmp.symlink_to(target)
            tmp.replace(link)  # atomic: a parallel process never sees a half-made link
    return folder


def ensure_ros() -> None:
    """Make rospy, genpy and rosbag importable, and set loopback defaults for ROS_IP and
    ROS_MASTER_URI; raise :class:`RosUnavailable` if ROS 1 is not installed or does not load."""
    os.environ.setdefault("ROS_IP", "127.0.0.1")
    os.environ.setdefault("ROS_MASTER_URI", DEFAULT_MASTER_URI)
    os.environ.setdefault("ROS_HOME", str(cache_dir() / "ros-home"))
    if importlib.util.find_spec("rospy") is None:
        source = dist_packages()
        if source is None:
            raise RosUnavailable(
                "ROS 1 is not installed: zenomission uses Debian's packages "
                f"(apt-get install --no-install-recommends {DEBIAN_PACKAGES})"
            )
        folder = str(_linked_modules(source))
        if folder not in sys.path:
            sys.path.insert(0, folder)
    try:
        import genpy  # noqa: F401
        import rosbag  # noqa: F401
        import rospy  # noqa: F401
    except ImportError as exc:
        raise RosUnavailable(f"Debian's ROS 1 does not load here: {exc}") from None


def ros_available() -> str | None:
    """None if ROS 1 can be used here, else the reason it cannot (for skipping tests)."""
    try:
        ensure_ros()
    except RosUnavailable as exc:
        return str(exc)
    return None


def check_master(uri: str, timeout_s: float = 2.0) -> None:
    """Raise :class:`RosUnavailable` unless a ROS master answers at ``uri`` within
    ``timeout_s`` seconds (rospy.init_node would wait for one forever)."""
    import socket

    old = socket.getdefaulttimeout()
    socket.setdefaulttimeout(timeout_s)
    try:
        answer: Any = xmlrpc.client.ServerProxy(uri).getPid("/zenomission_probe")
        code = answer[0]
        if code != 1:
            raise RosUnavailable(f"the ROS master at {uri} refused the probe (code {code})")
    except (OSError, ValueError, xmlrpc.client.Error) as exc:  # ValueError: a malformed URI
        raise RosUnavailable(
            f"no ROS master answers at {uri} ({exc.__class__.__name__}: {exc}); start one "
            "with `roscore -p PORT` or set --master / ROS_MASTER_URI"
        ) from None
    finally:
        socket.setdefaulttimeout(old)


def start_node(name: str, master_uri: str | None = None) -> str:
    """Load ROS and marta_msgs, check the master (``master_uri``, default $ROS_MASTER_URI)
    and initialise this process's rospy node ``name`` (once per process, Ctrl-C left to
    the caller); returns the master's URI. Raises :class:`RosUnavailable`."""
    from zenomission.ros.messages import marta_msgs

    ensure_ros()
    if master_uri:
        os.environ["ROS_MASTER_URI"] = master_uri
    uri = os.environ["ROS_MASTER_URI"]
    check_master(uri)
    marta_msgs()
    import rospy

    try:
        rospy.init_node(name, disable_signals=True)
    except rospy.ROSException as exc:
        raise RosUnavailable(f"rospy could not start node {name} on {uri}: {exc}") from None
    return uri
