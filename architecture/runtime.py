"""Process-wide numeric setup, the one place it is defined: one thread per process, denormals flushed.

The thread variables cover numpy's OpenBLAS (used only outside the learning path), OpenMP, MKL, numexpr and numba
(whose kernel is serial anyway: no ``parallel=True``). The classifier engine calls no BLAS, so no BLAS kernel is
pinned: its bits do not depend on which one OpenBLAS picks (``architecture/classifier/kernel.py``).

Nothing here runs at import. The ``emdb`` CLI calls :func:`configure_process` first thing in ``main`` (before
numpy or torch are imported) and every worker process it starts inherits those variables and calls it again;
library users who want the same speed call it at the top of their script. :func:`configure_torch` applies the
torch settings (one intra-op thread, denormals flushed); the classifier bank calls it when it is built, so the
flush-to-zero state the engine runs under does not depend on who configured the process.
"""

from __future__ import annotations

import os
import sys
from typing import Final

THREAD_VARIABLES: Final[tuple[str, ...]] = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                                            "NUMEXPR_NUM_THREADS", "NUMBA_NUM_THREADS")
CPUINFO_PATH: Final = "/proc/cpuinfo"


def cpu_flags(cpuinfo_path: str = CPUINFO_PATH) -> frozenset[str]:
    """The CPU's feature flags from the first ``flags`` line of ``cpuinfo_path`` (empty where it cannot be read)."""
    try:
        with open(cpuinfo_path, encoding="utf-8") as handle:
            for line in handle:
                if line.startswith("flags"):
                    return frozenset(line.partition(":")[2].split())
    except OSError:
        return frozenset()
    return frozenset()


def numeric_environment() -> dict[str, str]:
    """The variables :func:`configure_process` sets: one thread each (values already in the environment kept)."""
    return {name: os.environ.get(name, "1") for name in THREAD_VARIABLES}


def configure_process() -> None:
    """Sets :func:`numeric_environment`'s variables and, if torch is loaded, torch's settings.

    The variables only take effect when this runs before numpy and torch are first imported in the process.
    """
    os.environ.update(numeric_environment())
    if "torch" in sys.modules:
        configure_torch()


def configure_torch() -> None:
    """Sets torch to one intra-op thread and flushes denormals (flush-to-zero and denormals-are-zero)."""
    import torch

    if torch.get_num_threads() != 1:
        torch.set_num_threads(1)
    torch.set_flush_denormal(True)
