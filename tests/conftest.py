"""Shared hypothesis settings: deterministic, CI-friendly. ``make mutate`` selects the
smaller "mutation" profile through ``FTCEVAL_HYPOTHESIS_PROFILE`` (each mutant reruns the
tests)."""

import os

from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci",
    max_examples=60,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile("mutation", parent=settings.get_profile("ci"), max_examples=12)
settings.load_profile(os.environ.get("FTCEVAL_HYPOTHESIS_PROFILE", "ci"))
