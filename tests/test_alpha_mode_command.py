"""Issue 25: the choice between one constant Hunt-Crossley alpha (the physics of one material:
e falls with impact speed) and alpha re-derived per impact speed (e the target at every height by
construction) is offered on the command line too: ``export --restitution E --alpha-mode constant``.

Oracle: the tests' own ODE (``tests/helpers.hunt_crossley_ode``) with one alpha, solved on that ODE
for e = 0.75 at 0.3 m (the median tuned height; ``helpers.alpha_for_restitution``), at every
exported height."""
from __future__ import annotations

import json
import math

import pytest

from hertz_head_drop import cli
from hertz_head_drop.scenes import registry
from tests.helpers import alpha_for_restitution, hunt_crossley_ode, require

E, G, HEIGHTS = 0.75, 9.81, (0.15, 0.3, 2.0)


def test_export_alpha_mode_constant_gives_the_speed_dependent_restitution_of_one_alpha(tmp_path, capsys):
    require("opensim")
    out = tmp_path / "exp"
    rc = cli.main(["export", "--engine", "opensim", "--subject", "9mo", "--heights", ",".join(map(str, HEIGHTS)),
                   "--restitution", str(E), "--alpha-mode", "constant", "--out", str(out)])
    printed = capsys.readouterr().out
    assert rc == 0
    (path,) = out.glob("*.json")
    rec = json.loads(path.read_text())
    s = registry.drop("9mo", "aluminium", 0.3)
    m, k = s.mass_kg, s.stiffness_N_per_m1p5
    alpha = alpha_for_restitution(m, k, math.sqrt(2 * G * 0.3), E)
    by_h = {round(a["height_m"], 9): a for a in rec["achieved"]}
    es = []
    for h in HEIGHTS:
        want = hunt_crossley_ode(m, k, math.sqrt(2 * G * h), alpha)["e"]
        es.append(want)
        assert by_h[h]["rebound_velocity_ratio"] == pytest.approx(want, abs=2e-3), h
        assert by_h[h]["reference_restitution"] == pytest.approx(want, abs=2e-3), h   # graded against one alpha
    assert es[0] > 0.8 > E > 0.55 > es[2]          # measured 0.806, 0.750, 0.539: e depends on the speed
    assert "constant" in json.dumps(rec["restitution"]) and "depends on impact speed" in json.dumps(rec)
    assert "depends on impact speed" in printed, printed


def test_export_alpha_mode_per_speed_grades_against_e_at_every_height(tmp_path, capsys):
    """The file holds one dissipation either way (an .osim has one constant); per_speed grades it
    against alpha re-derived at each height (reference e = 0.75 everywhere, so the file misses it
    away from the height its alpha was taken at), constant against the same one alpha (above)."""
    require("opensim")
    out = tmp_path / "exp"
    assert cli.main(["export", "--engine", "opensim", "--subject", "9mo", "--heights", "0.15,0.3,2.0",
                     "--restitution", str(E), "--alpha-mode", "per-speed", "--out", str(out)]) == 0
    capsys.readouterr()
    rec = json.loads(next(out.glob("*.json")).read_text())
    for a in rec["achieved"]:
        assert a["reference_restitution"] == pytest.approx(E, abs=1e-6)
    far = [a for a in rec["achieved"] if a["height_m"] == 2.0][0]
    assert abs(far["restitution_err"]) > 0.1 and rec["meets_target"]["met"] is False


def test_alpha_mode_constant_is_refused_by_an_engine_that_cannot_hold_it(tmp_path, capsys):
    require("mujoco")
    rc = cli.main(["export", "--engine", "mujoco", "--subject", "9mo", "--heights", "0.3", "--restitution", str(E),
                   "--alpha-mode", "constant", "--out", str(tmp_path / "m")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "alpha_mode 'constant' is not offered" in err[0], err


def test_a_damped_drop_says_what_its_restitution_rests_on(capsys):
    """``drop --restitution`` shows e; the line saying that alpha is re-derived per impact speed
    (so e is the target by construction) is its own entry, not only inside the parameters."""
    require("opensim")
    assert cli.main(["drop", "--engine", "opensim", "--subject", "9mo", "--height", "2.0", "--restitution", str(E),
                     "--calibrate-heights", "0.3,2.0", "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["restitution_basis"].startswith("alpha re-derived per impact speed"), rec.get("restitution_basis")
    assert rec["rebound_velocity_ratio"] == pytest.approx(E, abs=2e-3)
