"""Shared hypothesis settings: deterministic, CI-friendly.

``make mutate`` selects the cheaper "mutation" profile through ``FTCEVAL_HYPOTHESIS_PROFILE``:
every mutant reruns the tests that cover its function, so a survivor costs those tests in
full. It draws 4 examples instead of 60 and does not shrink a failure (a mutant only needs
one failing example); derandomized like "ci", so a survivor survives again on a rerun and
its examples are the same on every machine. ``benchmarks/mutation_recheck.py`` reruns the
survivors under "ci" to count the mutants the cheaper profile lets through.
"""

import os

from hypothesis import HealthCheck, Phase, settings

settings.register_profile(
    "ci",
    max_examples=60,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "mutation",
    parent=settings.get_profile("ci"),
    max_examples=4,
    phases=(Phase.explicit, Phase.generate),
)
settings.load_profile(os.environ.get("FTCEVAL_HYPOTHESIS_PROFILE", "ci"))
