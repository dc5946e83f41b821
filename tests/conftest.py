"""Test settings. Hypothesis profiles: The default, 'repeatable', fixes the generated examples
(derandomize) so that CI on a fresh clone sees the same cases every run; failures found
while exploring are pinned with @example. HYPOTHESIS_PROFILE=explore draws new random
cases on every run (run it a few times before adding or changing a property)."""

import os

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
