"""Terminal output: rich consoles (colour only on a terminal), problems and figure tables."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from rich.console import Console
from rich.table import Table

from zenomission.params import Problem

console = Console(highlight=False, soft_wrap=True)
err_console = Console(stderr=True, highlight=False, soft_wrap=True)


def print_problems(problems: Iterable[Problem], as_warning: Iterable[Problem] = ()) -> None:
    """Print each problem as its one line on stderr, errors red, warnings yellow.

    Problems in ``as_warning`` are printed as warnings whatever their severity.
    """
    downgraded = set(map(id, as_warning))
    for p in problems:
        is_warning = p.severity == "warning" or id(p) in downgraded
        line = p.format(as_warning=is_warning)
        err_console.print(
            line, style="yellow" if is_warning else "bold red", markup=False, highlight=False
        )
        if p.fix:
            for line in p.fix.splitlines():
                err_console.print(f"    {line}", markup=False, highlight=False)


def warn(message: str) -> None:
    """One warning line on stderr."""
    err_console.print(f"[yellow]warning:[/] {message}", highlight=False)


def figures_table(title: str, rows: Iterable[tuple[str, Any]]) -> None:
    """A two-column table of figures on stdout."""
    table = Table(title=title, show_header=False, title_justify="left")
    table.add_column("what", style="bold")
    table.add_column("value", justify="right")
    for name, value in rows:
        table.add_row(name, str(value))
    console.print(table)


def duration_text(seconds: float) -> str:
    """``12 min 34 s`` from seconds."""
    minutes, sec = divmod(round(seconds), 60)
    return f"{minutes} min {sec:02d} s" if minutes else f"{sec} s"


def exploration_text(figures: dict[str, Any]) -> str:
    """The summary's ``exploration`` figures as one line: its time, the area it covered,
    and against a lawnmower's estimate."""
    text = (
        f"{duration_text(figures['duration_s'])}, {100 * figures['area_coverage']:.0f} % of "
        "the area within r"
    )
    if figures.get("lawnmower_estimate_s"):
        text += (
            f"; a lawnmower (lines 2 r apart) would take {duration_text(figures['lawnmower_estimate_s'])}"
            f" ({figures['over_lawnmower']:.2f}x)"
        )
    return text
