"""The compiled training kernel: whole training calls of one perceptual classifier as one numba function.

:func:`fit_epochs` runs epochs of a :meth:`architecture.classifier.ClassifierBank.train` call on one slot's flat
parameter row and Adam state, in float32, the same mathematics as the numpy kernel of
:mod:`architecture.classifier` (forward, class-weighted BCE backward from logits, ``torch.optim.Adam``'s update)
but with one compiled loop instead of about 40 numpy calls per mini-batch:

* the GEMMs of the hidden layers are BLAS ``sgemm`` calls (numba's ``np.dot`` on contiguous float32 arrays calls
  scipy's BLAS); bias, ReLU, the output layer (one column), the bias gradients and Adam are fused loops;
* the mini-batch rows are gathered from the window through the epoch's permutation into one buffer per call.

The order of the float32 operations differs from the numpy kernel (other BLAS calls and shapes, fused loops), so
results agree only within float32 rounding, not bit for bit (``docs/fidelity.md``). The kernel itself is
deterministic: the same inputs give the same bits, so a resumed run is byte-identical to an uninterrupted one.

Nothing compiles at import: numba compiles :func:`fit_epochs` on its first call and caches the machine code on
disk (``cache=True``, next to this file or in numba's cache folder), so later processes only load it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba
import numpy as np

_F = TypeVar("_F", bound=Callable[..., Any])


def _jit(function: _F) -> _F:
    """``numba.njit(cache=True)`` with the function's own type kept for mypy (compiled lazily on first call)."""
    return cast(_F, numba.njit(cache=True, nogil=True, error_model="numpy")(function))


@_jit
def _forward_backward(params: np.ndarray, grad: np.ndarray, sizes: np.ndarray, offsets: np.ndarray,
                      xb: np.ndarray, yb: np.ndarray, cb: np.ndarray, act: np.ndarray, delta: np.ndarray,
                      act_offsets: np.ndarray) -> None:
    """Writes the mini-batch gradient of ``sum(cb * BCE(sigmoid(z), yb))`` into ``grad`` (overwritten)."""
    bs = xb.shape[0]
    n_layers = sizes.shape[0] - 1
    last = n_layers - 1
    # forward
    h = xb
    for k in range(n_layers):
        fan_in, fan_out = sizes[k], sizes[k + 1]
        w = params[offsets[k]:offsets[k] + fan_in * fan_out].reshape((fan_in, fan_out))
        b = params[offsets[k] + fan_in * fan_out:offsets[k + 1]]
        out = act[act_offsets[k]:act_offsets[k] + bs * fan_out].reshape((bs, fan_out))
        np.dot(h, w, out)
        for i in range(bs):
            for j in range(fan_out):
                out[i, j] += b[j]
        if k < last:
            for i in range(bs):
                for j in range(fan_out):
                    if out[i, j] < 0.0:
                        out[i, j] = 0.0
        h = out
    # dL/dz = c * (sigmoid(z) - y)
    z = act[act_offsets[last]:act_offsets[last] + bs]
    dz = delta[act_offsets[last]:act_offsets[last] + bs]
    one = np.float32(1.0)
    for i in range(bs):
        dz[i] = (one / (np.exp(-z[i]) + one) - yb[i]) * cb[i]
    # backward
    for k in range(last, -1, -1):
        fan_in, fan_out = sizes[k], sizes[k + 1]
        w = params[offsets[k]:offsets[k] + fan_in * fan_out].reshape((fan_in, fan_out))
        gw = grad[offsets[k]:offsets[k] + fan_in * fan_out].reshape((fan_in, fan_out))
        gb = grad[offsets[k] + fan_in * fan_out:offsets[k + 1]]
        d = delta[act_offsets[k]:act_offsets[k] + bs * fan_out].reshape((bs, fan_out))
        if k > 0:
            below = act[act_offsets[k - 1]:act_offsets[k - 1] + bs * fan_in].reshape((bs, fan_in))
        else:
            below = xb
        np.dot(below.T, d, gw)
        for j in range(fan_out):
            gb[j] = 0.0
        for i in range(bs):
            for j in range(fan_out):
                gb[j] += d[i, j]
        if k > 0:
            d_below = delta[act_offsets[k - 1]:act_offsets[k - 1] + bs * fan_in].reshape((bs, fan_in))
            if fan_out == 1:
                for i in range(bs):
                    for j in range(fan_in):
                        d_below[i, j] = d[i, 0] * w[j, 0]
            else:
                np.dot(d, w.T, d_below)
            for i in range(bs):
                for j in range(fan_in):
                    if below[i, j] <= 0.0:
                        d_below[i, j] = 0.0


@_jit
def _adam(params: np.ndarray, m: np.ndarray, v: np.ndarray, grad: np.ndarray, one_minus_beta1: np.float32,
          beta2: np.float32, one_minus_beta2: np.float32, inverse_bias_correction2_sqrt: np.float32,
          eps: np.float32, step_size: np.float32) -> None:
    """One ``torch.optim.Adam`` update of a flat row, fused per element.

    ``p -= step_size * m / (sqrt(v) / sqrt(1 - beta2^t) + eps)`` with the division by the bias correction as a
    multiplication by its inverse: one square root and one division per parameter (their throughput bounds this
    loop), where torch and the numpy kernel divide twice; the results differ by float32 rounding only.
    """
    for i in range(params.shape[0]):
        g = grad[i]
        mi = m[i] + (g - m[i]) * one_minus_beta1
        vi = v[i] * beta2 + (g * g) * one_minus_beta2
        m[i] = mi
        v[i] = vi
        params[i] -= (mi / (np.sqrt(vi) * inverse_bias_correction2_sqrt + eps)) * step_size


@_jit
def fit_epochs(params: np.ndarray, m: np.ndarray, v: np.ndarray, step: int, x: np.ndarray, y: np.ndarray,
               weight: np.ndarray, order: np.ndarray, epoch_start: int, epoch_stop: int, batch_size: int,
               sizes: np.ndarray, learning_rate: float, beta1: float, beta2: float, eps: float) -> int:
    """Runs epochs ``epoch_start .. epoch_stop - 1`` of one training call in place; returns the Adam step count.

    Args:
        params: the slot's flat parameter row (per layer the ``(in, out)`` kernel row-major, then the bias).
        m: its Adam first moments (same layout). v: its Adam second moments.
        step: Adam steps taken before this call.
        x: the window's inputs ``(N, in)`` float32 (C-contiguous). y: labels ``(N,)`` float32 in {0, 1}.
        weight: per-sample class weights ``(N,)`` float32.
        order: the call's permutations ``(epochs, N)`` int64 (all epochs, drawn by the caller).
        epoch_start: first epoch to run. epoch_stop: one past the last.
        batch_size: mini-batch size (the last batch of an epoch is smaller when it does not divide N).
        sizes: layer widths from input to output, int64. learning_rate, beta1, beta2, eps: Adam's settings.
    """
    n = x.shape[0]
    n_in = x.shape[1]
    n_layers = sizes.shape[0] - 1
    offsets = np.zeros(n_layers + 1, dtype=np.int64)
    act_offsets = np.zeros(n_layers + 1, dtype=np.int64)
    batch = min(batch_size, n)
    for k in range(n_layers):
        offsets[k + 1] = offsets[k] + sizes[k] * sizes[k + 1] + sizes[k + 1]
        act_offsets[k + 1] = act_offsets[k] + batch * sizes[k + 1]
    grad = np.zeros(params.shape[0], dtype=np.float32)
    act = np.zeros(act_offsets[n_layers], dtype=np.float32)
    delta = np.zeros(act_offsets[n_layers], dtype=np.float32)
    xb_all = np.empty((batch, n_in), dtype=np.float32)
    yb_all = np.empty(batch, dtype=np.float32)
    cb_all = np.empty(batch, dtype=np.float32)
    one_minus_beta1 = np.float32(1.0 - beta1)
    one_minus_beta2 = np.float32(1.0 - beta2)
    beta2_32 = np.float32(beta2)
    eps32 = np.float32(eps)
    for epoch in range(epoch_start, epoch_stop):
        for start in range(0, n, batch_size):
            stop = min(start + batch_size, n)
            bs = stop - start
            size32 = np.float32(bs)
            xb = xb_all[:bs]
            yb = yb_all[:bs]
            cb = cb_all[:bs]
            for i in range(bs):
                row = order[epoch, start + i]
                for j in range(n_in):
                    xb[i, j] = x[row, j]
                yb[i] = y[row]
                cb[i] = weight[row] / size32
            _forward_backward(params, grad, sizes, offsets, xb, yb, cb, act, delta, act_offsets)
            step += 1
            inverse_bias_correction2_sqrt = np.float32(1.0 / np.sqrt(1.0 - beta2 ** step))
            step_size = np.float32(learning_rate / (1.0 - beta1 ** step))
            _adam(params, m, v, grad, one_minus_beta1, beta2_32, one_minus_beta2, inverse_bias_correction2_sqrt,
                  eps32, step_size)
    return step


def specialisations() -> int:
    """How many type specialisations of :func:`fit_epochs` this process has compiled or loaded (0 before the
    first call; 1 after any number of calls with the bank's float32/int64 arrays, whatever the window size)."""
    return len(cast(Any, fit_epochs).signatures)


def warm_up() -> None:
    """Compiles :func:`fit_epochs` (or loads it from numba's disk cache) with a two-point call on scratch arrays.

    A process that starts workers calls this first, so that the workers find the cache written and only load it.
    """
    sizes = np.array([2, 2, 1], dtype=np.int64)
    n_params = 2 * 2 + 2 + 2 * 1 + 1
    params = np.zeros(n_params, dtype=np.float32)
    x = np.zeros((2, 2), dtype=np.float32)
    y = np.array([0.0, 1.0], dtype=np.float32)
    order = np.array([[0, 1]], dtype=np.int64)
    fit_epochs(params, params.copy(), params.copy(), 0, x, y, np.ones(2, dtype=np.float32), order, 0, 1, 2, sizes,
               1e-3, 0.9, 0.999, 1e-7)
