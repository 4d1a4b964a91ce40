"""``torch.optim.Adam``'s update of one flat float32 row as one compiled loop, bit for bit the numpy kernel's.

The numpy kernel of :mod:`architecture.classifier` updates a row with twelve whole-array numpy calls per mini-batch
(about half of its training time). :func:`adam_update` does the same float32 operations in the same order for each
element in one pass: ``m += (g - m) * (1 - beta1)``, ``v = v * beta2 + (g * g) * (1 - beta2)``,
``p -= m / (sqrt(v) / bias_correction2_sqrt + eps) * step_size``. Every operation is an IEEE float32 add, multiply,
divide or square root, correctly rounded whether numpy's SIMD loops or this loop computes it, and numba contracts no
multiply-add (no ``fastmath``), so the result is the same bits (``tests/architecture/test_adam_update.py``).

Nothing compiles at import: numba compiles on the first call and caches the machine code on disk (``cache=True``).
"""

from __future__ import annotations

from typing import Any, cast

import numba
import numpy as np


def _adam_update(params: np.ndarray, m: np.ndarray, v: np.ndarray, grad: np.ndarray, one_minus_beta1: np.float32,
                 beta2: np.float32, one_minus_beta2: np.float32, bias_correction2_sqrt: np.float32,
                 eps: np.float32, step_size: np.float32) -> None:
    for i in range(params.shape[0]):
        g = grad[i]
        mi = m[i] + (g - m[i]) * one_minus_beta1
        m[i] = mi
        vi = v[i] * beta2 + (g * g) * one_minus_beta2
        v[i] = vi
        params[i] = params[i] - (mi / (np.sqrt(vi) / bias_correction2_sqrt + eps)) * step_size


_compiled = numba.njit(cache=True, nogil=True, error_model="numpy")(_adam_update)


def adam_update(params: np.ndarray, m: np.ndarray, v: np.ndarray, grad: np.ndarray, one_minus_beta1: np.float32,
                beta2: np.float32, one_minus_beta2: np.float32, bias_correction2_sqrt: np.float32,
                eps: np.float32, step_size: np.float32) -> None:
    """One Adam update of ``params`` with moments ``m``, ``v`` from ``grad``, in place (all float32, same length).

    Args:
        params: the flat parameter row.
        m: first moment (updated).
        v: second moment (updated).
        grad: the gradient.
        one_minus_beta1: ``1 - beta1`` as float32.
        beta2: ``beta2`` as float32.
        one_minus_beta2: ``1 - beta2`` as float32.
        bias_correction2_sqrt: ``sqrt(1 - beta2 ** t)`` as float32.
        eps: ``eps`` as float32.
        step_size: ``learning_rate / (1 - beta1 ** t)`` as float32.
    """
    cast(Any, _compiled)(params, m, v, grad, one_minus_beta1, beta2, one_minus_beta2, bias_correction2_sqrt, eps,
                         step_size)
