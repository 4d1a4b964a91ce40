"""Shared fixtures (the builders they use are in :mod:`tests.helpers`)."""

from __future__ import annotations

import pytest

from architecture.runtime import configure_process
from tests.helpers import make_world
from twin.world.discrete import DiscreteEventWorld

configure_process()


@pytest.fixture
def world() -> DiscreteEventWorld:
    return make_world()
