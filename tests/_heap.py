"""The suite's heap, kept out of a benchmark's garbage collections (imported by name: pytest puts this folder on sys.path)."""

from __future__ import annotations

import contextlib
import gc


@contextlib.contextmanager
def frozen_heap():
    """Everything alive now is frozen out of the garbage collector (``gc.freeze``) inside the block.

    The benchmarks collect garbage before each timing (``gc.collect()``, outside the timed part).
    In the suite's process every full collection also walks the objects of every module the suite
    imported (measured: 0.13 s each with the suite collected, 50 collections in a quick bench),
    which a ``python -m experiments.bench`` process does not hold. Frozen, they are skipped;
    what the block itself allocates is collected as usual, and ``gc.unfreeze`` ends it.
    """
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()
