"""URDF preparation, scene templates and the Pinocchio model (no physics stepping)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from skills.ik import DOWN, STALL_ITERATIONS, IkSettings, IkTarget, _norm, solve_dls, solve_pink
from skills.kinematics import FINGERTIP_OFFSET_M, RobotKinematics, chain_joint_names
from twin.sim.bullet import pb
from twin.sim.config import TwinConfig
from twin.sim.robot_model import MOVABLE_JOINTS, prepared_robot_urdf, prepared_urdf_text
from twin.sim.scene import build_scene
from urdf import TEMPLATES, render_urdf


@pytest.fixture(scope="module")
def urdf_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return prepared_robot_urdf(tmp_path_factory.mktemp("cache"))


def test_prepared_urdf_locks_everything_but_torso_head_and_arms(urdf_path: Path) -> None:
    robot = ET.parse(urdf_path).getroot()
    movable = {j.get("name") for j in robot.findall("joint") if j.get("type") != "fixed"}
    assert movable == set(MOVABLE_JOINTS)
    assert len(movable) == 17
    assert robot.findall("gazebo") == [] and robot.findall("transmission") == []
    meshes = [m.get("filename", "") for m in robot.iter("mesh")]
    assert meshes and all(Path(m).is_absolute() and Path(m).is_file() for m in meshes)


def test_preparation_is_cached_and_leaves_no_temp_files(tmp_path: Path) -> None:
    first = prepared_robot_urdf(tmp_path)
    stamp = first.stat().st_mtime_ns
    assert prepared_robot_urdf(tmp_path) == first
    assert first.stat().st_mtime_ns == stamp
    assert [p.name for p in tmp_path.iterdir()] == [first.name]


def test_cache_folder_follows_the_environment_variable(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("EMDB_TWIN_CACHE", str(tmp_path / "elsewhere"))
    assert prepared_robot_urdf().parent == tmp_path / "elsewhere"


def test_preprocessing_is_deterministic(urdf_path: Path) -> None:
    from skills.kinematics import ROBOT_URDF_RELATIVE
    from twin.sim.robot_model import example_robot_data_dir

    root = example_robot_data_dir()
    assert prepared_urdf_text(root / ROBOT_URDF_RELATIVE, root) == urdf_path.read_text(encoding="utf-8")


def test_templates_render_and_report_missing_parameters() -> None:
    text = render_urdf("fruit_sphere", radius=0.03, mass=0.1, inertia=3.6e-5, rgba="1 0 0 1")
    sphere = ET.fromstring(text).find("link/collision/geometry/sphere")
    assert sphere is not None and float(sphere.get("radius", "0")) == pytest.approx(0.03)
    with pytest.raises(KeyError):
        render_urdf("fruit_sphere", radius=0.03)
    with pytest.raises(KeyError):
        render_urdf("no_such_template")
    assert set(TEMPLATES) >= {"table", "scale", "basket", "button"}


def test_pinocchio_fingertip_matches_pybullet_links(urdf_path: Path) -> None:
    """Joint order is mapped by name: Pinocchio's tip equals PyBullet's hand link frame + the tip offset."""
    kinematics = RobotKinematics.from_urdf(urdf_path)
    scene = build_scene(TwinConfig(cache_dir=urdf_path.parent))
    generator = np.random.default_rng(3)
    tips_in_link: dict[str, list[np.ndarray]] = {"left": [], "right": []}
    try:
        for _ in range(10):
            for side, chain in kinematics.chains.items():
                q = generator.uniform(chain.lower, chain.upper)
                for name, value in zip(chain_joint_names(side), q, strict=True):
                    pb.resetJointState(scene.robot, scene.joint_index[name], value, physicsClientId=scene.client)
                link = pb.getLinkState(scene.robot, scene.joint_index[f"arm_{side}_7_joint"],
                                       computeForwardKinematics=True, physicsClientId=scene.client)
                rotation = np.array(pb.getMatrixFromQuaternion(link[5])).reshape(3, 3)
                tips_in_link[side].append(rotation.T @ (chain.tip_pose(q).translation - np.array(link[4])))
    finally:
        pb.disconnect(scene.client)
    for tips in tips_in_link.values():
        # A wrong name mapping would move Pinocchio's tip relative to PyBullet's hand link between configurations.
        spread = np.ptp(np.array(tips), axis=0)
        assert np.all(spread < 1e-5), (side, spread)
        assert 0.15 < np.linalg.norm(tips[0]) < 0.40  # the hand's length
    assert FINGERTIP_OFFSET_M == pytest.approx(0.10)


@pytest.mark.parametrize("solver", [solve_dls, solve_pink])
def test_ik_reaches_a_table_target_within_limits(urdf_path: Path, solver: object) -> None:
    chain = RobotKinematics.from_urdf(urdf_path).chains["left"]
    seed = np.array([0.2, 0.2, -0.6, -1.2, 1.8, 0.0, 0.0, 0.0])
    target = IkTarget(np.array([0.55, 0.25, 0.85]), DOWN)
    solution = solver(chain, seed, target)  # type: ignore[operator]
    assert solution.success
    pose = chain.tip_pose(solution.q)
    assert np.linalg.norm(pose.translation - target.position_m) < 1.5e-3
    assert pose.rotation[:, 0] @ DOWN > np.cos(0.03)
    assert np.all(solution.q >= chain.lower - 1e-9) and np.all(solution.q <= chain.upper + 1e-9)


@pytest.mark.parametrize("solver", [solve_dls, solve_pink])
def test_ik_reports_an_unreachable_target_without_raising(urdf_path: Path, solver: object) -> None:
    chain = RobotKinematics.from_urdf(urdf_path).chains["right"]
    solution = solver(chain, np.zeros(8), IkTarget(np.array([1.6, -0.2, 0.8]), DOWN))  # type: ignore[operator]
    assert not solution.success
    assert solution.position_error_m > 0.2


@pytest.mark.parametrize("solver", [solve_dls, solve_pink])
def test_ik_attempts_on_an_unreachable_target_stop_when_they_stall(urdf_path: Path, solver: object) -> None:
    chain = RobotKinematics.from_urdf(urdf_path).chains["right"]
    settings = IkSettings()
    solution = solver(chain, np.zeros(8), IkTarget(np.array([1.6, -0.2, 0.8]), DOWN), settings)  # type: ignore[operator]
    attempts = settings.restarts + 1
    # Without the stall rule every attempt runs to max_iterations; an arm stretched towards a point 1.6 m away
    # stops improving within a few iterations, so each attempt ends at most a stall window after that.
    assert solution.iterations < attempts * settings.max_iterations / 2
    assert solution.iterations > attempts * STALL_ITERATIONS


def test_gui_without_a_display_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    from twin.errors import ConfigError

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(ConfigError, match="display"):
        build_scene(TwinConfig(gui=True))


def test_twin_config_names_bad_fields() -> None:
    from skills.config import MotionConfig
    from twin.errors import ConfigError
    from twin.sim.config import TwinLayout

    with pytest.raises(ConfigError, match="twin.ik_solver='ikfast'"):
        TwinConfig(ik_solver="ikfast")
    with pytest.raises(ConfigError, match="collection_distance_m"):
        TwinLayout(collection_distance_m=(0.9, 0.5))
    with pytest.raises(ValueError, match="motion.carry_height_m"):
        MotionConfig(carry_height_m=-1.0)


def test_ik_norm_has_the_bits_of_numpys_norm() -> None:
    # The DLS loop's own norm must round as np.linalg.norm does, so the solver's results stay what they were.
    generator = np.random.default_rng(3)
    for size in (3, 6, 9):
        for vector in generator.normal(scale=generator.uniform(1e-6, 10.0), size=(2000, size)):
            assert _norm(vector) == float(np.linalg.norm(vector))
