"""``zenomission convert``: between the four plan formats, saying what cannot be carried."""

from __future__ import annotations

import click

from zenomission.cli.console import console, warn
from zenomission.cli.options import force_option
from zenomission.export import FORMATS, format_for
from zenomission.export.readers import read_plan
from zenomission.fileio import write_atomic

#: What each output format cannot hold.
LOSSES = {
    "waypoints": "a .waypoints file carries no geofence and no rally (recovery) point",
    "yaml": "a WaypointList carries no home, geofence or recovery point",
}


@click.command("convert")
@click.argument("input_file", type=click.Path(dir_okay=False))
@click.argument("output_file", type=click.Path(dir_okay=False))
@click.option(
    "--from",
    "fmt_in",
    type=click.Choice(sorted(FORMATS)),
    default=None,
    help="Input format (default: from the extension).",
)
@click.option(
    "--to",
    "fmt_out",
    type=click.Choice(sorted(FORMATS)),
    default=None,
    help="Output format (default: from the extension).",
)
@force_option
def command(
    input_file: str, output_file: str, fmt_in: str | None, fmt_out: str | None, force: bool
) -> None:
    """Convert a plan between .yaml (WaypointList), .waypoints, .plan and .geojson.

    Waypoints keep their position (to well under 1 cm), speed and depth; what the output
    format cannot hold is said in a warning, and so is what the input had that is dropped.

    \b
    Example:
      zenomission convert plans/laghetti_campo_from_V0.plan v0.waypoints
    """
    mission, warnings = read_plan(input_file, fmt_in)
    exporter = format_for(output_file, fmt_out)
    for w in warnings:
        if "carries no" not in w:  # the input's own limits are not news about the output
            warn(w)
    if exporter.name in LOSSES and (mission.fence_ll_deg or exporter.name == "yaml"):
        warn(f"{output_file}: {LOSSES[exporter.name]}")
    write_atomic(output_file, exporter.render(mission), force=force)
    console.print(f"wrote {output_file} ({exporter.name}, {len(mission.waypoints)} waypoints)")
