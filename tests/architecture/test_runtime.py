"""The process-wide numeric setup: one thread per library, and the BLAS kernel pinned where the CPU allows it."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from architecture.runtime import (
    BLAS_KERNEL_CHOICE_VARIABLE,
    BLAS_KERNEL_VARIABLE,
    PINNED_BLAS_KERNEL,
    PINNED_KERNEL_CPU_FLAGS,
    THREAD_VARIABLES,
    cpu_flags,
    numeric_environment,
)


def _cpuinfo(tmp_path: Path, flags: set[str]) -> str:
    path = tmp_path / "cpuinfo"
    path.write_text("processor\t: 0\nvendor_id\t: AuthenticAMD\n"
                    f"flags\t\t: fpu sse2 avx2 {' '.join(sorted(flags))}\n\nprocessor\t: 1\nflags\t\t: fpu\n")
    return str(path)


def test_cpu_flags_reads_the_first_flags_line(tmp_path: Path) -> None:
    assert cpu_flags(_cpuinfo(tmp_path, {"avx512f"})) == {"fpu", "sse2", "avx2", "avx512f"}
    assert cpu_flags(str(tmp_path / "missing")) == frozenset()


def test_kernel_pinned_on_an_avx512_cpu_over_the_machine_value(tmp_path: Path,
                                                              monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(BLAS_KERNEL_CHOICE_VARIABLE, raising=False)
    monkeypatch.setenv(BLAS_KERNEL_VARIABLE, "Haswell")
    environment = numeric_environment(_cpuinfo(tmp_path, set(PINNED_KERNEL_CPU_FLAGS)))
    assert environment[BLAS_KERNEL_VARIABLE] == PINNED_BLAS_KERNEL


def test_no_pin_without_the_kernel_flags_or_when_asked(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(BLAS_KERNEL_CHOICE_VARIABLE, raising=False)
    partial = set(PINNED_KERNEL_CPU_FLAGS) - {"avx512bw"}
    assert BLAS_KERNEL_VARIABLE not in numeric_environment(_cpuinfo(tmp_path, partial))
    monkeypatch.setenv(BLAS_KERNEL_CHOICE_VARIABLE, "system")
    assert BLAS_KERNEL_VARIABLE not in numeric_environment(_cpuinfo(tmp_path, set(PINNED_KERNEL_CPU_FLAGS)))
    monkeypatch.setenv(BLAS_KERNEL_CHOICE_VARIABLE, "Zen")
    assert numeric_environment(_cpuinfo(tmp_path, set()))[BLAS_KERNEL_VARIABLE] == "Zen"


def test_thread_counts_default_to_one_and_a_set_value_is_kept(tmp_path: Path,
                                                               monkeypatch: pytest.MonkeyPatch) -> None:
    for name in THREAD_VARIABLES:
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setenv("OMP_NUM_THREADS", "3")
    environment = numeric_environment(_cpuinfo(tmp_path, set()))
    assert environment["OMP_NUM_THREADS"] == "3"
    assert all(environment[name] == "1" for name in THREAD_VARIABLES if name != "OMP_NUM_THREADS")


_CORENAME_SCRIPT = """
from architecture.runtime import configure_process
configure_process()
from architecture.numeric_provenance import numpy_blas_core
print(numpy_blas_core())
"""


def test_numpy_runs_on_the_pinned_kernel_after_configure_process(monkeypatch: pytest.MonkeyPatch) -> None:
    """What ``emdb`` does first (configure, then import numpy) makes numpy's OpenBLAS run the pinned kernel, or,
    on a CPU without its AVX-512 subsets, the machine's own choice."""
    expected = PINNED_BLAS_KERNEL if PINNED_KERNEL_CPU_FLAGS <= cpu_flags() else "Haswell"
    monkeypatch.delenv(BLAS_KERNEL_CHOICE_VARIABLE, raising=False)
    monkeypatch.setenv(BLAS_KERNEL_VARIABLE, "Haswell")  # a machine's own setting, as on the AMD machines here
    corename = subprocess.run([sys.executable, "-c", _CORENAME_SCRIPT], check=True, capture_output=True,
                              text=True, timeout=120).stdout.strip()
    assert corename.lower() == expected.lower()
