"""Options and arguments shared by the commands, and loading parameters for a command."""

from __future__ import annotations

import contextlib
import math
import signal
import sys
from collections.abc import Callable, Iterator
from typing import Any

import click

from zenomission.area import LatLon
from zenomission.cli.console import err_console, print_problems
from zenomission.errors import Terminated
from zenomission.export import FORMATS
from zenomission.params import Params, load_params
from zenomission.sim.scenario import Scenario


class LatLonType(click.ParamType):
    """``LAT,LON`` in decimal degrees (lat first)."""

    name = "LAT,LON"

    def convert(
        self, value: Any, param: click.Parameter | None, ctx: click.Context | None
    ) -> LatLon:
        if isinstance(value, tuple):
            return value
        parts = str(value).replace(" ", "").split(",")
        try:
            lat, lon = (float(x) for x in parts)
        except ValueError:
            self.fail(
                f"{value!r} is not LAT,LON in decimal degrees (e.g. 43.70600,10.47500)", param, ctx
            )
        if (
            not (math.isfinite(lat) and math.isfinite(lon))
            or not -90 <= lat <= 90
            or not -180 <= lon <= 180
        ):
            self.fail(
                f"{value!r}: latitude must be in [-90, 90] and longitude in [-180, 180] (lat first)",
                param,
                ctx,
            )
        return (lat, lon)


LATLON = LatLonType()

params_argument = click.argument("params_file", metavar="PARAMS", type=click.Path(dir_okay=False))
start_option = click.option(
    "--start",
    "start",
    type=LATLON,
    required=True,
    help="Launch position of the vehicle, LAT,LON in degrees.",
)
output_option = click.option(
    "-o",
    "--output",
    "output",
    type=click.Path(dir_okay=False, writable=False),
    required=True,
    help="Output file; its extension picks the format unless --format is given.",
)
format_option = click.option(
    "--format",
    "fmt",
    type=click.Choice(sorted(FORMATS)),
    default=None,
    help="Output format: "
    + "; ".join(f"{k} ({v.description})" for k, v in sorted(FORMATS.items()))
    + ".",
)
force_option = click.option("--force", is_flag=True, help="Overwrite the output file if it exists.")


def output_options(f: Callable[..., Any]) -> Callable[..., Any]:
    """-o/--output, --format and --force together."""
    return output_option(format_option(force_option(f)))


def load_or_exit(path: str, allow_order: bool) -> Params:
    """Load a parameter file for a command, printing every problem; exit 1 if unusable.

    With ``allow_order`` a file whose vertices are out of canonical order is used in
    canonical order, with a warning that says so.
    """
    result = load_params(path)
    errors = result.errors(allow_order=allow_order)
    print_problems(
        result.problems, as_warning=result.warnings(allow_order=allow_order) if allow_order else ()
    )
    if (
        allow_order
        and result.params is not None
        and any(p.code == "vertex-order" for p in result.problems)
    ):
        click.echo(
            f"warning: {path}: planning with the vertices in canonical order (listed above)",
            err=True,
        )
    if errors or result.params is None:
        sys.exit(1)
    return result.params


plot_option = click.option(
    "--plot",
    "plot_file",
    type=click.Path(dir_okay=False),
    default=None,
    help="Also draw the work area and the path to this PNG (overwritten only with --force).",
)

connect_option = click.option(
    "--connect",
    "url",
    required=True,
    help="pymavlink URL of the vehicle, e.g. udpout:127.0.0.1:14550.",
)
connect_timeout_option = click.option(
    "--connect-timeout",
    "connect_timeout_s",
    type=click.FloatRange(min=1.0),
    default=30.0,
    show_default=True,
    help="Seconds to wait for the vehicle's first heartbeat.",
)
log_option = click.option(
    "--log",
    "log_file",
    type=click.Path(dir_okay=False),
    required=True,
    help="JSON Lines log, one record per sensor sample.",
)
summary_option = click.option(
    "--summary",
    "summary_file",
    type=click.Path(dir_okay=False),
    default=None,
    help="Summary JSON (scored against the scenario's true field).",
)
patches_option = click.option(
    "--patches",
    "patches_file",
    type=click.Path(dir_okay=False),
    default=None,
    help="GeoJSON of the patches gone round: each one's estimated soglia contour, area, "
    "centroid, when, drift ([lon, lat]).",
)


def autopilot_option(help_text: str) -> Callable[..., Any]:
    """``--autopilot zeno|ardupilot`` (default zeno), with the command's own help."""
    return click.option(
        "--autopilot",
        type=click.Choice(["zeno", "ardupilot"]),
        default="zeno",
        show_default=True,
        help=help_text,
    )


frame_option = click.option(
    "--frame",
    type=click.Choice(["sub", "boat"]),
    default="sub",
    show_default=True,
    help="With --autopilot ardupilot: ArduSub (steered by position and velocity) or "
    "ArduRover on a boat (by velocity).",
)
max_time_option = click.option(
    "--max-time",
    "max_time_s",
    type=click.FloatRange(min=1.0),
    default=7200.0,
    show_default=True,
    help="Mission seconds (the vehicle's clock since the mission started; wall seconds while "
    "it is silent) before the vehicle is sent home and the run ends with exit 1.",
)


def remote_run_options(f: Callable[..., Any]) -> Callable[..., Any]:
    """--log, --summary, --patches, --max-time, --connect-timeout and --force: what ``fly``
    and ``ros`` share."""
    return log_option(
        summary_option(patches_option(max_time_option(connect_timeout_option(force_option(f)))))
    )


@contextlib.contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """While the block runs, SIGTERM raises :class:`Terminated` (a KeyboardInterrupt)."""

    def handler(signum: int, frame: Any) -> None:
        raise Terminated()

    try:
        previous = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread: leave SIGTERM alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def open_log(log_file: str, force: bool) -> Any:
    """The log writer of an online run (``FILE.part`` until the run ends)."""
    from zenomission.record import LogWriter

    return LogWriter(log_file, force=force)


def end_run(
    command: str,
    result: Any,
    writer: Any,
    summary_file: str | None,
    force: bool,
    extra: str = "",
    patches_file: str | None = None,
    doc: dict[str, Any] | None = None,
) -> None:
    """Close an online run's log (``simulate``, ``fly``, ``ros``), write its summary (``doc``
    when the caller has already made it) and
    its patches, say how it ended, and exit: 0 only for a mission flown to its end; 1 if it
    was cut short (time limit, a vehicle that refused, a pilot who took over); 130 on
    Ctrl-C, 143 on SIGTERM (the vehicle was held)."""
    import json

    from zenomission.export import patches
    from zenomission.fileio import write_atomic
    from zenomission.sim.score import summary

    log_path = writer.close(result)
    if summary_file:
        doc = summary(result) if doc is None else doc
        write_atomic(summary_file, json.dumps(doc, indent=2) + "\n", force=force)
    if patches_file and result.planner is not None:
        found = result.planner.patch_estimates
        write_atomic(patches_file, patches.render(result.params.area, found), force=force)
        extra += f", {patches_file} ({len(found)} patch{'es' if len(found) != 1 else ''})"
    phase = result.planner.phase if result.planner else "-"
    if result.interrupted:
        click.echo(
            f"{command}: interrupted in phase {phase}, vehicle held; wrote {log_path}{extra}"
        )
        sys.exit(143 if result.interrupted == "SIGTERM" else 130)
    if result.stopped or result.timed_out or phase != "done":
        why = result.stopped or "the mission did not end"
        click.echo(f"{command}: stopped in phase {phase}: {why}; wrote {log_path}{extra}")
        err_console.print(f"[bold red]error:[/] {command}: {why}", highlight=False)
        sys.exit(1)
    click.echo(f"{command}: phase {phase}; wrote {log_path}{extra}")


def scenario_option(required: bool, help_text: str) -> Callable[..., Any]:
    """``--scenario FILE`` (the scenario's field, start and sensor), required or not."""
    return click.option(
        "--scenario",
        "scenario_file",
        type=click.Path(dir_okay=False),
        required=required,
        default=None,
        help=help_text,
    )


def tracker_option(f: Callable[..., Any]) -> Callable[..., Any]:
    """``--tracker NAME``, the circumnavigation strategy (default: the robust one)."""
    from zenomission.planning.trackers import DEFAULT_TRACKER, TRACKERS

    return click.option(
        "--tracker",
        type=click.Choice(sorted(TRACKERS)),
        default=DEFAULT_TRACKER,
        show_default=True,
        help="Circumnavigation strategy.",
    )(f)


def explore_option(f: Callable[..., Any]) -> Callable[..., Any]:
    """``--explore PATTERN``, the online exploration (default: the tracker's own)."""
    from zenomission.planning.planner import EXPLORATIONS

    return click.option(
        "--explore",
        type=click.Choice(EXPLORATIONS),
        default=None,
        help="Exploration pattern (default: transects for the robust tracker, the report's "
        "clessidra-rombo for seed and backup).",
    )(f)


master_option = click.option(
    "--master",
    "master_uri",
    default=None,
    help="ROS master URI (default: $ROS_MASTER_URI, else http://127.0.0.1:11311).",
)


#: The horizon (s) of a navigation error's random walk when no time budget is set: an hour.
NAV_HORIZON_S = 3600.0


def load_scenario_or_exit(path: str, params: Params | None = None) -> Scenario:
    """Load a scenario file for a command, printing every problem; exit 1 if unusable.
    With ``params``, also warn where the scenario's world is worse than the parameter
    file tells the planner (navigation error, sensor lag)."""
    from zenomission.sim.scenario import load_scenario, world_warnings

    scen, problems = load_scenario(path)
    print_problems(problems)
    if scen is None:
        sys.exit(1)
    if params is not None:
        horizon = params.max_mission_s or NAV_HORIZON_S
        print_problems(world_warnings(scen, params, horizon))
    return scen
