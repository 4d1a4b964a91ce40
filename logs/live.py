"""The live view of a run: the recorder's messages served over the Foxglove WebSocket protocol (``foxglove-sdk``).

``emdb run ... --view [HOST:PORT]`` hands every message the recorder builds (the same CDR bytes a bag holds) to a
:class:`LiveView`, which serves it on a channel per topic (message encoding ``cdr``, schema encoding ``ros2msg``
with the definition rosbag2 embeds), so Foxglove (desktop, or the web app with *Open connection* ->
``ws://127.0.0.1:8765``) shows the run as it goes, with the layout of ``ros/foxglove/``. Channels are advertised as
their first message arrives. The server binds loopback (``127.0.0.1:8765``) unless another host is given; it takes
no commands (no client publishing, services or parameters). A client that subscribes to a latched topic
(``/robot_description``, ``/tf_static``, ``/scene/robot``, ``/emdb/run_metadata``) gets its latest message again
with the next message the run produces, as a transient-local subscriber would.

``foxglove-sdk`` is the optional ``view`` extra (``pip install 'emdb-twin[view]'``); it is imported only here.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Any, Final

from logs import topics
from logs.errors import LogsConfigError, LogsError
from logs.types import bag_typestore

DEFAULT_HOST: Final[str] = "127.0.0.1"
DEFAULT_PORT: Final[int] = 8765
#: The WebSocket subprotocol foxglove-sdk's server accepts: the Foxglove WebSocket protocol (the messages of
#: ``foxglove.websocket.v1``) under the SDK's name; a client offering only ``foxglove.websocket.v1`` is refused
#: (HTTP 400). Foxglove's app offers it.
SUBPROTOCOL: Final[str] = "foxglove.sdk.v1"
#: The protocol's older subprotocol name, which clients offer beside :data:`SUBPROTOCOL`.
LEGACY_SUBPROTOCOL: Final[str] = "foxglove.websocket.v1"


@dataclass(frozen=True)
class ViewEndpoint:
    """Where the live view listens.

    Attributes:
        host: the address to bind (loopback by default; another address serves the run beyond this machine).
        port: the TCP port (0: any free port).
    """

    host: str = DEFAULT_HOST
    port: int = DEFAULT_PORT

    def __post_init__(self) -> None:
        if not self.host:
            raise LogsConfigError("view.host='': allowed a host name or address, e.g. 127.0.0.1")
        if isinstance(self.port, bool) or not isinstance(self.port, int) or not 0 <= self.port <= 65535:
            raise LogsConfigError(f"view.port={self.port!r}: allowed an integer from 0 to 65535")

    @classmethod
    def parse(cls, text: str) -> ViewEndpoint:
        """Parses ``HOST:PORT``, ``PORT`` or ``HOST`` (the rest from the defaults).

        Raises:
            LogsConfigError: the port is not an integer in 0..65535 (names the value).
        """
        host, sep, port = text.rpartition(":")
        if not sep:
            host, port = (DEFAULT_HOST, text) if text.isdigit() else (text, str(DEFAULT_PORT))
        try:
            number = int(port)
        except ValueError:
            raise LogsConfigError(f"--view {text!r}: the port {port!r} is not an integer (allowed HOST:PORT, "
                                  f"e.g. {DEFAULT_HOST}:{DEFAULT_PORT})") from None
        return cls(host or DEFAULT_HOST, number)


class _Subscriptions:
    """Server listener: counts subscriptions and remembers the latched topics subscribed to since the last message
    (it implements the two callbacks of ``foxglove.websocket.ServerListener`` it needs; the SDK calls only those a
    listener has)."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.pending: set[str] = set()
        self.count = 0

    def on_subscribe(self, client: Any, channel: Any) -> None:
        with self.lock:
            self.count += 1
            if channel.topic in topics.LATCHED_TOPICS:
                self.pending.add(str(channel.topic))

    def on_unsubscribe(self, client: Any, channel: Any) -> None:
        with self.lock:
            self.count -= 1

    def take(self) -> set[str]:
        with self.lock:
            pending, self.pending = self.pending, set()
        return pending


class LiveView:
    """A Foxglove WebSocket server fed with the recorder's messages; a :data:`logs.recorder.MessageSink`.

    Args:
        endpoint: where to listen.
        name: the server name clients show.

    Raises:
        LogsError: ``foxglove-sdk`` is not installed, or the server cannot listen there (names the endpoint).
    """

    def __init__(self, endpoint: ViewEndpoint | None = None, name: str = "emdb-twin") -> None:
        try:
            import foxglove
        except ImportError as err:
            raise LogsError("--view needs the foxglove-sdk package: pip install 'emdb-twin[view]'") from err
        self.endpoint = endpoint or ViewEndpoint()
        self._foxglove = foxglove
        self._context = foxglove.Context()
        self._subscriptions = _Subscriptions()
        try:
            self._server = foxglove.start_server(name=name, host=self.endpoint.host, port=self.endpoint.port,
                                                 context=self._context,
                                                 server_listener=self._subscriptions)  # type: ignore[arg-type]
        except Exception as err:  # the SDK raises its own error types for bind failures
            raise LogsError(f"--view {self.endpoint.host}:{self.endpoint.port}: cannot listen: {err}") from err
        self._channels: dict[str, Any] = {}
        self._latched: dict[str, tuple[int, bytes]] = {}
        self._closed = False

    @property
    def port(self) -> int:
        """The port the server listens on (the one chosen when the endpoint's port is 0)."""
        return int(self._server.port)

    @property
    def subscriptions(self) -> int:
        """Channel subscriptions the clients hold now."""
        with self._subscriptions.lock:
            return self._subscriptions.count

    def __call__(self, topic: str, msgtype: str, stamp_ns: int, raw: bytes) -> None:
        """Serves one message (topic, ROS 2 type, stamp in ns, CDR bytes); after :meth:`close`, nothing."""
        if self._closed:
            return
        for latched in self._subscriptions.take():
            if latched in self._latched and latched in self._channels:
                again_ns, again = self._latched[latched]
                self._channels[latched].log(again, log_time=again_ns)
        channel = self._channels.get(topic)
        if channel is None:
            definition, _ = bag_typestore().generate_msgdef(msgtype, ros_version=2)
            schema = self._foxglove.Schema(name=msgtype, encoding="ros2msg", data=definition.encode("utf-8"))
            channel = self._channels[topic] = self._foxglove.Channel(topic, schema=schema, message_encoding="cdr",
                                                                     context=self._context)
        if topic in topics.LATCHED_TOPICS:
            self._latched[topic] = (stamp_ns, raw)
        channel.log(raw, log_time=stamp_ns)

    def close(self) -> None:
        """Stops the server (idempotent)."""
        if not self._closed:
            self._closed = True
            self._server.stop()
