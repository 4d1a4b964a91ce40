"""Shared fixtures (the builders they use are in :mod:`tests.helpers`)."""

from __future__ import annotations

from architecture.runtime import configure_process

configure_process()  # before numpy loads (below): one thread, the pinned BLAS kernel

import pytest  # noqa: E402

from tests.helpers import make_world  # noqa: E402
from twin.world.discrete import DiscreteEventWorld  # noqa: E402

#: Driver factories the conformance suite runs against when no ``--driver`` is given.
DEFAULT_DRIVERS = ("twin.sim.conformance:factory", "skills.fake_driver:factory")


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--driver", action="append", default=[], metavar="package.module:factory",
                     help="driver factory for tests/conformance (repeatable; default: the twin and the fake)")


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    if "driver_spec" in metafunc.fixturenames:
        specs = metafunc.config.getoption("--driver") or list(DEFAULT_DRIVERS)
        metafunc.parametrize("driver_spec", specs, scope="module")


@pytest.fixture
def world() -> DiscreteEventWorld:
    return make_world()
