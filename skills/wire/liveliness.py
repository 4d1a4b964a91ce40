"""Liveliness token keys as zenoh-bridge-ros2dds declares them for the ROS 2 interfaces it routes.

``@/<zenoh_id>/@ros2_lv/<kind>/<key>/<type>[/<qos>]`` with the slashes of key and type replaced by ``§``; kinds
``MP``/``MS`` (message publisher/subscriber, with a QoS part), ``SS``/``SC`` (service server/client), ``AS``/``AC``
(action server/client). The QoS part is ``<K or empty>:<reliability>:<durability>:<history kind>,<depth>`` with
empty fields for the defaults (``liveliness_mgt.rs``). Other bridges (and tools) discover a robot's interfaces
from these tokens.
"""

from __future__ import annotations

from typing import Final, Literal

Kind = Literal["MP", "MS", "SS", "SC", "AS", "AC"]
ESCAPED_SLASH: Final[str] = "§"
#: Cyclone DDS enum values the bridge writes: reliability RELIABLE, durability TRANSIENT_LOCAL, history KEEP_LAST.
RELIABLE: Final[int] = 1
TRANSIENT_LOCAL: Final[int] = 1
KEEP_LAST: Final[int] = 0


def escape(text: str) -> str:
    """``text`` with ``/`` replaced by ``§`` (one key chunk)."""
    return text.replace("/", ESCAPED_SLASH)


def qos_chunk(transient_local: bool = False, depth: int = 0) -> str:
    """The bridge's QoS chunk of a keyless, reliable topic (transient local with history ``depth`` if asked)."""
    durability = str(TRANSIENT_LOCAL) if transient_local else ""
    history = f"{KEEP_LAST},{depth}" if depth else ""
    return f":{RELIABLE}:{durability}:{history}"


def token_key(zenoh_id: str, kind: Kind, key: str, ros_type: str, qos: str = "") -> str:
    """The liveliness key of one interface (``qos`` only for ``MP``/``MS``)."""
    base = f"@/{zenoh_id}/@ros2_lv/{kind}/{escape(key)}/{escape(ros_type)}"
    return f"{base}/{qos}" if kind in ("MP", "MS") else base
