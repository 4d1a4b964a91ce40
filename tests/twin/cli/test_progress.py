"""Progress off a terminal is sparse plain lines: one per 10 % (or per minute), never carriage returns."""

from __future__ import annotations

import io

from twin.cli.progress import Progress


def test_a_pipe_gets_about_ten_lines_for_750_updates() -> None:
    stream = io.StringIO()
    with Progress("full seed 0", stream=stream) as progress:
        for done in range(751):
            progress.update(done, 750)
    text = stream.getvalue()
    assert "\r" not in text
    lines = text.splitlines()
    assert 10 <= len(lines) <= 12
    assert lines[-1] == "full seed 0: 750/750 trials (100 %)"
    assert len(text) < 500


def test_disabled_progress_writes_nothing() -> None:
    stream = io.StringIO()
    with Progress("x", enabled=False, stream=stream) as progress:
        for done in range(10):
            progress.update(done, 9)
    assert stream.getvalue() == ""
