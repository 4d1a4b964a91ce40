"""Fixtures shared by the wire tests."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from tests.twin.wire.served import Served, start_server


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Served]:
    """One lockstep ``emdb serve`` per test module (a module may define its own ``served`` to serve otherwise)."""
    server = start_server(tmp_path_factory.mktemp("serve") / "serve.log")
    yield server
    server.stop()
