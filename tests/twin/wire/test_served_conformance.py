"""The driver conformance suite against the Zenoh driver connected to ``emdb serve`` in another process (issue #13).

Runs ``pytest tests/conformance --driver skills.zenoh_driver:factory`` in a subprocess with the served endpoint in
``EMDB_ZENOH_ENDPOINT``: the same suite the twin and the kinematic fake pass, operator tests included (the
served twin's scene service answers them).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from skills.zenoh_driver import ENDPOINT_ENV
from tests.twin.wire.served import REPO, start_server

pytestmark = pytest.mark.slow

SUITE_TIMEOUT_S = 900.0


def test_the_conformance_suite_passes_against_the_served_twin(tmp_path: Path) -> None:
    served = start_server(tmp_path / "serve.log")
    try:
        env = {**os.environ, ENDPOINT_ENV: served.endpoint}
        done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "tests/conformance",
                               "--driver", "skills.zenoh_driver:factory"],
                              cwd=str(REPO), env=env, capture_output=True, text=True, timeout=SUITE_TIMEOUT_S)
    finally:
        log = served.stop()
    summary = done.stdout.strip().splitlines()[-1] if done.stdout.strip() else ""
    assert done.returncode == 0, f"{summary}\n{done.stdout[-4000:]}\n{done.stderr[-2000:]}\nserver log:\n{log[-2000:]}"
    passed = re.search(r"(\d+) passed", summary)
    assert passed is not None and int(passed.group(1)) >= 20, summary
    assert "failed" not in summary and "error" not in summary, summary
