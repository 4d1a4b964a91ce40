"""The perceptual classifier as a torch module: the model's definition and the format of the bank's ``.pt`` export.

The bank (:mod:`architecture.classifier`) trains and evaluates the classifiers with its own engine; this module is
what the exported weights load into and what the tests check the engine against (torch autograd + Adam). It is the
one module of the package that imports torch at import time.
"""

from __future__ import annotations

import torch

from architecture.classifier import ClassifierConfig


class PerceptualMLP(torch.nn.Module):
    """The perceptual classifier as a torch module: Linear+ReLU hidden layers, one sigmoid output.

    Its ``state_dict`` keys are ``layers.<k>.weight`` (shape ``(out, in)``) and ``layers.<k>.bias``; the bank
    file stores one such dict per classifier.
    """

    def __init__(self, layer_sizes: tuple[int, ...] = ClassifierConfig.layer_sizes) -> None:
        super().__init__()
        self.layers = torch.nn.ModuleList(
            torch.nn.Linear(a, b) for a, b in zip(layer_sizes[:-1], layer_sizes[1:], strict=True))

    def logits(self, x: torch.Tensor) -> torch.Tensor:
        """Pre-sigmoid output, shape ``(m,)`` for input ``(m, in)``."""
        for index, layer in enumerate(self.layers):
            x = layer(x)
            if index < len(self.layers) - 1:
                x = torch.relu(x)
        return x.squeeze(-1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Class probability, shape ``(m,)`` for input ``(m, in)``."""
        return torch.sigmoid(self.logits(x))
