"""``zenomission fly``: the online planner as a ground station for a MAVLink vehicle."""

from __future__ import annotations

import click

from zenomission.cli.console import err_console
from zenomission.cli.options import (
    connect_option,
    load_or_exit,
    load_scenario_or_exit,
    params_argument,
    remote_run_options,
    scenario_option,
    tracker_option,
    write_remote_run,
)
from zenomission.cli.simulate import check_outputs
from zenomission.planning.trackers import TRACKERS


@click.command("fly")
@params_argument
@connect_option
@scenario_option(
    required=False,
    help_text="Virtual sensor on this scenario's field (for a vehicle without the sensor).",
)
@tracker_option
@remote_run_options
def command(
    params_file: str,
    url: str,
    scenario_file: str | None,
    tracker: str,
    log_file: str,
    summary_file: str | None,
    max_time_s: float,
    connect_timeout_s: float,
    force: bool,
) -> None:
    """Drive a MAVLink vehicle with the online planner: wait for its heartbeat, upload,
    start, pause and clear missions, read position and readings, and log as simulate does.
    Ctrl-C pauses the vehicle and writes the log.

    \b
    Example (two terminals):
      zenomission sitl templates/laghetti_campo.yaml --scenario templates/scenarios/round.yaml --speedup 10
      zenomission fly templates/laghetti_campo.yaml --connect udpout:127.0.0.1:14550 --log fly.jsonl
    """
    from zenomission.link.fly import fly

    check_outputs([log_file, summary_file], force)
    params = load_or_exit(params_file, allow_order=True)
    scen = None
    if scenario_file:
        scen = load_scenario_or_exit(scenario_file)
    say = lambda text: err_console.print(text, markup=False, highlight=False)  # noqa: E731
    result = fly(params, url, TRACKERS[tracker](), scen, max_time_s, connect_timeout_s, say)
    write_remote_run("fly", result, log_file, summary_file, force)
