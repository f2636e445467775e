"""``zenomission fly``: the online planner as a ground station for a MAVLink vehicle."""

from __future__ import annotations

import json
import sys

import click

from zenomission.cli.console import console, err_console
from zenomission.cli.options import (
    connect_option,
    connect_timeout_option,
    force_option,
    load_or_exit,
    load_scenario_or_exit,
    log_option,
    max_time_option,
    params_argument,
    scenario_option,
    summary_option,
    tracker_option,
)
from zenomission.cli.simulate import check_outputs
from zenomission.fileio import write_atomic
from zenomission.planning.trackers import TRACKERS


@click.command("fly")
@params_argument
@connect_option
@scenario_option(
    required=False,
    help_text="Virtual sensor on this scenario's field (for a vehicle without the sensor).",
)
@tracker_option
@log_option
@summary_option
@max_time_option
@connect_timeout_option
@force_option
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
    from zenomission.sim.score import summary

    check_outputs([log_file, summary_file], force)
    params = load_or_exit(params_file, allow_order=True)
    scen = None
    if scenario_file:
        scen = load_scenario_or_exit(scenario_file)
    say = lambda text: err_console.print(text, markup=False, highlight=False)  # noqa: E731
    result = fly(params, url, TRACKERS[tracker](), scen, max_time_s, connect_timeout_s, say)
    write_atomic(log_file, "\n".join(result.log_lines()) + "\n", force=force)
    if summary_file:
        write_atomic(summary_file, json.dumps(summary(result), indent=2) + "\n", force=force)
    if result.interrupted:
        console.print(f"fly: interrupted, vehicle paused; wrote {log_file}")
        sys.exit(130)
    console.print(f"fly: phase {result.planner.phase if result.planner else '-'}; wrote {log_file}")
