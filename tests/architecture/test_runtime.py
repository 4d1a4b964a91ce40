"""The process-wide numeric setup: one thread per library, no BLAS kernel pinned."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from architecture.runtime import THREAD_VARIABLES, cpu_flags, numeric_environment


def _cpuinfo(tmp_path: Path, flags: set[str]) -> str:
    path = tmp_path / "cpuinfo"
    path.write_text("processor\t: 0\nvendor_id\t: AuthenticAMD\n"
                    f"flags\t\t: fpu sse2 avx2 {' '.join(sorted(flags))}\n\nprocessor\t: 1\nflags\t\t: fpu\n")
    return str(path)


def test_cpu_flags_reads_the_first_flags_line(tmp_path: Path) -> None:
    assert cpu_flags(_cpuinfo(tmp_path, {"avx512f"})) == {"fpu", "sse2", "avx2", "avx512f"}
    assert cpu_flags(str(tmp_path / "missing")) == frozenset()


def test_thread_counts_default_to_one_and_a_set_value_is_kept(monkeypatch: pytest.MonkeyPatch) -> None:
    for name in THREAD_VARIABLES:
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setenv("OMP_NUM_THREADS", "3")
    environment = numeric_environment()
    assert environment["OMP_NUM_THREADS"] == "3"
    assert all(environment[name] == "1" for name in THREAD_VARIABLES if name != "OMP_NUM_THREADS")
    assert "OPENBLAS_CORETYPE" not in environment  # the engine calls no BLAS: nothing to pin


_CORENAME_SCRIPT = """
from architecture.runtime import configure_process
configure_process()
from architecture.numeric_provenance import numpy_blas_core
print(numpy_blas_core())
"""


def test_configure_process_leaves_the_machines_blas_kernel(monkeypatch: pytest.MonkeyPatch) -> None:
    """``configure_process`` no longer overrides OpenBLAS's kernel choice: a machine's own setting stays."""
    monkeypatch.setenv("OPENBLAS_CORETYPE", "Haswell")
    corename = subprocess.run([sys.executable, "-c", _CORENAME_SCRIPT], check=True, capture_output=True,
                              text=True, timeout=120).stdout.strip()
    assert corename.lower() == "haswell"
