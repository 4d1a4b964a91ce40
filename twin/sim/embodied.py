"""The embodied fruit shop: the PyBullet TIAGo++ body, the eight skills and the shared task rules.

Implements the :class:`twin.world.World` contract exactly like :class:`twin.world.discrete.DiscreteEventWorld`: the same
preconditions (a failed one is a no-op with ``success=False``), the same :class:`twin.world.task.FruitShopTask`
bookkeeping and reward sensors, and the same 10-D percept, computed here from detected object poses and the
grasp state. A precondition that holds but a skill that fails physically (unreachable, IK failure, collision)
also reports ``success=False`` with the skill's reason; the task bookkeeping follows the physical outcome.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Final

import numpy as np

from skills.base import Skill, SkillContext, SkillFailure, SkillResult, planar_distance
from skills.driver import Detection
from skills.geometry import closest_fruit, find, other_side, side_of
from skills.handover import ChangeHands
from skills.ik import IkSolverName, ik_solver
from skills.interaction import AskNicely, PressButton
from skills.kinematics import SIDES, RobotKinematics, Side
from skills.manipulation import grasp_path
from skills.motion import LIFT_FALLBACKS_M, move_chain, park, ready_configuration, solve
from skills.pick_place import PickFruit, PlaceFruit, SortFruit, TestFruit
from twin.sim.camera import CameraImage, HeadCamera, HeadCameraConfig
from twin.sim.config import TwinConfig
from twin.sim.driver import PyBulletDriver
from twin.sim.experimenter import SETTLE_S, SimExperimenter
from twin.sim.reset import Arrangement, centre_spot_xy, collection_fruits, draw_arrangement
from twin.sim.robot_model import prepared_robot_urdf
from twin.sim.scene import (
    FruitSpec,
    SceneFrame,
    build_scene,
    capture_frame,
    move_scale,
    place_fruit,
    remove_fruits,
    spawn_fruit,
)
from twin.world.arrangement import collection_xy
from twin.world.base import Observation, PolicyOutcome, TaskWorld
from twin.world.config import WorldConfig
from twin.world.frames import sim_polar
from twin.world.percept import FruitView, SceneView, encode_percept
from twin.world.task import FruitShopTask, Situation

LOG = logging.getLogger("emdb.twin")
#: A fruit whose bottom is within this of the scale plate's top rests on the plate.
ON_PLATE_M: Final[float] = 0.02


@dataclass
class FailedPicks:
    """Failed picks of one fruit in a row within the trial (what the experimenter watches for).

    Attributes:
        fruit: the fruit of the last failed pick ("" = none since the last success or reset).
        count: failed picks of ``fruit`` in a row.
    """

    fruit: str = ""
    count: int = 0

    def record(self, fruit: str) -> int:
        """Counts a failed pick of ``fruit`` and returns how many in a row it makes."""
        self.count = self.count + 1 if fruit == self.fruit else 1
        self.fruit = fruit
        return self.count

    def clear(self) -> None:
        """Forgets the failures (after a successful pick, a reset or the experimenter's help)."""
        self.fruit, self.count = "", 0


class EmbodiedWorld(TaskWorld):
    """The fruit shop on the PyBullet twin.

    Args:
        config: shared world constants (stages, reset probabilities, percept bounds).
        rng: the run's generator (handed down; a fresh seeded one if omitted).
        twin_config: twin layout, physics and motion settings.
    """

    def __init__(self, config: WorldConfig | None = None, rng: np.random.Generator | None = None,
                 twin_config: TwinConfig | None = None) -> None:
        self.config = config or WorldConfig()
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.twin_config = twin_config or TwinConfig()
        self.task = FruitShopTask(self.config)
        self.scene = build_scene(self.twin_config)
        kinematics = RobotKinematics.from_urdf(prepared_robot_urdf(self.twin_config.cache_dir))
        self.driver = PyBulletDriver(self.scene, self.twin_config, kinematics)
        layout = self.twin_config.layout
        primary: IkSolverName = "pink" if self.twin_config.ik_solver == "pink" else "dls"
        self.context = SkillContext(
            self.driver, kinematics,
            self.twin_config.motion, {side: centre_spot_xy(layout, side) for side in SIDES},
            solver=ik_solver(primary), fallback_solver=ik_solver("dls" if primary == "pink" else "pink"))
        self.experimenter = SimExperimenter(self.scene, self.driver, self.context)
        self.last_skill: SkillResult | None = None
        self.failed_picks = FailedPicks()
        #: Fruits the reset laid on the scale plate: as in the reference they leave the scale inactive.
        self.laid_on_scale: set[str] = set()
        self._policies: dict[str, Callable[[], PolicyOutcome]] = {
            "pick_fruit": self._pick, "test_fruit": self._test, "accept_fruit": self._accept,
            "discard_fruit": self._discard, "change_hands": self._change_hands, "place_fruit": self._place,
            "ask_nicely": self._ask_nicely, "press_button": self._press_button,
        }
        self.experimenter.home()

    # ----------------------------------------------------------------- World contract
    def reset(self, seed: int | None = None) -> Observation:
        """Draws a new trial layout from the generator and builds it in the scene."""
        self._reseed(seed)
        self.task.reset()
        self.failed_picks.clear()
        self.arrange(draw_arrangement(self.rng, self.config, self.twin_config.layout, self.stage))
        self.laid_on_scale = set(self.fruits_on_plate())
        return self._observe("reset", PolicyOutcome(True))

    def execute(self, policy: str) -> Observation:
        """Runs ``policy`` through its skill; see the module docstring for failure handling.

        Raises:
            PolicyError: ``policy`` is not one of the eight task policies.
        """
        self.last_skill = None
        return super().execute(policy)

    def close(self) -> None:
        """Disconnects the physics client."""
        self.driver.shutdown()

    # ----------------------------------------------------------------- frames for loggers
    def add_frame_listener(self, listener: Callable[[SceneFrame], None], rate_hz: float) -> None:
        """Calls ``listener`` with a :class:`SceneFrame` at ``rate_hz`` of simulated time."""
        self.driver.add_step_listener(lambda time_s: listener(capture_frame(
            self.scene, time_s, self.driver.button_light(), self.task.scale_state)), rate_hz)

    def add_camera_listener(self, listener: Callable[[CameraImage], None], rate_hz: float,
                            camera: HeadCameraConfig | None = None) -> None:
        """Calls ``listener`` with a rendered head-camera image at ``rate_hz`` of simulated time."""
        head = HeadCamera(self.scene, prepared_robot_urdf(self.twin_config.cache_dir).read_text(encoding="utf-8"),
                          camera)
        self.driver.add_step_listener(lambda time_s: listener(head.capture(time_s)), rate_hz)

    # ----------------------------------------------------------------- perception
    def fruit_names(self) -> list[str]:
        """Fruit names in creation order (index i is ``fruit_<i>``, the task's fruit index)."""
        return list(self.scene.fruits)

    def on_centre_spot(self, fruit: Detection) -> bool:
        """True when ``fruit`` lies within the layout's tolerance of a centre spot (planar)."""
        return any(float(np.hypot(fruit.position_m[0] - x, fruit.position_m[1] - y))
                   <= self.twin_config.layout.centre_tolerance_m for x, y in self.context.centre_spots_m.values())

    def scene_view(self) -> SceneView:
        """What perception sees now: the closest detected fruit, the scale, the hands and the light."""
        detections = self.driver.detect()
        closest = closest_fruit(detections)
        scale = find(detections, "scale")
        assert scale is not None
        scale_distance, scale_angle = sim_polar(float(scale.position_m[0]), float(scale.position_m[1]))
        fruit = None
        if closest is not None:
            distance, angle = sim_polar(float(closest.position_m[0]), float(closest.position_m[1]))
            fruit = FruitView(distance, angle, closest.size_m)
        return SceneView(
            fruit=fruit, scale_distance_m=scale_distance, scale_angle_rad=scale_angle,
            scale_active=self.task.scale_active, scale_state=self.task.scale_state,
            left_holding=self.driver.held_object("left") is not None,
            right_holding=self.driver.held_object("right") is not None,
            button_light=self.driver.button_light(),
            fruit_on_centre_spot=closest is not None and self.on_centre_spot(closest))

    def fruits_on_plate(self) -> list[str]:
        """The free (not held) fruits resting on the scale plate, closest to its centre first."""
        detections = self.driver.detect()
        scale = find(detections, "scale")
        assert scale is not None
        held = {self.driver.held_object(side) for side in SIDES}
        on_plate = [d for d in detections if d.kind == "fruit" and d.name not in held
                    and max(abs(d.position_m[0] - scale.position_m[0]), abs(d.position_m[1] - scale.position_m[1]))
                    <= scale.size_m / 2 and abs(d.position_m[2] - d.height_m / 2 - scale.top_z_m) <= ON_PLATE_M]
        return [d.name for d in sorted(on_plate, key=lambda d: planar_distance(d.position_m, scale.position_m))]

    def sync_scale(self) -> None:
        """Makes the task's scale bookkeeping follow the load cell (only while the stage has the scale on).

        The scale counts as weighing when its load cell reads at least the activation mass and a fruit other than
        one the reset laid there (:attr:`laid_on_scale`, inactive as in the reference) lies on the plate. The
        tested fruit leaving the plate deactivates the scale (as a pick does); a fruit weighed while the task
        says inactive activates it, and the task draws its verdict (``FruitShopTask.on_test``).
        """
        if not self.task.scale_on:
            return
        on_plate = self.fruits_on_plate()
        self.laid_on_scale &= set(on_plate)
        weighed = [name for name in on_plate if name not in self.laid_on_scale]
        active = self.driver.scale_reading().active and bool(weighed)
        if self.task.scale_active and not active:
            self.task.on_pick(self.task.tested_fruit if self.task.tested_fruit is not None else 0)
        elif active and not self.task.scale_active:
            self.task.on_test(self._index(weighed[0]), self.rng)

    def _observe(self, policy: str, outcome: PolicyOutcome) -> Observation:
        self.sync_scale()
        view = self.scene_view()
        info: dict[str, Any] = {"policy": policy, "success": outcome.success, "reason": outcome.reason,
                                "stage": int(self.stage), "state": self.get_state(),
                                "sim_time_s": self.driver.time_s()}
        if self.last_skill is not None:
            info["skill_time_s"] = self.last_skill.sim_time_s
        return Observation(encode_percept(view, self.config.percept), self.task.sensors(view).as_dict(), info)

    # ----------------------------------------------------------------- scene control (the experimenter)
    def arrange(self, arrangement: Arrangement) -> None:
        """Sets up a trial: the robot opens its hands and parks its arms (trajectories within the limits), the
        experimenter lays out ``arrangement``; when it starts with a fruit in hand, the robot holds its palm out
        above the closest fruit, the experimenter puts the fruit in and the hand closes. Then everything settles."""
        for side in SIDES:
            if self.driver.held_object(side) is not None:
                self.driver.release(side)
        for side in SIDES:
            self._move_arm(side, ready_configuration(self.context, side), "park")
        self.experimenter.lay_out(arrangement)
        if arrangement.hold_closest:
            closest = closest_fruit(self.driver.detect())
            assert closest is not None
            self._hold_out(closest.name, side_of(float(closest.position_m[1])))
        self.driver.advance(SETTLE_S)

    def _everything(self) -> tuple[str, ...]:
        return (*self.scene.fixtures, *self.scene.fruits)

    def _move_arm(self, side: Side, q: np.ndarray, why: str) -> bool:
        """A straight joint move of ``side``'s arm that may brush anything; False (logged) when it falls short."""
        try:
            move_chain(self.context, side, q, allowed=self._everything(), check=False)
        except SkillFailure as failure:
            LOG.warning("the %s arm's %s move fell short (%s); it stays where it stopped", side, why, failure)
            return False
        return True

    def _hold_out(self, name: str, side: Side) -> bool:
        """The robot holds ``side``'s palm at carry height above fruit ``name``; the experimenter puts it in."""
        fruit = find(self.driver.detect(), name)
        assert fruit is not None
        x, y = float(fruit.position_m[0]), float(fruit.position_m[1])
        for drop in LIFT_FALLBACKS_M:
            try:
                q = solve(self.context, side, (x, y, self.context.motion.carry_height_m - drop),
                          seed=ready_configuration(self.context, side))
            except SkillFailure:
                continue
            if not self._move_arm(side, q, "hold-out"):
                return False
            self.experimenter.place_in_hand(name, side)
            return self.driver.attach(side, name).ok
        return False

    def add_fruit(self, spec: FruitSpec, xy_m: tuple[float, float]) -> str:
        """Creates a fruit resting on the table at ``xy_m``; returns its name."""
        return self.experimenter.add_fruit(spec, xy_m)

    # ----------------------------------------------------------------- skills
    def _run(self, skill: Skill) -> PolicyOutcome:
        result = skill.run(self.context)
        self.last_skill = result
        if not result.success:
            self._recover()
        return PolicyOutcome(result.success, result.reason)

    def _recover(self) -> None:
        for side in SIDES:
            try:
                park(self.context, side)
            except SkillFailure:
                try:  # straight back, allowed to scrape along the fixtures it is stuck on
                    move_chain(self.context, side, ready_configuration(self.context, side),
                               allowed=tuple(self.scene.fixtures), check=False)
                except SkillFailure:  # again, allowed to push past the fruit too; else it stays where it is
                    self._move_arm(side, ready_configuration(self.context, side), "recovery")
        self.context.trajectory_log.clear()

    def _holding(self) -> tuple[Side, str] | None:
        for side in SIDES:
            name = self.driver.held_object(side)
            if name is not None:
                return side, name
        return None

    def _index(self, name: str) -> int:
        return self.fruit_names().index(name)

    def _scale_side(self) -> Side:
        return side_of(self.scene.fixture_xy_m["scale"][1])

    def situation(self) -> Situation:
        """What the preconditions look at now (from detections and grasp state)."""
        holding = self._holding()
        closest = closest_fruit(self.driver.detect())
        return Situation(held_side=None if holding is None else holding[0],
                         held_size_m=None if holding is None else self.scene.fruits[holding[1]][1].size_m,
                         closest_fruit=None if closest is None else self._index(closest.name),
                         fruit_count=len(self.scene.fruits), scale_on_left=self._scale_side() == "left")

    # ----------------------------------------------------------------- the policies' effects
    # Each runs only after FruitShopTask.precondition_failure found nothing in the way.
    def _pick(self) -> PolicyOutcome:
        closest = closest_fruit(self.driver.detect())
        assert closest is not None
        index = self._index(closest.name)
        outcome = self._run(PickFruit(closest.name, side_of(float(closest.position_m[1]))))
        if self._holding() is not None:
            self.task.on_pick(index)
            self.failed_picks.clear()
        else:
            in_a_row = self.failed_picks.record(closest.name)
            if 0 < self.twin_config.help_after_failed_picks <= in_a_row:
                self._move_within_reach(closest.name)
        return outcome

    def _move_within_reach(self, name: str) -> None:
        """The experimenter's help after repeated failed picks of fruit ``name`` (``docs/fidelity.md``).

        As a person supervising the robot would, the experimenter sets the fruit down on a free spot of the
        collection area (drawn from the run's generator, ``help_clearance_m`` clear of the other fruit and the
        scale) where a grasp of the arm on that side plans clear, trying up to ``help_spot_tries`` spots; after the
        last try the fruit stays on that spot.
        """
        self.failed_picks.clear()
        spec = self.scene.fruits[name][1]
        others = [(float(d.position_m[0]), float(d.position_m[1]), d.size_m / 2) for d in self.driver.detect()
                  if d.kind == "fruit" and d.name != name]
        scale_xy = self.scene.fixture_xy_m["scale"]
        for attempt in range(1, self.twin_config.help_spot_tries + 1):
            xy = collection_xy(self.rng, self.twin_config.layout, spec.size_m / 2 + self.twin_config.help_clearance_m,
                               list(others), scale_xy)
            self.experimenter.move(name, xy)
            detections = self.driver.detect()
            target = find(detections, name)
            assert target is not None
            try:  # the first IK solver only: a quick screen (a failed full search takes seconds)
                grasp_path(self.context, side_of(xy[1]), target, [d.name for d in detections if d.kind == "fruit"],
                           fallback=False)
            except SkillFailure as failure:
                LOG.debug("spot %d (%.3f, %.3f) m: %s", attempt, *xy, failure)
                continue
            LOG.info("the experimenter moved %s within reach to (%.3f, %.3f) m (spot %d)", name, *xy, attempt)
            return
        LOG.warning("the experimenter found no spot where %s can be grasped in %d tries", name,
                    self.twin_config.help_spot_tries)

    def _test(self) -> PolicyOutcome:
        holding = self._holding()
        assert holding is not None
        side, name = holding
        outcome = self._run(TestFruit(side, self.twin_config.scale_settle_s))
        if outcome.success:
            self.task.on_test(self._index(name), self.rng)
        return outcome

    def _sort(self, accept: bool) -> PolicyOutcome:
        table_z = self.scene.table_top_z_m
        if self.task.scale_active:
            tested = self.task.tested_fruit
            assert tested is not None
            outcome = self._run(SortFruit(accept, self._scale_side(), self.fruit_names()[tested], table_z))
            if outcome.success:
                self.task.on_sort_from_scale(accept)
            # on failure the load cell decides (sync_scale): the scale stays active while the fruit is still on it
            return outcome
        hand: Side = "left" if accept else "right"
        return self._run(SortFruit(accept, hand, None, table_z))

    def _accept(self) -> PolicyOutcome:
        return self._sort(accept=True)

    def _discard(self) -> PolicyOutcome:
        return self._sort(accept=False)

    def _change_hands(self) -> PolicyOutcome:
        holding = self._holding()
        assert holding is not None
        return self._run(ChangeHands(holding[0], self.config.layout.gripper_limit_m))

    def _place(self) -> PolicyOutcome:
        holding = self._holding()
        assert holding is not None
        return self._run(PlaceFruit(holding[0], self.scene.table_top_z_m, self.twin_config.layout.centre_tolerance_m))

    def _ask_nicely(self) -> PolicyOutcome:
        outcome = self._run(AskNicely())
        count = int(self.rng.integers(1, self.config.reset.ask_nicely_max_fruits + 1))
        layout = self.twin_config.layout
        for placement in collection_fruits(self.rng, layout, count, [], self.scene.fixture_xy_m["scale"]):
            self.experimenter.add(placement)
        self.rng.uniform()  # the reference always draws the extra-fruit chance, and adds none
        self.driver.advance(SETTLE_S)
        return outcome

    def _press_button(self) -> PolicyOutcome:
        side: Side = "left" if self.driver.held_object("left") is None else other_side("left")
        return self._run(PressButton(side))

    # ----------------------------------------------------------------- state
    def get_state(self) -> dict[str, Any]:
        """Returns fruits (spec and pose), grasps, scale, light, robot joints, task bookkeeping and the simulated
        clock (in physics steps)."""
        detections = {d.name: d for d in self.driver.detect()}
        fruits = []
        for name, (_, spec) in self.scene.fruits.items():
            found = detections[name]
            fruits.append({"name": name, "shape": spec.shape, "size_m": spec.size_m, "mass_kg": spec.mass_kg,
                           "position_m": [float(v) for v in found.position_m],
                           "orientation_xyzw": [float(v) for v in found.orientation_xyzw]})
        joints = self.driver.joint_names
        return {
            "fruits": fruits,
            "held": {side: self.driver.held_object(side) for side in SIDES},
            "scale_xy_m": list(self.scene.fixture_xy_m["scale"]),
            "button_light": self.driver.button_light(),
            "joints": dict(zip(joints, (float(v) for v in self.driver.read_joints(joints)), strict=True)),
            "task": self.task.get_state(),
            "laid_on_scale": sorted(self.laid_on_scale),
            "failed_picks": [self.failed_picks.fruit, self.failed_picks.count],
            "sim_steps": self.driver.step_count,
        }

    def set_state(self, state: dict[str, Any]) -> None:
        """Restores a state from :meth:`get_state`: joints, scale, fruit poses, grasps, light, bookkeeping, and the
        simulated clock when it is ahead of this world's (so a resumed run's time, and its bag, go on)."""
        self.driver.release_all()
        remove_fruits(self.scene)
        move_scale(self.scene, *state["scale_xy_m"])
        names = tuple(state["joints"])
        self.driver.reset_joints(names, np.array([state["joints"][n] for n in names]))
        for fruit in state["fruits"]:
            spec = FruitSpec(fruit["shape"], float(fruit["size_m"]), float(fruit["mass_kg"]))
            name = spawn_fruit(self.scene, spec, fruit["position_m"])
            place_fruit(self.scene, name, fruit["position_m"], fruit["orientation_xyzw"])
        for side in SIDES:
            held = state["held"].get(side)
            if held is not None:
                self.driver.restore_grasp(side, held)
        self.driver.set_button_light(bool(state["button_light"]))
        self.restore_bookkeeping(state)
        if int(state.get("sim_steps", 0)) > self.driver.step_count:  # the clock goes on (a resumed run's bag)
            self.driver.continue_time(int(state["sim_steps"]))

    def restore_bookkeeping(self, state: dict[str, Any]) -> None:
        """Restores the task's bookkeeping, the reset's scale fruits and the failed-pick count of ``state``."""
        self.task.set_state(state["task"])
        self.laid_on_scale = set(state.get("laid_on_scale", ()))
        fruit, count = state.get("failed_picks", ("", 0))
        self.failed_picks = FailedPicks(str(fruit), int(count))
