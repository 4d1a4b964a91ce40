"""Process-wide numeric setup, the one place it is defined: one thread per process, one BLAS kernel, denormals
flushed.

The thread variables cover numpy's and scipy's OpenBLAS (scipy's is the BLAS that the compiled training kernel
calls), OpenMP, MKL, numexpr and numba (whose kernel is serial anyway: no ``parallel=True``).

Nothing here runs at import. The ``emdb`` CLI calls :func:`configure_process` first thing in ``main`` (before
numpy or torch are imported) and every worker process it starts inherits those variables and calls it again;
library users who want the same speed call it at the top of their script. :func:`configure_torch` applies the
torch settings (one intra-op thread, denormals flushed: 2x faster training, measured in ``docs/benchmarks.md``);
the classifier bank calls it when it is built, so results do not depend on who configured the process.

The BLAS kernel: OpenBLAS picks its float32 matmul kernel by CPU model (or takes ``OPENBLAS_CORETYPE``, which
some machines set), and kernels sum in different orders, so the same seed gave other runs on another machine
(baseline seed 0 ends at 4.43 iterations per trial with the "Haswell" kernel an AMD EPYC machine here sets, and at
3.86 with "SkylakeX", the one OpenBLAS picks on the Intel Xeon the published results were made on).
:func:`configure_process` therefore pins ``OPENBLAS_CORETYPE`` to that AVX-512 kernel whenever the CPU has the
AVX-512 subsets it needs, so every such machine gives the same bits, and leaves the machine's choice on other
CPUs (their runs may differ, see ``docs/fidelity.md``). ``EMDB_BLAS_KERNEL`` overrides this: ``system`` keeps
the machine's choice, any other value is the kernel to pin.
"""

from __future__ import annotations

import os
import sys
from typing import Final

THREAD_VARIABLES: Final[tuple[str, ...]] = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                                            "NUMEXPR_NUM_THREADS", "NUMBA_NUM_THREADS")
#: The variable that makes OpenBLAS (numpy's and scipy's) use a named kernel instead of its CPU-model choice.
BLAS_KERNEL_VARIABLE: Final = "OPENBLAS_CORETYPE"
#: The kernel of the published results (what OpenBLAS picks on the Intel Xeon they were made on).
PINNED_BLAS_KERNEL: Final = "SkylakeX"
#: CPU flags (``/proc/cpuinfo``) the pinned kernel's instructions need.
PINNED_KERNEL_CPU_FLAGS: Final[frozenset[str]] = frozenset({"avx512f", "avx512cd", "avx512bw", "avx512dq",
                                                            "avx512vl"})
CPUINFO_PATH: Final = "/proc/cpuinfo"
#: The project's own switch for the pin: unset = pin where the CPU allows, "system" = no pin, else a kernel name.
BLAS_KERNEL_CHOICE_VARIABLE: Final = "EMDB_BLAS_KERNEL"
SYSTEM_BLAS_KERNEL: Final = "system"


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


def numeric_environment(cpuinfo_path: str = CPUINFO_PATH) -> dict[str, str]:
    """The variables :func:`configure_process` sets: one thread each, and the BLAS kernel (see the module).

    Thread counts already in the environment are kept. ``OPENBLAS_CORETYPE`` is the ``EMDB_BLAS_KERNEL`` value
    when that is set (not "system"), else the pinned kernel when the CPU has its flags; it is left out (the
    machine's value, if any, stays) for "system" and on CPUs without those flags.
    """
    environment = {name: os.environ.get(name, "1") for name in THREAD_VARIABLES}
    choice = os.environ.get(BLAS_KERNEL_CHOICE_VARIABLE, "")
    if choice and choice != SYSTEM_BLAS_KERNEL:
        environment[BLAS_KERNEL_VARIABLE] = choice
    elif not choice and PINNED_KERNEL_CPU_FLAGS <= cpu_flags(cpuinfo_path):
        environment[BLAS_KERNEL_VARIABLE] = PINNED_BLAS_KERNEL
    return environment


def configure_process() -> None:
    """Sets :func:`numeric_environment`'s variables and, if torch is loaded, torch's settings.

    The variables only take effect when this runs before numpy and torch are first imported in the process.
    """
    os.environ.update(numeric_environment())
    if "torch" in sys.modules:
        configure_torch()


def configure_torch() -> None:
    """Sets torch to one intra-op thread and flushes denormals."""
    import torch

    if torch.get_num_threads() != 1:
        torch.set_num_threads(1)
    torch.set_flush_denormal(True)
