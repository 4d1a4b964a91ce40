"""The perceptual classifiers (10-128-64-32-1 MLPs) and the numeric engine that trains and evaluates them.

* :mod:`~architecture.classifier.config`: :class:`ClassifierConfig`, the network's shape and training schedule.
* :mod:`~architecture.classifier.bank`: :class:`ClassifierBank`, many classifiers in stacked float32 arrays.
* :mod:`~architecture.classifier.kernel` (with :mod:`~architecture.classifier.gemm` and
  :mod:`~architecture.classifier.simd`): the engine, whose float32 results are the same bits on every CPU.
* :mod:`~architecture.classifier.export`: the ``.pt`` format (torch state dicts of
  :class:`architecture.torch_mlp.PerceptualMLP`, which is also the tests' autograd reference).

Importing this package loads neither torch nor numba.
"""

from __future__ import annotations

from typing import Any

from architecture.classifier.bank import ClassifierBank, sigmoid
from architecture.classifier.config import ENGINE, ClassifierConfig

__all__ = ["ENGINE", "ClassifierBank", "ClassifierConfig", "sigmoid"]


def __getattr__(name: str) -> Any:
    """``PerceptualMLP`` (defined in :mod:`architecture.torch_mlp`) stays importable from here, loading torch only
    when it is asked for."""
    if name == "PerceptualMLP":
        from architecture.torch_mlp import PerceptualMLP

        return PerceptualMLP
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
