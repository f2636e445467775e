"""``zenomission sitl``: the vehicle stub served over MAVLink 2 (or ROS 1) on loopback."""

from __future__ import annotations

import click

from zenomission.cli.console import err_console
from zenomission.cli.options import (
    autopilot_option,
    frame_option,
    load_or_exit,
    load_scenario_or_exit,
    master_option,
    params_argument,
    scenario_option,
)


@click.command("sitl")
@params_argument
@scenario_option(required=True, help_text="Scenario file: the field the stub's sensor reads.")
@click.option(
    "--listen",
    default="udpin:127.0.0.1:14550",
    show_default=True,
    help="pymavlink URL to serve on (keep it on loopback for rehearsals).",
)
@click.option(
    "--ros",
    "use_ros",
    is_flag=True,
    help="Serve on Zeno's ROS 1 topics instead of MAVLink (needs a ROS master).",
)
@master_option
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
@autopilot_option(
    "The vehicle's personality: Zeno's mission manager, or enough of ArduPilot (arming, "
    "modes, AUTO, GUIDED) to rehearse fly without the real autopilot."
)
@frame_option
@click.option(
    "--latency",
    "latency_s",
    type=click.FloatRange(0, 30),
    default=0.0,
    show_default=True,
    help="One-way delay of the link in each direction, simulated seconds.",
)
@click.option(
    "--jitter",
    "jitter_s",
    type=click.FloatRange(0, 30),
    default=0.0,
    show_default=True,
    help="Extra random delay, up to this many simulated seconds (messages stay in order).",
)
@click.option(
    "--loss",
    type=click.FloatRange(0, 0.9),
    default=0.0,
    show_default=True,
    help="Fraction of the messages lost in each direction (seeded from the scenario).",
)
@click.option(
    "--drop-mission",
    "drop",
    type=click.FloatRange(0, 0.9),
    default=0.0,
    hidden=True,
    help="Test option: fraction of incoming mission messages dropped.",
)
@click.option(
    "--boot-s",
    type=click.FloatRange(0, 10**7),
    default=0.0,
    hidden=True,
    help="Test option: the vehicle's clock at start (s), as if it booted that long ago.",
)
@click.option("--refuse-all", is_flag=True, hidden=True, help="Test option: refuse every command.")
@click.option(
    "--pilot-at",
    "pilot_at_s",
    type=click.FloatRange(0),
    default=None,
    hidden=True,
    help="Test option (ardupilot): a pilot switches to MANUAL at this simulated time (s).",
)
def command(
    params_file: str,
    scenario_file: str,
    listen: str,
    use_ros: bool,
    master_uri: str | None,
    speedup: float,
    sysid: int,
    autopilot: str,
    frame: str,
    latency_s: float,
    jitter_s: float,
    loss: float,
    drop: float,
    boot_s: float,
    refuse_all: bool,
    pilot_at_s: float | None,
) -> None:
    """Serve the closed-loop vehicle stub as a MAVLink 2 vehicle (HEARTBEAT, position,
    attitude, the pollutant reading as NAMED_VALUE_FLOAT "POLLUT"; the mission protocol for
    MISSION, FENCE and RALLY; MISSION_START, DO_PAUSE_CONTINUE, DO_SET_MODE,
    GET_HOME_POSITION), with Zeno's mission manager or, with --autopilot ardupilot, as
    ArduSub or ArduRover (arming, modes, AUTO, GUIDED targets); or with --ros as Zeno on
    its ROS 1 topics (/nav_status, zeno/mm/*, percentuale_inquinante). --latency, --jitter
    and --loss impair the MAVLink link like a telemetry radio. Ctrl-C stops it.

    \b
    Examples:
      zenomission sitl templates/laghetti_campo.yaml --scenario templates/scenarios/round.yaml \\
          --listen udpin:127.0.0.1:14550 --speedup 10
      roscore -p 11311 &
      zenomission sitl --ros templates/laghetti_campo.yaml --scenario templates/scenarios/round.yaml
    """
    params = load_or_exit(params_file, allow_order=True)
    scen = load_scenario_or_exit(scenario_file, params)

    def log(text: str) -> None:
        err_console.print(text, markup=False, highlight=False)

    if use_ros:
        from zenomission.ros.vehicle import serve

        ctx = click.get_current_context()
        ignored = [
            f"--{name.replace('_s', '').replace('_', '-')}"
            for name in ("listen", "sysid", "autopilot", "frame", "latency_s", "jitter_s", "loss")
            if ctx.get_parameter_source(name) is not click.core.ParameterSource.DEFAULT
        ]
        if ignored:
            err_console.print(
                f"warning: {', '.join(ignored)}: MAVLink options, ignored with --ros",
                highlight=False,
            )

        try:
            serve(params, scen, speedup, master_uri, log=log)
        except KeyboardInterrupt:
            err_console.print("sitl --ros: stopped", highlight=False)
        return
    from zenomission.link.sitl import StubOptions, serve_stub

    options = StubOptions(
        autopilot=autopilot,
        frame=frame,
        speedup=speedup,
        sysid=sysid,
        latency_s=latency_s,
        jitter_s=jitter_s,
        loss=loss,
        drop_mission=drop,
        boot_s=boot_s,
        refuse_all=refuse_all,
        pilot_at_s=pilot_at_s,
    )
    vehicle = serve_stub(params, scen, listen, options, log=log)
    who = "Zeno's mission manager" if autopilot == "zeno" else f"ArduPilot ({frame})"
    link = (
        f", link {latency_s:g} s +{jitter_s:g} s, {100 * loss:g} % lost"
        if (latency_s or jitter_s or loss)
        else ""
    )
    err_console.print(
        f"sitl: {who} serving on {listen} (system {sysid}), {speedup:g} x real time{link}; Ctrl-C stops",
        highlight=False,
    )
    try:
        vehicle.run()
    except KeyboardInterrupt:
        err_console.print("sitl: stopped", highlight=False)
