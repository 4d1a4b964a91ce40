"""Many perceptual classifiers in stacked float32 arrays, trained and evaluated by the engine.

:class:`ClassifierBank` holds every classifier's weights, Adam moments and step counts in ``(capacity, n_params)``
arrays (row layout: :class:`~architecture.classifier.layout.LayerLayout`) and hands the float work to
:mod:`architecture.classifier.kernel`, whose results are the same bits on every CPU. The training call follows
the reference's Keras ``fit`` (``reference-architecture.md`` section 3): class-weighted BCE, ``epochs`` epochs of
shuffled mini-batches, Adam with torch's formula (``denom = sqrt(v) / sqrt(1 - beta2^t) + eps``) and Keras'
``eps = 1e-7``, warm-started across calls. Only the window's permutations come from the run's generator.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from architecture import runtime
from architecture.classifier import export
from architecture.classifier.config import ClassifierConfig
from architecture.classifier.layout import LayerLayout
from architecture.errors import ClassifierConfigError
from architecture.validation import Validator

if TYPE_CHECKING:  # torch is imported where a torch object is made, not with the bank
    import torch

_CHECK = Validator(ClassifierConfigError)


def _kernel() -> Any:
    """The engine's module (numba loads with it, on the first evaluation or training call)."""
    from architecture.classifier import kernel

    return kernel


def sigmoid(z: np.ndarray) -> np.ndarray:
    """The logistic function of float32 or float64 values, float64 results with the same bits on every CPU
    (:func:`architecture.exactmath.logistic` per value)."""
    values = np.ascontiguousarray(z, dtype=np.float64).reshape(-1)
    out = np.empty(values.shape[0], dtype=np.float64)
    _kernel().sigmoid(values, out)
    return out.reshape(np.shape(z))


class ClassifierBank:
    """Weights, Adam state and step counts of many perceptual classifiers in stacked float32 arrays.

    Slots are allocated one at a time; capacity doubles when full. Creating a bank calls
    :func:`architecture.runtime.configure_torch` (one thread, denormals flushed: the flush-to-zero state is part of
    what the engine's bits depend on, so every bank sets it the same way).
    """

    FORMAT = export.BANK_FORMAT

    def __init__(self, config: ClassifierConfig | None = None, initial_capacity: int = 32) -> None:
        runtime.configure_torch()
        _CHECK.integer("initial_capacity", initial_capacity, 1)
        self.config = config if config is not None else ClassifierConfig()
        self._layout = LayerLayout(self.config.layer_sizes)
        self._sizes = np.array(self.config.layer_sizes, dtype=np.int64)
        self._n = 0
        self._version = 0
        self.train_seconds = 0.0
        """Wall time spent in :meth:`train` so far."""
        self._allocate_arrays(initial_capacity)

    # ----------------------------------------------------------------- storage
    def _allocate_arrays(self, capacity: int) -> None:
        p = self._layout.n_params
        self._params = np.zeros((capacity, p), dtype=np.float32)
        self._adam_m = np.zeros((capacity, p), dtype=np.float32)
        self._adam_v = np.zeros((capacity, p), dtype=np.float32)
        self._steps = np.zeros(capacity, dtype=np.int64)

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
    def _input_row(self, x: np.ndarray) -> np.ndarray:
        point = np.ascontiguousarray(x, dtype=np.float32).reshape(-1)
        if point.shape[0] != self.config.layer_sizes[0]:
            raise ValueError(f"a point must have {self.config.layer_sizes[0]} values, got shape {np.shape(x)}")
        return point

    def logits_all(self, x: np.ndarray) -> np.ndarray:
        """Logits of every allocated classifier on one point ``x`` (shape ``(in,)``), shape ``(n,)``, float32."""
        out = np.empty(self._n, dtype=np.float32)
        _kernel().logits_all(self._params, self._n, self._sizes, self._input_row(x), out)
        return out

    def prob_all(self, x: np.ndarray) -> np.ndarray:
        """Sigmoid outputs of every allocated classifier on one point, shape ``(n,)``, float64."""
        return sigmoid(self.logits_all(x))

    def logits(self, slot: int, points: np.ndarray) -> np.ndarray:
        """Logits of one classifier on a batch ``(m, in)``, shape ``(m,)``, float32."""
        self._check_slot(slot)
        x32 = np.ascontiguousarray(points, dtype=np.float32).reshape(-1, self.config.layer_sizes[0])
        out = np.empty(x32.shape[0], dtype=np.float32)
        _kernel().logits_batch(self._params[slot], self._sizes, x32.reshape(-1), out)
        return out

    def prob(self, slot: int, points: np.ndarray) -> np.ndarray:
        """Sigmoid output of one classifier on a batch ``(m, in)``, shape ``(m,)``, float64."""
        return sigmoid(self.logits(slot, points))

    # ---------------------------------------------------------------- training
    def train(self, slot: int, points: np.ndarray, labels: np.ndarray, rng: np.random.Generator) -> int:
        """One Keras-style ``fit`` call on the given samples; returns the number of epochs run.

        Class-weighted BCE with ``w_c = N / (2 n_c)`` (1.0 for an absent class), ``epochs`` epochs, each a fresh
        permutation from ``rng`` (one ``rng.random((epochs, N))`` draw, argsorted) split into mini-batches of
        ``batch_size`` (the last one smaller), one Adam step per batch. The optimizer state persists across calls
        (warm start). With ``early_stopping`` the call ends after the first epoch at which no sample would
        trigger training.

        Args:
            slot: the classifier.
            points: inputs ``(N, in)``; the caller passes its training window.
            labels: ``(N,)``, 1 for positives and 0 for negatives (booleans accepted).
            rng: the run's generator.

        Raises:
            ValueError: the shapes do not match or ``N`` is 0.
        """
        started = time.perf_counter()
        self._check_slot(slot)
        cfg = self.config
        x32 = np.ascontiguousarray(points, dtype=np.float32)
        y = np.ascontiguousarray(labels, dtype=np.float32).reshape(-1)
        n = y.shape[0]
        if n == 0 or x32.shape != (n, cfg.layer_sizes[0]):
            raise ValueError(f"train: expected points (N, {cfg.layer_sizes[0]}) and labels (N,) with N >= 1, "
                             f"got {x32.shape} and {y.shape}")
        n_pos = int(np.count_nonzero(y))
        n_neg = n - n_pos
        w_pos = n / (2.0 * n_pos) if n_pos else 1.0
        w_neg = n / (2.0 * n_neg) if n_neg else 1.0
        weight = np.where(y > 0.5, np.float32(w_pos), np.float32(w_neg)).astype(np.float32)
        order = np.argsort(rng.random((cfg.epochs, n)), axis=1, kind="stable")
        self._version += 1
        kernel = _kernel()
        row, m, v = self._params[slot], self._adam_m[slot], self._adam_v[slot]
        stops = range(1, cfg.epochs + 1) if cfg.early_stopping else range(cfg.epochs, cfg.epochs + 1)
        start = 0
        for stop in stops:
            self._steps[slot] = kernel.fit_epochs(row, m, v, int(self._steps[slot]), x32, y, weight, order, start,
                                                  stop, cfg.batch_size, self._sizes, cfg.learning_rate, cfg.beta1,
                                                  cfg.beta2, cfg.eps)
            start = stop
            if cfg.early_stopping and not self._any_triggers(slot, x32, y):
                break
        self.train_seconds += time.perf_counter() - started
        return start

    def _any_triggers(self, slot: int, x32: np.ndarray, y: np.ndarray) -> bool:
        prediction = 2.0 * self.prob(slot, x32) - 1.0
        target = np.where(y > 0.5, 1.0, -1.0)
        return bool(np.any(np.abs(target - prediction) > self.config.early_stopping_margin))

    # ------------------------------------------------------------------- files
    def slot_arrays(self, slot: int) -> np.ndarray:
        """The slot's weights, Adam first and second moments as one ``(3, n_params)`` float32 array (a copy)."""
        self._check_slot(slot)
        return np.stack([self._params[slot], self._adam_m[slot], self._adam_v[slot]])

    def slot_views(self, slot: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Read-only views of the slot's weights, Adam first and second moments (each ``(n_params,)`` float32)."""
        self._check_slot(slot)
        views = (self._params[slot], self._adam_m[slot], self._adam_v[slot])
        for view in views:
            view.flags.writeable = False
        return views

    def load_arrays(self, slots: list[np.ndarray], steps: list[int], capacity: int) -> None:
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
        self._check_slot(slot)
        return export.mlp_state_dict(self._layout, self._params[slot])

    def state_dict(self) -> dict[str, Any]:
        """Everything needed for an exact resume: config, per-slot MLP weights, Adam moments and step counts."""
        return export.bank_state_dict(self.config, self.capacity, self._params, self._adam_m, self._adam_v,
                                      self._steps[: self._n])

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Replaces the bank's contents by a :meth:`state_dict`; the configs must be equal."""
        export.check_bank_state(state, self.config)
        mlps = state["mlp"]
        n = len(mlps)
        self._allocate_arrays(max(int(state["capacity"]), n, 1))
        self._n = n
        self._version += 1
        for slot, mlp in enumerate(mlps):
            export.load_mlp_state_dict(self._layout, mlp, self._params[slot])
        self._adam_m[:n] = state["adam_m"].numpy()
        self._adam_v[:n] = state["adam_v"].numpy()
        self._steps[:n] = state["steps"].numpy()

    def save(self, path: str | Path) -> None:
        """Writes :meth:`state_dict` with ``torch.save``; ``torch.load(path)["mlp"][k]`` loads into
        ``PerceptualMLP``."""
        export.save_state(self.state_dict(), path)

    def load(self, path: str | Path) -> None:
        """Reads a file written by :meth:`save` (``weights_only`` loading)."""
        self.load_state_dict(export.load_state(path))
