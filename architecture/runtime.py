"""Process-wide numeric setup, the one place it is defined: one thread per process, denormals flushed.

The thread variables cover numpy's and scipy's OpenBLAS (scipy's is the BLAS that the compiled training kernel
calls), OpenMP, MKL, numexpr and numba (whose kernel is serial anyway: no ``parallel=True``).

Nothing here runs at import. The ``emdb`` CLI calls :func:`configure_process` first thing in ``main`` (before
numpy or torch are imported) and every worker process it starts inherits those variables and calls it again;
library users who want the same speed call it at the top of their script. :func:`configure_torch` applies the
torch settings (one intra-op thread, denormals flushed: 2x faster training, measured in ``docs/benchmarks.md``);
the classifier bank calls it when it is built, so results do not depend on who configured the process.
"""

from __future__ import annotations

import os
import sys
from typing import Final

THREAD_VARIABLES: Final[tuple[str, ...]] = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                                            "NUMEXPR_NUM_THREADS", "NUMBA_NUM_THREADS")


def configure_process() -> None:
    """Sets the BLAS/OpenMP thread variables to 1 (unless already set) and, if torch is loaded, torch's settings.

    The variables only take effect when this runs before numpy and torch are first imported in the process.
    """
    for name in THREAD_VARIABLES:
        os.environ.setdefault(name, "1")
    if "torch" in sys.modules:
        configure_torch()


def configure_torch() -> None:
    """Sets torch to one intra-op thread and flushes denormals."""
    import torch

    if torch.get_num_threads() != 1:
        torch.set_num_threads(1)
    torch.set_flush_denormal(True)
