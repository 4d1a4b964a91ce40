"""``emdb serve``: the PyBullet twin as a ROS 2 robot process on Zenoh (see :mod:`twin.wire.server`)."""

from __future__ import annotations

import argparse
import signal
import threading
from typing import Any

from skills.wire.session import DEFAULT_ENDPOINT, Credentials, TlsFiles


def _main(args: argparse.Namespace) -> int:
    from twin.sim.config import TwinConfig  # imports pybullet and zenoh: only for this command
    from twin.sim.embodied import EmbodiedWorld
    from twin.wire.server import RobotServer, ServeConfig
    from twin.world.config import WorldConfig

    config = ServeConfig(listen=args.listen, clock=args.clock,
                         credentials=Credentials(dictionary_file=args.auth_dictionary or ""),
                         tls=TlsFiles(certificate=args.tls_certificate or "", private_key=args.tls_key or ""))
    world = EmbodiedWorld(WorldConfig(), twin_config=TwinConfig(gui=args.world == "twin-gui"))
    server = RobotServer(world, config)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    try:
        server.start()
        print(f"emdb serve: the twin is listening on {config.listen} ({config.clock} clock); Ctrl-C stops",
              flush=True)
        server.serve(stop)
    finally:
        server.close()
        world.close()
        if server.stats:
            print(f"emdb serve: {dict(server.stats)}", flush=True)
    return 0


def register(subparsers: Any) -> None:
    """Adds ``emdb serve``."""
    parser = subparsers.add_parser(
        "serve", help="serve the PyBullet twin as a ROS 2 robot on Zenoh (for emdb run --robot zenoh:...)",
        description="Serves the twin's body on Zenoh keys laid out as zenoh-bridge-ros2dds lays out a ROS 2 "
                    "robot's topics (CDR payloads). Listens on loopback by default; a non-loopback --listen "
                    "needs --auth-dictionary (or a tls/ endpoint).")
    parser.add_argument("--world", choices=("twin", "twin-gui"), default="twin", help="body to serve (default twin)")
    parser.add_argument("--listen", default=DEFAULT_ENDPOINT, metavar="ENDPOINT",
                        help="Zenoh endpoint to listen on (default: %(default)s)")
    parser.add_argument("--clock", choices=("lockstep", "realtime"), default="lockstep",
                        help="lockstep: time advances with the client's steps (reproducible); realtime: wall "
                             "clock pace (default: %(default)s)")
    parser.add_argument("--auth-dictionary", default="", metavar="FILE",
                        help="Zenoh user/password dictionary (user:password lines) peers must match")
    parser.add_argument("--tls-certificate", default="", metavar="PEM",
                        help="certificate of a tls/ listen endpoint (with --tls-key)")
    parser.add_argument("--tls-key", default="", metavar="PEM", help="private key of --tls-certificate")
    parser.set_defaults(func=_main)
