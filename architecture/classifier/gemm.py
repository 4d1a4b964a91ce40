"""Matrix products with a fixed order of every sum, vectorised across independent outputs.

:func:`gemm` computes ``C[i, j] = epilogue(init[j] + sum_k A[i, k] * B[k, j])`` where each output is accumulated in
one fixed order: the initial value (zero or a bias), then ``k = 0, 1, ...``, each product rounded to float32 and
then added (no fused multiply-add). Tiles of 4 rows x 16 columns keep eight
:data:`~architecture.classifier.simd.f32x8` accumulators in registers; the 1-row tile and the scalar loop for the
last columns do the same operations per output, so every output is the scalar definition's, bit for bit, on any
CPU. The epilogue is applied to the finished sum: none, ReLU (``0 if x < 0 else x``), or the ReLU derivative's mask
(0 where ``mask[c_index] <= 0``).

All operands are C-contiguous 1-D float32 arrays addressed by offsets: ``A[i, k]`` is
``a[a_offset + i * a_row_stride + k * a_k_stride]`` (so a transposed operand is a stride swap), ``B[k, j]`` is
``b[b_offset + k * ldb + j]`` and ``C[i, j]`` is ``c[c_offset + i * ldc + j]`` (the mask is read at the same index).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Final, TypeVar, cast

import numba
import numpy as np

from architecture.classifier.simd import load, muladd, relu, splat, splat_at, store, zero_where_not_positive

#: Columns of one vector tile (two eight-lane vectors).
TILE_COLUMNS: Final = 16
#: Rows of the main tile.
TILE_ROWS: Final = 4
#: ``init`` of :func:`gemm`: start every output at zero, or at ``bias[bias_offset + j]``.
INIT_ZERO: Final = 0
INIT_BIAS: Final = 1
#: ``epilogue`` of :func:`gemm`: store the sums, their ReLU, or the sums masked by ``mask > 0``.
EPILOGUE_NONE: Final = 0
EPILOGUE_RELU: Final = 1
EPILOGUE_MASK: Final = 2

_F = TypeVar("_F", bound=Callable[..., Any])


def _jit(function: _F) -> _F:
    """``numba.njit(cache=True)`` keeping the function's type for mypy (compiled lazily on first call)."""
    return cast(_F, numba.njit(cache=True, nogil=True, error_model="numpy")(function))


@_jit
def _start(init: int, bias: np.ndarray, index: int) -> Any:
    if init == INIT_BIAS:
        return load(bias, index)
    return splat(np.float32(0.0))


@_jit
def _finish(c: np.ndarray, index: int, value: Any, epilogue: int, mask: np.ndarray) -> None:
    if epilogue == EPILOGUE_RELU:
        value = relu(value)
    elif epilogue == EPILOGUE_MASK:
        value = zero_where_not_positive(value, load(mask, index))
    store(c, index, value)


@_jit
def _tile_4x16(a: np.ndarray, a_offset: int, a_row_stride: int, a_k_stride: int, b: np.ndarray, b_offset: int,
               ldb: int, c: np.ndarray, c_offset: int, ldc: int, n_k: int, init: int, bias: np.ndarray,
               bias_offset: int, epilogue: int, mask: np.ndarray) -> None:
    c00 = _start(init, bias, bias_offset)
    c01 = _start(init, bias, bias_offset + 8)
    c10, c11, c20, c21, c30, c31 = c00, c01, c00, c01, c00, c01
    a0, a1 = a_offset, a_offset + a_row_stride
    a2, a3 = a1 + a_row_stride, a1 + 2 * a_row_stride
    for k in range(n_k):
        row = b_offset + k * ldb
        b0 = load(b, row)
        b1 = load(b, row + 8)
        step = k * a_k_stride
        x = splat_at(a, a0 + step)
        c00 = muladd(c00, x, b0)
        c01 = muladd(c01, x, b1)
        x = splat_at(a, a1 + step)
        c10 = muladd(c10, x, b0)
        c11 = muladd(c11, x, b1)
        x = splat_at(a, a2 + step)
        c20 = muladd(c20, x, b0)
        c21 = muladd(c21, x, b1)
        x = splat_at(a, a3 + step)
        c30 = muladd(c30, x, b0)
        c31 = muladd(c31, x, b1)
    _finish(c, c_offset, c00, epilogue, mask)
    _finish(c, c_offset + 8, c01, epilogue, mask)
    _finish(c, c_offset + ldc, c10, epilogue, mask)
    _finish(c, c_offset + ldc + 8, c11, epilogue, mask)
    _finish(c, c_offset + 2 * ldc, c20, epilogue, mask)
    _finish(c, c_offset + 2 * ldc + 8, c21, epilogue, mask)
    _finish(c, c_offset + 3 * ldc, c30, epilogue, mask)
    _finish(c, c_offset + 3 * ldc + 8, c31, epilogue, mask)


@_jit
def _tile_1x16(a: np.ndarray, a_offset: int, a_k_stride: int, b: np.ndarray, b_offset: int, ldb: int,
               c: np.ndarray, c_offset: int, n_k: int, init: int, bias: np.ndarray, bias_offset: int, epilogue: int,
               mask: np.ndarray) -> None:
    c0 = _start(init, bias, bias_offset)
    c1 = _start(init, bias, bias_offset + 8)
    for k in range(n_k):
        row = b_offset + k * ldb
        x = splat_at(a, a_offset + k * a_k_stride)
        c0 = muladd(c0, x, load(b, row))
        c1 = muladd(c1, x, load(b, row + 8))
    _finish(c, c_offset, c0, epilogue, mask)
    _finish(c, c_offset + 8, c1, epilogue, mask)


@_jit
def gemm(a: np.ndarray, a_offset: int, a_row_stride: int, a_k_stride: int, b: np.ndarray, b_offset: int, ldb: int,
         c: np.ndarray, c_offset: int, ldc: int, n_rows: int, n_k: int, n_cols: int, init: int, bias: np.ndarray,
         bias_offset: int, epilogue: int, mask: np.ndarray) -> None:
    """``C = epilogue(init + A @ B)`` for ``n_rows x n_k`` A and ``n_k x n_cols`` B (addressing in the module
    docstring).

    ``init`` is :data:`INIT_ZERO` or :data:`INIT_BIAS` (then ``bias[bias_offset + j]`` starts column ``j``);
    ``epilogue`` is :data:`EPILOGUE_NONE`, :data:`EPILOGUE_RELU` or :data:`EPILOGUE_MASK` (``mask`` read at C's
    index). Each output sums its ``n_k`` products in order ``k = 0, 1, ...`` after the initial value.
    """
    vector_cols = n_cols - n_cols % TILE_COLUMNS
    full_rows = n_rows - n_rows % TILE_ROWS
    for j in range(0, vector_cols, TILE_COLUMNS):  # a 16-column panel of B stays in L1 while the rows pass
        for i in range(0, full_rows, TILE_ROWS):
            _tile_4x16(a, a_offset + i * a_row_stride, a_row_stride, a_k_stride, b, b_offset + j, ldb, c,
                       c_offset + i * ldc + j, ldc, n_k, init, bias, bias_offset + j, epilogue, mask)
    for i in range(full_rows, n_rows):
        for j in range(0, vector_cols, TILE_COLUMNS):
            _tile_1x16(a, a_offset + i * a_row_stride, a_k_stride, b, b_offset + j, ldb, c, c_offset + i * ldc + j,
                       n_k, init, bias, bias_offset + j, epilogue, mask)
    for i in range(n_rows):
        for j in range(vector_cols, n_cols):
            total = bias[bias_offset + j] if init == INIT_BIAS else np.float32(0.0)
            for k in range(n_k):
                total = total + a[a_offset + i * a_row_stride + k * a_k_stride] * b[b_offset + k * ldb + j]
            index = c_offset + i * ldc + j
            if epilogue == EPILOGUE_RELU:
                total = np.float32(0.0) if total < 0.0 else total
            elif epilogue == EPILOGUE_MASK and not mask[index] > 0.0:
                total = np.float32(0.0)
            c[index] = total
