"""Shared test settings: seeded Hypothesis profiles.

``ci`` (default): derandomised (seeded from each test's name, so every run checks the same
cases), bounded example counts. ``long``: the documented long fuzz run, selected with
``NURBSPLAN_FUZZ=long`` (see docs/reliability.md).
"""

from __future__ import annotations

import os

import matplotlib
from hypothesis import HealthCheck, settings

matplotlib.use("Agg")

settings.register_profile(
    "ci",
    derandomize=True,
    deadline=None,
    max_examples=40,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
settings.register_profile(
    "long",
    derandomize=False,
    deadline=None,
    max_examples=10_000,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    print_blob=True,
)
settings.load_profile(os.environ.get("NURBSPLAN_FUZZ", "ci"))
