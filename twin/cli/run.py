"""``emdb run``: one run of the architecture on a world (or ``--resume`` of a stopped one), optionally with a bag."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from architecture.checkpoint import read_loop
from architecture.config import CONDITION_NAMES
from architecture.errors import ArchitectureError
from architecture.events import RunObserver
from architecture.interrupts import exit_code, ignore_stop_signals, signal_name, signum_of
from architecture.run import RunResult
from architecture.run_files import DONE_FILE, MEMORY_DIR, has_checkpoint
from twin.cli.failures import interrupted_line, is_disk_full, os_error_line
from twin.cli.progress import Progress
from twin.env.factory import WORLD_NAMES
from twin.errors import ConfigError
from twin.experiment.run_folder import read_trials
from twin.experiment.runs import RunSpec, check_resume_flags, execute_run, resolve_condition
from twin.world.base import World
from twin.world.config import LAYOUT_NAMES

LAST_TRIALS = 100  # trials summarised when a run ends (the paper's final window is the last 100 of 750)
DEFAULT_VIEW = "127.0.0.1:8765"  # where --view listens without a value (logs.live.DEFAULT_HOST/DEFAULT_PORT)


@dataclass(frozen=True)
class RunCommandConfig:
    """Arguments of ``emdb run``: the run's fields (see :class:`twin.experiment.runs.RunSpec`) and the CLI's own.

    Attributes:
        condition, seed, trials, out, resume, world, max_iterations, memory, extend, layout, restart_curriculum,
            overwrite: as :class:`RunSpec`.
        progress: show progress (a bar on a terminal, sparse lines otherwise).
        bag: record the run as one ROS 2 bag in this folder, split into files ("" = no bag; see ``logs.recorder``).
        bag_storage: bag storage, ``mcap`` (zstd chunks) or ``sqlite3``.
        bag_segment_trials: start a new file of the bag every this many trials (0 = never by trials).
        bag_version: rosbag2 metadata version, 8 (ROS 2 Humble and later read it) or 9 (Jazzy and later).
        camera_rate_hz: head-camera images per simulated second in a twin bag (0 = no camera).
        robot: ``zenoh:ENDPOINT`` runs the mind and skills here against the twin (or robot) served there
            (``emdb serve``; world ``twin``); "" = the world in this process.
        robot_credentials: a file whose first line is ``user:password``, presented to the robot's Zenoh
            endpoint (``emdb serve --auth-dictionary``, or the bridge's); "" = none.
        robot_tls_ca: the certificate authority to trust on a ``tls/`` robot endpoint; "" = none.
        view: serve the run's topics live over the Foxglove WebSocket protocol at ``HOST:PORT`` (``logs.live``;
            "" = no live view).
    """

    condition: str = "full"
    seed: int = 0
    trials: int = 750
    out: str = ""
    resume: str = ""
    world: str = "discrete"
    max_iterations: int | None = None
    memory: str = ""
    extend: bool = False
    layout: str = ""
    restart_curriculum: bool = False
    progress: bool = True
    bag: str = ""
    bag_storage: str = "mcap"
    bag_segment_trials: int = 10
    bag_version: int = 8
    camera_rate_hz: float = 0.1
    robot: str = ""
    robot_credentials: str = ""
    robot_tls_ca: str = ""
    view: str = ""
    overwrite: bool = False

    @property
    def spec(self) -> RunSpec:
        """The run itself (validated when built)."""
        return RunSpec(condition=self.condition, seed=self.seed, trials=self.trials, out=self.out,
                       resume=self.resume, world=self.world, max_iterations=self.max_iterations, memory=self.memory,
                       extend=self.extend, layout=self.layout, restart_curriculum=self.restart_curriculum,
                       overwrite=self.overwrite)

    def __post_init__(self) -> None:
        _ = self.spec
        if self.view:
            from logs.live import ViewEndpoint

            ViewEndpoint.parse(self.view)
        if self.robot:
            from twin.wire.robot import parse_robot

            parse_robot(self.robot, self.world)
        if (self.robot_credentials or self.robot_tls_ca) and not self.robot:
            raise ConfigError("--robot-credentials and --robot-tls-ca need --robot zenoh:ENDPOINT")


def _observers_for(config: RunCommandConfig, view: Any = None) -> Any:
    """The run's observers: a recorder when ``config.bag`` is set or a live ``view`` is given (it also records a
    twin's frames; it writes the bag when there is one and hands every message to the view)."""
    if not config.bag and view is None:
        return None

    def make(world: World) -> Sequence[RunObserver]:
        from logs.attach import recorder_for
        from logs.recorder import RecorderConfig

        return [recorder_for(config.bag or None, world, RecorderConfig(storage=config.bag_storage,
                                                                       segment_trials=config.bag_segment_trials,
                                                                       bag_version=config.bag_version,
                                                                       camera_rate_hz=config.camera_rate_hz),
                             view)]

    return make


def run_command(config: RunCommandConfig) -> RunResult:
    """Runs (or resumes) one run as ``config`` says, with progress, observers and the live view, and returns how
    it ended (the view stops when the run ends)."""
    if not config.view:
        return _run(config, None)
    import sys

    from logs.live import LiveView, ViewEndpoint

    view = LiveView(ViewEndpoint.parse(config.view))
    print(f"live view: ws://{view.endpoint.host}:{view.port} (Foxglove: Open connection, Foxglove WebSocket)",
          file=sys.stderr, flush=True)
    try:
        return _run(config, view)
    finally:
        view.close()


def _run(config: RunCommandConfig, view: Any) -> RunResult:
    spec = config.spec
    label = f"resume {Path(spec.resume).name}" if spec.resume else f"{Path(spec.condition).stem} seed {spec.seed}"
    if config.robot:
        from twin.wire.robot import robot_world_maker

        maker = robot_world_maker(config.robot, credentials_file=config.robot_credentials,
                                  tls_ca=config.robot_tls_ca)
        with Progress(label, enabled=config.progress) as progress:
            return execute_run(spec, _observers_for(config, view), progress.update, maker)
    with Progress(label, enabled=config.progress) as progress:
        return execute_run(spec, _observers_for(config, view), progress.update)


#: The flags of a new run that a resume takes from the run folder instead (each defaults to None when not given).
RUN_FLAGS = ("condition", "seed", "out", "world", "layout", "memory", "max_iterations")


def config_from_args(args: argparse.Namespace) -> RunCommandConfig:
    """Converts the parsed arguments into a :class:`RunCommandConfig`.

    Raises:
        ConfigError: with ``--resume``, a run flag (``--condition``, ``--seed``, ...) that conflicts with the run.
    """
    defaults = RunCommandConfig()
    given = {name: getattr(args, name) for name in RUN_FLAGS if getattr(args, name) is not None}
    if args.restart_curriculum:
        given["restart_curriculum"] = True
    if args.overwrite:
        given["overwrite"] = True
    if args.resume:
        check_resume_flags(args.resume, given)
    values = {name: given.get(name, getattr(defaults, name)) for name in RUN_FLAGS}
    trials = args.trials if args.trials is not None else RunSpec().trials
    return RunCommandConfig(condition=values["condition"], seed=values["seed"], trials=trials, out=values["out"],
                            resume=args.resume or "", world="twin" if args.robot else values["world"],
                            max_iterations=values["max_iterations"],
                            memory=values["memory"], extend=bool(args.resume) and args.trials is not None,
                            layout=values["layout"], restart_curriculum=args.restart_curriculum,
                            overwrite=args.overwrite,
                            progress=args.progress, bag=args.bag or "", bag_storage=args.bag_storage,
                            bag_segment_trials=args.bag_segment_trials, bag_version=args.bag_version,
                            camera_rate_hz=args.camera_rate, robot=args.robot or "", view=args.view or "",
                            robot_credentials=args.robot_credentials or "", robot_tls_ca=args.robot_tls_ca or "")


def _run_dir_of(config: RunCommandConfig) -> Path:
    """The run folder ``config`` writes (as :attr:`architecture.run.RunConfig.run_dir` names it)."""
    if config.resume or config.out:
        return Path(config.resume or config.out)
    name = config.condition if config.condition in CONDITION_NAMES else resolve_condition(config.condition).name
    return Path("runs") / f"{name}_seed{config.seed}"


def _saved_state(run_dir: Path) -> str:
    """What the run folder holds now, for the message of a stopped run (only what is on disk)."""
    if (run_dir / DONE_FILE).is_file():
        return f"{run_dir} holds the complete run"
    if has_checkpoint(run_dir / MEMORY_DIR):
        try:
            trials = f" (trial {int(read_loop(run_dir / MEMORY_DIR)['agent']['trial'])})"
        except (ArchitectureError, OSError, ValueError, KeyError):
            trials = ""
        return f"{run_dir} keeps its last checkpoint{trials}: continue with emdb run --resume {run_dir}"
    return f"no checkpoint was written to {run_dir} yet: nothing to resume, start the run again"


def _main(args: argparse.Namespace) -> int:
    config = config_from_args(args)
    run_dir = _run_dir_of(config)
    try:
        if config.robot:
            from twin.wire.robot import run_on_robot

            return run_on_robot(config, run_command, _report)
        return _report(run_command(config))
    except KeyboardInterrupt as error:  # a second stop signal, or one before the run loop took over
        ignore_stop_signals()
        print(f"emdb run: {interrupted_line(signum_of(error), _saved_state(run_dir))}", file=sys.stderr)
        return exit_code(signum_of(error))
    except OSError as error:
        if not is_disk_full(error):
            raise
        print(f"emdb run: {os_error_line(error)}; {_saved_state(run_dir)}", file=sys.stderr)
        return 1


def _report(result: RunResult) -> int:
    """Prints how the run ended; returns 0 for a run that ended by itself, 128 + the signal for a stopped one."""
    if result.done:
        state = "done"
    elif result.stop_signal is not None:
        state = f"interrupted by {signal_name(result.stop_signal)} (resume with --resume {result.run_dir})"
    else:
        state = "interrupted (resume with --resume)" if result.interrupted else "stopped"
    print(f"{result.run_dir}: {result.trials} trials, {result.iterations} iterations, {state}")
    trials_file = Path(result.run_dir) / "trials.csv"
    if trials_file.exists():
        iterations = read_trials(trials_file)[0]
        if iterations.size:
            last = iterations[-LAST_TRIALS:]
            print(f"mean iterations per trial over the last {last.size} trials: {last.mean():.2f}")
    return 0 if result.stop_signal is None else exit_code(result.stop_signal)


def register(subparsers: Any) -> None:
    """Adds the ``run`` subcommand."""
    defaults = RunCommandConfig()
    parser = subparsers.add_parser(
        "run", help="run the architecture on a world (one condition, one seed)",
        description="Runs one condition until --trials trials, writing a run folder (config.json, trials.csv, "
                    "iterations.csv, memory.json, events.jsonl, memory/). Ctrl-C checkpoints; --resume continues "
                    "(with --trials N above the run's target it extends the run).")
    parser.add_argument("--condition", default=None,
                        help=f"{', '.join(CONDITION_NAMES)} or a condition TOML file (default: {defaults.condition})")
    parser.add_argument("--seed", type=int, default=None, help=f"run seed (default: {defaults.seed})")
    parser.add_argument("--trials", type=int, default=None,
                        help=f"trial target (default: {defaults.trials}; with --resume: the run's own)")
    parser.add_argument("--out", default=None,
                        help="run folder (default: runs/<condition>_seed<N>); one that holds a run is refused")
    parser.add_argument("--overwrite", action="store_true",
                        help="start anew in --out even when it holds a run (that run's files are deleted)")
    parser.add_argument("--resume", default="", metavar="RUN_DIR",
                        help="continue the run in RUN_DIR (as it was made: --condition, --seed, ... that differ "
                             "from the run's are refused)")
    parser.add_argument("--world", choices=WORLD_NAMES, default=None,
                        help=f"world (default: {defaults.world})")
    parser.add_argument("--max-iterations", type=int, default=None, help="iteration cap (default: none)")
    parser.add_argument("--memory", default=None, metavar="DIR",
                        help="start from the memory/ folder DIR (or a run folder) on this world; the run "
                             "continues at the memory's iteration count and curriculum stage, trials counted afresh")
    parser.add_argument("--restart-curriculum", action="store_true",
                        help="with --memory: start the curriculum (iteration count) over instead")
    parser.add_argument("--layout", choices=LAYOUT_NAMES, default=None,
                        help="the world's layout: reference (the paper's) or twin (the twin's reachable layout "
                             "and reset sampling); default: the condition file's [world] layout_name, else "
                             "reference for discrete, twin for the twins")
    parser.add_argument("--no-progress", dest="progress", action="store_false", help="hide the progress display")
    parser.add_argument("--bag", default="", metavar="PATH",
                        help="record the run as one ROS 2 bag PATH (a folder that must not exist), split into "
                             "files PATH/<name>_<i>.mcap listed by PATH/metadata.yaml (default: no bag)")
    parser.add_argument("--bag-storage", choices=("mcap", "sqlite3"), default=defaults.bag_storage,
                        help="bag storage (default: %(default)s, zstd chunk compression)")
    parser.add_argument("--bag-segment-trials", type=int, default=defaults.bag_segment_trials,
                        help="new file of the bag every N trials, 0 = never (default: %(default)s)")
    parser.add_argument("--bag-version", type=int, choices=(8, 9), default=defaults.bag_version,
                        help="rosbag2 metadata version: 8 is read by ROS 2 Humble and later, 9 by Jazzy and "
                             "later (default: %(default)s)")
    parser.add_argument("--camera-rate", type=float, default=defaults.camera_rate_hz, metavar="HZ",
                        help="head-camera images per simulated second in a twin bag, 0 = no camera "
                             "(default: %(default)s)")
    parser.add_argument("--view", nargs="?", const=f"{DEFAULT_VIEW}", default="", metavar="HOST:PORT",
                        help="serve the run's topics live over the Foxglove WebSocket protocol (open "
                             f"ws://HOST:PORT in Foxglove); without a value {DEFAULT_VIEW} (loopback); needs "
                             "foxglove-sdk (pip install 'emdb-twin[view]')")
    parser.add_argument("--robot", default="", metavar="zenoh:ENDPOINT",
                        help="run the mind and skills here against the body served at ENDPOINT by `emdb serve` "
                             "(or a TIAGo++ behind zenoh-bridge-ros2dds); world twin")
    parser.add_argument("--robot-credentials", default="", metavar="FILE",
                        help="file whose first line is user:password, for a robot endpoint that authenticates "
                             "(emdb serve --auth-dictionary)")
    parser.add_argument("--robot-tls-ca", default="", metavar="PEM",
                        help="certificate authority to trust on a tls/ robot endpoint")
    parser.set_defaults(func=_main)
