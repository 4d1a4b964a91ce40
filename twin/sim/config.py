"""Typed configuration of the PyBullet twin: physics and motion settings, and its layout.

The layout (:class:`twin.world.twin_layout.TwinLayout`, re-exported here) lives in the world layer, because the
discrete world can take it too (``--layout twin``); the twin only builds it in PyBullet.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from skills.config import MotionConfig
from skills.driver import ATTACH_TOLERANCE_M, AccelerationDefaults
from twin.errors import ConfigError, check_flag, check_int, check_number
from twin.world.twin_layout import TwinLayout

__all__ = ["TwinConfig", "TwinLayout"]


@dataclass(frozen=True)
class TwinConfig:
    """Everything the twin needs beyond the shared :class:`twin.world.config.WorldConfig`.

    Attributes:
        layout: reachable layout of the scene.
        motion: arm motion settings.
        time_step_s: physics step (240 Hz as measured).
        gui: open a PyBullet window (needs a display) instead of headless DIRECT.
        cache_dir: where the prepared robot URDF and generated fruit URDFs go; None means the env var
            ``EMDB_TWIN_CACHE`` or ``~/.cache/emdb-twin``.
        ik_solver: the IK solver tried first, ``"dls"`` (damped least squares) or ``"pink"`` (pin-pink QP); the
            other one is the fallback. DLS first measured best inside skills (docs/benchmarks.md).
        echo_speech: print what the robot says (ask_nicely's request).
        scale_settle_s: time the scale needs to read a steady mass.
        scale_active_kg: the scale is active while its load cell reads at least this mass.
        control_rate_hz: rate at which the driver updates motor targets while it executes a trajectory.
        monitor_rate_hz: rate of the driver's contact, stop and goal checks and of its device polling.
        attach_tolerance_m: largest distance of a fruit from a hand's power-grasp position for an attach.
        contact_force_n: a robot contact with a non-allowed body pushing harder than this stops a trajectory.
        acceleration: acceleration limits the driver reports (the TIAGo++ URDF has none).
        help_after_failed_picks: after this many failed picks of the same fruit in a row (within a trial), the
            experimenter moves that fruit to a spot of the collection area where a grasp plans (0 = never; see
            ``docs/fidelity.md``).
        help_spot_tries: spots the experimenter tries (each drawn from the run's generator) before giving up.
        help_clearance_m: extra gap the experimenter leaves around a moved fruit (room for the hand).
    """

    layout: TwinLayout = field(default_factory=TwinLayout)
    motion: MotionConfig = field(default_factory=MotionConfig)
    time_step_s: float = 1.0 / 240.0
    gui: bool = False
    cache_dir: Path | None = None
    ik_solver: str = "dls"
    echo_speech: bool = True
    scale_settle_s: float = 0.4
    scale_active_kg: float = 0.003
    control_rate_hz: float = 240.0
    monitor_rate_hz: float = 60.0
    attach_tolerance_m: float = ATTACH_TOLERANCE_M
    contact_force_n: float = 1.0
    acceleration: AccelerationDefaults = field(default_factory=AccelerationDefaults)
    help_after_failed_picks: int = 2
    help_spot_tries: int = 8
    help_clearance_m: float = 0.04

    def __post_init__(self) -> None:
        if not isinstance(self.layout, TwinLayout):
            raise ConfigError(f"twin.layout={self.layout!r}: expected TwinLayout")
        if not isinstance(self.motion, MotionConfig):
            raise ConfigError(f"twin.motion={self.motion!r}: expected MotionConfig")
        check_number("twin.time_step_s", self.time_step_s, 0, low_open=True)
        check_number("twin.scale_settle_s", self.scale_settle_s, 0, low_open=True)
        for name in ("scale_active_kg", "control_rate_hz", "monitor_rate_hz", "attach_tolerance_m",
                     "contact_force_n"):
            check_number(f"twin.{name}", getattr(self, name), 0, low_open=True)
        if not isinstance(self.acceleration, AccelerationDefaults):
            raise ConfigError(f"twin.acceleration={self.acceleration!r}: expected AccelerationDefaults")
        check_int("twin.help_after_failed_picks", self.help_after_failed_picks, 0)
        check_int("twin.help_spot_tries", self.help_spot_tries, 1)
        check_number("twin.help_clearance_m", self.help_clearance_m, 0)
        if self.ik_solver not in ("dls", "pink"):
            raise ConfigError(f"twin.ik_solver={self.ik_solver!r}: allowed 'dls', 'pink'")
        for name in ("gui", "echo_speech"):
            check_flag(f"twin.{name}", getattr(self, name))
