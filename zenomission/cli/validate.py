"""``zenomission validate``: check a parameter file before deployment."""

from __future__ import annotations

import json
import sys
from typing import Any

import click

from zenomission.cli.console import console, duration_text, figures_table, print_problems
from zenomission.cli.options import (
    NAV_HORIZON_S,
    force_option,
    params_argument,
    plot_option,
    scenario_option,
)
from zenomission.estimate import model_text, vehicle_model
from zenomission.params import Params, load_params
from zenomission.patterns import plan_exploration
from zenomission.schema import Problem
from zenomission.sim.scenario import load_scenario, world_warnings
from zenomission.summary import area_figures, mission_figures


def exploration_figures(params: Params) -> dict[str, Any]:
    """Clessidra-rombo length (m) and duration (s) from each vertex, and the lawnmower's
    duration (s; the online exploration's, lines 2 r apart): min and max."""
    runs = [
        mission_figures(plan_exploration("clessidra-rombo", params, v), params)
        for v in params.vertices_ll_deg
    ]
    lawn = [
        mission_figures(plan_exploration("transects", params, v), params)["duration_s"]
        for v in params.vertices_ll_deg
    ]
    return {
        "exploration_pattern": "clessidra-rombo",
        "exploration_length_m": [
            min(r["length_m"] for r in runs),
            max(r["length_m"] for r in runs),
        ],
        "exploration_duration_s": [
            min(r["duration_s"] for r in runs),
            max(r["duration_s"] for r in runs),
        ],
        "lawnmower_duration_s": [min(lawn), max(lawn)],
        "speed_mps": params.speed_mps,
        "contour_speed_mps": round(params.contour_speed_mps, 3),
    }


def _contour_why(params: Params | None) -> str:
    """Why the vehicle goes round a patch slower than it cruises (empty if it does not)."""
    if params is None or params.contour_speed_mps >= params.speed_mps:
        return ""
    if params.tracking_speed_mps is not None:
        return " (tracking_speed)"
    return (
        f" (at {params.speed_mps:g} m/s and {params.turn_rate_deg_s:g} deg/s it turns "
        f"{params.turn_radius_m:.1f} m wide; it slows down where the readings rise)"
    )


@click.command("validate")
@params_argument
@plot_option
@force_option
@click.option(
    "--json", "as_json", is_flag=True, help="Print one JSON object (problems, warnings, figures)."
)
@scenario_option(
    required=False,
    help_text="Also check the parameters against a scenario (its navigation error, sensor lag).",
)
def command(
    params_file: str,
    as_json: bool,
    plot_file: str | None,
    force: bool,
    scenario_file: str | None,
) -> None:
    """Check a parameter file: keys, values, and the work area's geometry and vertex order.

    Exit status 0 when the file is usable (warnings allowed), 1 when it is not. Every
    problem is one line FILE:LINE: KEY: what is wrong (what is expected). A file whose
    vertices are out of canonical order (counter-clockwise, WP0 the easternmost) is an
    error, with the corrected list ready to paste.

    \b
    Example:
      zenomission validate templates/laghetti_campo.yaml
      zenomission validate my_lake.yaml --json
      zenomission validate my_lake.yaml --scenario templates/scenarios/real_water.yaml
    """
    result = load_params(params_file)
    errors = result.errors()
    extra: list[Problem] = []
    if scenario_file is not None:
        scen, scen_problems = load_scenario(scenario_file)
        extra += scen_problems
        if scen is None:
            errors += [p for p in scen_problems if p.severity == "error"]
        elif result.params is not None:
            horizon = result.params.max_mission_s or NAV_HORIZON_S
            extra += world_warnings(scen, result.params, horizon)
    warnings = result.warnings() + [p for p in extra if p.severity == "warning"]
    if plot_file and result.params is not None:
        from zenomission.cli.plan import write_plot

        mission = (
            None
            if errors
            else plan_exploration(
                "clessidra-rombo", result.params, result.params.vertices_ll_deg[0]
            )
        )
        write_plot(
            plot_file,
            mission,
            result.params,
            force,
            f"{params_file}" + (" - vertex order as typed is WRONG" if errors else ""),
        )
    figures: dict[str, Any] = {}
    if result.params is not None and not errors:
        figures = area_figures(result.params) | exploration_figures(result.params)
    if as_json:
        doc = {
            "file": params_file,
            "ok": not errors,
            "problems": [p.as_dict() for p in errors],
            "warnings": [p.as_dict() for p in warnings],
            "figures": figures,
        }
        click.echo(json.dumps(doc, indent=2))
        sys.exit(1 if errors else 0)
    print_problems(result.problems)
    print_problems(extra)
    if errors:
        click.echo(f"{params_file}: {len(errors)} problem(s); not usable", err=True)
        sys.exit(1)
    f = figures
    lo, hi = f["exploration_length_m"]
    tlo, thi = f["exploration_duration_s"]
    rows = [
        ("area", f"{f['area_m2']:.0f} m²"),
        ("perimeter", f"{f['perimeter_m']:.1f} m"),
        *[(f"side {k}", f"{v:.1f} m") for k, v in f["sides_m"].items()],
        (
            "grid",
            f"{f['grid_rows']} rows x {f['grid_columns']} columns of {f['cell_m'][0]:g} x {f['cell_m'][1]:g} m",
        ),
        ("exploration (clessidra-rombo)", f"{lo:.0f}-{hi:.0f} m depending on the start vertex"),
        ("duration", f"{duration_text(tlo)} - {duration_text(thi)} at {f['speed_mps']:g} m/s"),
        (
            "exploration (transects)",
            " - ".join(duration_text(t) for t in f["lawnmower_duration_s"])
            + " from a vertex (the online default)",
        ),
        ("round a patch", f"at {f['contour_speed_mps']:g} m/s" + _contour_why(result.params)),
        ("vehicle", model_text(vehicle_model(result.params)) if result.params else "-"),
    ]
    figures_table(f"{params_file}: OK", rows)
    console.print(f"{params_file}: usable" + (f" ({len(warnings)} warning(s))" if warnings else ""))
