"""The classifier engine: training calls and evaluations of the perceptual MLPs, the same bits on every CPU.

One compiled (numba) kernel does all the float work of the classifiers: forward passes, the class-weighted BCE
gradient from logits, and ``torch.optim.Adam``'s update on one classifier's flat parameter row. Its float32
results depend on the inputs alone, not on the CPU, its vector width or a BLAS library:

* no BLAS call and no CPU-dispatched numpy routine: every product is :func:`architecture.classifier.gemm.gemm`,
  whose outputs each sum in one fixed order, vectorised across independent outputs only;
* no fused multiply-add (numba fuses only under ``fastmath``, never set here), no reassociation;
* ``exp`` is :func:`architecture.exactmath.exp` compiled here (IEEE additions and multiplications only); square
  roots and divisions are IEEE-exact; ``beta ** t`` is :func:`_power` (square and multiply in a fixed order);
* the mini-batches' rows come from the caller's permutation (drawn from the run's generator).

Layout of a flat row: per layer the ``(in, out)`` kernel row-major, then the bias ``(out,)``. Per mini-batch the
forward is ``h_{k+1} = relu(b_k + h_k @ W_k)`` (no ReLU on the output), ``dL/dz = c * (sigmoid(z) - y)`` with
``c = class weight / batch size``, the backward ``dW_k = h_k^T @ d_k``, ``db_k = sum_i d_k[i]`` (rows in order),
``d_{k-1} = (d_k @ W_k^T) * [h_k > 0]``, then Adam on the whole row.

Nothing compiles at import of the bank: numba compiles these functions on their first call and caches the machine
code on disk (``cache=True``), so later processes load it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba
import numpy as np

from architecture import exactmath
from architecture.classifier.gemm import (
    EPILOGUE_MASK,
    EPILOGUE_NONE,
    EPILOGUE_RELU,
    INIT_BIAS,
    INIT_ZERO,
    TILE_ROWS,
    gemm,
)

_F = TypeVar("_F", bound=Callable[..., Any])


def _jit(function: _F) -> _F:
    """``numba.njit(cache=True)`` keeping the function's type for mypy (compiled lazily on first call)."""
    return cast(_F, numba.njit(cache=True, nogil=True, error_model="numpy")(function))

exp = _jit(exactmath.exp)
""":func:`architecture.exactmath.exp` compiled (the same bits)."""


@_jit
def logistic(z: float) -> float:
    """:func:`architecture.exactmath.logistic` with the compiled :data:`exp` (the same bits)."""
    if z >= 0.0:
        return 1.0 / (1.0 + exp(-z))
    e = exp(z)
    return e / (1.0 + e)


@_jit
def _power(base: float, exponent: int) -> float:
    """``base ** exponent`` (float64, ``exponent >= 0``) by right-to-left square and multiply, a fixed sequence of
    IEEE multiplications (libm's ``pow`` has CPU-specific variants)."""
    result = 1.0
    factor = base
    remaining = exponent
    while remaining > 0:
        if remaining & 1:
            result = result * factor
        factor = factor * factor
        remaining >>= 1
    return result


@_jit
def offsets_of(sizes: np.ndarray) -> np.ndarray:
    """Start of each layer's kernel in a flat row (``len(sizes)`` entries; the last is the row's length)."""
    n_layers = sizes.shape[0] - 1
    offsets = np.zeros(n_layers + 1, dtype=np.int64)
    for k in range(n_layers):
        offsets[k + 1] = offsets[k] + sizes[k] * sizes[k + 1] + sizes[k + 1]
    return offsets


@_jit
def _forward(params: np.ndarray, sizes: np.ndarray, offsets: np.ndarray, x: np.ndarray, n_rows: int,
             act: np.ndarray, act_offsets: np.ndarray) -> None:
    """Forward pass of ``n_rows`` inputs ``x`` (flat, ``(n_rows, in)``): layer ``k``'s output into
    ``act[act_offsets[k]:]`` as ``(n_rows, out)``, ReLU on every layer but the last (its logits)."""
    n_layers = sizes.shape[0] - 1
    source = x
    source_offset = 0
    for k in range(n_layers):
        fan_in, fan_out = sizes[k], sizes[k + 1]
        weights = offsets[k]
        epilogue = EPILOGUE_RELU if k < n_layers - 1 else EPILOGUE_NONE
        gemm(source, source_offset, fan_in, 1, params, weights, fan_out, act, act_offsets[k], fan_out, n_rows, fan_in,
             fan_out, INIT_BIAS, params, weights + fan_in * fan_out, epilogue, act)
        source = act
        source_offset = act_offsets[k]


@_jit
def _activation_offsets(sizes: np.ndarray, n_rows: int) -> np.ndarray:
    n_layers = sizes.shape[0] - 1
    offsets = np.zeros(n_layers + 1, dtype=np.int64)
    for k in range(n_layers):
        offsets[k + 1] = offsets[k] + n_rows * sizes[k + 1]
    return offsets


@_jit
def logits_batch(params: np.ndarray, sizes: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """Logits of one classifier (flat row ``params``) on ``len(out)`` points ``x`` (flat ``(m, in)``) into ``out``."""
    n_rows = out.shape[0]
    offsets = offsets_of(sizes)
    act_offsets = _activation_offsets(sizes, n_rows)
    act = np.empty(act_offsets[-1], dtype=np.float32)
    _forward(params, sizes, offsets, x, n_rows, act, act_offsets)
    last = act_offsets[sizes.shape[0] - 2]
    for i in range(n_rows):
        out[i] = act[last + i]


@_jit
def logits_all(bank: np.ndarray, n: int, sizes: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """Logits of the first ``n`` classifiers (rows of ``bank``) on one point ``x`` (``(in,)``) into ``out[:n]``."""
    offsets = offsets_of(sizes)
    act_offsets = _activation_offsets(sizes, 1)
    act = np.empty(act_offsets[-1], dtype=np.float32)
    last = act_offsets[sizes.shape[0] - 2]
    for slot in range(n):
        _forward(bank[slot], sizes, offsets, x, 1, act, act_offsets)
        out[slot] = act[last]


_TRANSPOSE_BLOCK = 8


@_jit
def _transpose(params: np.ndarray, offset: int, rows: int, cols: int, out: np.ndarray, out_offset: int) -> None:
    """``out[j, i] = params[i, j]`` for a ``rows x cols`` block of ``params`` (copies, in 8 x 8 blocks)."""
    for i0 in range(0, rows, _TRANSPOSE_BLOCK):
        for j0 in range(0, cols, _TRANSPOSE_BLOCK):
            for i in range(i0, min(i0 + _TRANSPOSE_BLOCK, rows)):
                for j in range(j0, min(j0 + _TRANSPOSE_BLOCK, cols)):
                    out[out_offset + j * rows + i] = params[offset + i * cols + j]


@_jit
def _backward(params: np.ndarray, grad: np.ndarray, sizes: np.ndarray, offsets: np.ndarray, xb: np.ndarray,
              n_rows: int, padded_rows: int, act: np.ndarray, delta: np.ndarray, act_offsets: np.ndarray,
              transposed: np.ndarray) -> None:
    """Writes the mini-batch gradient into ``grad`` from the output layer's ``delta`` (overwrites ``grad``).

    ``n_rows`` rows are the batch; the rows up to ``padded_rows`` are padding whose values never reach a sum over
    the batch (the kernel gradients sum over the first ``n_rows`` only)."""
    n_layers = sizes.shape[0] - 1
    for k in range(n_layers - 1, -1, -1):
        fan_in, fan_out = sizes[k], sizes[k + 1]
        weights = offsets[k]
        d = act_offsets[k]
        below, below_offset = (xb, 0) if k == 0 else (act, act_offsets[k - 1])
        if fan_out == 1:  # dW as the row d^T @ below, vectorised across the fan_in outputs (the same sums)
            gemm(delta, d, 0, 1, below, below_offset, fan_in, grad, weights, fan_in, 1, n_rows, fan_in, INIT_ZERO,
                 grad, 0, EPILOGUE_NONE, grad)
        else:
            gemm(below, below_offset, 1, fan_in, delta, d, fan_out, grad, weights, fan_out, fan_in, n_rows, fan_out,
                 INIT_ZERO, grad, 0, EPILOGUE_NONE, grad)
        bias = weights + fan_in * fan_out
        for j in range(fan_out):
            grad[bias + j] = delta[d + j]
        for i in range(1, n_rows):
            for j in range(fan_out):
                grad[bias + j] = grad[bias + j] + delta[d + i * fan_out + j]
        if k > 0:
            _transpose(params, weights, fan_in, fan_out, transposed, 0)
            d_below = act_offsets[k - 1]
            gemm(delta, d, fan_out, 1, transposed, 0, fan_in, delta, d_below, fan_in, padded_rows, fan_out, fan_in,
                 INIT_ZERO, transposed, 0, EPILOGUE_MASK, act)


@_jit
def _adam(params: np.ndarray, m: np.ndarray, v: np.ndarray, grad: np.ndarray, step: int, learning_rate: float,
          beta1: float, beta2: float, eps: float) -> None:
    """One ``torch.optim.Adam`` update of a flat row (step ``step``, counted from 1), float32 per element:
    ``m += (g - m)(1 - beta1)``, ``v = v beta2 + g^2 (1 - beta2)``,
    ``p -= (m / (sqrt(v) / sqrt(1 - beta2^t) + eps)) * lr / (1 - beta1^t)``."""
    one_minus_beta1 = np.float32(1.0 - beta1)
    one_minus_beta2 = np.float32(1.0 - beta2)
    beta2_32 = np.float32(beta2)
    eps32 = np.float32(eps)
    bias_correction2_sqrt = np.float32(np.sqrt(1.0 - _power(beta2, step)))
    step_size = np.float32(learning_rate / (1.0 - _power(beta1, step)))
    for i in range(params.shape[0]):
        g = grad[i]
        mi = m[i] + (g - m[i]) * one_minus_beta1
        vi = v[i] * beta2_32 + (g * g) * one_minus_beta2
        m[i] = mi
        v[i] = vi
        params[i] = params[i] - (mi / (np.sqrt(vi) / bias_correction2_sqrt + eps32)) * step_size


@_jit
def fit_epochs(params: np.ndarray, m: np.ndarray, v: np.ndarray, step: int, x: np.ndarray, y: np.ndarray,
               weight: np.ndarray, order: np.ndarray, epoch_start: int, epoch_stop: int, batch_size: int,
               sizes: np.ndarray, learning_rate: float, beta1: float, beta2: float, eps: float) -> int:
    """Runs epochs ``epoch_start .. epoch_stop - 1`` of one training call in place; returns the Adam step count.

    Args:
        params: the classifier's flat parameter row (float32). m, v: its Adam moments (same layout).
        step: Adam steps taken before this call.
        x: the window's inputs ``(N, in)`` float32, C-contiguous. y: labels ``(N,)`` float32 in {0, 1}.
        weight: per-sample class weights ``(N,)`` float32.
        order: per epoch a permutation of the window ``(epochs, N)`` int64; epoch ``e`` takes its batches of
            ``batch_size`` rows in that order (the last one smaller when ``batch_size`` does not divide N).
        epoch_start, epoch_stop: the epochs to run. batch_size: mini-batch size.
        sizes: layer widths, int64. learning_rate, beta1, beta2, eps: Adam's settings.
    """
    n = x.shape[0]
    n_in = x.shape[1]
    n_layers = sizes.shape[0] - 1
    batch = min(batch_size, n)
    padded = -(-batch // TILE_ROWS) * TILE_ROWS
    offsets = offsets_of(sizes)
    act_offsets = _activation_offsets(sizes, padded)
    widest = 0
    for k in range(1, n_layers):
        widest = max(widest, sizes[k] * sizes[k + 1])
    grad = np.empty(params.shape[0], dtype=np.float32)
    act = np.zeros(act_offsets[-1], dtype=np.float32)
    delta = np.zeros(act_offsets[-1], dtype=np.float32)
    transposed = np.empty(max(widest, 1), dtype=np.float32)
    xb = np.zeros(padded * n_in, dtype=np.float32)
    for epoch in range(epoch_start, epoch_stop):
        for start in range(0, n, batch_size):
            stop = min(start + batch_size, n)
            rows = stop - start
            size32 = np.float32(rows)
            for i in range(rows):
                source = order[epoch, start + i]
                for j in range(n_in):
                    xb[i * n_in + j] = x[source, j]
            padded_rows = -(-rows // TILE_ROWS) * TILE_ROWS
            row_offsets = act_offsets if padded_rows == padded else _activation_offsets(sizes, padded_rows)
            _forward(params, sizes, offsets, xb, padded_rows, act, row_offsets)
            last = row_offsets[n_layers - 1]
            for i in range(rows):
                source = order[epoch, start + i]
                probability = np.float32(logistic(np.float64(act[last + i])))
                delta[last + i] = (probability - y[source]) * (weight[source] / size32)
            _backward(params, grad, sizes, offsets, xb, rows, padded_rows, act, delta, row_offsets, transposed)
            step += 1
            _adam(params, m, v, grad, step, learning_rate, beta1, beta2, eps)
    return step


@_jit
def sigmoid(z: np.ndarray, out: np.ndarray) -> None:
    """``out[i] = logistic(float64(z[i]))``, float64, the bits of :func:`architecture.exactmath.logistic`."""
    for i in range(z.shape[0]):
        out[i] = logistic(np.float64(z[i]))
