"""The benchmark report: Markdown tables with 95 % confidence intervals, CSV, targets, PNG grid."""

from __future__ import annotations

import csv
import io
import math
import statistics
from collections.abc import Sequence
from typing import Any

COLUMNS = (
    "area",
    "family",
    "scenario",
    "tracker",
    "completed",
    "coverage",
    "mean_distance_m",
    "p95_distance_m",
    "max_intrusion_m",
    "time_outside_area_s",
    "max_outside_m",
    "circumnavigation_s",
    "circ_over_lower_bound",
    "mission_time_s",
    "return_reached",
    "final_distance_m",
    "timed_out",
    "detection_t_s",
    "exploration_s",
    "area_coverage",
    "lawnmower_s",
    "mission_over_least",
    "patch_iou",
    "patch_hausdorff_m",
    "patch_area_error",
)


def _values(rows: Sequence[dict[str, Any]], key: str) -> list[float]:
    """Every number of a ";"-joined column (one per patch gone round), over the rows."""
    out: list[float] = []
    for r in rows:
        out += [float(v) for v in str(r.get(key) or "").split(";") if v not in ("", "None")]
    return out


def wilson(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval (lo, hi) of a proportion, 95 % by default."""
    if n == 0:
        return (0.0, 0.0)
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


def rate(rows: Sequence[dict[str, Any]], key: str, pred: Any = bool) -> str:
    """``93 % [85-97]`` for the rows where ``pred(row[key])``."""
    k = sum(1 for r in rows if pred(r[key]))
    lo, hi = wilson(k, len(rows))
    return f"{100 * k / len(rows):.0f} % [{100 * lo:.0f}-{100 * hi:.0f}]" if rows else "-"


def _median(values: list[float]) -> str:
    return f"{statistics.median(values):.2f}" if values else "-"


def csv_text(rows: Sequence[dict[str, Any]]) -> str:
    """Every mission, one CSV row."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(COLUMNS), lineterminator="\n")
    writer.writeheader()
    for r in rows:
        writer.writerow({k: ("" if r[k] is None else r[k]) for k in COLUMNS})
    return buf.getvalue()


def passes(row: dict[str, Any]) -> bool:
    """A mission that a field team would call a success: at most 0.5 m outside the area,
    intrusion <= 1 m, contour coverage >= 90 % (when there is a contour), and home
    (``return_reached``: the mission finished within 2 m of the recovery point)."""
    coverage = row["coverage"]
    return bool(
        (row.get("max_outside_m") or 0.0) <= 0.5
        and (row["max_intrusion_m"] or 0.0) <= 1.0
        and (coverage is None or coverage == "" or float(coverage) >= 0.9)
        and row["return_reached"]
    )


def targets(rows: Sequence[dict[str, Any]]) -> list[tuple[str, str, bool]]:
    """The issue's targets for one tracker's rows: (what, measured, met)."""
    n = len(rows)
    if n == 0:
        return []
    completed = sum(r["completed"] for r in rows) / n
    outside = sum(1 for r in rows if (r["time_outside_area_s"] or 0) > 0)
    shallow = sum(1 for r in rows if (r["max_intrusion_m"] or 0) <= 1.0) / n
    dists = [r["mean_distance_m"] for r in rows if r["mean_distance_m"] is not None]
    mean_d = statistics.fmean(dists) if dists else float("nan")
    ratios = [r["circ_over_lower_bound"] for r in rows if r["circ_over_lower_bound"] is not None]
    med = statistics.median(ratios) if ratios else float("nan")
    home = sum(r["return_reached"] for r in rows) / n
    far_out = sum(1 for r in rows if float(r.get("max_outside_m") or 0) > 0.5)
    near_home = sum(1 for r in rows if float(r.get("final_distance_m") or math.inf) <= 3.0) / n
    ious = _values(rows, "patch_iou")
    hausdorff = _values(rows, "patch_hausdorff_m")
    errors = _values(rows, "patch_area_error")
    iou_med = statistics.median(ious) if ious else float("nan")
    h_med = statistics.median(hausdorff) if hausdorff else float("nan")
    close_area = sum(1 for e in errors if abs(e) <= 0.15) / len(errors) if errors else float("nan")
    bare = [r for r in rows if r["family"] == "none" and r.get("mission_over_least") is not None]
    bare_ratio = max((float(r["mission_over_least"]) for r in bare), default=float("nan"))
    bare_cover = min((float(r["area_coverage"]) for r in bare), default=float("nan"))
    with_patch = [
        float(r["mission_over_least"])
        for r in rows
        if r["family"] != "none" and r.get("mission_over_least") is not None
    ]
    patch_ratio = statistics.median(with_patch) if with_patch else float("nan")
    time_targets: list[tuple[str, str, bool]] = []
    if bare:
        time_targets += [
            (
                f"no patch: mission <= 1.10 x a lawnmower's estimate (worst of {len(bare)})",
                f"{bare_ratio:.3f} x",
                bare_ratio <= 1.10,
            ),
            (
                "no patch: the true path within r of >= 95 % of the area (least)",
                f"{100 * bare_cover:.1f} %",
                bare_cover >= 0.95,
            ),
        ]
    if with_patch:
        time_targets.append(
            (
                "patches: mission <= 1.15 x (lawnmower + contours at the tracking speed), median",
                f"{patch_ratio:.3f} x",
                patch_ratio <= 1.15,
            )
        )
    return [
        *time_targets,
        ("completion >= 95 % of missions", f"{100 * completed:.1f} %", completed >= 0.95),
        ("0 missions outside the work area", f"{outside}", outside == 0),
        ("max intrusion <= 1 m in >= 95 % of missions", f"{100 * shallow:.1f} %", shallow >= 0.95),
        ("mean distance to the contour <= 1.5 m", f"{mean_d:.2f} m", mean_d <= 1.5),
        ("circumnavigation time <= 1.5 x lower bound (median)", f"{med:.2f} x", med <= 1.5),
        ("recovery point reached in 100 % of missions", f"{100 * home:.1f} %", home == 1.0),
        ("0 missions more than 0.5 m outside the area", f"{far_out}", far_out == 0),
        ("recovery point within 3 m in >= 95 %", f"{100 * near_home:.1f} %", near_home >= 0.95),
        (
            f"patch estimate IoU >= 0.85 (median of {len(ious)})",
            f"{iou_med:.3f}",
            iou_med >= 0.85,
        ),
        ("patch estimate Hausdorff <= 2 m (median)", f"{h_med:.2f} m", h_med <= 2.0),
        (
            "patch area error <= 15 % in >= 90 %",
            f"{100 * close_area:.1f} %",
            close_area >= 0.9,
        ),
    ]


def markdown(
    rows: Sequence[dict[str, Any]],
    trackers: Sequence[str],
    default: str,
    exploration: str | None = None,
    autopilot: str = "zeno",
) -> str:
    """The report: the targets for the default tracker, then a table per family and tracker
    (each exploring with ``exploration``, default its own; on ``autopilot``)."""
    out = ["# zenomission bench", ""]
    if exploration is not None:
        out += [f"Every tracker explored with `--explore {exploration}`.", ""]
    if autopilot != "zeno":
        out += [f"Every mission flown on `--autopilot {autopilot}`.", ""]
    for tracker in trackers:
        sub = [r for r in rows if r["tracker"] == tracker]
        out += [
            f"## Targets, tracker `{tracker}`" + (" (default)" if tracker == default else ""),
            "",
            f"{len(sub)} missions.",
            "",
        ]
        out += ["| target | measured | met |", "| --- | --- | --- |"]
        out += [f"| {what} | {got} | {'yes' if ok else 'NO'} |" for what, got, ok in targets(sub)]
        out.append("")
    out += [
        "## Per family (rates with 95 % Wilson intervals)",
        "",
        "pass: at most 0.5 m outside the area, intrusion <= 1 m, contour coverage >= 90 %, "
        "home within 2 m.",
        "",
    ]
    out += [
        "| family | tracker | missions | completed | intrusion <= 1 m | <= 0.5 m outside | return reached | pass | mean dist (m, median) | p95 dist (m, median) | circ / lower bound (median) | mission time (s, median) | detection (s, median) | mission / least (median) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    families = sorted({r["family"] for r in rows})
    for fam in families:
        for tracker in trackers:
            sub = [r for r in rows if r["family"] == fam and r["tracker"] == tracker]
            if not sub:
                continue
            out.append(
                f"| {fam} | {tracker} | {len(sub)} | {rate(sub, 'completed')} | "
                f"{rate(sub, 'max_intrusion_m', lambda x: (x or 0) <= 1.0)} | "
                f"{rate(sub, 'max_outside_m', lambda x: (x or 0) <= 0.5)} | {rate(sub, 'return_reached')} | "
                f"{rate([dict(r, pass_=passes(r)) for r in sub], 'pass_')} | "
                f"{_median([r['mean_distance_m'] for r in sub if r['mean_distance_m'] is not None])} | "
                f"{_median([r['p95_distance_m'] for r in sub if r['p95_distance_m'] is not None])} | "
                f"{_median([r['circ_over_lower_bound'] for r in sub if r['circ_over_lower_bound'] is not None])} | "
                f"{_median([r['mission_time_s'] for r in sub])} | "
                f"{_median([r['detection_t_s'] for r in sub if r.get('detection_t_s') is not None])} | "
                f"{_median([r['mission_over_least'] for r in sub if r.get('mission_over_least') is not None])} |"
            )
    return "\n".join(out) + "\n"


def grid_png(images: Sequence[tuple[str, bytes]], columns: int = 4) -> bytes:
    """Example runs (title, PNG bytes) tiled in one PNG."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.image import imread

    rows = max(1, math.ceil(len(images) / columns))
    fig = Figure(figsize=(5 * columns, 4.6 * rows))
    FigureCanvasAgg(fig)
    for k, (title, data) in enumerate(images):
        ax = fig.add_subplot(rows, columns, k + 1)
        ax.imshow(imread(io.BytesIO(data), format="png"))
        ax.set_title(title, fontsize=12)
        ax.axis("off")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=80, bbox_inches="tight")
    return buf.getvalue()
