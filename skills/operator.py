"""How the driver conformance suite sets up scenes on any driver: the :class:`SceneOperator` and driver factories.

A driver factory is a zero-argument callable named ``package.module:factory`` (``pytest --driver
package.module:factory`` or ``emdb check-driver package.module:factory``) that returns a :class:`DriverUnderTest`:
the driver and the operator of its scene. On the twin and the kinematic fake the operator teleports bodies; on a
real robot a person answers it (:attr:`SceneOperator.needs_person` is True, and the suite's tests that need it are
marked ``operator``). Positions are in the driver's base frame (``skills.driver.BASE_FRAME``).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal, Protocol, runtime_checkable

from skills.driver import RobotDriver
from skills.errors import DriverLoadError
from skills.kinematics import Side

FruitShape = Literal["sphere", "cylinder"]


@dataclass(frozen=True)
class FruitRequest:
    """A fruit the operator is asked to put somewhere.

    Attributes:
        size_m: diameter (largest horizontal dimension), 0.03-0.10 m in this task.
        shape: ``sphere`` or upright ``cylinder`` (height 0.8 x diameter).
        mass_kg: mass (what the scale should read).
    """

    size_m: float = 0.06
    shape: FruitShape = "sphere"
    mass_kg: float = 0.15


@runtime_checkable
class SceneOperator(Protocol):
    """The person (or simulator) that arranges the robot's surroundings for a test.

    Every method returns once the scene is as asked; a real operator confirms by hand. None of these is a robot
    skill: the robot does not move objects here (except ``home``, which moves the robot to its home posture).
    """

    @property
    def needs_person(self) -> bool:
        """True when a person carries out the requests (a real robot); tests that need it are marked."""
        ...

    def home(self) -> None:
        """Empties both hands (objects stay where they are) and brings the robot to its home posture: both arms
        parked beside the table, torso and head as after start-up. The button light is left as it is."""
        ...

    def remove_objects(self, names: Sequence[str] | None = None) -> None:
        """Takes the named fruits (None: every fruit) off the table, the scale, the baskets and the hands."""
        ...

    def place_fruit(self, fruit: FruitRequest, position_m: Sequence[float]) -> str:
        """Puts a fruit with its centre at ``position_m`` and returns its detection name.

        A centre at a surface's height plus half the fruit's height rests on that surface (table, scale plate,
        basket floor); a centre in the air means the fruit is held there (a person holds it still, the twin keeps
        it fixed) until the robot grasps it or :meth:`remove_objects` takes it.
        """
        ...

    def set_button_light(self, on: bool) -> None:
        """Switches the setup's fake button light (a real setup's light is a software output)."""
        ...


@dataclass(frozen=True)
class DriverUnderTest:
    """What a driver factory returns.

    Attributes:
        driver: the driver (connected or not; the suite calls ``connect``).
        operator: the operator of its scene.
        close: releases everything the factory made (the simulator, the connection); called once at the end.
        hand_sides: the hands the suite may test.
        robot_urdf: the robot's URDF, for the suite's forward kinematics (None: the twin's prepared TIAGo++).
    """

    driver: RobotDriver
    operator: SceneOperator
    close: Callable[[], None]
    hand_sides: tuple[Side, ...] = ("left", "right")
    robot_urdf: Path | None = None


#: The signature of a driver factory named on the command line.
DriverFactory = Callable[[], DriverUnderTest]


def load_factory(spec: str) -> DriverFactory:
    """Imports the factory named ``package.module:factory``.

    Raises:
        DriverLoadError: the spec is malformed, the module does not import, or the attribute is not callable.
    """
    module_name, sep, attribute = spec.partition(":")
    if not sep or not module_name or not attribute:
        raise DriverLoadError(f"driver factory {spec!r}: expected 'package.module:factory'")
    try:
        module = importlib.import_module(module_name)
    except ImportError as error:
        raise DriverLoadError(f"driver factory {spec!r}: cannot import {module_name}: {error}") from error
    factory = module.__dict__.get(attribute)
    if not callable(factory):
        raise DriverLoadError(f"driver factory {spec!r}: {module_name} has no callable {attribute!r}")
    return _checked(spec, factory)


def _checked(spec: str, factory: Callable[[], object]) -> DriverFactory:
    def make() -> DriverUnderTest:
        made = factory()
        if not isinstance(made, DriverUnderTest):
            raise DriverLoadError(f"driver factory {spec!r} returned {type(made).__name__}, "
                                  "expected skills.operator.DriverUnderTest")
        if not isinstance(made.driver, RobotDriver):
            raise DriverLoadError(f"driver factory {spec!r}: {type(made.driver).__name__} is not a RobotDriver")
        return made
    return make
