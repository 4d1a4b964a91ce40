"""``emdb run --robot zenoh:ENDPOINT``: the run's world on a body served by another process, and its failures.

A lost link stops the run with one message saying where its checkpoint is (the run folder holds the last
trial-end checkpoint) and how to continue once the server is back (``--resume``).
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, Final

import numpy as np

from skills.errors import DriverDisconnected, DriverTimeout, SkillsConfigError
from skills.wire.session import Credentials, TlsFiles, endpoint_host
from skills.zenoh_driver import ZenohDriverConfig
from twin.errors import ConfigError
from twin.world.base import World
from twin.world.config import WorldConfig

ROBOT_SCHEME: Final[str] = "zenoh:"


def parse_robot(robot: str, world: str = "twin") -> str:
    """The endpoint of ``zenoh:ENDPOINT``.

    Raises:
        ConfigError: another scheme, a malformed endpoint, or a world other than ``twin``.
    """
    if not robot.startswith(ROBOT_SCHEME):
        raise ConfigError(f"robot={robot!r}: expected zenoh:ENDPOINT, e.g. zenoh:tcp/127.0.0.1:7447")
    endpoint = robot[len(ROBOT_SCHEME):]
    try:
        endpoint_host(endpoint)
    except ValueError as error:
        raise ConfigError(f"robot={robot!r}: {error}") from error
    if world != "twin":
        raise ConfigError(f"robot={robot!r} runs the twin's task on a served body: world must be twin, not {world!r}")
    return endpoint


def robot_world_maker(robot: str, connect_timeout_s: float = 10.0, credentials_file: str = "",
                      tls_ca: str = "") -> Callable[[str, WorldConfig, np.random.Generator], World]:
    """A world maker for :func:`twin.experiment.runs.execute_run` that connects to the served body.

    Args:
        robot: ``zenoh:ENDPOINT``.
        connect_timeout_s: how long a connect waits.
        credentials_file: ``user:password`` file for an endpoint that authenticates ("" none).
        tls_ca: certificate authority to trust on a ``tls/`` endpoint ("" none).

    Raises:
        ConfigError: a bad robot, credentials file or CA file (one line naming it).
    """
    endpoint = parse_robot(robot)
    try:
        credentials = Credentials.from_file(credentials_file) if credentials_file else Credentials()
        tls = TlsFiles(root_ca=tls_ca)
    except SkillsConfigError as error:
        raise ConfigError(str(error)) from error
    driver_config = ZenohDriverConfig(endpoint=endpoint, credentials=credentials, tls=tls)

    def make(name: str, config: WorldConfig, rng: np.random.Generator) -> World:
        from twin.wire.remote_world import WireWorld

        parse_robot(robot, name)
        return WireWorld(config, rng, driver_config=driver_config, connect_timeout_s=connect_timeout_s)

    return make


def run_on_robot(config: Any, run: Callable[[Any], Any], report: Callable[[Any], int]) -> int:
    """Runs ``run(config)``: no body at the endpoint is one line on stderr and exit code 1 (like any bad input);
    a link lost mid-run is one line and exit code 3."""
    try:
        return report(run(config))
    except DriverTimeout as error:
        print(f"emdb run: {error}", file=sys.stderr)
        return 1
    except DriverDisconnected as error:
        folder = config.resume or config.out or "the run folder"
        print(f"emdb run: {error}; stopped with the checkpoint of the last finished trial in {folder}; "
              f"continue with: emdb run --resume {Path(folder)} --robot {config.robot}", file=sys.stderr)
        return 3
