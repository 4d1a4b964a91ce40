"""``emdb snapshot``: renders PNG images of the PyBullet twin's scene headless."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any


def _main(args: argparse.Namespace) -> int:
    from twin.sim.snapshot import SnapshotConfig, take_snapshots  # imports pybullet: only for this command

    config = SnapshotConfig(out=Path(args.out), seed=args.seed, policies=tuple(args.policy), width=args.width,
                            height=args.height, gui=args.gui)
    snapshot = take_snapshots(config)
    print(f"seed {snapshot.seed}")
    failed = False
    for policy, success, reason in snapshot.outcomes:
        print(f"{policy}: {'ok' if success else 'failed: ' + reason}")
        failed = failed or not success
    for path in snapshot.files:
        print(path)
    return 1 if failed else 0


def register(subparsers: Any) -> None:
    """Adds ``emdb snapshot``."""
    parser = subparsers.add_parser("snapshot", help="render PNG images of the PyBullet twin's scene (headless)")
    parser.add_argument("--out", required=True, help="folder for the PNG files")
    parser.add_argument("--seed", type=int, default=None,
                        help="seed of the reset layout (default: the first seed whose layout has fruit on the table)")
    parser.add_argument("--policy", action="append", default=[],
                        help="a policy to execute before rendering (repeatable, e.g. --policy pick_fruit)")
    parser.add_argument("--width", type=int, default=800, help="image width in pixels (default 800)")
    parser.add_argument("--height", type=int, default=600, help="image height in pixels (default 600)")
    parser.add_argument("--gui", action="store_true", help="also open the PyBullet window (needs a display)")
    parser.set_defaults(func=_main)
