"""``zenomission upload``: send a plan file to a vehicle and read it back to confirm."""

from __future__ import annotations

import click

from zenomission.cli.console import console, warn
from zenomission.cli.options import connect_option, connect_timeout_option
from zenomission.errors import ZenoError
from zenomission.export import FORMATS
from zenomission.export.readers import read_plan


@click.command("upload")
@click.argument("plan_file", type=click.Path(dir_okay=False))
@connect_option
@click.option(
    "--format",
    "fmt",
    type=click.Choice(sorted(FORMATS)),
    default=None,
    help="Input format (default: from the extension).",
)
@click.option("--start", is_flag=True, help="Start the mission once it is confirmed.")
@connect_timeout_option
def command(
    plan_file: str, url: str, fmt: str | None, start: bool, connect_timeout_s: float
) -> None:
    """Upload a plan (.waypoints, .plan with its fence and rally point, .yaml, .geojson),
    read it back and compare; exit 1 with the reason if the vehicle refuses or the
    read-back differs.

    \b
    Example:
      zenomission upload plans/laghetti_campo_from_V2.plan --connect udpout:127.0.0.1:14550 --start
    """
    from zenomission.link.gcs import GroundLink, plan_items, same_items
    from zenomission.link.mav import MISSION, TYPE_NAMES, mavlink

    mission, warnings = read_plan(plan_file, fmt)
    for w in warnings:
        warn(w)
    ground = GroundLink(url)
    ground.wait_heartbeat(connect_timeout_s)
    if ground.state_name not in ("IDLE",):
        # The mission manager accepts an upload only in IDLE: pause and clear first.
        if ground.state_name == "RUNNING":
            ground.command(mavlink.MAV_CMD_DO_PAUSE_CONTINUE, 0)
        ground.clear(MISSION)
    for mission_type, items in plan_items(mission).items():
        ground.upload_items(items, mission_type)
        back = ground.download_items(mission_type)
        problem = same_items(items, back)
        if problem:
            raise ZenoError(f"{TYPE_NAMES[mission_type]} read-back differs: {problem}")
        console.print(f"{TYPE_NAMES[mission_type]}: {len(items)} items uploaded and confirmed")
    if start:
        ground.command(mavlink.MAV_CMD_MISSION_START, 0, 0)
        console.print("mission started")
