"""Every classifier on one point, compiled: :meth:`ClassifierBank.logits_all`'s numpy calls, bit for bit.

``logits_all`` evaluates the stacked networks with one ``np.matmul`` per layer, whose inner loop makes one BLAS
call per classifier: a vector-matrix product is ``cblas_sgemv(RowMajor, Trans, in, out, 1, W, out, h, 1, 0, y,
1)`` and the last layer's row-by-column product is ``cblas_sdot(in, h, 1, w, 1)`` (numpy's ``dot``, which adds the
result to a double 0 and rounds it back: the same float). :func:`logits_into` makes those calls in numpy's own
OpenBLAS (:func:`architecture.exact_kernel.bind`) one classifier after another, with the bias adds (float32) and
ReLU (``np.maximum(h, 0.0)``) between them as numpy does them: the same bits without numpy's per-call cost, and
each classifier's 47 kB row read once for all its layers.

:func:`agrees` checks the bits against the numpy path once per process; the bank falls back to numpy when they
differ (``tests/architecture/test_exact_inference.py`` checks them too).
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
from numba import types
from numba.core.types import ExternalFunction

from architecture import exact_kernel
from architecture.exact_kernel import _ROW_MAJOR, _TRANS, _ZERO, _address, _jit, _relu_rows, _sgemv

_sdot: Any = ExternalFunction(exact_kernel.SDOT_SYMBOL, types.float32(
    types.int64, types.voidptr, types.int64, types.voidptr, types.int64))


@_jit
def logits_into(params: np.ndarray, n: int, x: np.ndarray, sizes: np.ndarray, hidden: np.ndarray,
                out: np.ndarray) -> None:
    """Writes the logits of classifiers ``0 .. n - 1`` (rows of ``params``, the bank's flat layout: each layer's
    kernel ``(in, out)`` then its bias) at the float32 point ``x`` into ``out[:n]``; ``hidden`` is scratch of at
    least twice the widest hidden layer. ``sizes`` are the layer widths, the last one 1."""
    one = np.float32(1.0)
    n_layers = sizes.shape[0] - 1
    half = hidden.shape[0] // 2
    for c in range(n):
        row = params[c]
        below = x
        offset = 0
        for k in range(n_layers - 1):
            fan_in, fan_out = sizes[k], sizes[k + 1]
            target = hidden[(k % 2) * half:(k % 2) * half + fan_out]
            _sgemv(_ROW_MAJOR, _TRANS, fan_in, fan_out, one, _address(row[offset:]), fan_out, _address(below), 1,
                   _ZERO, _address(target), 1)
            offset += fan_in * fan_out
            for j in range(fan_out):
                target[j] = target[j] + row[offset + j]
            offset += fan_out
            _relu_rows(target, 0, 1, fan_out, fan_out)
            below = target
        fan_in = sizes[n_layers - 1]
        z = _sdot(fan_in, _address(below), 1, _address(row[offset:]), 1)
        out[c] = z + row[offset + fan_in]


def supports(layer_sizes: tuple[int, ...]) -> bool:
    """Whether :func:`logits_into` makes numpy's calls for this network: one output, hidden layers of at least two
    units (a one-unit layer is another numpy path), and numpy's OpenBLAS bound."""
    return layer_sizes[-1] == 1 and all(width >= 2 for width in layer_sizes[1:-1]) and exact_kernel.bind()


def agrees(layer_sizes: tuple[int, ...]) -> bool:
    """Whether :func:`logits_into` gives the numpy path's bits here: the same 24 random classifiers in a bank
    evaluating with numpy and one evaluating compiled, on 64 random points, compared byte for byte (once per
    process: the bank caches the answer). A mismatch warns and keeps numpy."""
    from architecture.classifier import ClassifierBank, ClassifierConfig

    if not supports(layer_sizes):
        return False
    config = ClassifierConfig(layer_sizes=layer_sizes)
    rng = np.random.default_rng(20261221)
    banks = [ClassifierBank(config, 24, numpy_kernel="loop"), ClassifierBank(config, 24, numpy_kernel="compiled")]
    for _ in range(24):
        banks[0].allocate(rng)
    noise = rng.normal(0.0, 0.3, (24, config.n_params)).astype(np.float32)
    slots = [np.stack([banks[0].slot_arrays(0)[0] + row, np.zeros_like(row), np.zeros_like(row)]) for row in noise]
    for bank in banks:
        bank.load_arrays(slots, [0] * 24, 24)
    for _ in range(64):
        x = rng.uniform(-0.5, 1.5, layer_sizes[0])
        if banks[1].logits_all(x).tobytes() != banks[0].logits_all(x).tobytes():
            warnings.warn("the compiled evaluation of all classifiers does not reproduce numpy's bits on this "
                          "machine; evaluation uses numpy", RuntimeWarning, stacklevel=2)
            return False
    return True
