"""The suite's defaults, one home for each (issue 24, rule 7). Import them from here; do not
write the number again."""
from __future__ import annotations

DEFAULT_TIMESTEP_S = 1e-4   # s: the engine timestep every tuned result is calibrated at by default
