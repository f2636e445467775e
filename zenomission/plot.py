"""Pictures (matplotlib, PNG bytes). North up, axes in metres east/north of WP0."""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from zenomission.area import LatLon
from zenomission.mission import Mission

if TYPE_CHECKING:
    from zenomission.params import Params
    from zenomission.record import RunResult

PHASE_COLOURS = {
    "explore": "#1f77b4",
    "approach": "#ff7f0e",
    "circumnavigate": "#2ca02c",
    "reverse": "#d62728",
    "return": "#9467bd",
    "done": "#7f7f7f",
}


def run_png(result: RunResult, dpi: int = 110) -> bytes:
    """A run's picture: the work area, the virtual map, the true contours at
    sogliaAvvicinamento and soglia, the patches as estimated, the path coloured by phase."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure

    from zenomission.sim.score import area_polygon_en, path_en, true_contours

    params = result.params
    area = params.area
    assert result.planner is not None
    maps = result.planner.maps
    fig = Figure(figsize=(9, 8))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    # The virtual map, cell corners mapped from Local to (east, north).
    ia = np.arange(maps.rows + 1) * maps.cell_a
    jb = np.arange(maps.cols + 1) * maps.cell_b
    aa, bb = np.meshgrid(ia, jb, indexing="ij")
    nn, ee = area.frame.local2ned(aa, bb)
    virtual = np.ma.masked_less(maps.virtual, 0)
    mesh = ax.pcolormesh(
        ee, nn, virtual, cmap="YlOrBr", vmin=0, vmax=100, shading="flat", alpha=0.85
    )
    poly = area_polygon_en(result)
    x, y = poly.exterior.xy
    ax.plot(x, y, color="black", lw=2, label="work area")
    for i, (px, py) in enumerate(list(poly.exterior.coords)[:4]):
        ax.annotate(
            f"WP{i}",
            (px, py),
            fontsize=13,
            fontweight="bold",
            xytext=(4, 4),
            textcoords="offset points",
        )
    t_mid = float(np.median(result.t)) if result.t else 0.0
    outcome = result.planner.outcome
    if outcome.circumnavigation_start_t_s is not None:
        t_mid = 0.5 * (
            outcome.circumnavigation_start_t_s + (outcome.circumnavigation_end_t_s or result.t[-1])
        )
    for level, style, name in (
        (params.soglia_avvicinamento, "--", "sogliaAvvicinamento"),
        (params.soglia, "-", "soglia"),
    ):
        for k, line in enumerate(true_contours(result, 100 * level, t_mid)):
            ax.plot(
                line[:, 0],
                line[:, 1],
                style,
                color="crimson",
                lw=1.6,
                label=f"true {name} ({100 * level:g} %)" if k == 0 else None,
            )
    for k, est in enumerate(result.planner.patch_estimates):
        for g in getattr(est.region_m, "geoms", [est.region_m]):
            if g.is_empty or not hasattr(g, "exterior"):
                continue
            a, b = np.asarray(g.exterior.coords).T
            pn, pe = area.frame.local2ned(a, b)
            ax.fill(pe, pn, color="#3182bd", alpha=0.25, zorder=1)
            ax.plot(pe, pn, color="#08519c", lw=1.8, label="estimated patch" if k == 0 else None)
    path = path_en(result)
    if len(path) > 1:
        # One line per stretch flown in one phase (a record's phase colours the step that
        # follows it), not one per step: a mission's 30,000 steps were most of its drawing.
        phases = result.phase[: len(path) - 1]
        cuts = [0, *(k for k in range(1, len(phases)) if phases[k] != phases[k - 1])]
        ends = [*cuts[1:], len(phases)]
        ax.add_collection(
            LineCollection(
                [path[i : j + 1] for i, j in zip(cuts, ends, strict=True)],
                colors=[PHASE_COLOURS.get(phases[i], "black") for i in cuts],
                linewidths=2.2,
            )
        )
        for phase, colour in PHASE_COLOURS.items():
            if phase in result.phase:
                ax.plot([], [], color=colour, lw=3, label=phase)
        ax.plot(*path[0], "o", color="black", ms=9, label="launch")
        ax.plot(*path[-1], "s", color="black", ms=9, label="end")
    ax.set_aspect("equal")
    # Room for the vertex labels inside the axes, and a colour bar as tall as the area.
    mesh.sticky_edges.x.clear()  # a mesh's edges would hold the margins back
    mesh.sticky_edges.y.clear()
    ax.margins(0.07)
    cax = ax.inset_axes((1.03, 0.0, 0.03, 1.0))
    fig.colorbar(mesh, cax=cax, label="virtual map (percent)")
    ax.set_xlabel("east of WP0 (m)")
    ax.set_ylabel("north of WP0 (m)")
    s = result.scenario.name
    ax.set_title(
        f"{s} - tracker {result.tracker} - {result.t[-1] if result.t else 0:.0f} s",
        fontsize=13,
        pad=18,
    )
    ax.grid(alpha=0.3)
    # Below the axes and their labels (inside them the legend hid whatever lay in that
    # corner: a patch at a vertex, the launch). Where that is is known once drawn: an
    # equal-aspect axes of a long thin area is a strip.
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    fig.canvas.draw()
    tight = ax.get_tightbbox(renderer)
    assert tight is not None  # the axes hold the area at least
    below = tight.transformed(fig.transFigure.inverted())
    handles, labels = ax.get_legend_handles_labels()
    box = ax.get_position()
    fig.legend(
        handles,
        labels,
        loc="upper center",
        bbox_to_anchor=(0.5 * (box.x0 + box.x1), below.y0 - 0.01),
        ncol=4,
        fontsize=9,
        frameon=False,
    )
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    return buf.getvalue()


def _scale_bar(ax: Any, width_m: float) -> None:
    """A scale bar of a round length in the lower right corner, and a north arrow."""
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    span = x1 - x0
    length = next((v for v in (1, 2, 5, 10, 20, 50, 100, 200, 500, 1000) if v >= span / 10), 1000)
    bx, by = x1 - span * 0.05 - length, y0 + (y1 - y0) * 0.05
    ax.plot([bx, bx + length], [by, by], color="black", lw=5, solid_capstyle="butt")
    ax.text(
        bx + length / 2,
        by + (y1 - y0) * 0.015,
        f"{length} m",
        ha="center",
        va="bottom",
        fontsize=13,
        fontweight="bold",
    )
    ax.annotate(
        "N",
        xy=(x0 + span * 0.06, y1 - (y1 - y0) * 0.05),
        xytext=(x0 + span * 0.06, y1 - (y1 - y0) * 0.16),
        ha="center",
        fontsize=15,
        fontweight="bold",
        arrowprops={"arrowstyle": "-|>", "lw": 2.5, "color": "black"},
    )


def mission_png(
    mission: Mission | None,
    params: Params | None = None,
    typed_ll_deg: Sequence[LatLon] | None = None,
    title: str = "",
    size_px: tuple[int, int] = (1200, 1000),
    patches_ll: Sequence[Sequence[LatLon]] = (),
    patch_labels: Sequence[str] = (),
    fence_ll: Sequence[LatLon] | None = None,
) -> bytes:
    """A plan's picture, north up, axes in metres east/north of the first area vertex (or
    the first waypoint): the work area with its vertices in canonical order (and, when the
    file's order differs, that order in a warning colour), the circumscribed grid, the path
    with direction arrows and waypoint names, launch and recovery points, a scale bar; and
    any patches given (rings of lat, lon deg, labelled with ``patch_labels``). ``fence_ll``
    overrides the work area (lat, lon deg) taken from ``params`` or the mission."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from zenomission.geo import geodetic2ned

    if fence_ll is not None:
        fence = tuple(fence_ll)
    else:
        fence = (
            tuple(params.vertices_ll_deg) if params else (mission.fence_ll_deg if mission else ())
        )
    if mission is not None:
        origin = fence[0] if fence else mission.waypoints[0].ll
    elif fence:
        origin = fence[0]
    elif patches_ll and patches_ll[0]:
        origin = patches_ll[0][0]
    else:
        raise ValueError("nothing to draw: no mission, work area or patch")

    def en(points: Sequence[LatLon]) -> np.ndarray:
        if not points:
            return np.zeros((0, 2))
        lat = np.array([p[0] for p in points])
        lon = np.array([p[1] for p in points])
        n, e, _ = geodetic2ned(lat, lon, 0.0, *origin)
        return np.column_stack([np.atleast_1d(e), np.atleast_1d(n)])

    dpi = 100
    fig = Figure(figsize=(size_px[0] / dpi, size_px[1] / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    if params is not None:
        area = params.area
        rows, cols = area.grid_shape
        corners = [
            (0, 0),
            (rows * area.cell_m[0], 0),
            (rows * area.cell_m[0], cols * area.cell_m[1]),
            (0, cols * area.cell_m[1]),
            (0, 0),
        ]
        n, e = area.frame.local2ned(
            np.array([c[0] for c in corners]), np.array([c[1] for c in corners])
        )
        n0, e0, _ = geodetic2ned(origin[0], origin[1], 0.0, *area.frame.origin_ll_deg)
        ax.plot(
            e - float(e0),
            n - float(n0),
            color="grey",
            lw=1.2,
            ls=":",
            label=f"grid {rows} x {cols} cells",
        )
    if fence:
        f = en(fence)
        ring = np.vstack([f, f[:1]])
        ax.fill(ring[:, 0], ring[:, 1], color="#dff0ff", zorder=0)
        ax.plot(ring[:, 0], ring[:, 1], color="black", lw=2.5, label="work area")
        centre = f.mean(axis=0)
        for i, p in enumerate(f):
            off = (p - centre) / (np.linalg.norm(p - centre) + 1e-9) * 14
            ax.annotate(
                f"WP{i}",
                p,
                xytext=tuple(off),
                textcoords="offset points",
                fontsize=16,
                fontweight="bold",
                ha="center",
                va="center",
            )
    for k, ring_ll in enumerate(patches_ll):
        ring = en(list(ring_ll))
        if len(ring) < 3:
            continue
        ring = np.vstack([ring, ring[:1]])
        ax.fill(ring[:, 0], ring[:, 1], color="#e34a33", alpha=0.35, zorder=1)
        ax.plot(ring[:, 0], ring[:, 1], color="#b30000", lw=2, label="patch" if k == 0 else None)
        if k < len(patch_labels):
            ax.annotate(
                patch_labels[k],
                tuple(ring[:-1].mean(axis=0)),
                fontsize=12,
                color="#7f0000",
                ha="center",
                va="center",
            )
    if typed_ll_deg is not None and fence and list(typed_ll_deg) != list(fence):
        t = en(list(typed_ll_deg))
        ring = np.vstack([t, t[:1]])
        ax.plot(
            ring[:, 0], ring[:, 1], color="#ff7f00", lw=2.5, ls="--", label="order as typed (wrong)"
        )
        for i, p in enumerate(t):
            ax.annotate(
                f"typed {i}",
                p,
                xytext=(0, -22),
                textcoords="offset points",
                fontsize=12,
                color="#d35400",
                ha="center",
            )
    if mission is not None:
        path = en([w.ll for w in mission.waypoints])
        ax.plot(path[:, 0], path[:, 1], color="#1f5fbf", lw=2.2, label=f"path ({mission.pattern})")
        if len(path) > 1:
            mid = 0.5 * (path[1:] + path[:-1])
            d = path[1:] - path[:-1]
            ax.quiver(
                mid[:, 0],
                mid[:, 1],
                d[:, 0],
                d[:, 1],
                angles="xy",
                scale_units="xy",
                scale=np.hypot(d[:, 0], d[:, 1]).max() / 6 + 1e-9,
                width=0.006,
                color="#1f5fbf",
                zorder=5,
            )
        seen: dict[tuple[float, float], int] = {}
        for w, p in zip(mission.waypoints, path, strict=True):
            key = (round(float(p[0]), 1), round(float(p[1]), 1))
            k = seen.get(key, 0)
            seen[key] = k + 1
            ax.plot(*p, "o", color="#1f5fbf", ms=6)
            ax.annotate(
                w.name,
                p,
                xytext=(8, 8 + 14 * k),
                textcoords="offset points",
                fontsize=12,
                color="#0b3a80",
            )
        home = en([mission.home_ll_deg])[0]
        rec = en([mission.recovery_ll_deg])[0]
        ax.plot(*home, "^", color="green", ms=14, label="launch (home)")
        ax.plot(*rec, "s", color="purple", ms=13, label="recovery")
    ax.set_aspect("equal")
    ax.margins(0.12)
    ax.set_xlabel("east (m)", fontsize=13)
    ax.set_ylabel("north (m)", fontsize=13)
    ax.tick_params(labelsize=11)
    ax.grid(alpha=0.25)
    ax.legend(loc="best", fontsize=11, framealpha=0.9)
    if title:
        ax.set_title(title, fontsize=15, pad=14)
    fig.canvas.draw()
    _scale_bar(ax, 0)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()
