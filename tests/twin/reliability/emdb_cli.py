"""Running the real ``emdb`` console script of this environment in a subprocess, as a user would."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
#: The console script installed next to this interpreter (``pyproject.toml`` ``[project.scripts]``).
EMDB = str(Path(sys.executable).with_name("emdb"))


def emdb(*args: str, timeout_s: float = 300.0) -> subprocess.CompletedProcess[str]:
    """Runs ``emdb ARGS`` to its end and returns it (stdout and stderr as text)."""
    return subprocess.run([EMDB, *args], cwd=ROOT, capture_output=True, text=True, timeout=timeout_s)


def one_line_error(done: subprocess.CompletedProcess[str], command: str, *needles: str) -> str:
    """Asserts ``done`` failed with exit code 1 and one line on stderr holding every needle; returns the line."""
    assert done.returncode == 1, (done.returncode, done.stderr)
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert "Traceback" not in done.stderr
    assert lines[0].startswith(f"emdb {command}: "), lines[0]
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


def rows(path: Path) -> int:
    """Data rows of a CSV file with a header (0 when absent)."""
    return len(path.read_text().splitlines()) - 1 if path.exists() else 0
