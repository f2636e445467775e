"""Python's cyclic garbage collector, paused for work that makes many objects and next to
no reference cycles: a simulated mission's loop and its scoring.

The collector runs a pass every few hundred new container objects (tuples, lists,
shapely geometries), and each pass that reaches the older generations walks every
object the process holds. A mission's loop makes hundreds of thousands of short-lived
tuples, its scoring tens of thousands of shapely points, and neither makes more than a
few thousand objects in cycles (mostly the run's own record): the passes find next to
nothing and cost about a tenth of the run. Paused, the few cycles wait for the next pass
after the block; reference counting frees everything else as it goes.
"""

from __future__ import annotations

import gc
from collections.abc import Iterator
from contextlib import contextmanager


@contextmanager
def collector_paused() -> Iterator[None]:
    """The collector off for the block, and as it was (on or off) after it, however the
    block ends."""
    collecting = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if collecting:
            gc.enable()
