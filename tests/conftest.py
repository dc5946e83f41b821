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
