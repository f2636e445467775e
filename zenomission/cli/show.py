"""``zenomission show``: draw any plan file and print its summary."""

from __future__ import annotations

import click

from zenomission.cli.console import console, duration_text, figures_table, warn
from zenomission.cli.options import force_option
from zenomission.export import FORMATS
from zenomission.export.readers import read_plan
from zenomission.fileio import write_atomic
from zenomission.mission import Mission


def summary_rows(mission: Mission) -> list[tuple[str, str]]:
    """Waypoints, length, duration and depth range of a plan."""
    depths = [w.depth_m for w in mission.waypoints]
    return [
        ("waypoints", str(len(mission.waypoints))),
        ("path length", f"{mission.length_m():.1f} m"),
        (
            "duration",
            f"{duration_text(mission.duration_s())} at {mission.speed_mps:g} m/s (turns not counted)",
        ),
        ("depth range", f"{min(depths):.1f} - {max(depths):.1f} m"),
        ("home", f"{mission.home_ll_deg[0]:.7f}, {mission.home_ll_deg[1]:.7f}"),
        ("fence", f"{len(mission.fence_ll_deg)} vertices" if mission.fence_ll_deg else "none"),
    ]


@click.command("show")
@click.argument("plan_file", type=click.Path(dir_okay=False))
@click.option(
    "--format",
    "fmt",
    type=click.Choice(sorted(FORMATS)),
    default=None,
    help="Input format (default: from the extension).",
)
@click.option(
    "-o",
    "--output",
    "output",
    type=click.Path(dir_okay=False),
    default=None,
    help="Draw the plan to this PNG.",
)
@force_option
def command(plan_file: str, fmt: str | None, output: str | None, force: bool) -> None:
    """Print the summary of a plan file and draw it: .yaml WaypointList, .waypoints, .plan,
    .geojson, whether zenomission or another tool wrote it.

    \b
    Example:
      zenomission show plans/laghetti_campo_from_V0.plan -o v0.png
    """
    mission, warnings = read_plan(plan_file, fmt)
    for w in warnings:
        warn(w)
    figures_table(plan_file, summary_rows(mission))
    if output:
        from zenomission.plot import mission_png

        write_atomic(output, mission_png(mission, title=plan_file), force=force)
        console.print(f"wrote {output}")
