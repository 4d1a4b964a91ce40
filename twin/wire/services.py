"""The served twin's request-reply services beside the controllers: the lab, the simulator's reset, speech, and
what the twin still serves under ``emdb/`` (the hands' attach service, the collision check).

Each handler takes a request payload (CDR) and returns the reply payload; a bad request raises (``ValueError``,
``MalformedMessage`` or a project error), which the server answers with an error reply.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from skills.kinematics import SIDES
from skills.wire import actions as a
from skills.wire import convert, keys
from skills.wire import messages as m
from skills.wire.messages import decode, encode, message_class
from twin.sim.embodied import EmbodiedWorld
from twin.sim.tftree import Transform
from twin.wire.goals import KEPT_GOALS
from twin.wire.scene_service import SceneService


class Services:
    """The handlers of the served twin's services, by key.

    Args:
        world: the twin.
        publish: publishes every state topic (after a request that changed the scene or the hands).
    """

    def __init__(self, world: EmbodiedWorld, publish: Callable[[], None]) -> None:
        self.world = world
        self.driver = world.driver
        self.scene = SceneService(world)
        self.publish = publish
        self._spoken: dict[bytes, str] = {}  # the speech action's goals and what they said
        self.handlers: dict[str, Callable[[bytes], bytes]] = {
            keys.GRASP: self._on_grasp, keys.COLLISION_CHECK: self._on_collision,
            keys.named_action_key(keys.TTS, "send_goal"): self._on_tts_goal,
            keys.named_action_key(keys.TTS, "get_result"): self._on_tts_result,
            keys.named_action_key(keys.TTS, "cancel_goal"): self._on_tts_cancel,
            keys.LAB_EXPERIMENTER: self._on_lab, keys.SIM_RESET: self._on_sim_reset}

    def _on_grasp(self, payload: bytes) -> bytes:
        request = decode(payload, m.GRASP_REQUEST)
        side = request.side
        if side not in SIDES:
            raise ValueError(f"grasp side={side!r}: expected left or right")
        status, name, distance, message = "", str(request.object_name), float("nan"), ""
        if request.action == "attach":
            result = self.driver.attach(side, name)
            status, distance, message = result.status, result.distance_m, result.message
        elif request.action == "release":
            name = self.driver.release(side) or ""
        elif request.action != "held":
            raise ValueError(f"grasp action={request.action!r}: expected attach, release or held")
        if request.action != "held":
            self.publish()
        held = {s: self.driver.held_object(s) or "" for s in SIDES}
        reply = message_class(m.GRASP_REPLY)(status=status, object_name=name, distance_m=distance, message=message,
                                             left_held=held["left"], right_held=held["right"])
        return encode(reply, m.GRASP_REPLY)

    def _on_collision(self, payload: bytes) -> bytes:
        request = decode(payload, m.COLLISION_QUERY)
        hit = self.driver.check_collision(tuple(request.names), np.array(request.positions, dtype=np.float64),
                                          tuple(request.allowed))
        return encode(message_class(m.STRING)(data=hit), m.STRING)

    def _on_tts_goal(self, payload: bytes) -> bytes:
        """The speech action: the twin speaks at once, so the goal has its result when it is accepted."""
        request = decode(payload, m.SAY_SEND_GOAL_REQUEST)
        text = str(request.goal.text)
        self.driver.say(text)
        self._spoken[a.uuid_bytes(request.goal_id)] = text
        while len(self._spoken) > KEPT_GOALS:
            del self._spoken[next(iter(self._spoken))]
        return a.send_goal_response(True, self.driver.time_s())

    def _on_tts_result(self, payload: bytes) -> bytes:
        uuid = a.uuid_bytes(decode(payload, m.GET_RESULT_REQUEST).goal_id)
        spoken = self._spoken.get(uuid)
        result = message_class("emdb_msgs/action/Say_Result")(text=spoken or "",
                                                             msg="" if spoken is not None else "unknown goal")
        return encode(message_class(m.SAY_GET_RESULT_RESPONSE)(
            status=a.STATUS_SUCCEEDED if spoken is not None else 0, result=result), m.SAY_GET_RESULT_RESPONSE)

    def _on_tts_cancel(self, payload: bytes) -> bytes:
        uuid = a.uuid_bytes(decode(payload, m.CANCEL_REQUEST).goal_info.goal_id)
        code = a.CANCEL_ERROR_GOAL_TERMINATED if uuid in self._spoken else a.CANCEL_ERROR_UNKNOWN_GOAL_ID
        return a.cancel_response(code, [])

    def _on_lab(self, payload: bytes) -> bytes:
        return self._on_scene(payload, keys.LAB_OPS, keys.LAB_EXPERIMENTER)

    def _on_sim_reset(self, payload: bytes) -> bytes:
        return self._on_scene(payload, keys.SIM_RESET_OPS, keys.SIM_RESET)

    def _on_scene(self, payload: bytes, ops: frozenset[str], key: str) -> bytes:
        request = decode(payload, m.SCENE_REQUEST)
        if request.op not in ops:
            raise ValueError(f"{key} op={request.op!r}: expected one of {', '.join(sorted(ops))}")
        args = json.loads(request.text) if request.text else {}
        if not isinstance(args, dict):
            raise ValueError(f"{key} op {request.op!r}: text={request.text!r}: expected a JSON object of arguments")
        text = self.scene.handle(str(request.op), args)
        self.publish()
        return encode(message_class(m.SCENE_REPLY)(ok=True, message="", text=text), m.SCENE_REPLY)


def tf_message(transforms: Sequence[Transform], time_s: float) -> Any:
    """A ``tf2_msgs/TFMessage`` of parent -> child transforms (as ``robot_state_publisher`` publishes them)."""
    classes = message_class
    out = []
    for item in transforms:
        position, orientation = item.translation, item.rotation_xyzw
        transform = classes("geometry_msgs/msg/Transform")(
            translation=classes("geometry_msgs/msg/Vector3")(x=float(position[0]), y=float(position[1]),
                                                             z=float(position[2])),
            rotation=classes("geometry_msgs/msg/Quaternion")(x=float(orientation[0]), y=float(orientation[1]),
                                                             z=float(orientation[2]), w=float(orientation[3])))
        out.append(classes("geometry_msgs/msg/TransformStamped")(
            header=convert.header(time_s, item.parent), child_frame_id=item.child, transform=transform))
    return classes(m.TF_MESSAGE)(transforms=out)
