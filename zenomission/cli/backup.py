"""``zenomission backup``: the offline circumnavigation of a known patch."""

from __future__ import annotations

import click
from shapely.geometry import Polygon

from zenomission.area import LatLon
from zenomission.cli.console import console
from zenomission.cli.options import (
    load_or_exit,
    output_options,
    params_argument,
    plot_option,
    start_option,
)
from zenomission.cli.plan import check_start, write_and_report
from zenomission.errors import InputError
from zenomission.export.readers import geojson_polygon, read_patches
from zenomission.fileio import read_text
from zenomission.params import Params
from zenomission.patterns.backup import backup, patch_from_circle, patch_from_ll


class PatchCircle(click.ParamType):
    """``LAT,LON,RADIUS_M``."""

    name = "LAT,LON,RADIUS_M"

    def convert(
        self, value: object, param: click.Parameter | None, ctx: click.Context | None
    ) -> tuple[float, float, float]:
        if isinstance(value, tuple):
            return value
        try:
            lat, lon, radius = (float(x) for x in str(value).replace(" ", "").split(","))
        except ValueError:
            self.fail(f"{value!r} is not LAT,LON,RADIUS_M (e.g. 43.70615,10.47549,8)", param, ctx)
        if not -90 <= lat <= 90 or not -180 <= lon <= 180 or not radius > 0:
            self.fail(
                f"{value!r}: latitude in [-90, 90], longitude in [-180, 180], radius > 0 m",
                param,
                ctx,
            )
        return (lat, lon, radius)


def read_patch_geojson(path: str, index: int | None = None) -> list[LatLon]:
    """The exterior ring (lat, lon deg) of a patch in a GeoJSON file: of the patch
    ``index`` of a patches file (``simulate``/``fly``/``ros --patches``; the only one when
    ``index`` is None), else of the file's one Polygon."""
    text = read_text(path)
    patches = read_patches(text, path)
    if patches:
        if index is None and len(patches) > 1:
            raise InputError(
                f"{path}: holds {len(patches)} patches; choose one with --patch-index "
                f"(0 to {len(patches) - 1})"
            )
        k = 0 if index is None else index
        if not 0 <= k < len(patches):
            raise InputError(
                f"{path}: --patch-index {k} is out of range: the file holds "
                f"{len(patches)} patch(es), 0 to {len(patches) - 1}"
            )
        ring = patches[k].ring_ll_deg
    elif index is not None:
        raise InputError(f"{path}: --patch-index needs a patches file; this one has no patch")
    else:
        ring = geojson_polygon(text, path, "patch polygon")
    if len(ring) < 4:
        raise InputError(f"{path}: the polygon needs at least 3 distinct [lon, lat] points")
    return ring


def _patch(
    params: Params,
    circle: tuple[float, float, float] | None,
    geojson: str | None,
    index: int | None,
) -> Polygon:
    if circle is not None:
        return patch_from_circle(params, (circle[0], circle[1]), circle[2])
    assert geojson is not None
    return patch_from_ll(params, read_patch_geojson(geojson, index))


@click.command("backup")
@params_argument
@click.option(
    "--patch",
    "circle",
    type=PatchCircle(),
    default=None,
    help="Known patch as a circle: LAT,LON,RADIUS_M.",
)
@click.option(
    "--patch-geojson",
    "geojson",
    type=click.Path(dir_okay=False),
    default=None,
    help="Known patch as a GeoJSON Polygon ([lon, lat]), or a patches file written by "
    "simulate/fly/ros --patches.",
)
@click.option(
    "--patch-index",
    "patch_index",
    type=click.IntRange(min=0),
    default=None,
    help="Which patch of a patches file (its 'index'; needed when it holds several).",
)
@click.option(
    "--margin",
    "margin_m",
    type=float,
    required=True,
    help="Distance (m) every leg keeps from the patch.",
)
@start_option
@output_options
@plot_option
def command(
    params_file: str,
    circle: tuple[float, float, float] | None,
    geojson: str | None,
    patch_index: int | None,
    margin_m: float,
    start: LatLon,
    output: str,
    fmt: str | None,
    force: bool,
    plot_file: str | None,
) -> None:
    """Build an offline circumnavigation around a known patch, then the way home.

    The path goes once round the minimum rotated rectangle around the patch grown by
    --margin, from its corner nearest --start, then returns to the recovery point
    without coming closer than --margin to the patch, inside the work area shrunk by
    border_clearance. If the rectangle does not fit, it flies the reachable side from
    border to border and warns; if nothing can be flown it exits 1 with the reason.

    \b
    Examples:
      zenomission backup templates/laghetti_campo.yaml --patch 43.70615,10.47549,8 \\
          --margin 3 --start 43.70600,10.47500 -o backup.waypoints
      zenomission backup templates/laghetti_campo.yaml --patch-geojson templates/patch.geojson \\
          --margin 3 --start 43.70600,10.47500 -o backup.plan
      zenomission backup templates/laghetti_campo.yaml --patch-geojson run.patches.geojson \\
          --patch-index 0 --margin 3 --start 43.70600,10.47500 -o backup.plan
    """
    if (circle is None) == (geojson is None):
        raise click.UsageError(
            "give exactly one of --patch LAT,LON,RADIUS_M or --patch-geojson FILE"
        )
    params = load_or_exit(params_file, allow_order=True)
    patch = _patch(params, circle, geojson, patch_index)
    mission = backup(params, start, patch, margin_m)
    check_start(mission, start)
    patch_ll = [params.area.to_geodetic(p) for p in patch.exterior.coords[:-1]]
    write_and_report(mission, params, output, fmt, force, plot_file, patches_ll=[patch_ll])
    console.print(f"wrote {output}")
