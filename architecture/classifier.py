"""The perceptual-class MLP (10-128-64-32-1) and a numpy bank that trains and evaluates many of them.

Reference: ``ANNSpace`` of the e-MDB code (``reference-architecture.md`` section 3): Keras ``Sequential``
Dense 128/64/32 ReLU, Dense 1 sigmoid, Adam (lr 1e-3), binary cross-entropy with class weights, 50 epochs of
shuffled mini-batches of 50, warm-started forever. Speed design: ``perceptual-class-speed.md`` (numpy with manual
backprop, Adam on one flat row per classifier, all classifiers stacked in one array, one thread, denormals flushed).

* :class:`architecture.torch_mlp.PerceptualMLP` is the model's definition and file format (torch); it is used to
  save and load weights and to check the numpy kernel against torch autograd in the tests. This module imports
  torch only where a torch object is made (the bank's state dict and ``.pt`` file), so loading it stays light.
* :class:`ClassifierBank` holds every classifier's weights in one ``(capacity, n_params)`` float32 array. Row
  layout per layer: the Keras kernel ``(in, out)`` row-major, then the bias ``(out,)``. Its training runs either
  the numpy kernel of this module (:meth:`ClassifierBank._fit`, the default) or the compiled kernel
  (:mod:`architecture.compiled_kernel`); both are checked against torch autograd + Adam in the tests. The numpy
  kernel itself runs compiled where it can (:mod:`architecture.exact_kernel`: the same float32 operations and
  BLAS calls, so the same bits, about 1.7x faster), its numpy loop otherwise.

Numerical choices (see the module docstrings' notes in the report / ``docs/fidelity.md``):

* Adam follows ``torch.optim.Adam`` (``denom = sqrt(v) / sqrt(1 - beta2^t) + eps``) with Keras' default
  ``eps = 1e-7``; Keras adds eps to ``sqrt(v_hat)`` in the same way up to the factor placement, a difference far
  below float32 training noise.
* The loss is weighted BCE computed from logits (gradient ``w * (sigmoid(z) - y) / B``), mean over the batch as
  Keras' ``sum_over_batch_size``. tf.keras 2.x also recovers the logits from a sigmoid output, so its clipping of
  probabilities to ``[1e-7, 1 - 1e-7]`` only matters for Keras 3 / the reported loss value, which we never use.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, get_args

import numpy as np

from architecture import runtime
from architecture.errors import ClassifierConfigError
from architecture.validation import Validator

if TYPE_CHECKING:  # torch is imported where a torch object is made, not with the bank
    import torch

FloatArray = np.ndarray


_CHECK = Validator(ClassifierConfigError)

#: The training kernels of :meth:`ClassifierBank.train`: ``compiled`` (:mod:`architecture.compiled_kernel`, one
#: numba loop per call) and ``numpy`` (:meth:`ClassifierBank._fit`, the kernel whose results the earlier
#: reproductions hold bit for bit, run by :mod:`architecture.exact_kernel` with the same bits where it can). They
#: agree within float32 rounding, not bit for bit.
TRAINING_KERNELS: tuple[str, ...] = ("compiled", "numpy")
DEFAULT_TRAINING_KERNEL = "numpy"
#: How the numpy kernel runs: ``auto`` compiled when :func:`exact_kernel_agrees` (else the loop), ``compiled``
#: always (the probe itself), ``loop`` the numpy loop (the reference, timed by ``emdb bench``). Same bits in all.
NumpyKernelMode = Literal["auto", "compiled", "loop"]
NUMPY_KERNEL_MODES: tuple[str, ...] = get_args(NumpyKernelMode)


@dataclass(frozen=True)
class ClassifierConfig:
    """Network shape and training schedule of one perceptual classifier (reference values as defaults).

    Attributes:
        layer_sizes: widths from input to output; hidden layers use ReLU, the single output a sigmoid.
        learning_rate: Adam step size (Keras default 1e-3).
        beta1: Adam first-moment decay.
        beta2: Adam second-moment decay.
        eps: Adam epsilon; 1e-7 is the Keras default (torch's default is 1e-8).
        epochs: epochs per training call (reference: 50).
        batch_size: mini-batch size; the last batch of an epoch is smaller when it does not divide the window.
        window: the number of most recent stored samples a training call uses (reference: 400).
        early_stopping: stop a training call after the first epoch at which no window sample would trigger
            training any more (margin criterion of ``perceptual-class-speed.md`` 2e). Off in the reference.
        early_stopping_margin: the trigger margin used by that criterion (the class store's ``train_margin``).
    """

    layer_sizes: tuple[int, ...] = (10, 128, 64, 32, 1)
    learning_rate: float = 1e-3
    beta1: float = 0.9
    beta2: float = 0.999
    eps: float = 1e-7
    epochs: int = 50
    batch_size: int = 50
    window: int = 400
    early_stopping: bool = False
    early_stopping_margin: float = 0.4

    def __post_init__(self) -> None:
        sizes = self.layer_sizes
        if not isinstance(sizes, tuple) or len(sizes) < 2:
            raise ClassifierConfigError(f"layer_sizes={sizes!r}: expected a tuple of at least 2 layer widths")
        for index, width in enumerate(sizes):
            _CHECK.integer(f"layer_sizes[{index}]", width, 1)
        if sizes[-1] != 1:
            raise ClassifierConfigError(f"layer_sizes={sizes!r}: the output layer must have width 1")
        _CHECK.number("learning_rate", self.learning_rate, 0, low_open=True)
        _CHECK.number("beta1", self.beta1, 0, 1.0, low_open=True, high_open=True)
        _CHECK.number("beta2", self.beta2, 0, 1.0, low_open=True, high_open=True)
        _CHECK.number("eps", self.eps, 0, low_open=True)
        _CHECK.integer("epochs", self.epochs, 1)
        _CHECK.integer("batch_size", self.batch_size, 1)
        _CHECK.integer("window", self.window, 1)
        _CHECK.flag("early_stopping", self.early_stopping)
        _CHECK.number("early_stopping_margin", self.early_stopping_margin, 0, 2.0, low_open=True, high_open=True)

    @property
    def n_params(self) -> int:
        """Number of trainable parameters of one classifier (11,777 for the reference shape)."""
        return sum(a * b + b for a, b in zip(self.layer_sizes[:-1], self.layer_sizes[1:], strict=True))

    def to_dict(self) -> dict[str, Any]:
        """Plain-type dict of the fields (``layer_sizes`` as a list), for files."""
        values = dataclasses.asdict(self)
        values["layer_sizes"] = list(self.layer_sizes)
        return values

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> ClassifierConfig:
        """Inverse of :meth:`to_dict`."""
        fields = dict(values)
        fields["layer_sizes"] = tuple(int(w) for w in fields["layer_sizes"])
        return cls(**fields)


def __getattr__(name: str) -> Any:
    """``PerceptualMLP``, defined in :mod:`architecture.torch_mlp`, stays importable from this module (where it
    was defined before), loading torch only when it is asked for."""
    if name == "PerceptualMLP":
        from architecture.torch_mlp import PerceptualMLP

        return PerceptualMLP
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def sigmoid(z: FloatArray) -> FloatArray:
    """Overflow-free logistic function, float64 result."""
    z64 = np.asarray(z, dtype=np.float64)
    e = np.exp(-np.abs(z64))
    return np.where(z64 >= 0.0, 1.0 / (1.0 + e), e / (1.0 + e))


class _LayerLayout:
    """Offsets of each layer's kernel and bias inside one classifier's flat parameter row."""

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

    def row_views(self, row: FloatArray) -> tuple[list[FloatArray], list[FloatArray]]:
        """Kernel ``(in, out)`` and bias ``(out,)`` views into one flat row."""
        kernels = [row[k].reshape(shape) for k, shape in zip(self.kernel, self.shapes, strict=True)]
        biases = [row[b] for b in self.bias]
        return kernels, biases

    def augmented_views(self, row: FloatArray) -> list[FloatArray]:
        """Per layer, the kernel with its bias as one more row: ``(in + 1, out)`` views into one flat row.

        The row layout puts each bias right after its kernel, so ``[kernel; bias]`` is one contiguous block.
        """
        return [row[k.start:b.stop].reshape(fan_in + 1, fan_out)
                for k, b, (fan_in, fan_out) in zip(self.kernel, self.bias, self.shapes, strict=True)]

    def stacked_views(self, rows: FloatArray) -> tuple[list[FloatArray], list[FloatArray]]:
        """Kernel ``(n, in, out)`` and bias ``(n, out)`` views into a ``(n, n_params)`` array."""
        n = rows.shape[0]
        kernels = [rows[:, k].reshape(n, *shape) for k, shape in zip(self.kernel, self.shapes, strict=True)]
        biases = [rows[:, b] for b in self.bias]
        for view in kernels:
            if not np.shares_memory(view, rows):
                raise AssertionError("stacked kernel view is a copy")  # cannot happen for C-ordered rows
        return kernels, biases


def _with_ones_column(x_all: FloatArray) -> FloatArray:
    """``(epochs, N, in)`` inputs with a column of ones appended (``(epochs, N, in + 1)`` float32): the input of
    the bias-fused first layer."""
    x_ones = np.ones((*x_all.shape[:2], x_all.shape[2] + 1), dtype=np.float32)
    x_ones[..., :-1] = x_all
    return x_ones


class _Workspace:
    """Preallocated activations and gradient buffers for one mini-batch size.

    ``act_ones[k]`` is layer ``k``'s activation with a column of ones appended (``(batch, out + 1)``), the input
    of layer ``k + 1`` in the fused training loop; ``act[k]`` of the hidden layers is a view of its first
    ``out`` columns.
    """

    def __init__(self, shapes: list[tuple[int, int]], batch: int) -> None:
        self.act_ones = [np.ones((batch, fan_out + 1), dtype=np.float32) for _, fan_out in shapes[:-1]]
        self.act = [a[:, :-1] for a in self.act_ones] + [np.empty((batch, shapes[-1][1]), dtype=np.float32)]
        self.delta = [np.empty((batch, fan_out), dtype=np.float32) for _, fan_out in shapes]
        self.mask = [np.empty((batch, fan_out), dtype=bool) for _, fan_out in shapes]


@functools.cache
def exact_kernel_agrees(layer_sizes: tuple[int, ...]) -> bool:
    """Whether :mod:`architecture.exact_kernel` can run networks of ``layer_sizes`` and gives the numpy loop's bits
    on this machine: checked once per process on two small training calls (37 points, and 101 points, whose
    epochs end in a one-sample batch), compared byte for byte. A mismatch warns and keeps the numpy loop."""
    from architecture import exact_kernel

    if not exact_kernel.supports(layer_sizes):
        return False
    config = ClassifierConfig(layer_sizes=layer_sizes, epochs=2)
    rng = np.random.default_rng(20261221)
    banks = [ClassifierBank(config, 1, "numpy", numpy_kernel="loop"),
             ClassifierBank(config, 1, "numpy", numpy_kernel="compiled")]  # "compiled": not asking this function
    rngs = [np.random.default_rng(7), np.random.default_rng(7)]
    slots = [bank.allocate(r) for bank, r in zip(banks, rngs, strict=True)]
    for n in (37, 101):
        x = rng.uniform(size=(n, layer_sizes[0]))
        labels = rng.uniform(size=n) < 0.4
        for bank, slot, r in zip(banks, slots, rngs, strict=True):
            bank.train(slot, x, labels, r)
    if banks[0].slot_arrays(slots[0]).tobytes() != banks[1].slot_arrays(slots[1]).tobytes():
        warnings.warn("the compiled numpy kernel does not reproduce the numpy loop's bits on this machine; "
                      "training uses the (slower) numpy loop", RuntimeWarning, stacklevel=2)
        return False
    return True


@functools.cache
def _inference_agrees(layer_sizes: tuple[int, ...]) -> bool:
    from architecture import exact_inference

    return exact_inference.agrees(layer_sizes)


class ClassifierBank:
    """Weights, Adam state and step counts of many perceptual classifiers in stacked float32 arrays.

    Slots are allocated one at a time; capacity doubles when full. Creating a bank calls
    :func:`architecture.runtime.configure_torch` (one thread, denormals flushed, which also speeds up numpy and
    the compiled kernel). ``training_kernel`` picks how :meth:`train` computes (:data:`TRAINING_KERNELS`).
    """

    FORMAT = "emdb.classifier_bank.v1"

    @property
    def numpy_kernel_compiled(self) -> bool | None:
        """Whether the numpy kernel runs compiled (True) or as the numpy loop (False); None until decided."""
        return self._exact

    @property
    def inference_compiled(self) -> bool | None:
        """Whether :meth:`logits_all` runs compiled (True) or as numpy calls (False); None until first used."""
        return self._inference_compiled

    def __init__(self, config: ClassifierConfig | None = None, initial_capacity: int = 32,
                 training_kernel: str = DEFAULT_TRAINING_KERNEL, numpy_kernel: NumpyKernelMode = "auto") -> None:
        runtime.configure_torch()
        _CHECK.integer("initial_capacity", initial_capacity, 1)
        _CHECK.choice("training_kernel", training_kernel, TRAINING_KERNELS)
        self.config = config if config is not None else ClassifierConfig()
        self.training_kernel = training_kernel
        """Which kernel :meth:`train` runs: ``"compiled"`` or ``"numpy"`` (see :data:`TRAINING_KERNELS`)."""
        _CHECK.choice("numpy_kernel", numpy_kernel, NUMPY_KERNEL_MODES)
        compiled: bool | None = {"auto": None, "compiled": True, "loop": False}[numpy_kernel]
        self._exact = compiled
        """Whether the numpy kernel runs as :mod:`architecture.exact_kernel` (the same bits, compiled): with
        ``numpy_kernel="auto"`` decided on the first training call by :func:`exact_kernel_agrees`."""
        self._inference_compiled = compiled
        """The same for :meth:`logits_all` (:mod:`architecture.exact_inference`): with ``"auto"`` decided on the
        first call by :func:`architecture.exact_inference.agrees`."""
        self._adam_table: Any = None
        self._sizes = np.array(self.config.layer_sizes, dtype=np.int64)
        self._hidden = np.empty(2 * max(self.config.layer_sizes[1:-1], default=1), dtype=np.float32)
        self._layout = _LayerLayout(self.config.layer_sizes)
        self._n = 0
        self._version = 0
        self.train_seconds = 0.0
        """Wall time spent in :meth:`train` so far."""
        self._allocate_arrays(initial_capacity)
        self._workspaces: dict[int, _Workspace] = {}
        self._grad = np.zeros(self._layout.n_params, dtype=np.float32)
        self._grad_kernels, self._grad_biases = self._layout.row_views(self._grad)
        self._tmp = np.empty(self._layout.n_params, dtype=np.float32)

    # ----------------------------------------------------------------- storage
    def _allocate_arrays(self, capacity: int) -> None:
        p = self._layout.n_params
        self._params = np.zeros((capacity, p), dtype=np.float32)
        self._adam_m = np.zeros((capacity, p), dtype=np.float32)
        self._adam_v = np.zeros((capacity, p), dtype=np.float32)
        self._steps = np.zeros(capacity, dtype=np.int64)
        self._kernels, self._biases = self._layout.stacked_views(self._params)

    def _grow(self) -> None:
        old: list[np.ndarray] = [self._params, self._adam_m, self._adam_v, self._steps]
        self._allocate_arrays(2 * self._params.shape[0])
        new: list[np.ndarray] = [self._params, self._adam_m, self._adam_v, self._steps]
        for new_array, old_array in zip(new, old, strict=True):
            new_array[: self._n] = old_array[: self._n]

    @property
    def version(self) -> int:
        """A counter that changes whenever any weight changes (allocation, training, loading); for caches."""
        return self._version

    @property
    def n(self) -> int:
        """Number of allocated classifiers (slots ``0 .. n-1``)."""
        return self._n

    @property
    def capacity(self) -> int:
        """Slots available before the arrays are doubled."""
        return int(self._params.shape[0])

    def steps(self, slot: int) -> int:
        """Adam steps taken so far by one classifier."""
        self._check_slot(slot)
        return int(self._steps[slot])

    def step_counts(self) -> np.ndarray:
        """Adam steps taken so far by every allocated classifier, shape ``(n,)`` int64 (a copy)."""
        return self._steps[: self._n].copy()

    def _check_slot(self, slot: int) -> None:
        if not 0 <= slot < self._n:
            raise IndexError(f"classifier slot {slot} is not allocated (bank holds {self._n})")

    def allocate(self, rng: np.random.Generator) -> int:
        """Adds one classifier with Keras' default initialisation and returns its slot.

        Kernels are Glorot-uniform (``U(-l, l)``, ``l = sqrt(6 / (fan_in + fan_out))``) drawn from ``rng``
        layer by layer; biases, Adam moments and the step count start at zero.
        """
        if self._n == self.capacity:
            self._grow()
        slot = self._n
        self._n += 1
        self._version += 1
        row = self._params[slot]
        row[:] = 0.0
        kernels, _ = self._layout.row_views(row)
        for kernel, (fan_in, fan_out) in zip(kernels, self._layout.shapes, strict=True):
            limit = math.sqrt(6.0 / (fan_in + fan_out))
            kernel[:] = rng.uniform(-limit, limit, size=(fan_in, fan_out)).astype(np.float32)
        self._adam_m[slot] = 0.0
        self._adam_v[slot] = 0.0
        self._steps[slot] = 0
        return slot

    # --------------------------------------------------------------- inference
    def logits_all(self, x: FloatArray) -> FloatArray:
        """Logits of every allocated classifier on one point ``x`` (shape ``(in,)``), shape ``(n,)``, float32.

        Compiled (:mod:`architecture.exact_inference`, the same bits) unless the numpy kernel runs as the numpy
        loop or the compiled evaluation does not agree on this machine."""
        if self._inference_compiled is None:
            self._inference_compiled = self._exact is not False and _inference_agrees(self.config.layer_sizes)
        if self._inference_compiled:
            from architecture import exact_inference

            out = np.empty(self._n, dtype=np.float32)
            exact_inference.logits_into(self._params, self._n, np.ascontiguousarray(x, dtype=np.float32),
                                        self._sizes, self._hidden, out)
            return out
        return self._logits_all_numpy(x)

    def _logits_all_numpy(self, x: FloatArray) -> FloatArray:
        n = self._n
        h = np.matmul(np.asarray(x, dtype=np.float32), self._kernels[0][:n])  # (n, 128)
        h += self._biases[0][:n]
        last = len(self._kernels) - 1
        for index in range(1, last + 1):
            np.maximum(h, 0.0, out=h)
            h = np.matmul(h[:, None, :], self._kernels[index][:n])[:, 0, :]
            h += self._biases[index][:n]
        result: FloatArray = h[:, 0]
        return result

    def prob_all(self, x: FloatArray) -> FloatArray:
        """Sigmoid outputs of every allocated classifier on one point, shape ``(n,)``, float64."""
        return sigmoid(self.logits_all(x))

    def _forward(self, slot: int, x32: FloatArray) -> FloatArray:
        kernels, biases = self._layout.row_views(self._params[slot])
        h = x32
        for index, (kernel, bias) in enumerate(zip(kernels, biases, strict=True)):
            h = h @ kernel
            h += bias
            if index < len(kernels) - 1:
                np.maximum(h, 0.0, out=h)
        result: FloatArray = h[:, 0]
        return result

    def logits(self, slot: int, points: FloatArray) -> FloatArray:
        """Logits of one classifier on a batch ``(m, in)``, shape ``(m,)``, float32 (one batched forward)."""
        self._check_slot(slot)
        x32 = np.ascontiguousarray(points, dtype=np.float32).reshape(-1, self.config.layer_sizes[0])
        return self._forward(slot, x32)

    def prob(self, slot: int, points: FloatArray) -> FloatArray:
        """Sigmoid output of one classifier on a batch ``(m, in)``, shape ``(m,)``, float64."""
        return sigmoid(self.logits(slot, points))

    # ---------------------------------------------------------------- training
    def _workspace(self, batch: int) -> _Workspace:
        space = self._workspaces.get(batch)
        if space is None:
            space = _Workspace(self._layout.shapes, batch)
            self._workspaces[batch] = space
        return space

    def _gradient(self, kernels: list[FloatArray], biases: list[FloatArray], xb: FloatArray, yb: FloatArray,
                  coef: FloatArray) -> None:
        """Writes d(loss)/d(params) of one mini-batch into ``self._grad`` (loss = sum(coef * BCE))."""
        space = self._workspace(xb.shape[0])
        act, delta, mask = space.act, space.delta, space.mask
        last = len(kernels) - 1
        h = xb
        for index in range(last + 1):
            np.matmul(h, kernels[index], out=act[index])
            act[index] += biases[index]
            if index < last:
                np.maximum(act[index], 0.0, out=act[index])
            h = act[index]
        # dL/dz = coef * (sigmoid(z) - y); computed in place in the output buffer
        dz = delta[last]
        np.negative(act[last], out=dz)
        np.exp(dz, out=dz)
        dz += 1.0
        np.reciprocal(dz, out=dz)
        dz -= yb
        dz *= coef
        for index in range(last, -1, -1):
            below = act[index - 1] if index > 0 else xb
            np.matmul(below.T, delta[index], out=self._grad_kernels[index])
            np.sum(delta[index], axis=0, out=self._grad_biases[index])
            if index > 0:
                np.matmul(delta[index], kernels[index].T, out=delta[index - 1])
                np.greater(act[index - 1], 0.0, out=mask[index - 1])
                delta[index - 1] *= mask[index - 1]

    def _adam_step(self, slot: int) -> None:
        """One ``torch.optim.Adam`` update of the slot's flat row from ``self._grad``."""
        cfg = self.config
        p, m, v, g, tmp = self._params[slot], self._adam_m[slot], self._adam_v[slot], self._grad, self._tmp
        self._steps[slot] += 1
        t = int(self._steps[slot])
        np.subtract(g, m, out=tmp)
        tmp *= np.float32(1.0 - cfg.beta1)
        m += tmp
        v *= np.float32(cfg.beta2)
        np.multiply(g, g, out=tmp)
        tmp *= np.float32(1.0 - cfg.beta2)
        v += tmp
        step_size = cfg.learning_rate / (1.0 - cfg.beta1 ** t)
        bias_correction2_sqrt = math.sqrt(1.0 - cfg.beta2 ** t)
        np.sqrt(v, out=tmp)
        tmp /= np.float32(bias_correction2_sqrt)
        tmp += np.float32(cfg.eps)
        np.divide(m, tmp, out=tmp)
        tmp *= np.float32(step_size)
        p -= tmp

    def train_step(self, slot: int, xb: FloatArray, yb: FloatArray, sample_weight: FloatArray) -> None:
        """One Adam step on one mini-batch: loss ``mean(sample_weight * BCE(sigmoid(z), yb))``.

        Args:
            slot: the classifier.
            xb: inputs ``(B, in)``.
            yb: labels ``(B,)`` in {0, 1}.
            sample_weight: per-sample weights ``(B,)``.
        """
        self._check_slot(slot)
        self._version += 1
        batch = xb.shape[0]
        x32 = np.ascontiguousarray(xb, dtype=np.float32)
        y32 = np.asarray(yb, dtype=np.float32).reshape(batch, 1)
        coef = (np.asarray(sample_weight, dtype=np.float32) / np.float32(batch)).reshape(batch, 1)
        kernels, biases = self._layout.row_views(self._params[slot])
        with np.errstate(over="ignore"):
            self._gradient(kernels, biases, x32, y32, coef)
        self._adam_step(slot)

    def train(self, slot: int, points: FloatArray, labels: FloatArray, rng: np.random.Generator) -> int:
        """One Keras-style ``fit`` call on the given samples; returns the number of epochs run.

        Class-weighted BCE with ``w_c = N / (2 n_c)`` (1.0 for an absent class), ``epochs`` epochs, each a fresh
        permutation from ``rng`` split into mini-batches of ``batch_size`` (the last one smaller), one Adam step
        per batch on the slot's flat row. The optimizer state persists across calls (warm start). With
        ``early_stopping`` the call ends after the first epoch at which no sample would trigger training.

        Args:
            slot: the classifier.
            points: inputs ``(N, in)``; the caller passes its training window.
            labels: ``(N,)``, 1 for positives and 0 for negatives (booleans accepted).
            rng: the run's generator (permutations are drawn for all epochs up front).
        """
        started = time.perf_counter()
        self._check_slot(slot)
        cfg = self.config
        x32 = np.ascontiguousarray(points, dtype=np.float32)
        y = np.asarray(labels, dtype=np.float32).reshape(-1)
        n = y.shape[0]
        if n == 0 or x32.shape != (n, cfg.layer_sizes[0]):
            raise ValueError(f"train: expected points (N, {cfg.layer_sizes[0]}) and labels (N,) with N >= 1, "
                             f"got {x32.shape} and {y.shape}")
        n_pos = int(np.count_nonzero(y))
        n_neg = n - n_pos
        w_pos = n / (2.0 * n_pos) if n_pos else 1.0
        w_neg = n / (2.0 * n_neg) if n_neg else 1.0
        weight = np.where(y > 0.5, np.float32(w_pos), np.float32(w_neg)).astype(np.float32)
        order = np.argsort(rng.random((cfg.epochs, n)), axis=1)
        self._version += 1
        if self.training_kernel == "compiled":
            epochs = self._fit_compiled(slot, x32, np.ascontiguousarray(y), weight, order)
        else:
            epochs = self._fit_numpy(slot, x32, y, weight, order)
        self.train_seconds += time.perf_counter() - started
        return epochs

    def _fit_compiled(self, slot: int, x32: FloatArray, y: FloatArray, weight: FloatArray,
                      order: np.ndarray) -> int:
        """The epochs of :meth:`train` in :func:`architecture.compiled_kernel.fit_epochs` (one call per epoch
        with ``early_stopping``, so the stopping test stays :meth:`_any_triggers`, else one call in all)."""
        from architecture.compiled_kernel import fit_epochs  # numba loads on the first compiled training call

        cfg = self.config
        row, m, v = self._params[slot], self._adam_m[slot], self._adam_v[slot]
        stops = range(1, cfg.epochs + 1) if cfg.early_stopping else range(cfg.epochs, cfg.epochs + 1)
        start = 0
        for stop in stops:
            step = fit_epochs(row, m, v, int(self._steps[slot]), x32, y, weight, order, start, stop,
                              cfg.batch_size, self._sizes, cfg.learning_rate, cfg.beta1, cfg.beta2, cfg.eps)
            self._steps[slot] = step
            start = stop
            if cfg.early_stopping and not self._any_triggers(slot, x32, y):
                break
        return start

    def _fit_numpy(self, slot: int, x32: FloatArray, y: FloatArray, weight: FloatArray, order: np.ndarray) -> int:
        """The epochs of :meth:`train` with the numpy kernel :meth:`_fit` (the pre-compiled-kernel results)."""
        cfg = self.config
        n = y.shape[0]
        x_all, y_all, w_all = x32[order], y[order][..., None], weight[order][..., None]  # (E, N, ...)
        batch = cfg.batch_size
        position = np.arange(n)
        batch_start = (position // batch) * batch
        batch_len = np.minimum(batch_start + batch, n) - batch_start
        c_all = w_all / batch_len.astype(np.float32)[None, :, None]  # weight / size of the sample's batch
        if self._exact is None:
            self._exact = exact_kernel_agrees(self.config.layer_sizes)
        if self._exact and n > 1 and batch > 1:
            return self._fit_exact(slot, x_all, y_all, c_all, x32, y)
        with np.errstate(over="ignore"):
            return self._fit(slot, x_all, y_all, c_all, x32, y)

    def _fit_exact(self, slot: int, x_all: FloatArray, y_all: FloatArray, c_all: FloatArray, x32: FloatArray,
                   y: FloatArray) -> int:
        """The epochs of :meth:`_fit` in :func:`architecture.exact_kernel.fit_epochs` (the same bits): one call for
        all epochs, or one per epoch when an epoch ends in a one-sample batch (run here by :meth:`_gradient`, as
        :meth:`_fit` does) or with ``early_stopping`` (tested here after each epoch)."""
        from architecture import exact_kernel

        cfg = self.config
        n, batch = x32.shape[0], cfg.batch_size
        lone = n % batch == 1
        if self._adam_table is None:
            self._adam_table = exact_kernel.AdamTable(cfg.learning_rate, cfg.beta1, cfg.beta2)
        table = self._adam_table
        table.cover(int(self._steps[slot]) + cfg.epochs * -(-n // batch))
        x_ones = _with_ones_column(x_all)
        row, m, v = self._params[slot], self._adam_m[slot], self._adam_v[slot]
        hyper = (np.float32(1.0 - cfg.beta1), np.float32(cfg.beta2), np.float32(1.0 - cfg.beta2),
                 np.float32(cfg.eps))
        per_epoch = lone or cfg.early_stopping
        segments = [(e, e + 1) for e in range(cfg.epochs)] if per_epoch else [(0, cfg.epochs)]
        epochs_run = 0
        for start, stop in segments:
            self._steps[slot] = exact_kernel.fit_epochs(
                row, m, v, self._grad, x_ones, y_all, c_all, start, stop, n - 1 if lone else n, batch, self._sizes,
                int(self._steps[slot]), table.bias_correction2_sqrt, table.step_size, *hyper)
            if lone:
                kernels, biases = self._layout.row_views(row)
                with np.errstate(over="ignore"):
                    self._gradient(kernels, biases, x_all[start, n - 1:], y_all[start, n - 1:], c_all[start, n - 1:])
                self._adam_step(slot)
            epochs_run = stop
            if cfg.early_stopping and not self._any_triggers(slot, x32, y):
                break
        return epochs_run

    def _fit(self, slot: int, x_all: FloatArray, y_all: FloatArray, c_all: FloatArray, x32: FloatArray,
             y: FloatArray) -> int:
        """The epochs of :meth:`train` on pre-shuffled ``(epochs, N, ...)`` inputs, labels and loss coefficients.

        The same float32 values as :meth:`_gradient` + :meth:`_adam_step` per mini-batch (bit for bit, checked
        in ``tests/architecture/test_speed_kernels.py``), with less work per step:

        * every buffer, view and constant is prepared once per call;
        * each layer's input carries a column of ones and its kernel the bias as one more row (they are
          adjacent in the flat row), so one matmul gives ``h @ W + b`` and one ``[h, 1].T @ delta`` gives the
          kernel and the bias gradients. OpenBLAS's SkylakeX kernel (pinned by :mod:`architecture.runtime`;
          its Haswell kernel sums otherwise) accumulates each output over k in order, so adding the bias
          as the last product (``1 * b``) and summing the bias gradient as products ``1 * delta`` round
          exactly like the separate add and the axis-0 sum; the output layer's single-column bias gradient
          keeps ``np.add.reduce`` (numpy sums a contiguous column pairwise), and a one-sample batch (a gemv
          in OpenBLAS, which splits its sums) takes the plain :meth:`_gradient`;
        * the output layer's input gradient, an outer product, is one multiply instead of a K = 1 matmul (the
          same single products; the hidden layers keep ``delta @ W.T`` on the transposed view: a transposed
          copy is faster but OpenBLAS then sums in another order for some batch sizes);
        * Adam's update is one compiled pass over the row (:func:`architecture.adam_update.adam_update`: the
          same float32 operations per element as :meth:`_adam_step`'s twelve numpy calls, the same bits).
        """
        from architecture.adam_update import adam_update  # numba loads on the first training call

        cfg = self.config
        n = x32.shape[0]
        batch = cfg.batch_size
        starts = [(start, min(start + batch, n)) for start in range(0, n, batch)]
        spaces = [self._workspace(stop - start) for start, stop in starts]
        x_ones = _with_ones_column(x_all)
        row = self._params[slot]
        weights = self._layout.augmented_views(row)
        kernels, biases = self._layout.row_views(row)
        last = len(weights) - 1
        transposed = [kernel.T for kernel in kernels]
        grads = self._layout.augmented_views(self._grad)
        last_bias_grad = grads[last][-1]
        outer_last = kernels[last].shape[1] == 1
        p, m, v, g = row, self._adam_m[slot], self._adam_v[slot], self._grad
        one_minus_beta1, beta2 = np.float32(1.0 - cfg.beta1), np.float32(cfg.beta2)
        one_minus_beta2, eps = np.float32(1.0 - cfg.beta2), np.float32(cfg.eps)
        matmul, maximum, multiply, greater = np.matmul, np.maximum, np.multiply, np.greater
        step = int(self._steps[slot]) + 1
        epochs_run = 0
        for epoch in range(cfg.epochs):
            xe, ye, ce = x_ones[epoch], y_all[epoch], c_all[epoch]
            for (start, stop), space in zip(starts, spaces, strict=True):
                if stop - start == 1:  # a one-sample batch: OpenBLAS takes its gemv path, so no bias fusion
                    self._gradient(kernels, biases, x_all[epoch, start:stop], ye[start:stop], ce[start:stop])
                    self._adam_step(slot)
                    step += 1
                    continue
                xb = xe[start:stop]
                act, act_ones, delta, mask = space.act, space.act_ones, space.delta, space.mask
                # forward: h_{k+1} = relu([h_k, 1] @ [W_k; b_k])
                h = xb
                for index in range(last):
                    matmul(h, weights[index], out=act[index])
                    maximum(act[index], 0.0, out=act[index])
                    h = act_ones[index]
                z = act[last]
                matmul(h, weights[last], out=z)
                # dL/dz = coef * (sigmoid(z) - y)
                dz = delta[last]
                np.negative(z, out=dz)
                np.exp(dz, out=dz)
                dz += 1.0
                np.reciprocal(dz, out=dz)
                dz -= ye[start:stop]
                dz *= ce[start:stop]
                # backward: [dW_k; db_k] = [h_k, 1].T @ delta_k
                for index in range(last, -1, -1):
                    below = act_ones[index - 1] if index > 0 else xb
                    matmul(below.T, delta[index], out=grads[index])
                    if index == last:
                        np.add.reduce(delta[index], axis=0, out=last_bias_grad)
                    if index > 0:
                        if index == last and outer_last:
                            multiply(delta[index], transposed[index], out=delta[index - 1])
                        else:
                            matmul(delta[index], transposed[index], out=delta[index - 1])
                        greater(act[index - 1], 0.0, out=mask[index - 1])
                        delta[index - 1] *= mask[index - 1]
                # Adam (torch.optim.Adam's formula, as _adam_step, in one compiled pass with the same bits)
                adam_update(p, m, v, g, one_minus_beta1, beta2, one_minus_beta2,
                            np.float32(math.sqrt(1.0 - cfg.beta2 ** step)), eps,
                            np.float32(cfg.learning_rate / (1.0 - cfg.beta1 ** step)))
                self._steps[slot] = step
                step += 1
            epochs_run += 1
            if cfg.early_stopping and not self._any_triggers(slot, x32, y):
                break
        return epochs_run

    def _any_triggers(self, slot: int, x32: FloatArray, y: FloatArray) -> bool:
        prediction = 2.0 * sigmoid(self._forward(slot, x32)) - 1.0
        target = np.where(y > 0.5, 1.0, -1.0)
        return bool(np.any(np.abs(target - prediction) > self.config.early_stopping_margin))

    # ------------------------------------------------------------------- files
    def slot_arrays(self, slot: int) -> FloatArray:
        """The slot's weights, Adam first and second moments as one ``(3, n_params)`` float32 array (a copy)."""
        self._check_slot(slot)
        return np.stack([self._params[slot], self._adam_m[slot], self._adam_v[slot]])

    def slot_views(self, slot: int) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Read-only views of the slot's weights, Adam first and second moments (each ``(n_params,)`` float32)."""
        self._check_slot(slot)
        views = (self._params[slot], self._adam_m[slot], self._adam_v[slot])
        for view in views:
            view.flags.writeable = False
        return views

    def load_arrays(self, slots: list[FloatArray], steps: list[int], capacity: int) -> None:
        """Replaces the bank's contents by per-slot :meth:`slot_arrays` and step counts (an exact restore).

        Raises:
            ValueError: the lists differ in length or an array does not have shape ``(3, n_params)``.
        """
        if len(slots) != len(steps):
            raise ValueError(f"load_arrays: {len(slots)} slot arrays but {len(steps)} step counts")
        expected = (3, self._layout.n_params)
        for slot, array in enumerate(slots):
            if array.shape != expected or array.dtype != np.float32:
                raise ValueError(f"load_arrays: slot {slot} has shape {array.shape} and dtype {array.dtype}, "
                                 f"expected {expected} float32")
        n = len(slots)
        self._allocate_arrays(max(capacity, n, 1))
        self._n = n
        self._version += 1
        for slot, array in enumerate(slots):
            self._params[slot], self._adam_m[slot], self._adam_v[slot] = array
            self._steps[slot] = steps[slot]

    def mlp_state_dict(self, slot: int) -> dict[str, torch.Tensor]:
        """The slot's weights as a :class:`~architecture.torch_mlp.PerceptualMLP` state dict (copies, weights
        transposed to (out, in))."""
        import torch

        self._check_slot(slot)
        kernels, biases = self._layout.row_views(self._params[slot])
        state: dict[str, torch.Tensor] = {}
        for index, (kernel, bias) in enumerate(zip(kernels, biases, strict=True)):
            state[f"layers.{index}.weight"] = torch.from_numpy(np.ascontiguousarray(kernel.T))
            state[f"layers.{index}.bias"] = torch.from_numpy(bias.copy())
        return state

    def state_dict(self) -> dict[str, Any]:
        """Everything needed for an exact resume: config, per-slot MLP weights, Adam moments and step counts."""
        import torch

        n = self._n
        return {
            "format": self.FORMAT,
            "config": self.config.to_dict(),
            "capacity": self.capacity,
            "mlp": [self.mlp_state_dict(slot) for slot in range(n)],
            "adam_m": torch.from_numpy(self._adam_m[:n].copy()),
            "adam_v": torch.from_numpy(self._adam_v[:n].copy()),
            "steps": torch.from_numpy(self._steps[:n].copy()),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Replaces the bank's contents by a :meth:`state_dict`; the configs must be equal."""
        if state.get("format") != self.FORMAT:
            raise ValueError(f"not a classifier bank state (format={state.get('format')!r})")
        saved = ClassifierConfig.from_dict(state["config"])
        if saved != self.config:
            raise ValueError(f"classifier config mismatch: file has {saved}, bank has {self.config}")
        mlps = state["mlp"]
        n = len(mlps)
        self._allocate_arrays(max(int(state["capacity"]), n, 1))
        self._n = n
        self._version += 1
        for slot, mlp in enumerate(mlps):
            kernels, biases = self._layout.row_views(self._params[slot])
            for index, (kernel, bias) in enumerate(zip(kernels, biases, strict=True)):
                kernel[:] = mlp[f"layers.{index}.weight"].numpy().T
                bias[:] = mlp[f"layers.{index}.bias"].numpy()
        self._adam_m[:n] = state["adam_m"].numpy()
        self._adam_v[:n] = state["adam_v"].numpy()
        self._steps[:n] = state["steps"].numpy()

    def save(self, path: str | Path) -> None:
        """Writes :meth:`state_dict` with ``torch.save``; ``torch.load(path)["mlp"][k]`` loads into
        ``PerceptualMLP``."""
        import torch

        torch.save(self.state_dict(), Path(path))

    def load(self, path: str | Path) -> None:
        """Reads a file written by :meth:`save` (``weights_only`` loading)."""
        import torch

        self.load_state_dict(torch.load(Path(path), weights_only=True))
