"""``zenomission ros``: the online planner as a ROS 1 node on Zeno's topics."""

from __future__ import annotations

from pathlib import Path

import click

from zenomission.cli.console import err_console
from zenomission.cli.options import (
    end_run,
    explore_option,
    load_or_exit,
    load_scenario_or_exit,
    master_option,
    open_log,
    params_argument,
    remote_run_options,
    scenario_option,
    sigterm_as_interrupt,
    tracker_option,
)
from zenomission.cli.simulate import check_outputs
from zenomission.planning.trackers import make_tracker


@click.command("ros")
@params_argument
@tracker_option
@explore_option
@scenario_option(
    required=False,
    help_text="Virtual sensor on this scenario's field: the node samples it at each "
    "navigation message and publishes percentuale_inquinante, as the sensing team did.",
)
@click.option(
    "--bag",
    "bag_file",
    type=click.Path(dir_okay=False),
    default=None,
    help="Record every topic of the run to this ROS 1 bag.",
)
@master_option
@remote_run_options
def command(
    params_file: str,
    tracker: str,
    explore: str | None,
    scenario_file: str | None,
    bag_file: str | None,
    master_uri: str | None,
    log_file: str,
    summary_file: str | None,
    patches_file: str | None,
    max_time_s: float,
    connect_timeout_s: float,
    force: bool,
) -> None:
    """Run the online planner as a rospy node on Zeno's topics: /nav_status and
    zeno/mm/mission_status in, the readings (percentuale_inquinante) or the mapping team's
    maps in, WaypointLists and start/pause/delete out, /posWay and (when it builds them
    itself) the three maps out. Logs as simulate does, as the run goes. --max-time (mission
    time) sends the vehicle home and exits 1; Ctrl-C pauses the vehicle (exit 130).

    \b
    Example (three terminals):
      roscore -p 11311
      zenomission sitl --ros templates/laghetti_campo.yaml --scenario templates/scenarios/round.yaml
      zenomission ros templates/laghetti_campo.yaml --log ros.jsonl --bag ros.bag
    """
    from zenomission.ros.node import run_node

    check_outputs([log_file, summary_file, patches_file, bag_file], force)
    params = load_or_exit(params_file, allow_order=True)
    scen = load_scenario_or_exit(scenario_file, params) if scenario_file else None

    def say(text: str) -> None:
        err_console.print(text, markup=False, highlight=False)

    writer = open_log(log_file, force)
    try:
        with sigterm_as_interrupt():
            result = run_node(
                params,
                make_tracker(tracker, explore),
                scen,
                Path(bag_file) if bag_file else None,
                master_uri,
                max_time_s,
                connect_timeout_s,
                say,
                force=force,
                writer=writer,
            )
    except BaseException:
        writer.abandon()
        raise
    end_run(
        "ros",
        result,
        writer,
        summary_file,
        force,
        f" and {bag_file}" if bag_file else "",
        patches_file,
    )
