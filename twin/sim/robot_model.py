"""Prepares TIAGo++ (``tiago_dual.urdf`` from example-robot-data) for PyBullet and Pinocchio at run time.

Recipe of ``sim-stack.md`` section 1: every movable joint except the torso lift, the two head joints and the 14
arm joints becomes fixed (Hey5 fingers, casters, wheels, suspension), ``<gazebo>`` and ``<transmission>`` go,
mesh paths become absolute, and the file is written atomically (temp file + ``os.replace``) into the cache folder
so parallel processes never read a half-written file. The meshes stay in the installed package.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Final

from skills.kinematics import ROBOT_URDF_RELATIVE, RobotFilesError, example_robot_data_root
from twin.errors import TwinError

PACKAGE_PREFIX: Final[str] = "package://example-robot-data/"
TORSO_JOINT: Final[str] = "torso_lift_joint"
HEAD_JOINTS: Final[tuple[str, ...]] = ("head_1_joint", "head_2_joint")
LEFT_ARM_JOINTS: Final[tuple[str, ...]] = tuple(f"arm_left_{i}_joint" for i in range(1, 8))
RIGHT_ARM_JOINTS: Final[tuple[str, ...]] = tuple(f"arm_right_{i}_joint" for i in range(1, 8))
MOVABLE_JOINTS: Final[tuple[str, ...]] = (TORSO_JOINT, *HEAD_JOINTS, *LEFT_ARM_JOINTS, *RIGHT_ARM_JOINTS)
#: Bump when the preprocessing changes, so stale cached files are not reused.
RECIPE_VERSION: Final[int] = 2
#: Padding boxes around the Hey5 hands (a planning margin, not a body): dropped so a fruit can touch the palm.
SAFETY_BOX_SUFFIX: Final[str] = "_safety_box"


class RobotModelError(TwinError):
    """The robot description could not be found or prepared."""


def example_robot_data_dir() -> Path:
    """Returns the installed ``example-robot-data`` share folder (the one holding ``robots/``).

    Raises:
        RobotModelError: the package is not installed or has no TIAGo++ description.
    """
    try:
        return example_robot_data_root()
    except RobotFilesError as error:
        raise RobotModelError(str(error)) from error


def cache_dir(override: Path | None = None) -> Path:
    """Returns (and creates) the cache folder: ``override``, else ``$EMDB_TWIN_CACHE``, else ``~/.cache/emdb-twin``."""
    folder = override or Path(os.environ.get("EMDB_TWIN_CACHE", Path.home() / ".cache" / "emdb-twin"))
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def write_atomically(path: Path, text: str) -> None:
    """Writes ``text`` to ``path`` through a temp file in the same folder and ``os.replace``."""
    handle, temp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    try:
        with os.fdopen(handle, "w", encoding="utf-8") as stream:
            stream.write(text)
        os.replace(temp, path)
    except BaseException:
        Path(temp).unlink(missing_ok=True)
        raise


def prepared_urdf_text(source: Path, package_root: Path) -> str:
    """Returns the preprocessed URDF text of ``source`` (locked joints, no gazebo/transmission, no hand safety
    boxes, absolute meshes)."""
    tree = ET.parse(source)
    robot = tree.getroot()
    for tag in ("gazebo", "transmission"):
        for element in robot.findall(tag):
            robot.remove(element)
    for link in robot.findall("link"):
        if link.get("name", "").endswith(SAFETY_BOX_SUFFIX):
            for collision in link.findall("collision"):
                link.remove(collision)
    for joint in robot.findall("joint"):
        if joint.get("type") != "fixed" and joint.get("name") not in MOVABLE_JOINTS:
            joint.set("type", "fixed")
            for child in ("limit", "dynamics", "safety_controller", "mimic"):
                for element in joint.findall(child):
                    joint.remove(element)
    for mesh in robot.iter("mesh"):
        filename = mesh.get("filename", "")
        if filename.startswith(PACKAGE_PREFIX):
            mesh.set("filename", str(package_root / filename[len(PACKAGE_PREFIX):]))
    return ET.tostring(robot, encoding="unicode")


def portable_urdf_text(text: str, package_root: Path | None = None) -> str:
    """Returns prepared URDF ``text`` with its absolute mesh paths turned back into ``package://example-robot-data/``.

    The result names meshes the way ROS 2 tools resolve them on any machine (``docs/viewing.md``); the kinematics
    and every other element are unchanged.
    """
    root = str(package_root or example_robot_data_dir())
    tree = ET.fromstring(text)
    for mesh in tree.iter("mesh"):
        filename = mesh.get("filename", "")
        if filename.startswith(root + "/"):
            mesh.set("filename", PACKAGE_PREFIX + filename[len(root) + 1:])
    return ET.tostring(tree, encoding="unicode")


def prepared_robot_urdf(cache_override: Path | None = None) -> Path:
    """Returns the path of the prepared TIAGo++ URDF, building it into the cache folder on first use.

    The file name carries a hash of the source path and the recipe version, so different installs or recipes
    never share a file. The write is atomic; concurrent first uses produce identical files.
    """
    root = example_robot_data_dir()
    source = root / ROBOT_URDF_RELATIVE
    key = hashlib.sha1(f"{source}:{source.stat().st_size}:{RECIPE_VERSION}".encode()).hexdigest()[:12]
    target = cache_dir(cache_override) / f"tiago_dual_locked_{key}.urdf"
    if not target.is_file():
        write_atomically(target, prepared_urdf_text(source, root))
    return target
