"""The embodied fruit shop with its body in another process: the mind, the task and the skills here, the twin
behind ``emdb serve`` (``emdb run --robot zenoh:ENDPOINT``).

:class:`WireWorld` is :class:`twin.sim.embodied.EmbodiedWorld` with the PyBullet driver replaced by a
:class:`skills.zenoh_driver.ZenohDriver` and the experimenter's scene changes sent to the server's scene service.
Random draws (layouts, fruits added by ``ask_nicely``) stay here on the run's generator; the server makes the same
physics calls in the same order as an in-process run, so in lockstep a run on a freshly started server gives the
same ``trials.csv`` as the in-process twin with the same seed.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from skills.base import SkillContext
from skills.driver import JointState
from skills.ik import IkSolverName, ik_solver
from skills.kinematics import SIDES, RobotKinematics, Side
from skills.zenoh_driver import ZenohDriver, ZenohDriverConfig
from twin.sim.camera import HeadCameraConfig
from twin.sim.config import TwinConfig
from twin.sim.embodied import EmbodiedWorld, FailedPicks
from twin.sim.reset import Arrangement, FruitPlacement, centre_spot_xy
from twin.sim.robot_model import prepared_robot_urdf
from twin.sim.scene import FruitSpec, SceneFrame
from twin.wire.scene_service import arrangement_to_json, placement_to_json
from twin.world.config import WorldConfig
from twin.world.task import FruitShopTask

LOG = logging.getLogger(__name__)

Array = npt.NDArray[np.float64]


@dataclass
class SceneMirror:
    """What the client knows of the served scene: the fruits' specs in creation order and the fixtures' geometry.

    Attributes:
        fruits: fruit name -> (0, spec), as ``Scene.fruits`` (no body ids on this side).
        fixture_xy_m: planar positions of the fixtures.
        table_top_z_m: height of the table top.
    """

    fruits: dict[str, tuple[int, FruitSpec]] = field(default_factory=dict)
    fixture_xy_m: dict[str, tuple[float, float]] = field(default_factory=dict)
    table_top_z_m: float = 0.0

    @property
    def fixtures(self) -> dict[str, int]:
        """Fixture name -> 0, as ``Scene.fixtures`` (no body ids on this side)."""
        return dict.fromkeys(self.fixture_xy_m, 0)

    def update(self, description: dict[str, Any]) -> None:
        """Takes the server's ``describe`` answer."""
        self.fruits = {f["name"]: (0, FruitSpec(f["shape"], float(f["size_m"]), float(f["mass_kg"])))
                       for f in description["fruits"]}
        self.fixture_xy_m = {k: (float(v[0]), float(v[1])) for k, v in description["fixture_xy_m"].items()}
        self.table_top_z_m = float(description["table_top_z_m"])


class WireBody(ZenohDriver):
    """The Zenoh driver plus what the embodied world reads of the joints and the clock."""

    #: The served twin's physics step (the clock in steps for checkpoints), set by :class:`WireWorld`.
    time_step_s: float = TwinConfig().time_step_s

    @property
    def step_count(self) -> int:
        """The robot's clock in the served twin's physics steps."""
        return round(self.time_s() / self.time_step_s)

    def read_joints(self, names: Sequence[str]) -> Array:
        """Measured positions of ``names``."""
        return self.joint_state(names).positions.copy()

    def shutdown(self) -> None:
        """Closes the link (the server keeps running)."""
        self.close()


class RemoteExperimenter:
    """The experimenter of :class:`SimExperimenter`'s interface, acting through the lab's ``lab/experimenter``.

    Args:
        world: the world whose mirror follows every change.
    """

    def __init__(self, world: WireWorld) -> None:
        self.world = world

    def _call(self, op: str, **args: Any) -> str:
        text = self.world.body.scene_request(op, **args)
        self.world.refresh()
        return text

    def lay_out(self, arrangement: Arrangement) -> None:
        """Lays out ``arrangement``'s scale, fruit and light."""
        self._call("lay_out", **arrangement_to_json(arrangement))

    def add(self, placement: FruitPlacement) -> str:
        """Creates the fruit of ``placement``; returns its name."""
        return self._call("add", **placement_to_json(placement))

    def add_fruit(self, spec: FruitSpec, xy_m: tuple[float, float]) -> str:
        """Creates a fruit resting on the table at ``xy_m``."""
        return self.add(FruitPlacement(spec, "table", xy_m))

    def move(self, name: str, xy_m: tuple[float, float]) -> None:
        """Sets fruit ``name`` down upright on the table at ``xy_m``; it settles there."""
        self._call("move_fruit", name=name, xy_m=[float(xy_m[0]), float(xy_m[1])])

    def place_in_hand(self, name: str, side: Side) -> None:
        """Puts fruit ``name`` into ``side``'s palm, held out above it."""
        self._call("place_in_hand", name=name, side=side)


class WireWorld(EmbodiedWorld):
    """The fruit shop on a served twin (see the module docstring).

    Args:
        config: shared world constants.
        rng: the run's generator.
        twin_config: the twin settings the server was started with (layout, motion, IK solver).
        driver_config: endpoint and timeouts of the link.
        connect_timeout_s: how long ``connect`` waits for the server.

    Raises:
        DriverTimeout: no server answered at the endpoint.
    """

    def __init__(self, config: WorldConfig | None = None, rng: np.random.Generator | None = None,
                 twin_config: TwinConfig | None = None, driver_config: ZenohDriverConfig | None = None,
                 connect_timeout_s: float = 10.0) -> None:
        self.config = config or WorldConfig()
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.twin_config = twin_config or TwinConfig()
        self.task = FruitShopTask(self.config)
        self.body = WireBody(driver_config)
        self.body.time_step_s = self.twin_config.time_step_s
        self.body.connect(connect_timeout_s)
        self.driver = self.body  # type: ignore[assignment]  # the parent's methods use only the contract
        self.scene = SceneMirror()  # type: ignore[assignment]
        kinematics = RobotKinematics.from_urdf(prepared_robot_urdf(self.twin_config.cache_dir))
        layout = self.twin_config.layout
        primary: IkSolverName = "pink" if self.twin_config.ik_solver == "pink" else "dls"
        self.context = SkillContext(
            self.driver, kinematics, self.twin_config.motion,
            {side: centre_spot_xy(layout, side) for side in SIDES},
            solver=ik_solver(primary), fallback_solver=ik_solver("dls" if primary == "pink" else "pink"))
        self.experimenter = RemoteExperimenter(self)  # type: ignore[assignment]
        self.last_skill = None
        self.failed_picks = FailedPicks()
        self.laid_on_scale: set[str] = set()
        self._policies = self._policy_table()
        self.refresh()

    def _policy_table(self) -> dict[str, Callable[[], Any]]:
        return {"pick_fruit": self._pick, "test_fruit": self._test, "accept_fruit": self._accept,
                "discard_fruit": self._discard, "change_hands": self._change_hands, "place_fruit": self._place,
                "ask_nicely": self._ask_nicely, "press_button": self._press_button}

    def refresh(self) -> None:
        """Reads the served scene's fruits and fixtures into :attr:`scene`."""
        mirror: SceneMirror = self.scene  # type: ignore[assignment]
        mirror.update(json.loads(self.body.scene_request("describe")))

    def close(self) -> None:
        """Closes the link (the server keeps running)."""
        self.body.close()

    def add_frame_listener(self, listener: Callable[[SceneFrame], None], rate_hz: float) -> None:
        """Calls ``listener`` with frames built from what the driver received (joints and detected poses).

        Frames come at ``rate_hz`` of robot time from ``joint_states``; poses are the latest detections (the
        robot's links are not included: the client sees ``tf`` only as a topic it does not follow).
        """
        period = 1.0 / rate_hz
        due = [0.0]

        def on_state(state: JointState) -> None:
            if state.stamp_s + 1e-9 < due[0]:
                return
            due[0] = state.stamp_s + period
            poses = {d.name: (d.position_m, d.orientation_xyzw) for d in self.body.last_detections()}
            listener(SceneFrame(state.stamp_s, state.names, state.positions, poses))

        self.body.add_state_listener(on_state)

    def add_camera_listener(self, listener: Callable[[Any], None], rate_hz: float,
                            camera: HeadCameraConfig | None = None) -> None:
        """Registers nothing: the served body publishes no camera images, so a client-side bag has none (logged)."""
        LOG.warning("the served twin sends no camera images; the client-side bag records none")

    def set_state(self, state: dict[str, Any]) -> None:
        """Restores a checkpointed state on the server, then the task's bookkeeping here."""
        self.body.scene_request("set_state", **state)
        self.refresh()
        self.restore_bookkeeping(state)
