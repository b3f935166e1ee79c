"""check_model's figure agrees with its table (issue 25): every stage's curve and the reference
it is graded against are drawn, and the peak of each drawn curve, read back from the figure,
is the table's peak (``model`` and ``hertz`` columns of check.csv) to 1e-9 relative, over the
time from touchdown on (the table grades the contact from the head's touchdown,
``engines.metrics.contact_interval``; the figure also draws the millisecond before it, where this
humanoid's MuJoCo contact already pushes: 746 N at 0.76 mm before the surfaces touch).

Before the fix the whole-model curve was drawn against the isolated head's Hertz curve only
(the age group's law with the head's mass), while its table's ``hertz`` column is the exact
force law in the same whole model, which has more mass behind the head: the curve lay below
the drawn Hertz curve while the table said it was above its reference.
"""
from pathlib import Path

import numpy as np
import pybullet_data
import pytest

from tests.helpers import require

require("mujoco")

from hertz_head_drop import io  # noqa: E402
from hertz_head_drop.compare.check_api import check  # noqa: E402
from hertz_head_drop.compare.check_figures import WHOLE_REF_LABEL, panels  # noqa: E402

DATA = Path(pybullet_data.getDataPath())
HUMANOID_MJCF = DATA / "mjcf" / "humanoid.xml"


@pytest.fixture(scope="module")
def whole(tmp_path_factory):
    """The pybullet_data humanoid's head: isolated and whole model, 0.3 m, figures captured."""
    figs = {}
    mp = pytest.MonkeyPatch()
    mp.setattr(io, "save_figure", lambda path, fig: figs.__setitem__(Path(path).name, fig))
    try:
        res = check(HUMANOID_MJCF, "9mo", geom="head", heights_m=[0.3], whole_model=True,
                    out=tmp_path_factory.mktemp("whole"))
    finally:
        mp.undo()
    return res, figs


def _drawn_peak(t_ms, a_g) -> float:
    """The peak of a drawn curve from touchdown (t >= 0) on."""
    t_ms, a_g = np.asarray(t_ms), np.asarray(a_g)
    return float(np.max(a_g[t_ms >= 0]))


def _peak(rows, stage, column):
    d = rows[(rows.stage == stage) & (rows.metric == "peak_accel_g")]
    assert len(d) == 1
    return float(d[column].iloc[0])


def test_each_drawn_curve_peaks_where_its_table_says(whole):
    res, figs = whole
    lines = {ln.get_label(): ln for ln in figs["check_accel.png"].axes[0].get_lines()}
    head = res.head_name
    refs = {lab: _drawn_peak(ln.get_xdata(), ln.get_ydata()) for lab, ln in lines.items() if not lab.startswith(head)}
    for stage in ("as_given", "whole_model"):
        drawn = _drawn_peak(lines[f"{head} {stage}"].get_xdata(), lines[f"{head} {stage}"].get_ydata())
        assert drawn == pytest.approx(_peak(res.rows, stage, "model"), rel=1e-9), stage
        want = _peak(res.rows, stage, "hertz")
        # the reference this stage is graded against is among the drawn curves
        assert any(v == pytest.approx(want, rel=1e-9) for v in refs.values()), (stage, want, refs)


def test_whole_model_curve_and_its_reference_are_on_the_same_side(whole):
    """The sign of the table's whole-model departure is what the figure shows against the
    reference drawn for that stage (the curve above its reference when the departure is > 0)."""
    res, figs = whole
    curves = {c["label"]: c for c in panels(res.runs, res.head_name)[0.3]}
    model = _drawn_peak(curves[f"{res.head_name} whole_model"]["t_ms"], curves[f"{res.head_name} whole_model"]["a_g"])
    ref = _drawn_peak(curves[WHOLE_REF_LABEL]["t_ms"], curves[WHOLE_REF_LABEL]["a_g"])
    d = res.rows[(res.rows.stage == "whole_model") & (res.rows.metric == "peak_accel_g")]
    dep = float(d.departure_pct.iloc[0])
    assert (model / ref - 1) * 100 == pytest.approx(dep, rel=1e-9, abs=1e-9)
