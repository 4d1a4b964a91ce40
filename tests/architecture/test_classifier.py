"""ClassifierBank: numpy forward, manual backprop and Adam against torch autograd; files; config validation."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from architecture.classifier import ClassifierBank, ClassifierConfig
from architecture.errors import ClassifierConfigError
from architecture.torch_mlp import PerceptualMLP


def _mlp_from_bank(bank: ClassifierBank, slot: int) -> PerceptualMLP:
    model = PerceptualMLP(bank.config.layer_sizes)
    model.load_state_dict(bank.mlp_state_dict(slot))
    return model


def _box_data(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    x = rng.random((n, 10))
    y = np.all((x[:, :3] > 0.3) & (x[:, :3] < 0.8), axis=1).astype(np.float64)
    return x, y


def test_config_defaults_and_validation() -> None:
    cfg = ClassifierConfig()
    assert cfg.layer_sizes == (10, 128, 64, 32, 1)
    assert cfg.n_params == 11777
    assert cfg.eps == 1e-7
    with pytest.raises(ClassifierConfigError, match="epochs"):
        ClassifierConfig(epochs=0)
    with pytest.raises(ClassifierConfigError, match="beta2"):
        ClassifierConfig(beta2=1.0)
    with pytest.raises(ClassifierConfigError, match="layer_sizes"):
        ClassifierConfig(layer_sizes=(10, 5, 2))
    with pytest.raises(ClassifierConfigError, match="learning_rate"):
        ClassifierConfig(learning_rate=-1.0)
    assert ClassifierConfig.from_dict(cfg.to_dict()) == cfg


def test_allocate_glorot_uniform_zero_bias_and_growth() -> None:
    bank = ClassifierBank(initial_capacity=2)
    rng = np.random.default_rng(0)
    slots = [bank.allocate(rng) for _ in range(5)]
    assert slots == [0, 1, 2, 3, 4]
    assert bank.capacity == 8
    state = bank.mlp_state_dict(3)
    for index, (fan_in, fan_out) in enumerate([(10, 128), (128, 64), (64, 32), (32, 1)]):
        weight = state[f"layers.{index}.weight"].numpy()
        limit = np.sqrt(6.0 / (fan_in + fan_out))
        assert weight.shape == (fan_out, fan_in)
        assert np.abs(weight).max() <= limit
        assert np.abs(weight).max() > 0.8 * limit  # spread over the whole range, not a tiny init
        assert np.all(state[f"layers.{index}.bias"].numpy() == 0.0)
    # growth keeps earlier slots: slot 0 still equals a fresh draw with the same seed
    again = ClassifierBank()
    again.allocate(np.random.default_rng(0))
    np.testing.assert_array_equal(again.mlp_state_dict(0)["layers.0.weight"], bank.mlp_state_dict(0)["layers.0.weight"])


def test_prob_all_and_prob_match_perceptual_mlp() -> None:
    rng = np.random.default_rng(1)
    bank = ClassifierBank(initial_capacity=4)
    for _ in range(7):  # crosses a capacity doubling
        bank.allocate(rng)
    x_train, y_train = _box_data(rng, 120)
    bank.train(2, x_train, y_train, rng)  # make one slot non-trivial
    points = rng.random((33, 10))
    expected = []
    for slot in range(bank.n):
        model = _mlp_from_bank(bank, slot)
        with torch.no_grad():
            expected.append(model(torch.from_numpy(points.astype(np.float32))).numpy())
        np.testing.assert_allclose(bank.prob(slot, points), expected[-1], atol=2e-6)
    for row in range(5):
        np.testing.assert_allclose(bank.prob_all(points[row]), [e[row] for e in expected], atol=2e-6)
        assert bank.prob_all(points[row]).shape == (7,)


def _torch_model_and_optimizer(bank: ClassifierBank, slot: int) -> tuple[PerceptualMLP, torch.optim.Adam]:
    model = _mlp_from_bank(bank, slot)
    cfg = bank.config
    optimizer = torch.optim.Adam(model.parameters(), lr=cfg.learning_rate, betas=(cfg.beta1, cfg.beta2),
                                 eps=cfg.eps)
    return model, optimizer


def _torch_step(model: PerceptualMLP, optimizer: torch.optim.Adam, xb: np.ndarray, yb: np.ndarray,
                wb: np.ndarray) -> None:
    optimizer.zero_grad()
    logits = model.logits(torch.from_numpy(xb.astype(np.float32)))
    loss = torch.nn.functional.binary_cross_entropy_with_logits(
        logits, torch.from_numpy(yb.astype(np.float32)), weight=torch.from_numpy(wb.astype(np.float32)))
    loss.backward()  # type: ignore[no-untyped-call]
    optimizer.step()


def _max_weight_difference(bank: ClassifierBank, slot: int, model: PerceptualMLP) -> float:
    ours = bank.mlp_state_dict(slot)
    return max(float((ours[k] - v.detach()).abs().max()) for k, v in model.state_dict().items())


def test_one_training_step_matches_torch_autograd_and_adam() -> None:
    rng = np.random.default_rng(2)
    bank = ClassifierBank(ClassifierConfig(epochs=1))  # one epoch of one batch of 50: one Adam step
    slot = bank.allocate(rng)
    model, optimizer = _torch_model_and_optimizer(bank, slot)
    x, y = _box_data(rng, 50)
    n_pos = y.sum()
    w = np.where(y > 0.5, 50 / (2 * n_pos), 50 / (2 * (50 - n_pos)))
    before = bank.mlp_state_dict(slot)["layers.0.weight"].clone()
    bank.train(slot, x, y, rng)
    assert bank.steps(slot) == 1
    _torch_step(model, optimizer, x, y, w)
    assert float((bank.mlp_state_dict(slot)["layers.0.weight"] - before).abs().max()) > 5e-4  # it moved ~lr
    assert _max_weight_difference(bank, slot, model) < 1e-6
    # Adam moments agree too
    first_weight: torch.Tensor = model.layers[0].weight  # type: ignore[assignment]
    m_torch = optimizer.state[first_weight]["exp_avg"].numpy().T
    m_ours = bank.state_dict()["adam_m"][slot, : 10 * 128].numpy().reshape(10, 128)
    np.testing.assert_allclose(m_ours, m_torch, atol=1e-7)


def test_full_training_call_matches_torch_on_identical_batches() -> None:
    """Replays ``train``'s own shuffles in torch: 3 epochs of a 130-point window (batches 50, 50, 30)."""
    cfg = ClassifierConfig(epochs=3)
    bank = ClassifierBank(cfg)
    rng = np.random.default_rng(3)
    slot = bank.allocate(rng)
    model, optimizer = _torch_model_and_optimizer(bank, slot)
    x, y = _box_data(rng, 130)
    for _call in range(2):  # second call checks the warm start (Adam state persists)
        state = rng.bit_generator.state
        assert bank.train(slot, x, y, rng) == 3
        replay = np.random.default_rng()
        replay.bit_generator.state = state
        order = np.argsort(replay.random((3, 130)), axis=1)
        n_pos = y.sum()
        w = np.where(y > 0.5, 130 / (2 * n_pos), 130 / (2 * (130 - n_pos)))
        for epoch in range(3):
            for start in range(0, 130, 50):
                idx = order[epoch, start:start + 50]
                _torch_step(model, optimizer, x[idx], y[idx], w[idx])
    assert bank.steps(slot) == 2 * 3 * 3
    assert _max_weight_difference(bank, slot, model) < 1e-5
    with torch.no_grad():
        torch_logits = model.logits(torch.from_numpy(x.astype(np.float32))).numpy()
    np.testing.assert_allclose(bank.logits(slot, x), torch_logits, atol=1e-5)


def test_training_learns_a_box_and_class_absent_weight() -> None:
    rng = np.random.default_rng(4)
    bank = ClassifierBank()
    slot = bank.allocate(rng)
    x, y = _box_data(rng, 400)
    for _ in range(3):
        bank.train(slot, x, y, rng)
    x_test, y_test = _box_data(rng, 2000)
    accuracy = np.mean((bank.prob(slot, x_test) > 0.5) == (y_test > 0.5))
    assert accuracy > 0.9
    # only positives: weight N/(2N) = 0.5, the model is pushed towards 1 everywhere
    only_pos = bank.allocate(rng)
    bank.train(only_pos, x[:60], np.ones(60), rng)
    assert bank.prob(only_pos, x_test).mean() > 0.9


def test_early_stopping_stops_once_no_sample_triggers() -> None:
    rng = np.random.default_rng(5)
    bank = ClassifierBank(ClassifierConfig(early_stopping=True))
    slot = bank.allocate(rng)
    x = rng.random((400, 10))
    x = x[np.abs(x[:, 0] - 0.5) > 0.15][:200]  # a separable half-space with a gap at the boundary
    y = (x[:, 0] > 0.5).astype(float)
    runs = [bank.train(slot, x, y, rng) for _ in range(3)]
    assert runs[0] < 50 and runs[-1] <= runs[0]
    p = bank.prob(slot, x)
    assert np.all(np.abs(np.where(y > 0.5, 1.0, -1.0) - (2 * p - 1)) <= 0.4)


def test_save_load_round_trip_is_exact(tmp_path: Path) -> None:
    rng = np.random.default_rng(6)
    bank = ClassifierBank(initial_capacity=2)
    for _ in range(3):
        bank.allocate(rng)
    x, y = _box_data(rng, 90)
    bank.train(1, x, y, rng)
    path = tmp_path / "classifiers.pt"
    bank.save(path)
    loaded = ClassifierBank()
    loaded.load(path)
    assert loaded.n == 3 and loaded.capacity == bank.capacity and loaded.steps(1) == bank.steps(1)
    point = rng.random(10)
    np.testing.assert_array_equal(loaded.prob_all(point), bank.prob_all(point))
    # identical future training from identical rng states
    rng_a, rng_b = np.random.default_rng(9), np.random.default_rng(9)
    bank.train(1, x, y, rng_a)
    loaded.train(1, x, y, rng_b)
    np.testing.assert_array_equal(loaded.prob(1, x), bank.prob(1, x))
    # the file's per-slot weights load into the torch module
    raw = torch.load(path, weights_only=True)
    model = PerceptualMLP()
    model.load_state_dict(raw["mlp"][2])
    with torch.no_grad():
        np.testing.assert_allclose(model(torch.from_numpy(x.astype(np.float32))).numpy(), bank.prob(2, x),
                                   atol=2e-6)
    with pytest.raises(ValueError, match="config mismatch"):
        ClassifierBank(ClassifierConfig(epochs=7)).load(path)


def test_classifier_benchmarks_run_and_report() -> None:
    from twin.cli.bench.mind import bench_containment, bench_eval_one_point, bench_train_call

    for timing in (bench_eval_one_point(n_classes=5, repeats=20), bench_train_call(n_points=60, repeats=2),
                   bench_containment(n_points=64, repeats=3)):
        assert 0.0 < timing.q1_ms <= timing.median_ms <= timing.q3_ms
        assert timing.budget_ms is not None and "median" in str(timing)


def test_the_torch_module_is_importable_from_its_old_place_too() -> None:
    from architecture import classifier, torch_mlp

    assert classifier.PerceptualMLP is torch_mlp.PerceptualMLP
    with pytest.raises(AttributeError, match="no attribute 'Perceptual'"):
        _ = classifier.Perceptual
