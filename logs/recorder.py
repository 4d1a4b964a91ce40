"""The bag recorder: an observer of runs (and of the twin's physics frames) that writes one split ROS 2 bag.

Layout (:mod:`logs.bagfolder`): ``<bag>/<name>_0.mcap``, ``<bag>/<name>_1.mcap``, ... and one ``<bag>/metadata.yaml``
(metadata version 8 by default, which ROS 2 Humble and later read; 9 on request) listing every closed file, as
rosbag2 splits a bag, so ``ros2 bag info/play <bag>`` take the whole run. A new file starts after every
``segment_trials`` trials or ``segment_seconds`` of bag time, whichever comes first. The open file is written into a
staging folder ``<bag>/<name>_<i>/``; when it closes (rosbags writes its MCAP summary then) it moves into the bag and
``metadata.yaml`` is rewritten atomically, so a process killed mid-run loses only the open file. The run metadata is
in ``custom_data``, in each file's MCAP Metadata record ``emdb.run`` and on the latched ``/emdb/run_metadata`` topic
(see :mod:`logs.bagmeta`). Each file starts with ``/robot_description``, ``/tf_static`` and the run metadata
(offered transient local, depth 1) and the full scene (``/scene/markers``, and the same as ``foxglove_msgs/SceneUpdate``
on ``/scene/entities``), so every file also reads on its own. The robot with its meshes embedded (``/scene/robot``,
:mod:`logs.scene_update`, several MB) is written once per bag, at the start of the first file (of every file with
``robot_model_every_file``).

TF (as ``robot_state_publisher`` would publish it from the URDF on ``/robot_description``): ``world -> base_footprint``,
every moving joint parent -> child, fruits and the scale on ``/tf``; every fixed joint and the fixtures that never move
(table, baskets, button) on ``/tf_static``. See docs/viewing.md.

Clock: on the twin, stamps are the physics simulation time of the latest frame (cognitive messages carry the time of the
last frame before them); on the discrete world, iteration ``k`` is stamped ``k * iteration_period_s`` (1 s by default)
and runs record only the cognitive topics.

The recorder never changes the run: it reads records, copies what it writes, draws no random numbers and keeps no
reference to the run's arrays (``logs.attach`` tilts the twin's head to the table before a run that records the
camera; that is the one change recording makes). Physics frames that arrive before ``on_run_start`` (the world's first
reset happens before the runner announces the run) are held, as built messages, and written when the run starts; other
events before ``on_run_start`` and all events after ``close`` are ignored. Every message written is also handed to the
optional ``sink`` (the live view, :mod:`logs.live`) as its topic, type, stamp and CDR bytes.
"""

from __future__ import annotations

import signal
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Final

from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
from rosbags.rosbag2.errors import WriterError

from logs import messages, topics
from logs.bagfolder import file_stem, merge_infos, publish_file, write_info
from logs.bagmeta import CLOCK_SIMULATED, CLOCK_SYNTHETIC, BagError, RunMetadata
from logs.errors import LogsConfigError, check_flag, check_int, check_number
from logs.markers import SceneMarkers, SceneModel
from logs.mcap_metadata import add_metadata
from logs.messages import FrameLike
from logs.scene_update import scene_update_from_markers
from logs.types import bag_typestore
from twin.sim.tftree import TfTree

if TYPE_CHECKING:
    from rosbags.interfaces import Connection

    from architecture.events import IterationRecord, MemoryEvent, RunStart, TrialRecord
    from twin.sim.camera import CameraImage

STORAGES: Final[dict[str, StoragePlugin]] = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}
#: Folder prefix of the segments of the older layout (one complete bag per ``segment_NNNN/``), still read.
SEGMENT_PREFIX: Final[str] = "segment_"
#: Most physics frames held before ``on_run_start`` (older ones are dropped beyond this).
MAX_EARLY_FRAMES: Final[int] = 10_000
#: rosbag2 metadata versions the recorder writes: 8 (read by Humble and later) and 9 (Jazzy and later).
BAG_VERSIONS: Final[tuple[int, ...]] = (8, 9)
#: Name of the MCAP Metadata record holding the run metadata (the ``custom_data`` map).
MCAP_METADATA_NAME: Final[str] = "emdb.run"
#: Fixtures that never move: published once per segment on ``/tf_static`` (the scale moves between trials).
STATIC_FIXTURES: Final[tuple[str, ...]] = ("table", "basket_accept", "basket_reject", "button")
_INFINITE = QosTime(sec=2147483647, nsec=4294967295)


def offered_qos(latched: bool) -> Qos:
    """Returns the QoS profile a topic is offered with: reliable, keep last (1 and transient local when
    ``latched``, else 10 and volatile), automatic liveliness, no deadline or lifespan."""
    return Qos(history=QosHistory.KEEP_LAST, depth=1 if latched else 10, reliability=QosReliability.RELIABLE,
               durability=QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE,
               deadline=_INFINITE, lifespan=_INFINITE, liveliness=QosLiveliness.AUTOMATIC,
               liveliness_lease_duration=_INFINITE, avoid_ros_namespace_conventions=False)


@dataclass(frozen=True)
class RecorderConfig:
    """How a run is recorded.

    Attributes:
        storage: ``mcap`` (default) or ``sqlite3``.
        compress: zstd chunk (storage) compression; MCAP only (sqlite3 cannot compress storage). Message
            compression is never used: the independent MCAP readers cannot decode it.
        segment_trials: start a new segment after this many trials (0: never by trials).
        segment_seconds: start a new segment after this much bag time in seconds (0: never by time).
        joint_rate_hz: rate of ``/joint_states``, ``/tf`` and ``/clock`` on the twin.
        iteration_period_s: seconds per iteration of the synthetic clock of discrete-world runs.
        bag_version: rosbag2 metadata version, 8 (Humble and later can read it) or 9 (Jazzy and later).
        camera_rate_hz: head camera images per second of simulated time on the twin (0: no camera). The default
            (one image per 10 s) keeps the real-time factor's drop within 25 %: an image costs about 0.13-0.16 s
            of TinyRenderer time on this 2-core machine (docs/benchmarks.md).
        marker_period_s: ``/scene/markers`` is repeated in full at least this often (bag time), besides every
            change of the scene.
        robot_model_every_file: write ``/scene/robot`` (the meshes: 7.9 MB of CDR, 2.8 MB compressed) at the start
            of every file instead of the first only.
    """

    storage: str = "mcap"
    compress: bool = True
    segment_trials: int = 10
    segment_seconds: float = 600.0
    joint_rate_hz: float = 30.0
    iteration_period_s: float = 1.0
    bag_version: int = 8
    camera_rate_hz: float = 0.1
    marker_period_s: float = 10.0
    robot_model_every_file: bool = False

    def __post_init__(self) -> None:
        if self.storage not in STORAGES:
            raise LogsConfigError(f"bag.storage={self.storage!r}: allowed {', '.join(STORAGES)}")
        if self.bag_version not in BAG_VERSIONS or isinstance(self.bag_version, bool):
            raise LogsConfigError(f"bag.bag_version={self.bag_version!r}: allowed "
                                  f"{', '.join(map(str, BAG_VERSIONS))}")
        check_number("bag.camera_rate_hz", self.camera_rate_hz, 0, finite=True)
        check_number("bag.marker_period_s", self.marker_period_s, 0, low_open=True, finite=True)
        check_flag("bag.compress", self.compress)
        check_flag("bag.robot_model_every_file", self.robot_model_every_file)
        check_int("bag.segment_trials", self.segment_trials, 0)
        check_number("bag.segment_seconds", self.segment_seconds, 0, finite=False)
        for name in ("joint_rate_hz", "iteration_period_s"):
            check_number(f"bag.{name}", getattr(self, name), 0, low_open=True, finite=False)


#: Receives every message the recorder writes: topic, message type, stamp (ns) and its CDR bytes.
MessageSink = Callable[[str, str, int, bytes], None]


class _Segment:
    """The open file of the bag: a single-file rosbag2 bag in its staging folder, and its connections (with no
    path, a file that is not written: the live view without a bag)."""

    def __init__(self, path: Path | None, config: RecorderConfig) -> None:
        self.path = path
        self.writer: Writer | None = None
        if path is not None:
            self.writer = Writer(path, version=config.bag_version,  # type: ignore[arg-type]
                                 storage_plugin=STORAGES[config.storage])
            if config.storage == "mcap" and config.compress:
                self.writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
            self.writer.open()
        self.connections: dict[str, Connection] = {}
        self.trials = 0
        self.start_ns: int | None = None
        self.has_static = False

    def write(self, topic: str, stamp_ns: int, raw: bytes) -> None:
        if self.start_ns is None:
            self.start_ns = stamp_ns
        if self.writer is None:
            return
        msgtype = topics.ALL_TOPICS[topic]
        conn = self.connections.get(topic)
        if conn is None:
            conn = self.writer.add_connection(topic, msgtype, typestore=bag_typestore(),
                                              offered_qos_profiles=[offered_qos(topic in topics.LATCHED_TOPICS)])
            self.connections[topic] = conn
        self.writer.write(conn, stamp_ns, raw)

    def close(self, metadata: RunMetadata) -> None:
        if self.writer is None or self.path is None:
            return
        data = metadata.to_custom_data()
        for key, value in data.items():
            self.writer.set_custom_data(key, value)
        self.writer.close()
        for mcap in self.path.glob("*.mcap"):
            add_metadata(mcap, MCAP_METADATA_NAME, data)


class BagRecorder:
    """Writes a run to one split ROS 2 bag; implements ``architecture.events.RunObserver``.

    Args:
        path: the bag folder to create (must not exist, or be an empty folder); None: write no bag, only hand the
            messages to ``sink`` (files still "split", so latched messages are repeated at each file start).
        config: storage, compression, splitting and rates.
        sink: also called with every message written (topic, type, stamp, CDR bytes); None: none.

    Raises:
        BagError: ``path`` exists and is not an empty folder.
    """

    def __init__(self, path: Path | str | None, config: RecorderConfig | None = None,
                 sink: MessageSink | None = None) -> None:
        self.path = None if path is None else Path(path)
        self.sink = sink
        self.config = config or RecorderConfig()
        if self.path is not None and self.path.exists() and (not self.path.is_dir() or any(self.path.iterdir())):
            raise BagError(f"{self.path}: exists already and is not an empty folder; not overwriting")
        self._metadata: RunMetadata | None = None
        self._segment: _Segment | None = None
        self._segment_index = 0
        self._clock_kind = CLOCK_SYNTHETIC
        self._clock_ns = 0
        self._robot_description: str | None = None
        self._busy = 0
        self._close_requested = False
        self._closed = False
        self._early_frames: list[tuple[int, list[tuple[str, Any]]]] = []
        self._tree: TfTree | None = None
        self._tree_links: frozenset[str] = frozenset()
        self._tf_static: Any | None = None
        self._markers: SceneMarkers | None = None
        self._robot_model: Any | None = None
        self._orders: dict[str, list[str]] = {}
        self._file_infos: list[dict[str, Any]] = []
        #: The storage files closed so far (each listed in ``<bag>/metadata.yaml``), in order.
        self.closed_segments: list[Path] = []
        self.message_count = 0

    # ----------------------------------------------------------------- twin hooks
    def use_simulated_clock(self, robot_description: str, scene: SceneModel | None = None,
                            robot_model: Any | None = None) -> None:
        """Switches to the twin's clock (frame simulation time) and records the robot and the scene.

        Args:
            robot_description: the URDF for ``/robot_description``; its joints give ``/tf`` and ``/tf_static``.
            scene: fixture and fruit models for ``/scene/markers`` and ``/scene/entities`` (None: neither).
            robot_model: the robot's ``SceneUpdate`` for ``/scene/robot``
                (:func:`logs.scene_update.robot_scene_update`; None: not written).
        """
        self._clock_kind = CLOCK_SIMULATED
        self._robot_description = robot_description
        self._tree = TfTree.from_urdf(robot_description)
        self._tree_links = frozenset({self._tree.root} | {j.child for j in self._tree.joints})
        self._markers = None if scene is None else SceneMarkers(scene, self.config.marker_period_s)
        self._robot_model = robot_model

    def on_frame(self, frame: FrameLike) -> None:
        """Physics-frame listener: writes ``/clock``, ``/joint_states``, ``/tf`` and (when due) ``/scene/markers``
        stamped with the frame's time; the first frame also fixes ``/tf_static``."""
        if self._closed:
            return
        self._clock_ns = max(self._clock_ns, messages.seconds_to_ns(frame.time_s))
        if self._tf_static is None:
            self._tf_static = self._static_message(frame)
        batch = self._frame_messages(frame)
        if self._segment is not None and not self._segment.has_static:
            batch.insert(0, (topics.TF_STATIC, self._tf_static))
        if self._metadata is None:
            if len(self._early_frames) < MAX_EARLY_FRAMES:
                self._early_frames.append((self._clock_ns, batch))
            return
        with self._writing():
            for topic, msg in batch:
                self._write(topic, msg)
        self._rotate_if_due(trial_ended=False)

    def on_image(self, image: CameraImage) -> None:
        """Head-camera listener: writes the JPEG image and its ``CameraInfo`` stamped with the image's time."""
        if self._closed or self._metadata is None:
            return
        self._clock_ns = max(self._clock_ns, messages.seconds_to_ns(image.time_s))
        camera = image.camera
        with self._writing():
            self._write(topics.CAMERA_IMAGE, messages.compressed_image_msg(self._clock_ns, image.frame_id,
                                                                           image.jpeg))
            self._write(topics.CAMERA_INFO_TOPIC, messages.camera_info_msg(
                self._clock_ns, image.frame_id, camera.width_px, camera.height_px, camera.focal_px,
                camera.focal_px, camera.width_px / 2.0, camera.height_px / 2.0))

    def _static_message(self, frame: FrameLike) -> Any:
        static = [] if self._tree is None else self._tree.static_transforms()
        static += messages.world_transforms(frame, [name for name in STATIC_FIXTURES if name not in self._tree_links])
        return messages.tf_message(self._clock_ns, static)

    def _frame_messages(self, frame: FrameLike) -> list[tuple[str, Any]]:
        stamp = self._clock_ns
        transforms = []
        root = None if self._tree is None else self._tree.root
        if root is not None:
            transforms += messages.world_transforms(frame, [root])
        if self._tree is not None:
            transforms += self._tree.moving_transforms(dict(zip(frame.joint_names, map(float, frame.joint_positions),
                                                                strict=True)))
        transforms += messages.world_transforms(frame, [name for name in frame.poses if name not in
                                                        self._tree_links and name not in STATIC_FIXTURES])
        batch = [(topics.CLOCK_TOPIC, messages.clock_msg(stamp)),
                 (topics.JOINT_STATES, messages.joint_state_msg(frame, stamp)),
                 (topics.TF, messages.tf_message(stamp, transforms))]
        if self._markers is not None:
            markers = self._markers.update(frame, stamp)
            if markers is not None:
                batch.append((topics.SCENE_MARKERS, markers))
                batch.append((topics.SCENE_ENTITIES, scene_update_from_markers(markers, stamp)))
        return batch

    # ----------------------------------------------------------------- RunObserver
    def on_run_start(self, start: RunStart) -> None:
        """Remembers the run metadata (a copy); recording starts here."""
        if self._closed:
            return
        period = self.config.iteration_period_s if self._clock_kind == CLOCK_SYNTHETIC else 0.0
        self._metadata = RunMetadata(
            condition=start.condition, seed=int(start.seed), world=start.world,
            config=dict(start.config), policy_names=tuple(start.policy_names),
            percept_fields=tuple(start.percept_fields), clock=self._clock_kind, iteration_period_s=period)
        early, self._early_frames = self._early_frames, []
        clock_ns = self._clock_ns
        with self._writing():
            for stamp_ns, batch in early:
                self._clock_ns = stamp_ns
                for topic, msg in batch:
                    self._write(topic, msg)
        self._clock_ns = clock_ns

    def on_iteration(self, record: IterationRecord) -> None:
        """Writes the percept, the executed policy, reward sensors, rewards, activations, node counts and a log
        line."""
        if self._metadata is None or self._closed:
            return
        self._advance_clock(record.iteration)
        it, trial = record.iteration, record.trial
        with self._writing():
            self._write(topics.PERCEPT_TOPIC,
                        messages.percept_msg(record, self._metadata.percept_fields, self._clock_ns))
            self._write(topics.POLICY_TOPIC, messages.policy_msg(record, self._clock_ns))
            counts = {name: float(count) for name, count in record.node_counts.items()}
            for topic, values in ((topics.REWARD_SENSORS, record.sensors), (topics.REWARDS, record.rewards),
                                  (topics.GOAL_ACTIVATIONS, record.goal_activations),
                                  (topics.DRIVE_ACTIVATIONS, record.drive_activations),
                                  (topics.POLICY_ACTIVATIONS, record.policy_activations),
                                  (topics.NODE_COUNTS, counts)):
                order = self._orders.setdefault(topic, [])
                self._write(topic, messages.named_values_msg(it, trial, values, self._clock_ns, order))
            self._write(topics.ROSOUT, messages.log_msg(self._clock_ns, messages.iteration_line(record),
                                                        "iteration"))
        self._rotate_if_due(trial_ended=False)

    def on_trial_end(self, record: TrialRecord) -> None:
        """Writes ``/trial_end`` and a log line; rotates the segment when its trial quota is reached."""
        if self._metadata is None or self._closed:
            return
        self._advance_clock(record.iteration)
        with self._writing():
            self._write(topics.TRIAL_END_TOPIC, messages.trial_end_msg(record, self._clock_ns))
            self._write(topics.ROSOUT, messages.log_msg(self._clock_ns, messages.trial_end_line(record),
                                                        "trial_end"))
            if self._segment is not None:
                self._segment.trials += 1
        self._rotate_if_due(trial_ended=True)

    def on_memory_event(self, event: MemoryEvent) -> None:
        """Writes ``/memory_events`` and a log line."""
        if self._metadata is None or self._closed:
            return
        self._advance_clock(event.iteration)
        with self._writing():
            self._write(topics.MEMORY_EVENTS, messages.memory_event_msg(event, self._clock_ns))
            self._write(topics.ROSOUT, messages.log_msg(self._clock_ns, messages.memory_event_line(event),
                                                        "memory_event"))

    def on_run_end(self) -> None:
        """Closes the open segment (same as :meth:`close`)."""
        self.close()

    # ----------------------------------------------------------------- closing
    def close(self) -> None:
        """Closes the open segment; idempotent, and safe from a signal handler.

        Called while a message is being written (a signal arrived mid-write), the close is deferred until that
        write has finished, so the segment is never closed half-written.
        """
        if self._closed:
            return
        if self._busy:
            self._close_requested = True
            return
        self._closed = True
        self._close_segment()

    @property
    def closed(self) -> bool:
        """True once :meth:`close` has taken effect."""
        return self._closed

    def __enter__(self) -> BagRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ----------------------------------------------------------------- internals
    def _advance_clock(self, iteration: int) -> None:
        if self._clock_kind == CLOCK_SYNTHETIC:
            stamp = messages.seconds_to_ns(iteration * self.config.iteration_period_s)
            self._clock_ns = max(self._clock_ns, stamp)

    def _writing(self) -> _Busy:
        return _Busy(self)

    def _write(self, topic: str, msg: Any) -> None:
        if self._segment is None:
            self._open_segment()
            if topic == topics.TF_STATIC:
                return  # the opening of the segment wrote it
        assert self._segment is not None
        self._put(topic, msg)
        if topic == topics.TF_STATIC:
            self._segment.has_static = True

    def _put(self, topic: str, msg: Any) -> None:
        assert self._segment is not None
        msgtype = topics.ALL_TOPICS[topic]
        raw = bytes(bag_typestore().serialize_cdr(msg, msgtype))
        self._segment.write(topic, self._clock_ns, raw)
        self.message_count += 1
        if self.sink is not None:
            self.sink(topic, msgtype, self._clock_ns, raw)

    def _open_segment(self) -> None:
        path = None if self.path is None else self.path / file_stem(self.path, self._segment_index)
        if self.path is not None:
            self.path.mkdir(parents=True, exist_ok=True)
        try:
            self._segment = _Segment(path, self.config)
        except WriterError as err:
            raise BagError(f"{path}: cannot create the bag file: {err}") from err
        opening = []
        if self._metadata is not None:
            meta = RunMetadata(**{**self._metadata.__dict__, "segment": self._segment_index})
            opening.append((topics.RUN_METADATA, messages.string_msg(meta.to_json())))
        if self._robot_description is not None:
            opening.append((topics.ROBOT_DESCRIPTION, messages.string_msg(self._robot_description)))
        if self._tf_static is not None:
            opening.append((topics.TF_STATIC, self._tf_static))
        if self._robot_model is not None and (self._segment_index == 0 or self.config.robot_model_every_file):
            opening.append((topics.ROBOT_MODEL, self._robot_model))
        if self._markers is not None:
            self._markers.restart()
        for topic, msg in opening:
            self._put(topic, msg)
        self._segment.has_static = self._tf_static is not None

    def _close_segment(self) -> None:
        segment, self._segment = self._segment, None
        if segment is None or self._metadata is None:
            return
        meta = RunMetadata(**{**self._metadata.__dict__, "segment": self._segment_index})
        try:
            segment.close(meta)
        except (WriterError, OSError) as err:
            raise BagError(f"{segment.path}: cannot close the bag file: {err}") from err
        if segment.path is None or self.path is None:
            self._segment_index += 1
            return
        info = publish_file(segment.path, self.path)
        self._file_infos.append(info)
        try:
            write_info(self.path, merge_infos(self._file_infos, self._metadata.to_custom_data()))
        except OSError as err:
            raise BagError(f"{self.path}: cannot write metadata.yaml: {err}") from err
        self.closed_segments.append(self.path / info["relative_file_paths"][0])
        self._segment_index += 1

    def _rotate_if_due(self, trial_ended: bool) -> None:
        segment = self._segment
        if segment is None or self._closed:
            return
        by_trials = trial_ended and 0 < self.config.segment_trials <= segment.trials
        by_time = (self.config.segment_seconds > 0.0 and segment.start_ns is not None
                   and self._clock_ns - segment.start_ns >= messages.seconds_to_ns(self.config.segment_seconds))
        if by_trials or by_time:
            self._close_segment()


_DEFERRED_SIGNALS: Final[frozenset[signal.Signals]] = frozenset({signal.SIGINT, signal.SIGTERM})


class _Busy:
    """Marks the recorder busy while messages are written, with SIGINT/SIGTERM held back meanwhile.

    A handler that would interrupt a half-written record runs right after the batch instead (delivery is only
    delayed by the few microseconds a batch takes). A close requested while busy runs at the end.
    """

    def __init__(self, recorder: BagRecorder) -> None:
        self.recorder = recorder
        self.previous_mask: set[int | signal.Signals] | None = None

    def __enter__(self) -> None:
        if not self.recorder._busy:
            self.previous_mask = signal.pthread_sigmask(signal.SIG_BLOCK, _DEFERRED_SIGNALS)
        self.recorder._busy += 1

    def __exit__(self, *exc: object) -> None:
        self.recorder._busy -= 1
        if self.previous_mask is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, self.previous_mask)
        if not self.recorder._busy and self.recorder._close_requested:
            self.recorder._close_requested = False
            self.recorder.close()
