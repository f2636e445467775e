"""Pictures (matplotlib, PNG bytes). North up, axes in metres east/north of WP0."""

from __future__ import annotations

import io
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from zenomission.sim.run import RunResult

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
    sogliaAvvicinamento and soglia, the path coloured by phase, the waypoints uploaded."""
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
    fig.colorbar(mesh, ax=ax, shrink=0.7, label="virtual map (percent)")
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
    path = path_en(result)
    if len(path) > 1:
        segs = np.stack([path[:-1], path[1:]], axis=1)
        colours = [PHASE_COLOURS.get(p, "black") for p in result.phase[:-1]]
        ax.add_collection(LineCollection(list(segs), colors=colours, linewidths=2.2))
        for phase, colour in PHASE_COLOURS.items():
            if phase in result.phase:
                ax.plot([], [], color=colour, lw=3, label=phase)
        ax.plot(*path[0], "o", color="black", ms=9, label="launch")
        ax.plot(*path[-1], "s", color="black", ms=9, label="end")
    ax.set_aspect("equal")
    ax.set_xlabel("east of WP0 (m)")
    ax.set_ylabel("north of WP0 (m)")
    s = result.scenario.name
    ax.set_title(
        f"{s} - tracker {result.tracker} - {result.t[-1] if result.t else 0:.0f} s",
        fontsize=13,
        pad=18,
    )
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=9, framealpha=0.9)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    return buf.getvalue()
