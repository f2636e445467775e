"""``zenomission show``: draw any plan file and print its summary."""

from __future__ import annotations

import click

from zenomission.cli.console import console, duration_text, figures_table, warn
from zenomission.cli.options import force_option
from zenomission.export import FORMATS
from zenomission.export.readers import PatchFeature, read_patches, read_plan
from zenomission.fileio import read_text, write_atomic
from zenomission.mission import Mission


def summary_rows(mission: Mission) -> list[tuple[str, str]]:
    """Waypoints, length, duration and depth range of a plan."""
    depths = [w.depth_m for w in mission.waypoints]
    return [
        ("waypoints", str(len(mission.waypoints))),
        ("path length", f"{mission.length_m():.1f} m"),
        (
            "duration",
            f"{duration_text(mission.duration_s())} at {mission.speed_mps:g} m/s (turns not counted)",
        ),
        ("depth range", f"{min(depths):.1f} - {max(depths):.1f} m"),
        ("home", f"{mission.home_ll_deg[0]:.7f}, {mission.home_ll_deg[1]:.7f}"),
        ("fence", f"{len(mission.fence_ll_deg)} vertices" if mission.fence_ll_deg else "none"),
    ]


def patch_rows(patches: list[PatchFeature]) -> list[tuple[str, str]]:
    """One row per patch of a patches file: area, perimeter, centroid, highest reading,
    when it was gone round, drift."""
    rows: list[tuple[str, str]] = []
    for p in patches:
        q = p.properties

        def num(key: str, fmt: str, q: dict[str, object] = q) -> str:
            v = q.get(key)
            return format(v, fmt) if isinstance(v, (int, float)) else "?"

        centroid = q.get("centroid")
        where = (
            f"centre {centroid[1]:.7f}, {centroid[0]:.7f}"
            if isinstance(centroid, list) and len(centroid) == 2
            else "centre ?"
        )
        drift = q.get("drift_mps")
        rows.append(
            (
                f"patch {q.get('index', len(rows))}",
                f"{num('area_m2', '.0f')} m2, perimeter {num('perimeter_m', '.0f')} m, {where}, "
                f"max {num('max_reading_pct', '.0f')} %, gone round {num('t_start', '.0f')}-"
                f"{num('t_end', '.0f')} s"
                + ("" if q.get("completed", True) else " (not completed)")
                + (
                    f", drifting {drift[0]:+.3f} N {drift[1]:+.3f} E m/s"
                    if isinstance(drift, list) and len(drift) == 2
                    else ""
                ),
            )
        )
    return rows


def _patches_of(path: str | None) -> list[PatchFeature]:
    return read_patches(read_text(path), path) if path else []


@click.command("show")
@click.argument("plan_file", type=click.Path(dir_okay=False))
@click.option(
    "--format",
    "fmt",
    type=click.Choice(sorted(FORMATS)),
    default=None,
    help="Input format (default: from the extension).",
)
@click.option(
    "-o",
    "--output",
    "output",
    type=click.Path(dir_okay=False),
    default=None,
    help="Draw the plan to this PNG.",
)
@click.option(
    "--patches",
    "patches_file",
    type=click.Path(dir_okay=False),
    default=None,
    help="Draw the patches of this file (simulate/fly/ros --patches) over the plan.",
)
@force_option
def command(
    plan_file: str, fmt: str | None, output: str | None, patches_file: str | None, force: bool
) -> None:
    """Print the summary of a plan file and draw it: .yaml WaypointList, .waypoints, .plan,
    .geojson, whether zenomission or another tool wrote it. A patches file (written by
    simulate/fly/ros --patches) is shown as its patches over the work area.

    \b
    Examples:
      zenomission show plans/laghetti_campo_from_V0.plan -o v0.png
      zenomission show run.patches.geojson -o patches.png
    """
    from zenomission.plot import mission_png

    own = _patches_of(plan_file) if plan_file.lower().endswith(".geojson") else []
    extra = _patches_of(patches_file)
    if own and fmt is None:
        mission = None
        fence = _work_area(plan_file)
        figures_table(plan_file, patch_rows(own))
    else:
        mission, warnings = read_plan(plan_file, fmt)
        for w in warnings:
            warn(w)
        fence = list(mission.fence_ll_deg)
        figures_table(plan_file, summary_rows(mission))
    patches = own + extra
    if extra:
        figures_table(str(patches_file), patch_rows(extra))
    if output:
        png = mission_png(
            mission,
            title=plan_file,
            fence_ll=fence,
            patches_ll=[p.ring_ll_deg for p in patches],
            patch_labels=[f"patch {p.properties.get('index', k)}" for k, p in enumerate(patches)],
        )
        write_atomic(output, png, force=force)
        console.print(f"wrote {output}")


def _work_area(path: str) -> list[tuple[float, float]]:
    """The work area ring (lat, lon deg) of a patches file, empty if it has none."""
    import json

    from zenomission.export.readers import geojson_polygon

    doc = json.loads(read_text(path))
    for f in doc.get("features", []):
        if isinstance(f, dict) and (f.get("properties") or {}).get("role") == "work_area":
            ring = geojson_polygon(json.dumps(f), path, "work area")
            return ring[:-1] if len(ring) > 1 and ring[0] == ring[-1] else ring
    return []
