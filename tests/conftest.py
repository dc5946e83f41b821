"""Test settings. Hypothesis profiles: The default, 'repeatable', fixes the generated examples
(derandomize) so that CI on a fresh clone sees the same cases every run; failures found
while exploring are pinned with @example. HYPOTHESIS_PROFILE=explore draws new random
cases on every run (run it a few times before adding or changing a property)."""

import os

import pytest
from hypothesis import settings

settings.register_profile("repeatable", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "repeatable"))

# every figure the tests draw, here and in the commands they run, is checked: text inside
# the canvas, legends off the curves (mjfinger.output.plots.layout_problems)
os.environ["MJFINGER_STRICT_FIGURES"] = "1"

# nothing a test runs may leave files in the checkout (MuJoCo's MUJOCO_LOG.TXT, OpenSim's
# opensim.log: both written to the working folder by default); checked when the session ends
_REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
_LEFTOVERS = ("MUJOCO_LOG.TXT", "opensim.log")
_BEFORE = {f for f in _LEFTOVERS if os.path.exists(os.path.join(_REPO, f))}


def pytest_sessionfinish(session, exitstatus):
    left = [f for f in _LEFTOVERS if f not in _BEFORE and os.path.exists(os.path.join(_REPO, f))]
    if left:
        print(f"\nerror: the tests left {', '.join(left)} in the checkout", flush=True)
        session.exitstatus = 1


# the slow ones (measured: benchmarks/test-suite-2026-12-25.txt): `pytest -m "not slow"` is the
# edit-test loop, the full suite (the README's test command) runs them all
SLOW_MODULES = {"test_documented_commands.py", "test_nothing_lost.py", "test_opensim.py", "test_install.py", "test_bench.py",
                "test_dask.py", "test_tutorial.py", "test_orphans.py", "test_anatomy.py", "test_scorecard.py",
                "test_external_loads.py", "test_validation.py"}
SLOW_TESTS = ("test_criteria_oracle.py::test_criterion_reaches_the_global_optimum_of_the_bilinear_problem[",
              "test_tracking.py::test_ordinary_trials_hold_within_the_issue_bounds", "test_render.py::",
              "test_cli.py::test_fit_check_passes_on_the_committed_model", "test_capability.py::test_capability_command")


def pytest_collection_modifyitems(config, items):
    for item in items:
        name = item.nodeid.split("/")[-1]
        if item.path.name in SLOW_MODULES or any(name.startswith(t) for t in SLOW_TESTS):
            item.add_marker(pytest.mark.slow)
