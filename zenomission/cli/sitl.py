"""``zenomission sitl``: the vehicle stub served over MAVLink 2 on loopback."""

from __future__ import annotations

import click

from zenomission.cli.console import err_console
from zenomission.cli.options import load_or_exit, load_scenario_or_exit, params_argument


@click.command("sitl")
@params_argument
@click.option(
    "--scenario",
    "scenario_file",
    type=click.Path(dir_okay=False),
    required=True,
    help="Scenario file: the field the stub's sensor reads.",
)
@click.option(
    "--listen",
    default="udpin:127.0.0.1:14550",
    show_default=True,
    help="pymavlink URL to serve on (keep it on loopback for rehearsals).",
)
@click.option(
    "--speedup",
    type=click.FloatRange(0.1, 1000),
    default=1.0,
    show_default=True,
    help="Simulated seconds per wall second.",
)
@click.option(
    "--sysid", type=click.IntRange(1, 255), default=1, show_default=True, help="MAVLink system id."
)
@click.option(
    "--drop-mission",
    "drop",
    type=click.FloatRange(0, 0.9),
    default=0.0,
    hidden=True,
    help="Test option: fraction of incoming mission messages dropped.",
)
def command(
    params_file: str, scenario_file: str, listen: str, speedup: float, sysid: int, drop: float
) -> None:
    """Serve the closed-loop vehicle stub as a MAVLink 2 vehicle (HEARTBEAT, position,
    attitude, the pollutant reading as NAMED_VALUE_FLOAT "POLLUT"; the mission protocol for
    MISSION, FENCE and RALLY; MISSION_START, DO_PAUSE_CONTINUE, DO_SET_MODE,
    GET_HOME_POSITION). Ctrl-C stops it.

    \b
    Example:
      zenomission sitl templates/laghetti_campo.yaml --scenario templates/scenarios/round.yaml \\
          --listen udpin:127.0.0.1:14550 --speedup 10
    """
    from zenomission.link.sitl import SitlVehicle

    params = load_or_exit(params_file, allow_order=True)
    scen = load_scenario_or_exit(scenario_file)
    vehicle = SitlVehicle(
        params,
        scen,
        listen,
        speedup,
        sysid,
        drop,
        log=lambda text: err_console.print(text, markup=False, highlight=False),
    )
    err_console.print(
        f"sitl: serving on {listen} (system {sysid}), {speedup:g} x real time; Ctrl-C stops",
        highlight=False,
    )
    try:
        vehicle.run()
    except KeyboardInterrupt:
        err_console.print("sitl: stopped", highlight=False)
