import os

from hypothesis import settings

# Locally, Hypothesis explores new examples on every run; in CI the examples are derived from the
# test itself, so that a submission's result does not depend on the draw.
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")
