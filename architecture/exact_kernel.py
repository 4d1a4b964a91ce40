"""The numpy training kernel compiled: the same float32 operations as :meth:`ClassifierBank._fit`, bit for bit.

:meth:`architecture.classifier.ClassifierBank._fit` spends most of a training call in numpy's per-call overhead
(about 25 numpy calls per mini-batch). :func:`fit_epochs` runs the same mini-batches in one numba function and
makes every float32 result the one numpy makes:

* each matrix product is the BLAS call numpy's ``matmul`` makes for those shapes and strides (``cblas_sgemm`` or
  ``cblas_sgemv``, same order, transposes, leading dimensions), in numpy's own OpenBLAS library, whose symbols
  :func:`bind` registers with numba's linker;
* ``exp`` is numpy's float32 SIMD algorithm (Cody-Waite reduction, the 5/2 rational polynomial with fused
  multiply-adds, scaling by ``2**k``), which is not glibc's ``expf`` (they differ in about 40 % of inputs);
* ``np.add.reduce`` of a contiguous column is numpy's pairwise sum (8 accumulators below 128 elements);
* ReLU is ``np.maximum(x, 0)`` (``-0.0`` becomes ``+0.0``), masks multiply by ``1.0`` / ``0.0`` as numpy's bool
  cast does, and Adam is :func:`architecture.adam_update.adam_update` (already the numpy kernel's bits).

``tests/architecture/test_exact_kernel.py`` checks the bits against the numpy loop. Mini-batches of one sample
(a different numpy path) are left to the caller. Nothing compiles at import; numba compiles on the first call
and caches the machine code on disk, and :func:`bind` must run first in each process (the cached code refers to
the BLAS symbols by name).
"""

from __future__ import annotations

import ctypes
import math
from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba
import numpy as np
from llvmlite import binding, ir
from numba import types
from numba.core.types import ExternalFunction
from numba.extending import intrinsic

from architecture.adam_update import _compiled as _adam_update
from architecture.numeric_provenance import numpy_blas_library

_F = TypeVar("_F", bound=Callable[..., Any])

SGEMM_SYMBOL = "scipy_cblas_sgemm64_"
SGEMV_SYMBOL = "scipy_cblas_sgemv64_"
SDOT_SYMBOL = "scipy_cblas_sdot64_"
_ROW_MAJOR, _COL_MAJOR, _NO_TRANS, _TRANS = 101, 102, 111, 112

_sgemm: Any = ExternalFunction(SGEMM_SYMBOL, types.void(
    types.intc, types.intc, types.intc, types.int64, types.int64, types.int64, types.float32, types.voidptr,
    types.int64, types.voidptr, types.int64, types.float32, types.voidptr, types.int64))
_sgemv: Any = ExternalFunction(SGEMV_SYMBOL, types.void(
    types.intc, types.intc, types.int64, types.int64, types.float32, types.voidptr, types.int64, types.voidptr,
    types.int64, types.float32, types.voidptr, types.int64))

_bound: bool | None = None


def bind() -> bool:
    """Registers numpy's ``cblas_sgemm`` / ``cblas_sgemv`` / ``cblas_sdot`` with numba's linker; False when numpy
    has no such BLAS.

    The library is the one numpy has already loaded (``dlopen`` returns the same instance), so its kernel choice
    and thread count are numpy's.
    """
    global _bound
    if _bound is None:
        path = numpy_blas_library()
        _bound = False
        if path:
            library = ctypes.CDLL(path)
            symbols = (SGEMM_SYMBOL, SGEMV_SYMBOL, SDOT_SYMBOL)
            if all(hasattr(library, name) for name in symbols):
                for name in symbols:
                    binding.add_symbol(name, cast(int, ctypes.cast(getattr(library, name), ctypes.c_void_p).value))
                _bound = True
    return _bound


@intrinsic
def _address_ir(typingctx: Any, array: Any) -> Any:
    """The data pointer of an array (or view) as ``void *``."""
    if not isinstance(array, types.Array):
        return None

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        view = context.make_array(signature.args[0])(context, builder, args[0])
        return builder.bitcast(view.data, ir.IntType(8).as_pointer())

    return types.voidptr(array), codegen


@intrinsic
def _fma_ir(typingctx: Any, a: Any, b: Any, c: Any) -> Any:
    """``a * b + c`` rounded once (``llvm.fma.f32``), float32."""
    signature = types.float32(types.float32, types.float32, types.float32)

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        return builder.fma(args[0], args[1], args[2])

    return signature, codegen


@intrinsic
def _float_from_bits_ir(typingctx: Any, bits: Any) -> Any:
    """The float32 whose IEEE bits are the int32 ``bits``."""
    signature = types.float32(types.int32)

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        return builder.bitcast(args[0], ir.FloatType())

    return signature, codegen


_address = cast(Callable[[np.ndarray], Any], _address_ir)
_fma = cast(Callable[[np.float32, np.float32, np.float32], np.float32], _fma_ir)
_float_from_bits = cast(Callable[[np.int32], np.float32], _float_from_bits_ir)


def _jit(function: _F) -> _F:
    return cast(_F, numba.njit(cache=True, nogil=True, error_model="numpy")(function))


_LOG2E = np.float32(1.442695040888963407359924681001892137)
_LN2_HIGH = np.float32(-6.93145752e-1)
_LN2_LOW = np.float32(-1.42860677e-6)
_MAGIC = np.float32(12582912.0)  # 1.5 * 2**23: adding and subtracting it rounds to an integer
_P0, _P1, _P2 = np.float32(9.999999999980870924916e-01), np.float32(7.257664613233124478488e-01), \
    np.float32(2.473615434895520810817e-01)
_P3, _P4, _P5 = np.float32(5.114512081637298353406e-02), np.float32(6.757896990527504603057e-03), \
    np.float32(5.082762527590693718096e-04)
_Q0, _Q1, _Q2 = np.float32(1.0), np.float32(-2.742335390411667452936e-01), np.float32(2.159509375685829852307e-02)
_X_MAX, _X_MIN = np.float32(88.72283935546875), np.float32(-103.97208404541015625)
_ZERO, _ONE, _INF = np.float32(0.0), np.float32(1.0), np.float32(np.inf)


@_jit
def exp_f32(x: np.float32) -> np.float32:
    """numpy's float32 ``exp`` of one value (its AVX-512F / AVX2+FMA algorithm); results below the normal range
    (x < -87.3) are whatever ``poly * 2**k`` rounds to, where numpy's ``scalef`` may flush or round otherwise."""
    if x != x:
        return x
    if x >= _X_MAX:
        return _INF
    if x <= _X_MIN:
        return _ZERO
    quadrant = x * _LOG2E
    quadrant = (quadrant + _MAGIC) - _MAGIC
    r = _fma(quadrant, _LN2_HIGH, x)
    r = _fma(quadrant, _LN2_LOW, r)
    r = _fma(quadrant, _ZERO, r)
    num = _fma(_P5, r, _P4)
    num = _fma(num, r, _P3)
    num = _fma(num, r, _P2)
    num = _fma(num, r, _P1)
    num = _fma(num, r, _P0)
    den = _fma(_Q2, r, _Q1)
    den = _fma(den, r, _Q0)
    poly = num / den
    k = np.int32(quadrant)
    half = k // 2
    first = np.int32(half + 127) << 23
    second = np.int32(k - half + 127) << 23
    return (poly * _float_from_bits(first)) * _float_from_bits(second)


@_jit
def pairwise_sum_f32(values: np.ndarray, n: int) -> np.float32:
    """numpy's pairwise float32 sum of ``values[:n]`` (contiguous), as ``np.add.reduce`` computes it."""
    if n < 8:
        total = _ZERO
        for i in range(n):
            total = total + values[i]
        return total
    if n <= 128:
        r0, r1, r2, r3 = values[0], values[1], values[2], values[3]
        r4, r5, r6, r7 = values[4], values[5], values[6], values[7]
        i = 8
        stop = n - n % 8
        while i < stop:
            r0 = r0 + values[i]
            r1 = r1 + values[i + 1]
            r2 = r2 + values[i + 2]
            r3 = r3 + values[i + 3]
            r4 = r4 + values[i + 4]
            r5 = r5 + values[i + 5]
            r6 = r6 + values[i + 6]
            r7 = r7 + values[i + 7]
            i += 8
        total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
        while i < n:
            total = total + values[i]
            i += 1
        return total  # type: ignore[no-any-return]
    half = n // 2
    half -= half % 8
    total = pairwise_sum_f32(values, half) + pairwise_sum_f32(values[half:], n - half)
    return total  # type: ignore[no-any-return]


@_jit
def _relu_rows(buffer: np.ndarray, offset: int, rows: int, width: int, stride: int) -> None:
    """``np.maximum(x, 0.0)`` in place on ``rows`` rows of ``width`` values ``stride`` apart (NaN kept).

    One comparison, a select and ``+ 0.0`` (which turns ``-0.0`` into ``+0.0`` and leaves every other value,
    NaN included, as it is), stored unconditionally: this form vectorises (5x faster than a branch per value, which
    mispredicts on about half of a ReLU layer's inputs, or a two-condition select, which numba leaves as branches).
    """
    for i in range(rows):
        row = buffer[offset + i * stride:offset + i * stride + width]
        for j in range(width):
            value = row[j]
            row[j] = (_ZERO if value < _ZERO else value) + _ZERO


@_jit
def fit_epochs(row: np.ndarray, m: np.ndarray, v: np.ndarray, grad: np.ndarray, x_ones: np.ndarray,
               y_all: np.ndarray, c_all: np.ndarray, epoch_start: int, epoch_stop: int, n_used: int,
               batch_size: int, sizes: np.ndarray, step: int, bias_correction2_sqrt: np.ndarray, step_size: np.ndarray,
               one_minus_beta1: np.float32, beta2: np.float32, one_minus_beta2: np.float32,
               eps: np.float32) -> int:
    """Runs the mini-batches of epochs ``epoch_start .. epoch_stop - 1`` on one slot; returns its Adam step count.

    Each epoch runs its first ``n_used`` shuffled samples in mini-batches of ``batch_size``; every mini-batch must
    hold at least 2 samples (the caller runs a last one-sample batch itself). The other arguments are what
    :meth:`ClassifierBank._fit` prepares: ``row``, ``m``, ``v`` the slot's flat parameters and Adam moments,
    ``grad`` a scratch row, ``x_ones`` the shuffled inputs with a ones column ``(epochs, N, in + 1)``, ``y_all``
    and ``c_all`` the shuffled labels and loss coefficients ``(epochs, N, 1)``, ``sizes`` the layer widths (the
    last one 1, the hidden ones at least 2), ``step`` the Adam steps taken, and per Adam step ``t`` (index
    ``t - 1``) ``bias_correction2_sqrt[t - 1] = float32(sqrt(1 - beta2 ** t))`` and ``step_size[t - 1] =
    float32(lr / (1 - beta1 ** t))``, computed by Python as the numpy kernel does.
    """
    n = n_used
    n_layers = sizes.shape[0] - 1
    last = n_layers - 1
    batch = min(batch_size, n)
    offsets = np.zeros(n_layers + 1, dtype=np.int64)  # layer k's kernel starts at offsets[k], bias follows
    for k in range(n_layers):
        offsets[k + 1] = offsets[k] + (sizes[k] + 1) * sizes[k + 1]
    act_offsets = np.zeros(n_layers + 1, dtype=np.int64)  # hidden k's [h, 1] rows (width sizes[k + 1] + 1)
    delta_offsets = np.zeros(n_layers + 1, dtype=np.int64)
    for k in range(n_layers):
        act_offsets[k + 1] = act_offsets[k] + batch * (sizes[k + 1] + 1)
        delta_offsets[k + 1] = delta_offsets[k] + batch * sizes[k + 1]
    act = np.ones(act_offsets[n_layers], dtype=np.float32)
    delta = np.empty(delta_offsets[n_layers], dtype=np.float32)
    one = np.float32(1.0)
    in_width = sizes[0] + 1
    for epoch in range(epoch_start, epoch_stop):
        xe = x_ones[epoch]
        ye = y_all[epoch]
        ce = c_all[epoch]
        for start in range(0, n, batch_size):
            stop = min(start + batch_size, n)
            bs = stop - start
            xb = xe[start:stop]
            # forward: [h_k, 1] @ [W_k; b_k] (numpy: sgemm NN), ReLU on the hidden layers
            below = _address(xb)
            below_width = in_width
            for k in range(last):
                out_width = sizes[k + 1]
                target = act[act_offsets[k]:]
                _sgemm(_ROW_MAJOR, _NO_TRANS, _NO_TRANS, bs, out_width, below_width, one, below, below_width,
                       _address(row[offsets[k]:]), out_width, _ZERO, _address(target), out_width + 1)
                _relu_rows(act, act_offsets[k], bs, out_width, out_width + 1)
                below = _address(target)
                below_width = out_width + 1
            # output column z (numpy: sgemv, column-major A^T)
            dz = delta[delta_offsets[last]:delta_offsets[last] + bs]
            _sgemv(_COL_MAJOR, _TRANS, below_width, bs, one, below, below_width, _address(row[offsets[last]:]), 1,
                   _ZERO, _address(dz), 1)
            # dL/dz = c * (1 / (exp(-z) + 1) - y)
            for i in range(bs):
                e = exp_f32(-dz[i]) + one
                dz[i] = ((one / e) - ye[start + i, 0]) * ce[start + i, 0]
            # backward, output layer: [dW; db] = [h, 1]^T @ dz (numpy: sgemv, row-major A^T), db pairwise
            fan_in = sizes[last]
            h_last = _address(act[act_offsets[last - 1]:]) if last > 0 else _address(xb)
            _sgemv(_ROW_MAJOR, _TRANS, bs, fan_in + 1, one, h_last, fan_in + 1, _address(dz), 1, _ZERO,
                   _address(grad[offsets[last]:]), 1)
            grad[offsets[last] + fan_in] = pairwise_sum_f32(dz, bs)
            if last > 0:
                # delta below = dz outer w (numpy: one multiply), then the ReLU mask as a 1.0 / 0.0 factor
                w_last = row[offsets[last]:offsets[last] + fan_in]
                d_below = delta[delta_offsets[last - 1]:]
                h = act[act_offsets[last - 1]:]
                for i in range(bs):
                    h_row = h[i * (fan_in + 1):i * (fan_in + 1) + fan_in]
                    d_row = d_below[i * fan_in:(i + 1) * fan_in]
                    dz_i = dz[i]
                    for j in range(fan_in):
                        d_row[j] = (dz_i * w_last[j]) * (one if h_row[j] > _ZERO else _ZERO)
            # backward, hidden layers: [dW; db] = [h, 1]^T @ delta (sgemm TN), delta below = delta @ W^T (sgemm NT)
            for k in range(last - 1, -1, -1):
                fan_in = sizes[k]
                fan_out = sizes[k + 1]
                d = delta[delta_offsets[k]:]
                if k > 0:
                    h_in = _address(act[act_offsets[k - 1]:])
                else:
                    h_in = _address(xb)
                _sgemm(_ROW_MAJOR, _TRANS, _NO_TRANS, fan_in + 1, fan_out, bs, one, h_in, fan_in + 1, _address(d),
                       fan_out, _ZERO, _address(grad[offsets[k]:]), fan_out)
                if k > 0:
                    d_below = delta[delta_offsets[k - 1]:]
                    _sgemm(_ROW_MAJOR, _NO_TRANS, _TRANS, bs, fan_in, fan_out, one, _address(d), fan_out,
                           _address(row[offsets[k]:]), fan_out, _ZERO, _address(d_below), fan_in)
                    h = act[act_offsets[k - 1]:]
                    for i in range(bs):
                        h_row = h[i * (fan_in + 1):i * (fan_in + 1) + fan_in]
                        d_row = d_below[i * fan_in:(i + 1) * fan_in]
                        for j in range(fan_in):  # x * 1.0 is x, bit for bit: the branch-free form of numpy's mask
                            d_row[j] = d_row[j] * (one if h_row[j] > _ZERO else _ZERO)
            step += 1
            _adam_update(row, m, v, grad, one_minus_beta1, beta2, one_minus_beta2, bias_correction2_sqrt[step - 1],
                         eps, step_size[step - 1])
    return step


class AdamTable:
    """Per Adam step ``t`` the float32 factors the numpy kernel computes in Python (``math.sqrt(1 - beta2 ** t)``
    and ``lr / (1 - beta1 ** t)``), kept for all steps so far so the compiled loop reads them (numba's own power
    of a float by an integer rounds differently from Python's)."""

    def __init__(self, learning_rate: float, beta1: float, beta2: float) -> None:
        self.learning_rate, self.beta1, self.beta2 = learning_rate, beta1, beta2
        self.bias_correction2_sqrt = np.zeros(0, dtype=np.float32)
        self.step_size = np.zeros(0, dtype=np.float32)

    def cover(self, steps: int) -> None:
        """Makes the tables hold steps ``1 .. steps`` at least (growing them by doubling)."""
        have = self.step_size.shape[0]
        if steps <= have:
            return
        size = max(steps, 2 * have, 1024)
        new = range(have + 1, size + 1)
        # Python floats rounded to float32 once, by numpy's cast (what np.float32() of each value does, 4x faster)
        sqrt, learning_rate, beta1, beta2 = math.sqrt, self.learning_rate, self.beta1, self.beta2
        self.bias_correction2_sqrt = np.concatenate([self.bias_correction2_sqrt, np.array(
            [sqrt(1.0 - beta2 ** t) for t in new], dtype=np.float64).astype(np.float32)])
        self.step_size = np.concatenate([self.step_size, np.array(
            [learning_rate / (1.0 - beta1 ** t) for t in new], dtype=np.float64).astype(np.float32)])


def supports(layer_sizes: tuple[int, ...]) -> bool:
    """Whether :func:`fit_epochs` computes this network with numpy's calls: one output, hidden layers of at least
    two units (a one-unit hidden layer makes numpy take its vector paths), and numpy's OpenBLAS bound."""
    return layer_sizes[-1] == 1 and all(width >= 2 for width in layer_sizes[1:-1]) and bind()
