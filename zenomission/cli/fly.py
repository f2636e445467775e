"""``zenomission fly``: the online planner as a ground station for a MAVLink vehicle."""

from __future__ import annotations

import click

from zenomission.cli.console import err_console
from zenomission.cli.options import (
    connect_option,
    end_run,
    explore_option,
    load_or_exit,
    load_scenario_or_exit,
    open_log,
    params_argument,
    remote_run_options,
    scenario_option,
    sigterm_as_interrupt,
    tracker_option,
)
from zenomission.cli.simulate import check_outputs
from zenomission.planning.trackers import make_tracker


@click.command("fly")
@params_argument
@connect_option
@scenario_option(
    required=False,
    help_text="Virtual sensor on this scenario's field (for a vehicle without the sensor).",
)
@tracker_option
@explore_option
@click.option(
    "--autopilot",
    type=click.Choice(["auto", "ardupilot", "zeno"]),
    default="auto",
    show_default=True,
    help="The vehicle's autopilot: ArduPilot (ArduSub, ArduRover) or Zeno's mission manager; "
    "auto recognises it from its HEARTBEAT.",
)
@click.option(
    "--disarm-at-end",
    is_flag=True,
    help="ArduPilot: disarm once the vehicle holds at the recovery point.",
)
@click.option(
    "--uplink-budget",
    "uplink_budget_bps",
    type=click.FloatRange(min=50.0),
    default=1000.0,
    show_default=True,
    help="Bytes per second (of the vehicle's time) fly may send: a 57.6 kbit/s telemetry "
    "radio shared with telemetry carries about 1000.",
)
@click.option(
    "--ready-timeout",
    "ready_timeout_s",
    type=click.FloatRange(min=1.0),
    default=300.0,
    show_default=True,
    help="ArduPilot: seconds to wait for a usable position estimate before giving up.",
)
@remote_run_options
def command(
    params_file: str,
    url: str,
    scenario_file: str | None,
    tracker: str,
    explore: str | None,
    autopilot: str,
    disarm_at_end: bool,
    uplink_budget_bps: float,
    ready_timeout_s: float,
    log_file: str,
    summary_file: str | None,
    patches_file: str | None,
    max_time_s: float,
    connect_timeout_s: float,
    force: bool,
) -> None:
    """Drive a MAVLink vehicle with the online planner and log as simulate does.

    An ArduPilot vehicle (ArduSub, ArduRover boat) is prepared (streams, a usable position,
    armed), flown in AUTO for exploration, sweeps and the return and in GUIDED round the
    patch, and held at the end (POSHOLD on Sub, HOLD on Rover). Zeno's mission manager
    (zenomission sitl) is driven by pause, delete, upload and start. A mode changed by
    someone else is the pilot taking over: fly stops commanding and exits 1. --max-time
    (mission time, or wall time while the vehicle is silent) sends the vehicle home and
    exits 1. Ctrl-C holds the vehicle, keeps the log and exits 130.

    \b
    Examples (two terminals):
      zenomission sitl templates/laghetti_campo.yaml --scenario templates/scenarios/round.yaml --speedup 10
      zenomission fly templates/laghetti_campo.yaml --connect udpout:127.0.0.1:14550 --log fly.jsonl
    A BlueROV2 (ArduSub) on its companion computer's MAVLink endpoint:
      zenomission fly lake.yaml --connect udpin:0.0.0.0:14550 --scenario lake_field.yaml --log dive.jsonl
    """
    from zenomission.link.fly import FlyOptions, fly

    check_outputs([log_file, summary_file, patches_file], force)
    params = load_or_exit(params_file, allow_order=True)
    scen = None
    if scenario_file:
        scen = load_scenario_or_exit(scenario_file, params)
    options = FlyOptions(
        autopilot=autopilot,
        max_time_s=max_time_s,
        connect_timeout_s=connect_timeout_s,
        ready_timeout_s=ready_timeout_s,
        disarm_at_end=disarm_at_end,
        uplink_budget_bps=uplink_budget_bps,
    )
    say = lambda text: err_console.print(text, markup=False, highlight=False)  # noqa: E731
    writer = open_log(log_file, force)
    try:
        with sigterm_as_interrupt():
            result = fly(
                params, url, make_tracker(tracker, explore), scen, options, say, writer=writer
            )
    except BaseException:
        writer.abandon()
        raise
    end_run("fly", result, writer, summary_file, force, patches_file=patches_file)
