"""The transfer measurement's plan (``benchmarks/transfer.py``): every memory comes from an earlier wave."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

SCRIPT = Path(__file__).resolve().parents[3] / "benchmarks" / "transfer.py"


def _load() -> ModuleType:
    spec = importlib.util.spec_from_file_location("transfer_benchmark", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def test_plan_orders_memories_before_their_transfers(tmp_path: Path) -> None:
    transfer = _load()
    waves = transfer.plan([0, 1], 750, 100, [0], tmp_path)
    seen: set[str] = set()
    for wave in waves:
        for planned in wave:
            assert not planned.after or planned.after in seen, planned.name
        seen |= {p.name for p in wave}
    runs = [p for wave in waves for p in wave]
    assert len({p.name for p in runs}) == len(runs)
    assert len({(p.spec.world, p.spec.seed, p.spec.layout, p.after) for p in runs}) == len(runs)
    by_name = {p.name: p for p in runs}
    assert by_name["discrete-twin_seed1"].spec.layout == "twin" and by_name["discrete-twin_seed1"].spec.trials == 750
    target = by_name["twin-from-discrete-twin_seed1"]
    assert target.spec.world == "twin" and target.spec.trials == 100 and target.after == "discrete-twin_seed1"
    assert {p.arm for p in runs if p.arm} == set(transfer.ARMS) - {"fresh discrete-twin"}
