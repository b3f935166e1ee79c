"""Developer tool: the models tried in their own falls (docs/guide.md "Your own fall").

Runs ``check_model`` with ``--apply`` of the 11-month MuJoCo export and ``--scenario`` on each
model and fall below, and prints one Markdown row per model, fall and set-up: m_eff at
touchdown, F/(k x^1.5) at the peak (and its range where F > 25 % of the peak), and the signed
departures from the exact force law in the same fall.

    python tools/own_fall_models.py > /tmp/rows.md      # about 2 minutes on 2 cores
"""
from __future__ import annotations

import math
import sys
import tempfile
import warnings
from pathlib import Path


def models():
    import dm_control
    import pybullet_data
    from hertz_head_drop import engines
    suite = Path(dm_control.__file__).parent / "suite"
    mimo = engines.example_model("mimo")
    return [("MIMo (sitting)", mimo, {"body": "head"}, ["topple:back:10"], "sitting"),
            ("MIMo (standing)", mimo, {"body": "head"}, ["drop:lead:0.3", "topple:back:10"], "standing"),
            ("dm_control humanoid", suite / "humanoid.xml", {"body": "head"}, ["drop:lead:0.3", "topple:back:10"], None),
            ("dm_control humanoid_CMU", suite / "humanoid_CMU.xml", {"body": "head"},
             ["drop:lead:0.3", "topple:back:10"], None),
            ("pybullet_data mjcf/humanoid.xml", Path(pybullet_data.getDataPath()) / "mjcf" / "humanoid.xml",
             {"geom": "head"}, ["drop:lead:0.3", "topple:back:10"], None)]


def _f(v, spec=".3g"):
    return format(v, spec) if isinstance(v, (int, float)) and math.isfinite(v) else ("inf" if v == math.inf else "")


def main() -> int:
    from hertz_head_drop.compare import check_model as cm
    from hertz_head_drop.engines.mujoco.export import export
    warnings.simplefilter("ignore")
    with tempfile.TemporaryDirectory() as d:
        params = export("11mo", 1e-4, [0.15, 0.3], Path(d) / "export")["files"]["json"]
        print("| model | fall | set-up | m_eff kg | F/(k x^1.5) peak (range) | peak | pulse | compression | HIC15 "
              "| targets |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        for name, path, sel, scen, key in models():
            rec = cm.check(path, "11mo", heights_m=[0.3], apply=params, out=Path(d) / name.replace(" ", "_"),
                           scenarios=scen, keyframe=key, **sel)
            for fall in rec["own_falls"]:
                for su in fall["setups"]:
                    m, dep = su["metrics"], su["departures_pct"]
                    if not m.get("head_strike"):
                        print(f"| {name} | `{fall['scenario']}` | {su['setup']} | no head strike | | | | | | |")
                        continue
                    print(f"| {name} | `{fall['scenario']}` | {su['setup']} | {_f(m['m_eff_touchdown_kg'])} | "
                          f"{_f(m['force_law_ratio_at_peak'])} ({_f(m['force_law_ratio_min'])}-"
                          f"{_f(m['force_law_ratio_max'])}) | "
                          + " | ".join(f"{dep[q]:+.1f} %" for q in ("peak_accel_g", "pulse_width_ms",
                                                                     "max_compression_mm", "hic15"))
                          + f" | {'met' if su['passed'] else 'missed'} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
