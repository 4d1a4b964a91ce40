"""The shape and training schedule of one perceptual classifier (reference values as defaults).

Reference: ``ANNSpace`` of the e-MDB code (``reference-architecture.md`` section 3): Keras ``Sequential`` Dense
128/64/32 ReLU, Dense 1 sigmoid, Adam (lr 1e-3), binary cross-entropy with class weights, 50 epochs of shuffled
mini-batches of 50, warm-started forever.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from architecture.errors import ClassifierConfigError
from architecture.validation import Validator

_CHECK = Validator(ClassifierConfigError)

#: The name of the numeric engine (:mod:`architecture.classifier.kernel`), recorded in every run's config and
#: provenance: a run is resumed only by the engine it ran on.
ENGINE = "fixed-order-f32-v1"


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
