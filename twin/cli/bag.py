"""``emdb inspect``, ``emdb plot`` and ``emdb replay``: reading ROS 2 bags written by ``emdb run --bag``."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any


def _inspect(args: argparse.Namespace) -> int:
    from logs.inspect import describe_bag
    from logs.reader import verify_bag

    info = verify_bag(Path(args.bag))  # every chunk read and every message decoded first
    print(describe_bag(info))
    if args.urdf:
        from logs.inspect import robot_description_of

        Path(args.urdf).write_text(robot_description_of(info), encoding="utf-8")
        print(f"wrote {args.urdf}")
    return 0


def _plot(args: argparse.Namespace) -> int:
    from logs.plot import PlotConfig, plot_bag

    out = plot_bag(PlotConfig(bag=Path(args.bag), out=Path(args.out) if args.out else None))
    print(f"wrote {out}")
    return 0


def _replay(args: argparse.Namespace) -> int:
    if args.on is not None:
        from logs.rerun import RerunConfig, rerun_on_world
        from twin.env.factory import make_world

        report = rerun_on_world(RerunConfig(bag=Path(args.bag), world=args.on), make_world)
        print(report.describe())
        return 0
    from logs.replay import ReplayConfig, replay_bag

    summary = replay_bag(ReplayConfig(bag=Path(args.bag), speed=args.speed, gui=args.gui,
                                      frames_dir=Path(args.frames) if args.frames else None,
                                      video=Path(args.video) if args.video else None, fps=args.fps))
    print(f"replayed {summary.frames_applied} frames over {summary.bag_duration_s:.2f} s of bag time, "
          f"rendered {summary.frames_rendered}")
    for path in summary.files[-1:] if args.video else summary.files[:1]:
        print(f"wrote {path}{' ...' if not args.video and len(summary.files) > 1 else ''}")
    return 0


def register(subparsers: Any) -> None:
    """Adds the ``inspect``, ``plot`` and ``replay`` subcommands."""
    inspect = subparsers.add_parser(
        "inspect", help="check a bag (every chunk and message read) and print its topics, message counts, "
                        "duration and run metadata",
        description="Reads every closed file of a bag written by `emdb run --bag` (the folder, or one file; every "
                    "chunk decompressed, every message decoded: a damaged one is an error) and prints its topics, "
                    "message counts, bag-time duration, the run's condition, seed and config.")
    inspect.add_argument("bag", help="bag folder, or one .mcap/.db3 file of it")
    inspect.add_argument("--urdf", default=None, metavar="FILE",
                         help="also write the bag's /robot_description to FILE (for ROS 1 rviz, which reads the "
                              "robot_description parameter: rosparam set /robot_description -t FILE)")
    inspect.set_defaults(func=_inspect)

    plot = subparsers.add_parser(
        "plot", help="draw iterations per trial and activation traces from a bag",
        description="Draws iterations per trial and the goal, drive and policy activation traces from the "
                    "bag alone (matplotlib, headless).")
    plot.add_argument("bag", help="bag folder, or one .mcap/.db3 file of it")
    plot.add_argument("--out", default=None, help="PNG to write (default: <bag>_plot.png beside the bag)")
    plot.set_defaults(func=_plot)

    replay = subparsers.add_parser(
        "replay", help="replay a twin bag kinematically in PyBullet, or re-run its policies on a fresh twin",
        description="Kinematic replay: /joint_states pose the robot and /tf places fruits and fixtures, at "
                    "the recorded timing divided by --speed (as fast as possible when only rendering "
                    "headless). --on twin instead re-executes the recorded policy sequence on a fresh twin "
                    "seeded with the recorded seed and reports where the outcomes differ.")
    replay.add_argument("bag", help="bag folder, or one .mcap/.db3 file of it")
    replay.add_argument("--speed", type=float, default=1.0, help="playback speed factor (default: 1)")
    replay.add_argument("--gui", action="store_true", help="open a PyBullet window (needs a display)")
    replay.add_argument("--frames", default=None, metavar="DIR", help="write rendered PNG frames into DIR")
    replay.add_argument("--video", default=None, metavar="FILE", help="write an animated GIF of the frames")
    replay.add_argument("--fps", type=float, default=10.0,
                        help="rendered frames per second of bag time (default: 10)")
    replay.add_argument("--on", default=None, metavar="WORLD",
                        help="re-execute the recorded policies on a fresh WORLD (twin, or discrete) seeded with "
                             "the recorded seed, instead of a kinematic replay")
    replay.set_defaults(func=_replay)
