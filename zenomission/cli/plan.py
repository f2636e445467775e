"""``zenomission plan``: the exploration mission from the vehicle's position."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import click

from zenomission.area import LatLon
from zenomission.cli.console import console, duration_text, figures_table, warn
from zenomission.cli.options import (
    load_or_exit,
    output_options,
    params_argument,
    plot_option,
    start_option,
)
from zenomission.errors import OutputExistsError, PlanningError
from zenomission.estimate import estimate_duration_s, model_text
from zenomission.export import format_for
from zenomission.fileio import write_atomic
from zenomission.geo import distance_m
from zenomission.mission import Mission
from zenomission.params import MAX_LEG_M, Params
from zenomission.patterns import EXPLORATION, plan_exploration
from zenomission.summary import mission_figures


def check_start(mission: Mission, start: LatLon) -> None:
    """Refuse a launch point farther than the vehicle's 1 km limit from the first waypoint."""
    d = distance_m(start, mission.waypoints[0].ll)
    if d > MAX_LEG_M:
        raise PlanningError(
            f"--start is {d:.0f} m from the first waypoint; the vehicle refuses legs over {MAX_LEG_M:g} m "
            "(is it LAT,LON in that order?)"
        )


def write_plot(
    plot_file: str | None,
    mission: Mission | None,
    params: Params,
    force: bool,
    title: str,
    patches_ll: Sequence[Sequence[LatLon]] = (),
) -> None:
    """Draw the plan (or the bare area), and the patches given (rings of lat, lon deg), to
    ``plot_file`` if one was asked for."""
    if plot_file:
        from zenomission.plot import mission_png

        write_atomic(
            plot_file,
            mission_png(
                mission, params, params.vertices_as_typed, title=title, patches_ll=patches_ll
            ),
            force=force,
        )


def write_and_report(
    mission: Mission,
    params: Params,
    output: str,
    fmt: str | None,
    force: bool,
    plot_file: str | None = None,
    patches_ll: Sequence[Sequence[LatLon]] = (),
) -> None:
    """Write the mission in its format (atomically), its picture if asked (with the patches
    given, rings of lat, lon deg), and print its summary."""
    exporter = format_for(output, fmt)
    text = exporter.render(mission)
    for w in mission.warnings:
        warn(w)
    if plot_file and Path(plot_file).exists() and not force:
        raise OutputExistsError(f"{plot_file}: exists (use --force to overwrite it)")
    write_atomic(output, text, force=force)
    write_plot(
        plot_file,
        mission,
        params,
        force,
        f"{Path(params.source).name}: {mission.pattern}",
        patches_ll,
    )
    f = mission_figures(mission, params)
    rows = [
        ("pattern", f["pattern"]),
        ("waypoints", f"{f['waypoints']}  ({' '.join(w.name for w in mission.waypoints)})"),
        ("path length", f"{f['length_m']:.1f} m"),
        ("duration", f"{duration_text(estimate_duration_s(mission))} ({model_text()})"),
        (
            "duration, no turns",
            f"{duration_text(f['duration_s'])} at {f['speed_mps']:g} m/s (length / speed)",
        ),
        ("longest leg", f"{f['longest_leg_m']:.1f} m"),
        ("coverage", f"{100 * f['coverage']:.1f} % of the area within r = {params.radius_m:g} m"),
        ("written", f"{output} ({exporter.name})"),
    ]
    figures_table("mission", rows)


@click.command("plan")
@params_argument
@start_option
@click.option(
    "--pattern",
    type=click.Choice(sorted(EXPLORATION)),
    default="clessidra-rombo",
    show_default=True,
    help="Exploration pattern.",
)
@click.option(
    "--spacing",
    "spacing_m",
    type=float,
    default=None,
    help="Transect spacing in metres (default 2 r); transects only.",
)
@output_options
@plot_option
def command(
    params_file: str,
    start: LatLon,
    pattern: str,
    spacing_m: float | None,
    output: str,
    fmt: str | None,
    force: bool,
    plot_file: str | None,
) -> None:
    """Compute the exploration mission from the vehicle's launch position and export it.

    clessidra-rombo (the report's hourglass-then-rhombus, 9 waypoints) starts at the
    vertex nearest --start and ends at WP0; transects is a lawnmower clear of the border
    by border_clearance, in the direction that makes the trip shortest, ending at the
    recovery point. The launch point is written as MAVLink home only.

    \b
    Examples:
      zenomission plan templates/laghetti_campo.yaml --start 43.70600,10.47500 -o explore.waypoints
      zenomission plan templates/laghetti_campo.yaml --start 43.70600,10.47500 \\
          --pattern transects --spacing 6 -o lawnmower.plan
    """
    if spacing_m is not None and pattern != "transects":
        raise click.UsageError("--spacing applies to --pattern transects only")
    params = load_or_exit(params_file, allow_order=True)
    options = {"spacing_m": spacing_m} if pattern == "transects" else {}
    mission = plan_exploration(pattern, params, start, **options)
    check_start(mission, start)
    write_and_report(mission, params, output, fmt, force, plot_file)
    console.print(f"wrote {output}")
