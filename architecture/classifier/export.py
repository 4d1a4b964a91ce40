"""The bank's file format: per-classifier :class:`~architecture.torch_mlp.PerceptualMLP` state dicts in a ``.pt``.

torch is the export format and the tests' reference (autograd + Adam), never the engine: this module imports torch
inside its functions only, so the bank loads without it.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from architecture.classifier.config import ClassifierConfig
from architecture.classifier.layout import LayerLayout

if TYPE_CHECKING:
    import torch

#: The ``format`` field of a bank state dict.
BANK_FORMAT = "emdb.classifier_bank.v1"


def mlp_state_dict(layout: LayerLayout, row: np.ndarray) -> dict[str, torch.Tensor]:
    """One flat parameter row as a ``PerceptualMLP`` state dict (copies, weights transposed to ``(out, in)``)."""
    import torch

    kernels, biases = layout.row_views(row)
    state: dict[str, torch.Tensor] = {}
    for index, (kernel, bias) in enumerate(zip(kernels, biases, strict=True)):
        state[f"layers.{index}.weight"] = torch.from_numpy(np.ascontiguousarray(kernel.T))
        state[f"layers.{index}.bias"] = torch.from_numpy(bias.copy())
    return state


def load_mlp_state_dict(layout: LayerLayout, state: dict[str, Any], row: np.ndarray) -> None:
    """Writes a ``PerceptualMLP`` state dict into one flat parameter row."""
    kernels, biases = layout.row_views(row)
    for index, (kernel, bias) in enumerate(zip(kernels, biases, strict=True)):
        kernel[:] = state[f"layers.{index}.weight"].numpy().T
        bias[:] = state[f"layers.{index}.bias"].numpy()


def bank_state_dict(config: ClassifierConfig, capacity: int, params: np.ndarray, adam_m: np.ndarray,
                    adam_v: np.ndarray, steps: np.ndarray) -> dict[str, Any]:
    """Everything an exact restore needs: config, per-slot MLP weights, Adam moments and step counts (the first
    ``len(steps)`` rows of the arrays)."""
    import torch

    n = steps.shape[0]
    layout = LayerLayout(config.layer_sizes)
    return {
        "format": BANK_FORMAT,
        "config": config.to_dict(),
        "capacity": capacity,
        "mlp": [mlp_state_dict(layout, params[slot]) for slot in range(n)],
        "adam_m": torch.from_numpy(adam_m[:n].copy()),
        "adam_v": torch.from_numpy(adam_v[:n].copy()),
        "steps": torch.from_numpy(steps[:n].copy()),
    }


def check_bank_state(state: dict[str, Any], config: ClassifierConfig) -> None:
    """Raises ValueError unless ``state`` is a bank state dict of ``config``."""
    if state.get("format") != BANK_FORMAT:
        raise ValueError(f"not a classifier bank state (format={state.get('format')!r})")
    saved = ClassifierConfig.from_dict(state["config"])
    if saved != config:
        raise ValueError(f"classifier config mismatch: file has {saved}, bank has {config}")


def save_state(state: dict[str, Any], path: str | Path) -> None:
    """Writes a bank state dict with ``torch.save``; ``torch.load(path)["mlp"][k]`` loads into ``PerceptualMLP``."""
    import torch

    torch.save(state, Path(path))


def load_state(path: str | Path) -> dict[str, Any]:
    """Reads a file written by :func:`save_state` (``weights_only`` loading)."""
    import torch

    state: dict[str, Any] = torch.load(Path(path), weights_only=True)
    return state
