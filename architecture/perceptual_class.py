"""Perceptual classes (the reference ``ANNSpace``): the point buffers and rules behind P-nodes and goal spaces.

Semantics follow ``reference-architecture.md`` sections 2.3 and 3 (paper-era ``cognitive_nodes/space.py``):

* ``add_point`` first sets ``there_are_points`` / ``there_are_antipoints`` from the sign of the sample (even when
  the sample is then not stored); an anti-point is stored only if the class's current probability for it is > 0;
  once both flags are set the raw prediction ``2 * sigmoid - 1`` is taken *before* storing and the classifier is
  trained on the last ``window`` stored samples iff ``|c - pred| > train_margin``.
* ``prob``: 0 with no points yet, 1.0 with points but no anti-points, else the sigmoid with values below
  ``clamp_below`` set to 0.
* ``contains(B, A)``: A has stored at least one positive point and every positive point A ever stored gets
  ``prob_B >= containment_threshold`` (one batched forward, where the reference does one forward per point).

All classes share one :class:`~architecture.classifier.ClassifierBank`; class id ``k`` is bank slot ``k``. The
store keeps a reference to the run's generator and draws initial weights and training shuffles from it; it does
not save the generator (the run checkpoint saves ``rng.bit_generator.state``).
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from architecture.classifier import ENGINE, ClassifierBank, ClassifierConfig
from architecture.errors import ArchitectureError, ClassifierConfigError
from architecture.validation import Validator

BANK_FILE = "classifiers.pt"
POINTS_FILE = "points.npz"
#: The engine named by a saved config from before the fixed-order engine (its ``training_kernel`` field).
LEGACY_ENGINE_PREFIX = "openblas-"


class ClassCapacityError(ArchitectureError, RuntimeError):
    """A perceptual class's point buffer is full (the reference raises RuntimeError at 15,000 points)."""


@dataclass(frozen=True)
class PerceptualClassConfig:
    """Rules of the perceptual classes (reference values as defaults).

    Attributes:
        capacity: stored samples (points and anti-points) per class before adding raises.
        train_margin: train when ``|c - (2 * sigmoid - 1)| > train_margin`` (c = +1 point, -1 anti-point).
        clamp_below: sigmoid outputs below this are reported as probability 0.
        containment_threshold: minimum container probability of every contained positive point.
        numeric_engine: the engine the classes were trained with (:data:`architecture.classifier.ENGINE`, the
            only one this version runs). It is how training was computed, not stored state: a memory trained
            with another engine loads into a store (``same_rules`` ignores it), but a store trains only with
            :data:`~architecture.classifier.ENGINE`, so an exact resume of a run made with another engine is
            refused.
    """

    capacity: int = 15000
    train_margin: float = 0.4
    clamp_below: float = 0.01
    containment_threshold: float = 0.9
    numeric_engine: str = ENGINE

    def __post_init__(self) -> None:
        check = Validator(ClassifierConfigError)
        check.integer("capacity", self.capacity, 1)
        for name, low, high in (("train_margin", 0.0, 2.0), ("clamp_below", 0.0, 1.0),
                                ("containment_threshold", 0.0, 1.0)):
            check.number(name, getattr(self, name), low, high)
        if self.containment_threshold <= 0.0:
            raise ClassifierConfigError(
                f"containment_threshold={self.containment_threshold!r}: must be > 0 (else an empty-rule class "
                "with probability 0 would contain everything)")

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> PerceptualClassConfig:
        """A config from a saved ``dataclasses.asdict`` dict. One saved before the fixed-order engine names the
        engine it trained with as ``openblas-<training_kernel>`` (``openblas-numpy`` when it predates that field)."""
        fields = dict(values)
        if "numeric_engine" not in fields:
            fields["numeric_engine"] = LEGACY_ENGINE_PREFIX + str(fields.pop("training_kernel", "numpy"))
        return cls(**fields)

    def same_rules(self, other: PerceptualClassConfig) -> bool:
        """Whether ``other`` has the same rules (every field but ``numeric_engine``): what stored classes need."""
        return dataclasses.replace(other, numeric_engine=self.numeric_engine) == self


class _PointBuffer:
    """Stored samples of one class in insertion order (float64 points, bool labels), grown by doubling."""

    def __init__(self, dim: int, capacity: int) -> None:
        self.capacity = capacity
        self.size = 0
        self.n_positive = 0
        self.points = np.empty((min(64, capacity), dim), dtype=np.float64)
        self.labels = np.empty(min(64, capacity), dtype=bool)

    @classmethod
    def from_arrays(cls, points: np.ndarray, labels: np.ndarray, capacity: int) -> _PointBuffer:
        points = np.array(points, dtype=np.float64, ndmin=2)
        labels = np.array(labels, dtype=bool).reshape(-1)
        if points.shape[0] != labels.shape[0] or points.shape[0] > capacity:
            raise ValueError(f"stored samples: {points.shape[0]} points, {labels.shape[0]} labels, "
                             f"capacity {capacity}")
        buffer = cls(points.shape[1], capacity)
        buffer.points = points if points.shape[0] else buffer.points
        buffer.labels = labels if labels.shape[0] else buffer.labels
        buffer.size = int(labels.shape[0])
        buffer.n_positive = int(np.count_nonzero(labels))
        return buffer

    def append(self, x: np.ndarray, positive: bool) -> None:
        if self.size == self.points.shape[0]:
            grown = min(2 * self.size, self.capacity)
            self.points = np.concatenate([self.points, np.empty((grown - self.size, self.points.shape[1]))])
            self.labels = np.concatenate([self.labels, np.empty(grown - self.size, dtype=bool)])
        self.points[self.size] = x
        self.labels[self.size] = positive
        self.size += 1
        self.n_positive += int(positive)

    def window(self, length: int) -> tuple[np.ndarray, np.ndarray]:
        start = max(0, self.size - length)
        return self.points[start:self.size], self.labels[start:self.size]

    def positives(self) -> np.ndarray:
        return self.points[: self.size][self.labels[: self.size]]


class PerceptualClassStore:
    """Many perceptual classes sharing one classifier bank.

    Args:
        bank_config: network and training schedule of every class.
        class_config: point rules and thresholds.
        rng: the run's generator (initial weights and training shuffles are drawn from it).

    Raises:
        ClassifierConfigError: ``class_config.numeric_engine`` is not this version's engine (an exact resume of a
            run made with another engine cannot continue its numbers).
    """

    def __init__(self, bank_config: ClassifierConfig, class_config: PerceptualClassConfig,
                 rng: np.random.Generator) -> None:
        if class_config.numeric_engine != ENGINE:
            raise ClassifierConfigError(
                f"perceptual_class.numeric_engine={class_config.numeric_engine!r}: this run was made with another "
                f"numeric engine; this version trains only with {ENGINE!r}, so it cannot continue the run's "
                "numbers exactly: start a new run (its memory can still be loaded with --memory), or resume it "
                "with the emdb-twin version that made it")
        self.bank_config = bank_config
        self.class_config = class_config
        self._rng = rng
        self._dim = bank_config.layer_sizes[0]
        self._bank = ClassifierBank(bank_config)
        self._buffers: list[_PointBuffer] = []
        self._has_points = np.zeros(32, dtype=bool)
        self._has_antipoints = np.zeros(32, dtype=bool)
        self._version = 0
        self._probs_key: tuple[int, int, bytes] | None = None
        self._probs_value = np.zeros(0)
        self._raw: list[tuple[tuple[int, bytes], np.ndarray]] = []  # the bank's outputs at the last two points

    # ------------------------------------------------------------- structure
    @property
    def n_classes(self) -> int:
        """Number of classes created so far (ids ``0 .. n_classes-1``)."""
        return len(self._buffers)

    @property
    def bank(self) -> ClassifierBank:
        """The shared classifier bank (read access for tests and benchmarks)."""
        return self._bank

    def create(self) -> int:
        """Creates an empty class with freshly initialised weights; returns its id."""
        cid = self._bank.allocate(self._rng)
        self._version += 1
        if cid != len(self._buffers):
            raise AssertionError("class ids and bank slots are out of step")
        self._buffers.append(_PointBuffer(self._dim, self.class_config.capacity))
        if cid == self._has_points.shape[0]:
            self._has_points = np.concatenate([self._has_points, np.zeros(cid, dtype=bool)])
            self._has_antipoints = np.concatenate([self._has_antipoints, np.zeros(cid, dtype=bool)])
        return cid

    def _check(self, cid: int) -> _PointBuffer:
        if not 0 <= cid < len(self._buffers):
            raise IndexError(f"perceptual class {cid} does not exist ({len(self._buffers)} classes)")
        return self._buffers[cid]

    def _point(self, x: np.ndarray) -> np.ndarray:
        point = np.asarray(x, dtype=np.float64).reshape(-1)
        if point.shape != (self._dim,):
            raise ValueError(f"a point must have shape ({self._dim},), got {np.shape(x)}")
        return point

    # ------------------------------------------------------------------ adding
    def add_point(self, cid: int, x: np.ndarray, positive: bool) -> bool:
        """Adds a point (``positive``) or an anti-point with the reference rules; returns whether it trained.

        Raises:
            ClassCapacityError: the class already stores ``capacity`` samples and this one would be stored.
        """
        buffer = self._check(cid)
        point = self._point(x)
        flags = self._has_points if positive else self._has_antipoints
        if not flags[cid]:
            flags[cid] = True
            self._version += 1  # the flags change probabilities; stored samples do not, training bumps the bank's
        both = bool(self._has_points[cid] and self._has_antipoints[cid])
        raw = self._raw_one(cid, point) if both else 0.0
        prediction = 2.0 * raw - 1.0
        # an anti-point is stored only where the class's current prob is > 0 (its flag is already set, so
        # that prob is 0 without points, else the clamped sigmoid)
        if not positive and (not both or raw < self.class_config.clamp_below or raw <= 0.0):
            return False
        if buffer.size >= buffer.capacity:
            raise ClassCapacityError(f"perceptual class {cid} is full: it stores {buffer.size} samples "
                                     f"(capacity={buffer.capacity})")
        buffer.append(point, positive)
        target = 1.0 if positive else -1.0
        if not both or abs(target - prediction) <= self.class_config.train_margin:
            return False
        points, labels = buffer.window(self.bank_config.window)
        self._bank.train(cid, points, labels, self._rng)
        return True

    # -------------------------------------------------------------- evaluation
    def _apply_rules(self, raw: np.ndarray, has_points: np.ndarray | bool,
                     has_antipoints: np.ndarray | bool) -> np.ndarray:
        clamped = np.where(raw < self.class_config.clamp_below, 0.0, raw)
        result: np.ndarray = np.where(has_points, np.where(has_antipoints, clamped, 1.0), 0.0)
        return result

    def probs(self, x: np.ndarray) -> np.ndarray:
        """Probability of every class on one point ``(dim,)``, shape ``(n_classes,)`` (one batched forward).

        The result of the last call is cached (read-only) and returned again for the same point while no class
        was created, given a sample or trained in between: the cycle asks for the post-action percept's
        probabilities for the rewards and again for the next iteration's activations.
        """
        point = self._point(x)
        key = (self._version, self._bank.version, point.tobytes())
        if key == self._probs_key:
            return self._probs_value
        n = len(self._buffers)
        raw = self._raw_all(point)
        value = self._apply_rules(raw, self._has_points[:n], self._has_antipoints[:n])
        value.flags.writeable = False
        self._probs_key, self._probs_value = key, value
        return value

    def _cached_raw(self, point: np.ndarray) -> tuple[tuple[int, bytes], np.ndarray | None]:
        """The cache key of ``point`` and the bank's outputs there if :meth:`_raw_all` still holds them."""
        key = (self._bank.version, point.tobytes())
        for cached_key, value in self._raw:
            if cached_key == key:
                return key, value
        return key, None

    def _raw_all(self, point: np.ndarray) -> np.ndarray:
        """The bank's outputs of every class at ``point``, kept for the last two points until a weight changes
        (the cycle's two percepts: a class's flags change between their evaluations, its weights seldom)."""
        key, value = self._cached_raw(point)
        if value is None:
            value = self._bank.prob_all(point)
            value.flags.writeable = False
            self._raw = [(key, value), *self._raw[:1]]
        return value

    def _raw_one(self, cid: int, point: np.ndarray) -> float:
        """The bank's output of class ``cid`` at ``point``: from :meth:`_raw_all`'s cache when it holds the point
        (the same bits: ``tests/architecture/test_classifier_store.py``), else one forward of that class."""
        _, value = self._cached_raw(point)
        return float(value[cid]) if value is not None else float(self._bank.prob(cid, point[None, :])[0])

    def prob(self, cid: int, x: np.ndarray) -> float:
        """Probability of one class on one point."""
        return float(self.prob_batch(cid, self._point(x)[None, :])[0])

    def prob_batch(self, cid: int, points: np.ndarray) -> np.ndarray:
        """Probability of one class on many points ``(m, dim)``, shape ``(m,)`` (one batched forward)."""
        self._check(cid)
        batch = np.asarray(points, dtype=np.float64).reshape(-1, self._dim)
        if not self._has_points[cid]:
            return np.zeros(batch.shape[0])
        if not self._has_antipoints[cid]:
            return np.ones(batch.shape[0])
        return self._apply_rules(self._bank.prob(cid, batch), True, True)

    # ------------------------------------------------------------- inspection
    def positive_points(self, cid: int) -> np.ndarray:
        """Every positive point the class ever stored, ``(m, dim)`` (a copy)."""
        return self._check(cid).positives().copy()

    def sample_count(self, cid: int) -> int:
        """Number of stored samples (points and anti-points) of a class."""
        return self._check(cid).size

    def samples(self, cid: int, start: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Stored samples ``start ..`` of a class in insertion order: points ``(m, dim)`` and labels ``(m,)``.

        Read-only views (samples are only ever appended, so earlier ones never change).
        """
        buffer = self._check(cid)
        points, labels = buffer.points[start:buffer.size], buffer.labels[start:buffer.size]
        points.flags.writeable = False
        labels.flags.writeable = False
        return points, labels

    def counts(self, cid: int) -> tuple[int, int]:
        """``(stored points, stored anti-points)`` of a class."""
        buffer = self._check(cid)
        return buffer.n_positive, buffer.size - buffer.n_positive

    def sample_counts(self) -> list[int]:
        """Number of stored samples of every class, by class id (:meth:`sample_count` of each)."""
        return [buffer.size for buffer in self._buffers]

    def point_flags(self) -> tuple[list[bool], list[bool]]:
        """The :meth:`has_points` and :meth:`has_antipoints` flags of every class, by class id."""
        n = len(self._buffers)
        return self._has_points[:n].tolist(), self._has_antipoints[:n].tolist()

    def has_points(self, cid: int) -> bool:
        """Whether a positive sample was ever added (stored or not): the ``there_are_points`` flag."""
        self._check(cid)
        return bool(self._has_points[cid])

    def has_antipoints(self, cid: int) -> bool:
        """Whether a negative sample was ever added (stored or not): the ``there_are_antipoints`` flag."""
        self._check(cid)
        return bool(self._has_antipoints[cid])

    def contains(self, container: int, contained: int) -> bool:
        """True iff ``contained`` stored >= 1 positive point and all of them get container prob >= threshold."""
        self._check(container)
        positives = self._check(contained).positives()
        if positives.shape[0] == 0:
            return False
        probs = self.prob_batch(container, positives)
        return bool(np.all(probs >= self.class_config.containment_threshold))

    # ------------------------------------------------------------------- files
    def state_dict(self) -> dict[str, Any]:
        """Bank state plus every class's stored samples and flags (numpy arrays, copies)."""
        n = len(self._buffers)
        return {
            "class_config": dataclasses.asdict(self.class_config),
            "bank": self._bank.state_dict(),
            "has_points": self._has_points[:n].copy(),
            "has_antipoints": self._has_antipoints[:n].copy(),
            "points": [b.points[: b.size].copy() for b in self._buffers],
            "labels": [b.labels[: b.size].copy() for b in self._buffers],
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Replaces the store's contents by a :meth:`state_dict`; configs must match this store's."""
        self._check_class_config(state)
        self._bank.load_state_dict(state["bank"])
        self._load_classes(state)

    def _check_class_config(self, state: dict[str, Any]) -> None:
        saved = PerceptualClassConfig.from_dict(state["class_config"])
        if not saved.same_rules(self.class_config):
            raise ValueError(f"perceptual class config mismatch: saved {saved}, store has {self.class_config}")

    def _load_classes(self, state: dict[str, Any]) -> None:
        n = len(state["points"])
        if self._bank.n != n:
            raise ValueError(f"bank holds {self._bank.n} classifiers but the state has {n} classes")
        self._buffers = [_PointBuffer.from_arrays(points, labels, self.class_config.capacity)
                         for points, labels in zip(state["points"], state["labels"], strict=True)]
        size = max(32, n)
        self._has_points = np.zeros(size, dtype=bool)
        self._has_antipoints = np.zeros(size, dtype=bool)
        self._has_points[:n] = state["has_points"]
        self._has_antipoints[:n] = state["has_antipoints"]
        self._version += 1

    def restore(self, slots: list[np.ndarray], steps: list[int], capacity: int, points: list[np.ndarray],
                labels: list[np.ndarray], has_points: np.ndarray, has_antipoints: np.ndarray) -> None:
        """Replaces the store's contents from plain arrays (the checkpoint format; an exact restore).

        Args:
            slots: per class, the bank's :meth:`~architecture.classifier.ClassifierBank.slot_arrays`.
            steps: per class, the Adam step count.
            capacity: the bank's slot capacity.
            points: per class, the stored points ``(m, dim)`` in insertion order.
            labels: per class, the stored labels ``(m,)``.
            has_points: per class, the ``there_are_points`` flag.
            has_antipoints: per class, the ``there_are_antipoints`` flag.
        """
        self._bank.load_arrays(slots, steps, capacity)
        self._load_classes({"points": points, "labels": labels, "has_points": has_points,
                            "has_antipoints": has_antipoints})

    def save(self, directory: str | Path) -> None:
        """Writes ``classifiers.pt`` (the bank, torch) and ``points.npz`` (samples, flags, class config)."""
        folder = Path(directory)
        folder.mkdir(parents=True, exist_ok=True)
        state = self.state_dict()
        self._bank.save(folder / BANK_FILE)
        sizes = np.array([len(p) for p in state["points"]], dtype=np.int64)
        all_points = np.concatenate(state["points"]) if state["points"] else np.empty((0, self._dim))
        all_labels = np.concatenate(state["labels"]) if state["labels"] else np.empty(0, dtype=bool)
        np.savez(folder / POINTS_FILE, sizes=sizes, points=all_points, labels=all_labels,
                 has_points=state["has_points"], has_antipoints=state["has_antipoints"],
                 class_config=np.array(json.dumps(state["class_config"])))

    def load(self, directory: str | Path) -> None:
        """Reads a folder written by :meth:`save` into this store (its configs must match)."""
        folder = Path(directory)
        with np.load(folder / POINTS_FILE, allow_pickle=False) as data:
            bounds = np.concatenate([[0], np.cumsum(data["sizes"])])
            all_points, all_labels = data["points"], data["labels"]
            points = [all_points[a:b] for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
            labels = [all_labels[a:b] for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
            state = {"class_config": json.loads(str(data["class_config"])), "has_points": data["has_points"],
                     "has_antipoints": data["has_antipoints"], "points": points, "labels": labels}
        self._check_class_config(state)
        self._bank.load(folder / BANK_FILE)
        self._load_classes(state)
