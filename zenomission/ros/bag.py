"""Recording a run to a ROS 1 bag with Debian's rosbag, written atomically.

The bag is written to a temporary file next to the target and renamed over it when the
run ends, so an interrupted run never leaves half a bag under the final name. Each
message is stamped with the ROS time at which the node handled it; the connection
records carry the full message definitions (marta_msgs included), so ``rosbag info``
and ``rosbag play`` work on a machine without marta_msgs.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from zenomission.fileio import move_into_place


class Recorder:
    """Writes messages to ``path`` (a .bag); :meth:`close` finishes and renames it (over an
    existing file only with ``force``)."""

    def __init__(self, path: Path, force: bool = False) -> None:
        import rosbag

        self.path = Path(path)
        self.force = force
        self.tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        self.bag = rosbag.Bag(str(self.tmp), "w")

    def write(self, topic: str, message: Any) -> None:
        """Record ``message`` on ``topic`` (absolute name) at the current ROS time."""
        import rospy

        name = topic if topic.startswith("/") else f"/{topic}"
        self.bag.write(name, message, rospy.Time.now())

    def close(self) -> None:
        """Finish the bag and move it to its final name."""
        try:
            self.bag.close()
            move_into_place(self.tmp, self.path, self.force)
        finally:
            self.tmp.unlink(missing_ok=True)
