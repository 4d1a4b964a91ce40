"""Where a run was made: the numeric engine, the numeric libraries, the CPU (``provenance.json`` in its folder).

The classifier engine's results do not depend on the CPU or its BLAS kernel (``docs/fidelity.md``, "One numeric
engine"), so a run's bits depend on its seed, its config, the engine (:data:`architecture.classifier.ENGINE`) and
numpy's random generator. The machine is still recorded (CPU model, AVX-512, the BLAS kernel numpy would use
outside the learning path) so that a report can show where its runs were made, and a resume with another engine or
numpy says so. No heavy imports: this module loads neither torch nor numba.
"""

from __future__ import annotations

import ctypes
import glob
import json
import logging
import os
import platform
from collections.abc import Sequence
from importlib import metadata
from pathlib import Path
from typing import Any, Final, cast

import numpy as np

from architecture.classifier.config import ENGINE

LOG = logging.getLogger("emdb.provenance")
PROVENANCE_FILE: Final = "provenance.json"
#: The fields whose difference can change a run's bits (the rest are informative).
BIT_FIELDS: Final[tuple[str, ...]] = ("engine", "numpy")


def numpy_blas_library() -> str:
    """Path of the OpenBLAS library numpy's wheel bundles (``numpy.libs/libscipy_openblas64_*.so``), or ``""``."""
    folder = os.path.join(os.path.dirname(os.path.dirname(np.__file__)), "numpy.libs")
    found = sorted(glob.glob(os.path.join(folder, "libscipy_openblas64_*.so")))
    return found[0] if found else ""


def numpy_blas_core() -> str:
    """The CPU kernel numpy's OpenBLAS runs on in this process (``"SkylakeX"``, ``"Haswell"``...), or ``""``.

    Informative only: the learning path calls no BLAS."""
    path = numpy_blas_library()
    if not path:
        return ""
    library = ctypes.CDLL(path)
    if not hasattr(library, "scipy_openblas_get_corename64_"):
        return ""
    library.scipy_openblas_get_corename64_.restype = ctypes.c_char_p
    return cast(bytes, library.scipy_openblas_get_corename64_()).decode()


def _cpu_info() -> str:
    try:
        return Path("/proc/cpuinfo").read_text()
    except OSError:
        return ""


def _cpu_model(cpu_info: str) -> str:
    for line in cpu_info.splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return platform.processor()


def _version(package: str) -> str:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return ""


def current_provenance() -> dict[str, str]:
    """This process's numeric setting: the engine, library versions, BLAS kernel, CPU model and AVX-512 support,
    Python."""
    cpu_info = _cpu_info()
    return {"engine": ENGINE, "blas_core": numpy_blas_core(), "numpy": np.__version__, "torch": _version("torch"),
            "cpu": _cpu_model(cpu_info), "avx512f": "yes" if " avx512f" in cpu_info else "no",
            "python": platform.python_version(), "machine": platform.machine()}


def bit_differences(recorded: dict[str, Any], current: dict[str, str]) -> list[str]:
    """The :data:`BIT_FIELDS` where ``current`` differs from ``recorded``, as ``"field: recorded -> current"``."""
    return [f"{name}: {recorded.get(name, '')!s} -> {current.get(name, '')}" for name in BIT_FIELDS
            if str(recorded.get(name, "")) != current.get(name, "")]


def read_provenance(run_dir: Path) -> dict[str, Any]:
    """The run's ``provenance.json`` (``started``, ``resumed``), or an unknown start for a run made before it."""
    path = run_dir / PROVENANCE_FILE
    if not path.is_file():
        return {"started": {}, "resumed": []}
    data: dict[str, Any] = json.loads(path.read_text())
    return data


def started_counts(run_dirs: Sequence[Path], field: str) -> dict[str, int]:
    """How many of ``run_dirs`` were started with each value of a provenance field (``engine``, ``cpu``...;
    ``"unknown"``: no record)."""
    counts: dict[str, int] = {}
    for run_dir in run_dirs:
        value = str(read_provenance(run_dir)["started"].get(field, "")) or "unknown"
        counts[value] = counts.get(value, 0) + 1
    return dict(sorted(counts.items()))


def record_start(run_dir: Path) -> None:
    """Writes ``provenance.json`` for a run that starts now (any older one in the folder is replaced)."""
    (run_dir / PROVENANCE_FILE).write_text(json.dumps({"started": current_provenance(), "resumed": []}, indent=1))


def record_resume(run_dir: Path) -> list[str]:
    """Appends this process to the run's ``provenance.json`` and returns the bit-relevant differences from where
    the run started (logged as a warning: the resumed part may round differently, so it need not give the bytes
    an uninterrupted run gives). A folder without the file (a run made before it existed) gets one with an
    unknown start."""
    data = read_provenance(run_dir)
    current = current_provenance()
    differences = bit_differences(data["started"], current) if data["started"] else []
    data["resumed"].append(current)
    (run_dir / PROVENANCE_FILE).write_text(json.dumps(data, indent=1))
    if differences:
        LOG.warning("%s was started with another numeric setting (%s): the resumed part may round differently "
                    "from an uninterrupted run", run_dir, "; ".join(differences))
    return differences
