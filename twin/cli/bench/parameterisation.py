"""ruckig against toppra for timing the skills' straight joint moves (the measurement behind the choice).

Random start/goal pairs of one arm's chain (torso + 7 joints) inside the joint limits, URDF velocity limits,
acceleration limits of :class:`skills.driver.AccelerationDefaults`, jerk 10 x the acceleration for ruckig. Each
method's duration, largest deviation from the straight joint line (what the collision check samples), peak
velocity and acceleration relative to the limits, and compute time per move. toppra is the optional extra
``bench`` (``pip install -e .[bench]``).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from skills.config import MotionConfig
from skills.driver import AccelerationDefaults, JointLimits
from skills.kinematics import RobotKinematics, raw_robot_urdf
from skills.trajectory import path_profile


def _line_deviation(q: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    s = (q - a) @ (b - a) / float((b - a) @ (b - a))
    return float(np.abs(q - (a + np.outer(s, b - a))).max())


def bench_parameterisation(moves: int = 200, seed: int = 0) -> dict[str, dict[str, Any]]:
    """Returns per method: median duration, max line deviation, peak v / a ratios, compute ms per move."""
    import ruckig
    import toppra
    import toppra.algorithm
    import toppra.constraint

    toppra.setup_logging("WARNING")
    chain = RobotKinematics.from_urdf(raw_robot_urdf()).chains["right"]
    accel = AccelerationDefaults()
    vmax = np.array(chain.model.velocityLimit, dtype=np.float64)
    amax = np.array([accel.prismatic_m_s2] + [accel.revolute_rad_s2] * 7)
    jmax = amax * MotionConfig().jerk_per_acceleration_hz
    limits = JointLimits(chain.joint_names, chain.lower, chain.upper, vmax, np.ones(8), amax)
    generator = np.random.default_rng(seed)
    pairs = [(generator.uniform(chain.lower, chain.upper), generator.uniform(chain.lower, chain.upper))
             for _ in range(moves)]

    def ruckig_phase(a: np.ndarray, b: np.ndarray) -> tuple[float, Any]:
        request = ruckig.InputParameter(8)
        request.current_position, request.target_position = list(a), list(b)
        request.max_velocity, request.max_acceleration, request.max_jerk = list(vmax), list(amax), list(jmax)
        request.synchronization = ruckig.Synchronization.Phase
        profile = ruckig.Trajectory(8)
        ruckig.Ruckig(8).calculate(request, profile)
        return profile.duration, lambda t: tuple(np.array(v) for v in profile.at_time(t))

    def ruckig_path(a: np.ndarray, b: np.ndarray) -> tuple[float, Any]:
        delta = b - a
        length = np.abs(delta)
        profile = path_profile(float(np.min(limits.velocity / length)), float(np.min(limits.acceleration / length)),
                               float(np.min(jmax / length)))
        return profile.duration, lambda t: tuple(a * (i == 0) + delta * v[0] for i, v in enumerate(profile.at_time(t)))

    def toppra_line(a: np.ndarray, b: np.ndarray) -> tuple[float, Any]:
        path = toppra.SplineInterpolator([0.0, 1.0], np.vstack([a, b]))
        constraints = [toppra.constraint.JointVelocityConstraint(np.vstack([-vmax, vmax]).T),
                       toppra.constraint.JointAccelerationConstraint(np.vstack([-amax, amax]).T)]
        algorithm = toppra.algorithm.TOPPRA(constraints, path, parametrizer="ParametrizeConstAccel")
        trajectory = algorithm.compute_trajectory()
        return trajectory.duration, lambda t: (trajectory(t), trajectory(t, 1), trajectory(t, 2))

    results: dict[str, dict[str, Any]] = {}
    for name, method in (("ruckig, 1-D path parameter (used)", ruckig_path),
                         ("ruckig, 8-DoF phase synchronisation", ruckig_phase),
                         ("toppra, straight line", toppra_line)):
        start = time.perf_counter()
        timed = [method(a, b) for a, b in pairs]
        compute_ms = (time.perf_counter() - start) / moves * 1000.0
        durations, deviations, off_line, peak_v, peak_a = [], [], 0, 0.0, 0.0
        for (a, b), (duration, at) in zip(pairs, timed, strict=True):
            samples = [at(t) for t in np.linspace(0.0, duration, 100)]
            q = np.array([s[0] for s in samples])
            deviation = _line_deviation(q, a, b)
            durations.append(duration)
            deviations.append(deviation)
            off_line += int(deviation > 1e-6)
            peak_v = max(peak_v, float(np.max(np.abs([s[1] for s in samples]) / vmax)))
            peak_a = max(peak_a, float(np.max(np.abs([s[2] for s in samples]) / amax)))
        results[name] = {"median_duration_s": float(np.median(durations)), "max_line_deviation": max(deviations),
                         "moves_off_the_line": off_line, "peak_velocity_ratio": peak_v,
                         "peak_acceleration_ratio": peak_a, "compute_ms_per_move": compute_ms}
    return results
