"""The marta_msgs messages, generated with genpy (no catkin) into the cache at first use.

The ``.msg`` files in ``zenomission/ros/msg`` are the report's definitions (Listings 1.8,
1.9 and 1.11) word for word. ROS matches publishers and subscribers by the md5 of each
definition, so they must match the robot's own marta_msgs byte for byte in their fields:
compare :func:`md5sums` with ``rosmsg md5 marta_msgs/NavStatus`` on the robot.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib
import os
import shutil
import sys
from pathlib import Path
from types import ModuleType

from zenomission.ros.env import RosUnavailable, cache_dir, ensure_ros

PACKAGE = "marta_msgs"
MSG_DIR = Path(__file__).resolve().parent / "msg"
#: Where genpy finds the standard messages the marta_msgs ones use (Debian's ros-*-msgs).
SHARE = Path("/usr/share")


def msg_files() -> list[Path]:
    """The shipped .msg files, sorted by name."""
    return sorted(MSG_DIR.glob("*.msg"))


def _generated_root() -> Path:
    digest = hashlib.sha256(b"".join(p.name.encode() + p.read_bytes() for p in msg_files()))
    return cache_dir() / f"marta_msgs-{digest.hexdigest()[:12]}"


def generate(root: Path) -> None:
    """Generate the marta_msgs Python package under ``root`` (``root/marta_msgs/msg``)."""
    import genmsg
    import genpy.generate_initpy
    import genpy.generator

    search = {
        PACKAGE: [str(MSG_DIR)],
        "std_msgs": [str(SHARE / "std_msgs" / "msg")],
        "geometry_msgs": [str(SHARE / "geometry_msgs" / "msg")],
    }
    for pkg, (folder,) in search.items():
        if not Path(folder).is_dir():
            raise RosUnavailable(
                f"{folder} is missing: install Debian's ros-{pkg.replace('_', '-')}"
            )
    tmp = root.with_name(f"{root.name}.{os.getpid()}.tmp")
    out = tmp / PACKAGE / "msg"
    try:
        out.mkdir(parents=True, exist_ok=True)
        code = genpy.generator.MsgGenerator().generate_messages(
            PACKAGE, [str(p) for p in msg_files()], str(out), search
        )
        if code:
            raise RosUnavailable(f"genpy could not generate {PACKAGE} (status {code})")
        genpy.generate_initpy.write_modules(str(out))
        (tmp / PACKAGE / "__init__.py").write_text("")
        with contextlib.suppress(OSError):  # a parallel process may have won the race
            tmp.rename(root)  # atomic: nobody imports a half-made package
        if not root.exists():
            raise RosUnavailable(f"could not write the generated {PACKAGE} to {root}")
    except (genmsg.MsgGenerationException, genmsg.InvalidMsgSpec, OSError) as exc:
        raise RosUnavailable(f"genpy could not generate {PACKAGE} into {root}: {exc}") from None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def marta_msgs() -> ModuleType:
    """The ``marta_msgs.msg`` module (NavStatus, Position, Euler, Quaternion, Waypoint,
    WaypointList), generating it first if needed."""
    ensure_ros()
    root = _generated_root()
    if not (root / PACKAGE / "msg" / "__init__.py").exists():
        generate(root)
    if str(root) not in sys.path:
        sys.path.insert(0, str(root))
    return importlib.import_module(f"{PACKAGE}.msg")


def python_path() -> str:
    """The folders to put on PYTHONPATH so that Debian's own tools (rostopic, rosbag,
    rosmsg) see marta_msgs: the generated package."""
    marta_msgs()
    return str(_generated_root())


def md5sums() -> dict[str, str]:
    """``{"marta_msgs/NavStatus": md5, ...}``: compare with ``rosmsg md5`` on the robot."""
    mod = marta_msgs()
    return {f"{PACKAGE}/{p.stem}": getattr(mod, p.stem)._md5sum for p in msg_files()}
