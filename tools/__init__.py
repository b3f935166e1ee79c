"""Developer tools (not shipped: the wheel holds only hertz_head_drop). Run them from a checkout,
e.g. ``python tools/golden.py check``; tests import the few they check as ``tools.NAME``."""
