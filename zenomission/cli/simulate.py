"""``zenomission simulate``: the closed loop on a scenario, deterministic and fast."""

from __future__ import annotations

from pathlib import Path

import click

from zenomission.cli.console import (
    duration_text,
    err_console,
    exploration_text,
    figures_table,
)
from zenomission.cli.options import (
    autopilot_option,
    end_run,
    explore_option,
    force_option,
    frame_option,
    load_or_exit,
    load_scenario_or_exit,
    log_option,
    max_time_option,
    open_log,
    params_argument,
    patches_option,
    scenario_option,
    sigterm_as_interrupt,
    summary_option,
    tracker_option,
)
from zenomission.errors import OutputExistsError
from zenomission.fileio import write_atomic
from zenomission.planning.trackers import make_tracker


def check_outputs(paths: list[str | None], force: bool) -> None:
    """Refuse before any work if an output exists (without --force) or its folder is missing."""
    for p in paths:
        if p is None:
            continue
        if Path(p).exists() and not force:
            raise OutputExistsError(f"{p}: exists (use --force to overwrite it)")
        if not Path(p).resolve().parent.is_dir():
            raise OutputExistsError(f"{p}: folder {Path(p).parent} does not exist")


@click.command("simulate")
@params_argument
@scenario_option(required=True, help_text="Scenario file (templates/scenarios/).")
@tracker_option
@explore_option
@click.option(
    "--seed",
    type=click.IntRange(min=0),
    default=None,
    help="Seed for every random draw (default: the scenario's).",
)
@log_option
@summary_option
@patches_option
@click.option(
    "--plot",
    "plot_file",
    type=click.Path(dir_okay=False),
    default=None,
    help="Picture of the run (PNG).",
)
@max_time_option
@autopilot_option(
    "The vehicle's autopilot: Zeno's mission manager (every list replaced with pause, "
    "delete, upload, start), or ArduPilot as fly commands it (missions in AUTO, stretches "
    "steered in GUIDED without stopping)."
)
@frame_option
@click.option(
    "--mission",
    "mission_file",
    type=click.Path(dir_okay=False),
    default=None,
    help="Fly this plan file (from its home) instead of exploring: no detection.",
)
@click.option(
    "--stepping",
    type=click.Choice(["block", "step"]),
    default="block",
    show_default=True,
    help="block: the planner's quiet ways where nothing can happen (fast); step: every "
    "check of the planner on every step, the reference. Both give the same log, byte for byte.",
)
@force_option
def command(
    params_file: str,
    scenario_file: str,
    tracker: str,
    explore: str | None,
    seed: int | None,
    log_file: str,
    summary_file: str | None,
    patches_file: str | None,
    plot_file: str | None,
    max_time_s: float,
    autopilot: str,
    frame: str,
    mission_file: str | None,
    stepping: str,
    force: bool,
) -> None:
    """Run a whole mission in closed loop: explore, detect, go round, return.

    The vehicle stub (mission-manager state machine, unicycle at the waypoints' speed,
    20 deg/s turns) flies what the online planner uploads; the sensor samples the
    scenario's field with seeded noise; the planner builds the maps from the readings.
    The simulated clock never sleeps. Same inputs and seed give a byte-identical log.

    \b
    Example:
      zenomission simulate templates/laghetti_campo.yaml \\
          --scenario templates/scenarios/round.yaml --log run.jsonl --plot run.png
    """
    from zenomission.sim.run import simulate
    from zenomission.sim.score import summary

    check_outputs([log_file, summary_file, patches_file, plot_file], force)
    params = load_or_exit(params_file, allow_order=True)
    scen = load_scenario_or_exit(scenario_file, params)
    replay = None
    if mission_file:
        from zenomission.export.readers import read_plan

        replay, _ = read_plan(mission_file)
    progress = None
    if err_console.is_terminal:
        from rich.progress import BarColumn, Progress, TextColumn

        bar = Progress(
            TextColumn("simulating"),
            BarColumn(),
            TextColumn("{task.completed:.0f} s simulated"),
            console=err_console,
            transient=True,
        )
        task = bar.add_task("sim", total=max_time_s)
        bar.start()

        def progress(t: float) -> None:
            bar.update(task, completed=t)

    writer = open_log(log_file, force)
    try:
        with sigterm_as_interrupt():
            result = simulate(
                params,
                scen,
                make_tracker(tracker, explore),
                seed=seed,
                max_time_s=max_time_s,
                progress=progress,
                replay=replay,
                writer=writer,
                autopilot=autopilot,
                frame=frame,
                stepping=stepping,
            )
    except BaseException:
        writer.abandon()
        raise
    finally:
        if progress is not None:
            bar.stop()
    doc = summary(result)
    if plot_file and not result.interrupted:
        from zenomission.plot import run_png

        write_atomic(plot_file, run_png(result), force=force)
    sc = doc["score"]
    circ = doc["circumnavigation"]
    cov = sc.get("contour_coverage")
    rows = [
        ("scenario", f"{doc['scenario']} (seed {doc['seed']}), tracker {doc['tracker']}"),
        (
            "mission time",
            duration_text(doc["duration_s"])
            + (f" (stopped: {result.stopped})" if result.stopped else ""),
        ),
        (
            "phases",
            ", ".join(f"{k} {duration_text(v)}" for k, v in doc["phase_durations_s"].items()),
        ),
        ("path length", f"{doc['path_length_m']:.0f} m"),
        ("exploration", exploration_text(doc["exploration"])),
        (
            "patch",
            f"detected at {duration_text(doc['detection_t_s'])}"
            if doc["detection_t_s"] is not None
            else "not found",
        ),
        (
            "circumnavigation",
            "completed" if circ["completed"] else ("not completed" if doc["patch_found"] else "-"),
        ),
        (
            "contour coverage",
            "-" if cov is None else f"{100 * cov:.0f} % of the true soglia contour within r",
        ),
        (
            "mean distance to contour",
            "-" if sc.get("mean_distance_m") is None else f"{sc['mean_distance_m']:.2f} m",
        ),
        ("max intrusion", f"{sc['max_intrusion_m']:.2f} m"),
        *[
            (
                f"patch {p['index']} estimate",
                f"{p['area_m2']:.0f} m2"
                + (
                    f", IoU {q['iou']:.2f} with the truth, Hausdorff {q['hausdorff_m']:.1f} m, "
                    f"area {100 * q['area_error']:+.0f} %"
                    if q.get("hausdorff_m") is not None
                    else ""
                ),
            )
            for p, q in zip(
                doc["patches"], sc["patches"] or [{}] * len(doc["patches"]), strict=True
            )
        ],
        *(
            [("navigation offset at launch", "north {:+.2f} m, east {:+.2f} m".format(*off))]
            if (off := doc.get("launch_offset_ne_m"))
            else []
        ),
        ("time outside area", f"{sc['time_outside_area_s']:.0f} s"),
        ("end, from recovery", f"{sc.get('final_distance_to_recovery_m', float('nan')):.1f} m"),
    ]
    if "commands" in doc:
        cmd = doc["commands"]
        rows.append(
            (
                "commands",
                f"{cmd['uploads']} uploads ({cmd['uploads_circumnavigating']} while going round), "
                f"vehicle standing {100 * cmd['standstill_fraction']:.1f} % of the mission",
            )
        )
    figures_table("simulation", rows)
    end_run(
        "simulate",
        result,
        writer,
        summary_file,
        force,
        "".join(f", {p}" for p in (plot_file,) if p),
        patches_file,
        doc=doc,
    )
