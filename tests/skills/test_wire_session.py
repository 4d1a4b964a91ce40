"""Networking rules of the wire: endpoints, loopback, scouting off, authentication off loopback."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from skills.errors import SkillsConfigError
from skills.wire.session import Credentials, endpoint_host, is_loopback, require_auth_off_loopback, zenoh_config


def test_endpoints_parse_and_loopback_is_recognised() -> None:
    assert endpoint_host("tcp/127.0.0.1:7447") == "127.0.0.1"
    assert endpoint_host("tcp/[::1]:7447") == "::1"
    assert is_loopback("tcp/127.0.0.1:7447") and is_loopback("tcp/localhost:1") and is_loopback("tcp/[::1]:2")
    assert not is_loopback("tcp/192.168.1.20:7447") and not is_loopback("tcp/0.0.0.0:7447")
    for bad in ("127.0.0.1:7447", "tcp/127.0.0.1", "xyz/127.0.0.1:1", "tcp/127.0.0.1:0", "tcp/h:99999"):
        with pytest.raises(SkillsConfigError, match="endpoint"):
            endpoint_host(bad)


def test_listening_off_loopback_needs_authentication(tmp_path: Path) -> None:
    with pytest.raises(SkillsConfigError, match="not loopback"):
        require_auth_off_loopback("tcp/0.0.0.0:7447", Credentials())
    dictionary = tmp_path / "users.txt"
    dictionary.write_text("robot:secret\n")
    require_auth_off_loopback("tcp/0.0.0.0:7447", Credentials(dictionary_file=str(dictionary)))
    require_auth_off_loopback("tls/0.0.0.0:7447", Credentials())
    require_auth_off_loopback("tcp/127.0.0.1:7447", Credentials())


def test_credentials_file_and_pairs(tmp_path: Path) -> None:
    path = tmp_path / "me.txt"
    path.write_text("robot:secret\n")
    assert Credentials.from_file(path) == Credentials("robot", "secret")
    path.write_text("no-colon\n")
    with pytest.raises(SkillsConfigError, match="user:password"):
        Credentials.from_file(path)
    with pytest.raises(SkillsConfigError, match="together"):
        Credentials(user="robot")


def test_zenoh_config_has_only_the_given_endpoints_and_no_scouting() -> None:
    pytest.importorskip("zenoh")
    config = json.loads(str(zenoh_config("client", connect=("tcp/127.0.0.1:7447",), connect_timeout_s=1.5,
                                         credentials=Credentials("robot", "secret"))))
    assert config["mode"] == "client"
    assert config["connect"]["endpoints"] == ["tcp/127.0.0.1:7447"]
    assert config["listen"]["endpoints"] == []
    assert config["scouting"]["multicast"]["enabled"] is False
    assert config["scouting"]["gossip"]["enabled"] is False
    assert config["transport"]["auth"]["usrpwd"]["user"] == "robot"
