"""The experiment's figures, one pure function per figure (data in, image file out).

Importing this package selects matplotlib's Agg backend unless a display exists, so figures render headless.
"""

from __future__ import annotations

import os

import matplotlib

if not os.environ.get("DISPLAY"):
    matplotlib.use("Agg")
