"""The compiled training kernel (``training_kernel="compiled"``) against torch autograd + ``torch.optim.Adam`` and
against the numpy kernel, within float32 tolerance; its determinism, its one compiled specialisation, the config
choice and the absence of import side effects."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import torch

from architecture.classifier import ClassifierBank, ClassifierConfig
from architecture.errors import ClassifierConfigError
from architecture.perceptual_class import PerceptualClassConfig, PerceptualClassStore
from architecture.torch_mlp import PerceptualMLP


def _box(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    x = rng.random((n, 10))
    y = np.all((x[:, :3] > 0.3) & (x[:, :3] < 0.8), axis=1) | (rng.random(n) < 0.1)
    return x, y


def _twin_banks(cfg: ClassifierConfig, seed: int) -> tuple[ClassifierBank, ClassifierBank, int]:
    """A compiled and a numpy bank whose slot 0 starts from the same weights."""
    compiled, numpy_bank = ClassifierBank(cfg, training_kernel="compiled"), ClassifierBank(cfg, training_kernel="numpy")
    slot = compiled.allocate(np.random.default_rng(seed))
    assert numpy_bank.allocate(np.random.default_rng(seed)) == slot
    return compiled, numpy_bank, slot


def _max_difference(a: ClassifierBank, b: ClassifierBank, slot: int) -> float:
    return float(np.abs(a.slot_arrays(slot)[0] - b.slot_arrays(slot)[0]).max())


def _torch_replay(bank: ClassifierBank, slot: int, x: np.ndarray, y: np.ndarray, calls: int, seed: int) -> float:
    """Trains ``bank`` ``calls`` times and torch on the same batches; returns the largest weight difference."""
    cfg = bank.config
    model = PerceptualMLP(cfg.layer_sizes)
    model.load_state_dict(bank.mlp_state_dict(slot))
    optimizer = torch.optim.Adam(model.parameters(), lr=cfg.learning_rate, betas=(cfg.beta1, cfg.beta2), eps=cfg.eps)
    n = len(y)
    n_pos = int(y.sum())
    w = np.where(y, n / (2 * n_pos) if n_pos else 1.0, n / (2 * (n - n_pos)) if n - n_pos else 1.0)
    rng = np.random.default_rng(seed)
    for _call in range(calls):
        state = rng.bit_generator.state
        assert bank.train(slot, x, y, rng) == cfg.epochs
        replay = np.random.default_rng()
        replay.bit_generator.state = state
        order = np.argsort(replay.random((cfg.epochs, n)), axis=1)
        for epoch in range(cfg.epochs):
            for start in range(0, n, cfg.batch_size):
                idx = order[epoch, start:start + cfg.batch_size]
                optimizer.zero_grad()
                logits = model.logits(torch.from_numpy(x[idx].astype(np.float32)))
                loss = torch.nn.functional.binary_cross_entropy_with_logits(
                    logits, torch.from_numpy(y[idx].astype(np.float32)),
                    weight=torch.from_numpy(w[idx].astype(np.float32)))
                loss.backward()  # type: ignore[no-untyped-call]
                optimizer.step()
    assert bank.steps(slot) == calls * cfg.epochs * -(-n // cfg.batch_size)
    ours = bank.mlp_state_dict(slot)
    return max(float((ours[k] - v.detach()).abs().max()) for k, v in model.state_dict().items())


@pytest.mark.parametrize("n", [1, 2, 37, 130, 399])
def test_compiled_kernel_matches_torch_autograd_and_adam(n: int) -> None:
    """Windows of 1..399 points (the last batch smaller), two warm-started calls of 4 epochs."""
    bank = ClassifierBank(ClassifierConfig(epochs=4), training_kernel="compiled")
    slot = bank.allocate(np.random.default_rng(n))
    x, y = _box(np.random.default_rng(100 + n), n)
    assert _torch_replay(bank, slot, x, y, calls=2, seed=n) < 1e-5


def test_compiled_and_numpy_kernels_agree_after_a_400_step_call() -> None:
    """One call of 400 points x 50 epochs (400 Adam steps) from the same state with the same shuffles.

    Later calls drift apart (rounding differences grow over thousands of steps: after 4 calls the weights of
    either kernel differ from torch's by about 0.3), so the check is on one call, plus the predictions after 4.
    """
    compiled, numpy_bank, slot = _twin_banks(ClassifierConfig(), 7)
    x, y = _box(np.random.default_rng(8), 400)
    rng_a, rng_b = np.random.default_rng(9), np.random.default_rng(9)
    assert compiled.train(slot, x, y, rng_a) == numpy_bank.train(slot, x, y, rng_b) == 50
    assert compiled.steps(slot) == numpy_bank.steps(slot) == 400
    assert rng_a.bit_generator.state == rng_b.bit_generator.state  # the same generator draws
    assert _max_difference(compiled, numpy_bank, slot) < 2e-5
    np.testing.assert_allclose(compiled.logits(slot, x), numpy_bank.logits(slot, x), atol=1e-4)
    moments = [np.abs(compiled.slot_arrays(slot)[k] - numpy_bank.slot_arrays(slot)[k]).max() for k in (1, 2)]
    assert moments[0] < 1e-5 and moments[1] < 1e-6
    for _call in range(3):
        compiled.train(slot, x, y, rng_a)
        numpy_bank.train(slot, x, y, rng_b)
    assert np.mean((compiled.prob(slot, x) > 0.5) == (numpy_bank.prob(slot, x) > 0.5)) >= 0.99


def test_every_window_size_from_1_to_399_agrees_with_the_numpy_kernel() -> None:
    """Two epochs on windows of 1..399 points. Nearly all agree to about 1e-6; a pre-activation within rounding
    of a ReLU's kink can switch that unit for one sample in one kernel only, which moves the Adam moments of its
    weights by a few per cent (measured: n = 344, 7.9e-5, the only one of 399 above 1e-5)."""
    from architecture.compiled_kernel import specialisations

    cfg = ClassifierConfig(epochs=2)
    x_all, y_all = _box(np.random.default_rng(10), 399)
    differences = []
    for n in range(1, 400):
        compiled, numpy_bank, slot = _twin_banks(cfg, n)
        rng_a, rng_b = np.random.default_rng(n), np.random.default_rng(n)
        compiled.train(slot, x_all[:n], y_all[:n], rng_a)
        numpy_bank.train(slot, x_all[:n], y_all[:n], rng_b)
        assert compiled.steps(slot) == numpy_bank.steps(slot) == 2 * -(-n // 50)
        differences.append(_max_difference(compiled, numpy_bank, slot))
    assert max(differences) < 2e-4  # a fifth of one Adam step (lr 1e-3)
    assert sum(d > 1e-5 for d in differences) <= 4 and float(np.median(differences)) < 1e-6
    assert specialisations() == 1  # one specialisation for every window size: no recompiles


def test_compiled_kernel_is_deterministic_and_early_stopping_matches_numpy() -> None:
    cfg = ClassifierConfig(early_stopping=True)
    x = np.random.default_rng(11).random((600, 10))
    x = x[np.abs(x[:, 0] - 0.5) > 0.15][:300]
    y = x[:, 0] > 0.5
    first, numpy_bank, slot = _twin_banks(cfg, 12)
    again = ClassifierBank(cfg, training_kernel="compiled")
    again.allocate(np.random.default_rng(12))
    rngs = [np.random.default_rng(13) for _ in range(3)]
    for _call in range(3):
        epochs = [bank.train(slot, x, y, rng) for bank, rng in zip((first, again, numpy_bank), rngs, strict=True)]
        assert epochs[0] == epochs[1] == epochs[2] < 50
        assert first.steps(slot) == numpy_bank.steps(slot)
    assert first.slot_arrays(slot).tobytes() == again.slot_arrays(slot).tobytes()  # same inputs, same bits
    p = first.prob(slot, x)
    assert np.all(np.abs(np.where(y, 1.0, -1.0) - (2 * p - 1)) <= 0.4)


def test_training_kernel_is_a_validated_class_config_field() -> None:
    assert PerceptualClassConfig().training_kernel == "numpy"  # the default keeps the published results' bits
    with pytest.raises(ClassifierConfigError) as error:
        PerceptualClassConfig(training_kernel="fortran")
    assert str(error.value) == "training_kernel='fortran': expected one of 'compiled', 'numpy'"
    with pytest.raises(ClassifierConfigError, match="training_kernel"):
        ClassifierBank(training_kernel="gpu")
    assert PerceptualClassConfig.from_dict({"capacity": 10}).training_kernel == "numpy"  # saved before the field
    store = PerceptualClassStore(ClassifierConfig(), PerceptualClassConfig(training_kernel="compiled"),
                                 np.random.default_rng(0))
    assert store.bank.training_kernel == "compiled"
    assert PerceptualClassConfig().same_rules(PerceptualClassConfig(training_kernel="compiled"))
    assert not PerceptualClassConfig().same_rules(PerceptualClassConfig(capacity=5))


def test_importing_the_mind_loads_no_numba_and_compiles_nothing() -> None:
    code = ("import sys, architecture.classifier, architecture.perceptual_class, architecture.run; "
            "assert 'numba' not in sys.modules; "
            "import architecture.compiled_kernel as k; assert k.specialisations() == 0")
    subprocess.run([sys.executable, "-c", code], check=True)
