"""The numeric engine's bits do not depend on the CPU: short runs of each condition give byte-identical
``trials.csv`` and ``iterations.csv`` with the CPU's vector features switched off or lowered, and the files' sha256
are the ones written here, so the same test on any other machine (another CPU, another vector width, arm64) checks
that machine against this one.

The variants: numba compiling for a generic x86-64 (SSE2 only: eight-lane vectors split into pairs, no FMA
instructions at all), numpy with its AVX2/FMA-dispatched loops disabled (``NPY_DISABLE_CPU_FEATURES``), OpenBLAS
told to run an old kernel (``OPENBLAS_CORETYPE``), and glibc's libm without its AVX/AVX2/FMA variants
(``GLIBC_TUNABLES``). Each variant compiles into its own numba cache, so no machine code is shared.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).with_name("cpu_independence_script.py")
CONDITIONS = ("baseline", "top-down", "full")
TRIALS = 200
FILES = ("trials.csv", "iterations.csv")
#: The sha256 of each run's files with the engine ``fixed-order-f32-v1`` (seed 0, 200 trials), made on a 2-core AMD
#: EPYC (Zen 3, AVX2 + FMA, no AVX-512); a different digest on another machine means the engine is not
#: CPU-independent there (or the engine changed: then these are re-made and docs/results re-published).
EXPECTED_SHA256: dict[str, dict[str, str]] = {
    "baseline": {"trials.csv": "c31ab5f4b679d2b369e0832a061cacaff9fa6502cd7f81e8409ab978527442f9",
                 "iterations.csv": "db12805af0884614e636e211f3d646e69108b222fa2f7f57193219001d352f4d"},
    "top-down": {"trials.csv": "76de1c0eb570b5d45c31ebd010c4395026db028b1e40affcfbba6b8f57720e11",
                 "iterations.csv": "0a38ed743e1e82543fcafcdc300b0320afc2c9e3fb3caa0febf108dfbfc34726"},
    "full": {"trials.csv": "e0a883d123468a3b262b9a0ea5c31b529ed634430ef476416af23101672d8c80",
             "iterations.csv": "1803515d826c30cabc04e9be3647eb5dba33133d474134d60859b509508d0837"},
}

VARIANTS: dict[str, dict[str, str]] = {
    "default": {},
    "numba generic CPU": {"NUMBA_CPU_NAME": "generic", "NUMBA_CPU_FEATURES": ""},
    "numpy without AVX2/FMA loops": {"NPY_DISABLE_CPU_FEATURES": "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"},
    "OpenBLAS Prescott kernel": {"OPENBLAS_CORETYPE": "Prescott"},
    "libm without AVX/AVX2/FMA": {"GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2,-FMA,-AVX"},
}


def _digests(folder: Path) -> dict[str, dict[str, str]]:
    return {condition: {name: hashlib.sha256((folder / condition / name).read_bytes()).hexdigest()
                        for name in FILES} for condition in CONDITIONS}


def _run(folder: Path, extra: dict[str, str], cache: Path) -> dict[str, dict[str, str]]:
    environment = {**os.environ, "NUMBA_CACHE_DIR": str(cache), **extra}
    if not extra.get("NPY_DISABLE_CPU_FEATURES"):
        environment.pop("NPY_DISABLE_CPU_FEATURES", None)
    subprocess.run([sys.executable, str(SCRIPT), str(folder), str(TRIALS), *CONDITIONS], check=True,
                   env=environment, timeout=900, capture_output=True)
    return _digests(folder)


@pytest.fixture(scope="module")
def default_digests(tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict[str, str]]:
    root = tmp_path_factory.mktemp("cpu-default")
    return _run(root / "runs", {}, root / "numba-cache")


def test_default_runs_have_the_published_digests(default_digests: dict[str, dict[str, str]]) -> None:
    assert default_digests == EXPECTED_SHA256


@pytest.mark.parametrize("variant", [name for name in VARIANTS if name != "default"])
def test_runs_are_byte_identical_with_lowered_cpu_features(variant: str, default_digests: dict[str, dict[str, str]],
                                                          tmp_path: Path) -> None:
    assert _run(tmp_path / "runs", VARIANTS[variant], tmp_path / "numba-cache") == default_digests
