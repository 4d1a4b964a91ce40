"""Link faults without a server: connect fails in one line naming the endpoint, within its timeout."""

from __future__ import annotations

import socket
import threading
import time

import pytest

from skills.errors import DriverDisconnected, DriverTimeout
from skills.zenoh_driver import ZenohDriver, ZenohDriverConfig
from tests.twin.wire.served import free_port

pytest.importorskip("zenoh")


def test_connect_to_nobody_fails_in_one_line_naming_the_endpoint() -> None:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    driver = ZenohDriver(ZenohDriverConfig(endpoint=endpoint))
    start = time.monotonic()
    with pytest.raises(DriverTimeout) as caught:
        driver.connect(timeout_s=1.0)
    assert time.monotonic() - start < 3.0
    message = str(caught.value)
    assert endpoint in message and "\n" not in message
    assert not driver.is_connected
    with pytest.raises(DriverDisconnected, match=endpoint):
        driver.joint_state()


def test_connect_to_a_silent_listener_times_out() -> None:
    """A TCP port that accepts and never speaks Zenoh (a hung process) fails connect within the timeout."""
    listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    listener.bind(("127.0.0.1", 0))
    listener.listen(4)
    accepted: list[socket.socket] = []
    threading.Thread(target=lambda: accepted.append(listener.accept()[0]), daemon=True).start()
    endpoint = f"tcp/127.0.0.1:{listener.getsockname()[1]}"
    driver = ZenohDriver(ZenohDriverConfig(endpoint=endpoint))
    start = time.monotonic()
    try:
        with pytest.raises(DriverTimeout, match=endpoint):
            driver.connect(timeout_s=1.5)
        assert time.monotonic() - start < 5.0
    finally:
        for connection in accepted:
            connection.close()
        listener.close()
