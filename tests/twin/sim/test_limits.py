"""Peak joint velocity and effort stay within the URDF limits over all eight skills (the twin)."""

from __future__ import annotations

import pytest

from twin.cli.bench.limits import SEQUENCE, bench_limits
from twin.world.policies import POLICY_NAMES


@pytest.mark.slow
def test_every_skill_stays_within_the_velocity_and_effort_limits() -> None:
    bench = bench_limits((0, 1, 2))
    assert set(SEQUENCE) == set(POLICY_NAMES)
    assert set(bench.executed) == set(POLICY_NAMES), dict(bench.executed)  # all eight skills ran
    for policy in POLICY_NAMES:
        assert bench.velocity_ratio[policy] <= 1.0, (policy, bench.worst_joint.get(policy),
                                                     bench.velocity_ratio[policy])
        assert bench.effort_ratio[policy] <= 1.0 + 1e-6, (policy, bench.effort_ratio[policy])
