"""``zenomission bench``: many missions per tracker, in parallel, and a report."""

from __future__ import annotations

import json
import multiprocessing
from pathlib import Path
from typing import Any

import click

from zenomission.cli.console import console, err_console, figures_table, warn
from zenomission.cli.options import autopilot_option, explore_option
from zenomission.errors import InputError, OutputExistsError
from zenomission.fileio import write_atomic
from zenomission.planning.trackers import DEFAULT_TRACKER, TRACKERS, make_tracker


def _csv_list(value: str, known: tuple[str, ...] | list[str], what: str) -> tuple[str, ...]:
    items = tuple(x.strip() for x in value.split(",") if x.strip())
    bad = [x for x in items if x not in known]
    if bad or not items:
        raise click.BadParameter(
            f"unknown {what} {', '.join(bad) or '(none)'}; choose from {', '.join(known)}"
        )
    return items


@click.command("bench")
@click.argument("suite_dir", required=False, type=click.Path(file_okay=False))
@click.option(
    "--families",
    default=None,
    help="Generate these families (comma-separated, or 'all') instead of reading SUITE_DIR.",
)
@click.option(
    "--trackers",
    default="robust,seed,backup",
    show_default=True,
    help="Trackers to compare, comma-separated.",
)
@click.option(
    "--seeds",
    type=click.IntRange(1, 1000),
    default=7,
    show_default=True,
    help="Scenarios per family and area.",
)
@click.option(
    "--workers",
    type=click.IntRange(1, 64),
    default=2,
    show_default=True,
    help="Parallel processes (ignored with --scheduler).",
)
@click.option(
    "--scheduler",
    metavar="tcp://HOST:PORT",
    default=None,
    help="Run the missions on this Dask scheduler's workers instead of local processes "
    "(pip install 'zenomission[dask]'; the report is the same).",
)
@click.option(
    "-o",
    "--output",
    "report_dir",
    type=click.Path(file_okay=False),
    required=True,
    help="Report folder.",
)
@click.option(
    "--examples/--no-examples",
    default=True,
    show_default=True,
    help="Draw the PNG grid of example runs.",
)
@explore_option
@autopilot_option(
    "The vehicle every mission flies: Zeno's mission manager, or ArduPilot as fly "
    "commands it (simulate --autopilot ardupilot; a vectored sub)."
)
@click.option("--force", is_flag=True, help="Overwrite an existing report.")
def command(
    suite_dir: str | None,
    families: str | None,
    trackers: str,
    seeds: int,
    workers: int,
    scheduler: str | None,
    report_dir: str,
    examples: bool,
    explore: str | None,
    autopilot: str,
    force: bool,
) -> None:
    """Run every scenario of a suite with each tracker and write a report.

    The suite is either a folder written by an earlier run (SUITE_DIR), or generated
    with --families (written to REPORT_DIR/suite for reuse): 10 families of the kind
    world and 4 of real water (current, nav, lag, polygon), on three work areas. The report has a Markdown table per family and tracker (rates with 95 %
    confidence intervals), the targets for the default tracker, a CSV of every mission
    and a PNG grid of example runs. Missions run in parallel; the result is the same
    for any --workers.

    \b
    With --scheduler the missions run on a Dask cluster (``dask scheduler``, then
    ``dask worker tcp://HOST:8786`` on each machine, each with this zenomission). The
    files travel with the missions, so the workers need no shared folder; a worker that
    dies has its missions re-run on another.

    \b
    Examples:
      zenomission bench --families all --seeds 7 --workers 2 -o bench-report
      zenomission bench bench-report/suite --trackers robust -o bench-again
      zenomission bench bench-report/suite --scheduler tcp://127.0.0.1:8786 -o on-dask
    """
    from zenomission.bench.execute import check_reachable, run_dask, run_local
    from zenomission.bench.families import ALL_FAMILIES, read_suite, write_suite
    from zenomission.bench.report import csv_text, markdown, targets

    out = Path(report_dir)
    names = _csv_list(trackers, list(TRACKERS), "tracker")
    if (suite_dir is None) == (families is None):
        raise click.UsageError("give a SUITE_DIR or --families (not both)")
    report_md = out / "report.md"
    if report_md.exists() and not force:
        raise OutputExistsError(f"{report_md}: exists (use --force to overwrite it)")
    if scheduler is not None:
        check_reachable(scheduler)
    out.mkdir(parents=True, exist_ok=True)
    if families is not None:
        fams = ALL_FAMILIES if families == "all" else _csv_list(families, ALL_FAMILIES, "family")
        pairs = write_suite(out / "suite", fams, seeds)
    else:
        assert suite_dir is not None
        pairs = read_suite(Path(suite_dir))
        if not pairs:
            raise InputError(
                f"{suite_dir}: no suite here (expected AREA.params.yaml and AREA/*.yaml)"
            )
    jobs = [(str(p), str(s), t, explore, autopilot) for t in names for p, s in pairs]
    default = DEFAULT_TRACKER if DEFAULT_TRACKER in names else names[0]
    drawer = drawing = None
    progress = None
    on_result = None
    if err_console.is_terminal:
        from rich.progress import Progress

        progress = Progress(console=err_console, transient=True)
        task = progress.add_task(
            f"missions on {scheduler}" if scheduler else "missions", total=len(jobs)
        )
        progress.start()

        def on_result(k: int, row: dict[str, Any]) -> None:
            assert progress is not None
            progress.advance(task)

    try:
        if examples:
            # Drawn while the workers run the missions (drawn after them, they added a
            # quarter of a minute), in a process of its own. In a thread of this one they
            # shared its interpreter lock with the threads that hand the workers their
            # missions and take their rows (the compiled simulation seldom lets go of
            # it): the whole bench took 6:16, against 3:51-4:26 without the examples.
            drawer = multiprocessing.Pool(1)
            drawing = drawer.apply_async(_examples, (pairs, default, explore, autopilot))
        if scheduler is not None:
            rows = run_dask(jobs, scheduler, on_result, warn)
        else:
            rows = run_local(jobs, workers, on_result)
        png = drawing.get() if drawing is not None else None
    finally:
        if drawer is not None:  # a bench that fails does not wait for the drawing to end
            drawer.terminate()
            drawer.join()
        if progress is not None:
            progress.stop()
    write_atomic(out / "missions.csv", csv_text(rows), force=True)
    write_atomic(report_md, markdown(rows, names, default, explore, autopilot), force=True)
    write_atomic(out / "missions.json", json.dumps(rows, indent=1) + "\n", force=True)
    if png is not None:
        write_atomic(out / "examples.png", png, force=True)
    figures_table(
        f"targets, tracker {default} ({sum(r['tracker'] == default for r in rows)} missions)",
        [
            (what, f"{got}  {'met' if ok else 'NOT MET'}")
            for what, got, ok in targets([r for r in rows if r["tracker"] == default])
        ],
    )
    console.print(
        f"wrote {report_md}, {out / 'missions.csv'}"
        + (f", {out / 'examples.png'}" if examples else "")
    )


def _examples(
    pairs: list[tuple[Path, Path]], tracker: str, explore: str | None, autopilot: str
) -> bytes:
    """One run per family (the first scenario of each on the first area), drawn in a
    grid (PNG bytes)."""
    from zenomission.bench.report import grid_png
    from zenomission.bench.runner import family_of
    from zenomission.params import load_params
    from zenomission.plot import run_png
    from zenomission.sim.run import simulate
    from zenomission.sim.scenario import require_scenario

    seen: set[str] = set()
    images = []
    for params_path, scen_path in pairs:
        fam = family_of(scen_path)
        if fam in seen:
            continue
        seen.add(fam)
        params = load_params(params_path).params
        assert params is not None
        scen, _ = require_scenario(scen_path)
        images.append(
            (
                f"{fam} ({scen_path.parent.name})",
                run_png(
                    simulate(params, scen, make_tracker(tracker, explore), autopilot=autopilot),
                    dpi=60,
                ),
            )
        )
    return grid_png(images)
