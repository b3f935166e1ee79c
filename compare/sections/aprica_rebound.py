"""The Aprica rebound (energy loss): elastic Hertz, the dissipative reference and the test
(``compare.aprica``); ``aprica_restitution.csv``. Its text is shown inside the Aprica study of
*The paper reproduced* (which reads this section's result), not as a section of its own."""
from __future__ import annotations

from hertz_head_drop.compare import aprica
from hertz_head_drop.compare.sections import Section


def run(ctx):
    return ctx.step("aprica_restitution", lambda: aprica.section(ctx.out))   # needs no engine


SECTION = Section("aprica_rebound", "The Aprica rebound", ("aprica_restitution.csv",), run_order=60, run=run)
