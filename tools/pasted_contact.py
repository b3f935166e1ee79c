"""F/(k x^1.5) at the force peak when the exported 9-month MuJoCo class is pasted as is onto a
head that sits on a torso (MuJoCo's defaults: no ``diagexact``, no helper code).

    python tools/pasted_contact.py

Exports the 9-month contact at dt 1e-4 s (heights 0.15, 0.30 m), gives its solref/solimp,
condim 1 and priority 1 to a head sphere alone, on a 2 kg and on a 6 kg torso (ball joint, weld),
drops it head first at sqrt(2 g h) and prints the summed normal contact force over k x^1.5 at
the force peak (x: the head centre's approach to the plane). The numbers in docs/guide.md
("Using the tuned contact in your own model") come from this script.
"""
from __future__ import annotations

import json
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

K_9MO, DT, G = 949000.0, 1e-4, 9.81          # the 9-month law's k (N/m^1.5), the timestep, g
HEAD_KG, HEAD_R, NECK_M = 2.1594, 0.07794, 0.2


def _mjcf(torso_kg: float, joint: str) -> str:
    head = f'<geom name="head_g" type="sphere" size="{HEAD_R}" mass="{HEAD_KG}"/>'
    if torso_kg <= 0:
        body = f'<body name="head" pos="0 0 1"><freejoint/>{head}</body>'
    else:
        j = '<joint name="neck" type="ball"/>' if joint == "ball" else ""
        body = (f'<body name="torso" pos="0 0 1"><freejoint/><geom type="box" size="0.06 0.08 0.1" '
                f'mass="{torso_kg}"/><body name="head" pos="0 0 {-NECK_M}">{j}{head}</body></body>')
    return f'<mujoco><option timestep="{DT}"/><worldbody><geom type="plane" size="5 5 .1"/>{body}</worldbody></mujoco>'


def ratio_at_peak(solref, solimp, torso_kg: float, joint: str, h: float) -> float:
    import mujoco
    m = mujoco.MjModel.from_xml_string(_mjcf(torso_kg, joint))
    hg = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "head_g")
    m.geom_solref[hg], m.geom_solimp[hg], m.geom_priority[hg], m.geom_condim[hg] = solref, solimp, 1, 1
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    d.qpos[2] -= d.geom_xpos[hg][2] - HEAD_R - 1e-3              # lowest point 1 mm above the plane
    d.qvel[2] = -math.sqrt(2 * G * h - 2 * G * 1e-3)             # touches down at sqrt(2 g h)
    f6, X, F = np.zeros(6), [], []
    for _ in range(int(0.08 / DT)):
        mujoco.mj_step(m, d)
        f = 0.0
        for c in range(d.ncon):
            mujoco.mj_contactForce(m, d, c, f6)
            f += f6[0]
        X.append(HEAD_R - d.geom_xpos[hg][2])
        F.append(f)
    i = int(np.argmax(F))
    return F[i] / (K_9MO * X[i] ** 1.5)


def main() -> int:
    from hertz_head_drop.engines.mujoco.export import export
    with tempfile.TemporaryDirectory() as tmp:
        rec = export("9mo", DT, [0.15, 0.30], Path(tmp))
        doc = json.loads(Path(rec["files"]["json"]).read_text())
    print("| head on | 0.15 m | 0.30 m |\n|---|---|---|")
    for tk, j in ((0.0, "free"), (2.0, "ball"), (6.0, "ball"), (6.0, "weld")):
        r = [ratio_at_peak(doc["solref"], doc["solimp"], tk, j, h) for h in (0.15, 0.30)]
        print(f"| {'nothing (free head)' if tk <= 0 else f'{tk:g} kg torso, {j}'} | {r[0]:.3f} | {r[1]:.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
