"""``emdb run --robot`` presents credentials to a server that demands them, and trusts a TLS server's CA."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

from skills.errors import DriverTimeout
from skills.zenoh_driver import ZenohDriver, ZenohDriverConfig
from tests.twin.wire.served import serving
from twin.cli.main import main

pytest.importorskip("zenoh")
pytestmark = pytest.mark.slow

RUN = ["run", "--condition", "baseline", "--seed", "0", "--trials", "1", "--max-iterations", "2", "--no-progress"]


def test_a_run_presents_the_credentials_the_server_demands(tmp_path: Path) -> None:
    dictionary = tmp_path / "users.txt"
    dictionary.write_text("emdb:s3cret\n")
    mine = tmp_path / "robot.txt"
    mine.write_text("emdb:s3cret\n")
    wrong = tmp_path / "wrong.txt"
    wrong.write_text("emdb:guess\n")
    with serving(tmp_path / "serve.log", "--auth-dictionary", str(dictionary)) as served:
        with pytest.raises(DriverTimeout, match=served.endpoint):
            ZenohDriver(ZenohDriverConfig(endpoint=served.endpoint)).connect(timeout_s=2.0)
        robot = ["--robot", f"zenoh:{served.endpoint}"]
        assert main([*RUN, "--out", str(tmp_path / "refused"), *robot, "--robot-credentials", str(wrong)]) == 1
        assert main([*RUN, "--out", str(tmp_path / "run"), *robot, "--robot-credentials", str(mine)]) == 0
    assert len((tmp_path / "run" / "iterations.csv").read_text().splitlines()) == 2 + 1


@pytest.mark.skipif(shutil.which("openssl") is None, reason="needs openssl to make a test certificate")
def test_a_run_over_tls_trusts_the_given_certificate_authority(tmp_path: Path) -> None:
    def openssl(*args: str) -> None:
        subprocess.run(["openssl", *args], cwd=tmp_path, check=True, capture_output=True)

    openssl("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", "ca.key", "-out", "ca.pem", "-days", "1",
            "-subj", "/CN=emdb test CA")
    openssl("req", "-newkey", "rsa:2048", "-nodes", "-keyout", "server.key", "-out", "server.csr", "-subj",
            "/CN=localhost")
    (tmp_path / "ext.cnf").write_text("subjectAltName=DNS:localhost\n")
    openssl("x509", "-req", "-in", "server.csr", "-CA", "ca.pem", "-CAkey", "ca.key", "-CAcreateserial", "-out",
            "server.pem", "-days", "1", "-extfile", "ext.cnf")
    with serving(tmp_path / "serve.log", "--tls-certificate", str(tmp_path / "server.pem"), "--tls-key",
                 str(tmp_path / "server.key"), host="tls/localhost") as served:
        robot = ["--robot", f"zenoh:{served.endpoint}"]
        assert main([*RUN, "--out", str(tmp_path / "run"), *robot, "--robot-tls-ca", str(tmp_path / "ca.pem")]) == 0
    assert len((tmp_path / "run" / "iterations.csv").read_text().splitlines()) == 2 + 1
