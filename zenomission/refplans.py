"""Regenerate the reference plans in ``plans/``: ``python -m zenomission.refplans [FOLDER]``.

The sample lake's clessidra-rombo plan launched from each of its four vertices, in every
export format. tests/test_refplans.py regenerates them and fails on any difference.
"""

from __future__ import annotations

import sys
from pathlib import Path

from zenomission.bundled import SOURCE
from zenomission.errors import ZenoError
from zenomission.export import FORMATS
from zenomission.fileio import write_atomic
from zenomission.params import load_params
from zenomission.patterns import plan_exploration

ROOT = Path(__file__).resolve().parent.parent
#: The source tree's template (these plans live in the source tree too).
TEMPLATE = SOURCE / "laghetti_campo.yaml"


def reference_plans(template: Path = TEMPLATE) -> dict[str, str]:
    """File name -> text of every reference plan."""
    params = load_params(template).params
    if params is None:
        raise ZenoError(f"{template}: not a usable parameter file")
    out = {}
    for i, vertex in enumerate(params.vertices_ll_deg):
        mission = plan_exploration("clessidra-rombo", params, vertex)
        for exporter in FORMATS.values():
            out[f"{template.stem}_from_V{i}{exporter.extensions[0]}"] = exporter.render(mission)
    return out


def main(argv: list[str] | None = None) -> int:
    """Write the reference plans into the folder given (default: the repository's plans/)."""
    args = sys.argv[1:] if argv is None else argv
    folder = Path(args[0]) if args else ROOT / "plans"
    for name, text in reference_plans().items():
        write_atomic(folder / name, text, force=True)
        print(folder / name)
    return 0


if __name__ == "__main__":
    sys.exit(main())
