"""Where each layer's kernel and bias sit in one classifier's flat parameter row."""

from __future__ import annotations

import numpy as np


class LayerLayout:
    """Offsets of each layer's kernel ``(in, out)`` (row-major) and bias ``(out,)`` in one flat row."""

    def __init__(self, layer_sizes: tuple[int, ...]) -> None:
        self.shapes: list[tuple[int, int]] = list(zip(layer_sizes[:-1], layer_sizes[1:], strict=True))
        self.kernel: list[slice] = []
        self.bias: list[slice] = []
        offset = 0
        for fan_in, fan_out in self.shapes:
            self.kernel.append(slice(offset, offset + fan_in * fan_out))
            offset += fan_in * fan_out
            self.bias.append(slice(offset, offset + fan_out))
            offset += fan_out
        self.n_params = offset

    def row_views(self, row: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Kernel ``(in, out)`` and bias ``(out,)`` views into one flat row."""
        kernels = [row[k].reshape(shape) for k, shape in zip(self.kernel, self.shapes, strict=True)]
        biases = [row[b] for b in self.bias]
        return kernels, biases
