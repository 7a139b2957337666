"""Settings shared by the property-based tests (hypothesis).

One profile for every run, local and CI: derandomized (the examples follow from the test's
code, so a failure reproduces and CI is deterministic), no example database written into the
tree, no per-example deadline (the machine is shared and its load varies). Each test sets its
own modest ``max_examples``; this default keeps any test that does not small.
"""

from __future__ import annotations

from hypothesis import HealthCheck, settings

settings.register_profile(
    "slam_uav",
    derandomize=True,
    database=None,
    deadline=None,
    max_examples=30,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
    print_blob=False,
)
settings.load_profile("slam_uav")
