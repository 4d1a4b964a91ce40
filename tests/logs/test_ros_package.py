"""The ROS 2 interface package ros/emdb_msgs holds exactly the recorder's message definitions."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

from logs.types import MSG_NAMES, MSG_PACKAGE, msg_text

PACKAGE = Path(__file__).resolve().parents[2] / "ros" / MSG_PACKAGE


def test_msg_files_are_copies_of_the_one_source() -> None:
    shipped = sorted(p.stem for p in (PACKAGE / "msg").glob("*.msg"))
    assert shipped == sorted(MSG_NAMES)
    for name in MSG_NAMES:
        assert (PACKAGE / "msg" / f"{name}.msg").read_text(encoding="utf-8") == msg_text(name), (
            f"ros/emdb_msgs/msg/{name}.msg differs from logs/msg/{name}.msg: run `make ros-msgs`")


def test_cmake_generates_every_message_and_the_manifest_names_the_package() -> None:
    cmake = (PACKAGE / "CMakeLists.txt").read_text(encoding="utf-8")
    assert re.search(r"project\(\s*emdb_msgs\s*\)", cmake)
    assert sorted(re.findall(r'"msg/(\w+)\.msg"', cmake)) == sorted(MSG_NAMES)
    manifest = ET.parse(PACKAGE / "package.xml").getroot()
    assert manifest.get("format") == "3"
    assert manifest.findtext("name") == MSG_PACKAGE
    assert manifest.findtext("member_of_group") == "rosidl_interface_packages"
    assert {e.text for e in manifest.findall("buildtool_depend")} >= {"ament_cmake", "rosidl_default_generators"}
    depends = {e.text for e in manifest.findall("depend")}
    used = {m.group(1) for name in MSG_NAMES for m in re.finditer(r"^(\w+)/\w+", msg_text(name), re.M)}
    assert used <= depends, f"message dependencies {used - depends} missing from package.xml"


def test_field_names_follow_ros_conventions() -> None:
    for name in MSG_NAMES:
        assert re.fullmatch(r"[A-Z][A-Za-z0-9]*", name)
        for line in msg_text(name).splitlines():
            code = line.split("#", 1)[0].strip()
            if code:
                field = code.split()[1]
                assert re.fullmatch(r"[a-z][a-z0-9_]*", field), (name, field)


def test_mesh_package_name_resolves_in_ros_2_and_through_the_ros_1_stand_in() -> None:
    from twin.sim.robot_model import PACKAGE_PREFIX, example_robot_data_dir
    from twin.sim.scene import robot_description

    name = PACKAGE_PREFIX.removeprefix("package://").strip("/")
    uris = set(re.findall(r'filename="(package://[^/"]+/)', robot_description()))
    assert uris == {PACKAGE_PREFIX}
    share = example_robot_data_dir()
    # ROS 2 looks the name up in the ament index of the prefix (AMENT_PREFIX_PATH=.../cmeel.prefix)
    assert (share.parent / "ament_index" / "resource_index" / "packages" / name).is_file()
    # ROS 1 (rospack) goes by the package.xml's <name>, which the installed one does not match
    assert ET.parse(share / "package.xml").getroot().findtext("name") != name
    stand_in = Path(__file__).resolve().parents[2] / "ros" / name / "package.xml"
    assert ET.parse(stand_in).getroot().findtext("name") == name
