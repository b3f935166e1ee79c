"""Report section "Whole-body falls": what a dummy simulation gives, and what it should (issue 26).

MIMo (``scenes/mimo``, trieschlab/MIMo, MIT), an 18-month infant body, falls in three ways on the
suite's own floor; its head contact is graded against the exact force law in the same model and
the same fall (``compare.own_fall``). MIMo is 18 months; the paper's oldest law is 11 months, so
the section uses the 11-month law (``11mo``, P15F: k on the aluminium plate) and says so.

Set-ups, each from the same initial state:

* ``mimo_own``: MIMo's contact as shipped (solref 0.005 1, solimp 0.95 0.99 0.001 0.5 1);
* ``isolated_export``: the MuJoCo export for the 11-month head, patched into MIMo as
  ``check-model --apply`` does for the isolated head (built for the head's own 1.77 kg);
* ``patch_for_this_fall``: the patch ``check-model --apply --scenario`` writes for that fall
  (re-calibrated for the effective mass the reference sees at touchdown, diagexact);
* ``head_contact_scaled``: ``HeadContact(mode="scaled")``, the native contact rescaled per step;
* ``head_contact``: ``HeadContact`` (its default, ``mode="applied"``): the exact force law applied
  each step. It is the reference itself, so its departures are zero by construction; its own
  accuracy is tested against an independent ODE (``tests/test_own_fall.py``);
* ``reference``: the exact force law in the same model.
"""
from __future__ import annotations

import math
import tempfile
from pathlib import Path

from hertz_head_drop.compare.sections import worker_section
from hertz_head_drop.scenes.defaults import DEFAULT_TIMESTEP_S

SUBJECT = "11mo"
SURFACE = "aluminium"
TIMESTEP_S = DEFAULT_TIMESTEP_S
EXPORT_HEIGHTS_M = (0.15, 0.3)
FALLS = (("head-first drop from 0.3 m", "drop:lead:0.3", "standing"),
         ("tipping backwards from sitting", "topple:back:10", "sitting"),
         ("falling backwards from standing", "topple:back:10", "standing"))
SETUPS = ("mimo_own", "isolated_export", "patch_for_this_fall", "head_contact_scaled", "head_contact", "reference")
CSV = "whole_body_falls.csv"
FIGURE = "figures/whole_body_falls.png"
METRICS = ("m_eff_touchdown_kg", "m_eff_min_kg", "m_eff_max_kg", "force_law_ratio_at_peak", "force_law_ratio_min",
           "force_law_ratio_max", "peak_accel_g", "pulse_width_ms", "max_compression_mm", "hic15")
DEPARTURES = ("peak_accel_g", "pulse_width_ms", "max_compression_mm", "hic15", "force_law_ratio_at_peak")


def compute(quick: bool) -> dict:
    """Run the falls (``quick``: the first only); returns rows, traces and notes (picklable)."""
    from hertz_head_drop.compare import own_fall
    from hertz_head_drop.compare.check_model import load_params
    from hertz_head_drop.engines.mujoco.export import export
    from hertz_head_drop.engines.mujoco.head_contact import HeadContact
    from hertz_head_drop.engines.mujoco.user_model import apply_mujoco, isolate_mujoco
    from hertz_head_drop.engines import example_model
    model = Path(example_model("mimo"))
    rows, traces, notes = [], {}, []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        rec = export(SUBJECT, TIMESTEP_S, list(EXPORT_HEIGHTS_M), tmp / "export")
        params_path = Path(rec["files"]["json"])
        params = load_params(str(params_path), "mujoco", SUBJECT)
        head = isolate_mujoco(model, body="head")
        iso = tmp / "mimo_isolated_patch.xml"
        apply_mujoco(head, params, iso)
        for label, scenario, key in (FALLS[:1] if quick else FALLS):
            setups = {"mimo_own": (model, None), "isolated_export": (iso, None),
                      "head_contact_scaled": (model, lambda m: HeadContact(m, "head", params=params_path,
                                                                           mode="scaled", quiet=True)),
                      "head_contact": (model, lambda m: HeadContact(m, "head", SUBJECT, SURFACE, quiet=True))}

            def per_fall(ref, scenario=scenario):
                p = tmp / f"mimo_patch_{own_fall._slug(scenario)}_{key}.xml"
                apply_mujoco(head, params, p, m_eff_kg=ref["m_eff_touchdown_kg"], impact=f"scenario {scenario}")
                return {"patch_for_this_fall": (p, None)}
            r = own_fall.check_fall(model, "head", scenario, SUBJECT, SURFACE, setups, TIMESTEP_S, keyframe=key,
                                    more_setups=per_fall, keep_traces=True)
            order = {s: i for i, s in enumerate(SETUPS)}
            for su in sorted([own_fall.SetupResult("reference", r.reference)] + r.setups,
                             key=lambda s: order[s.setup]):
                row = {"fall": label, "scenario": scenario, "pose": key, "setup": su.setup}
                row.update({q: su.metrics.get(q, math.nan) for q in METRICS})
                row.update({f"{q}_dep_pct": su.departures_pct.get(q, 0.0 if su.setup == "reference" else math.nan)
                            for q in DEPARTURES})
                row["meets_targets"] = "" if su.passed is None else bool(su.passed)
                rows.append(row)
            traces[label] = r.traces
            notes += [f"{label}: {n}" for n in r.notes if not n.startswith(("head_contact", "head_contact_scaled"))]
            notes += [f"{label}, {su.setup}: {n}" for su in r.setups for n in su.metrics.get("notes", [])]
    import pandas as pd
    return {"rows": pd.DataFrame(rows), "traces": traces, "notes": notes, "quick": quick}


def write(out, res: dict) -> None:
    """``whole_body_falls.csv`` (one row per fall and set-up) and the figure."""
    from hertz_head_drop import io
    io.write_csv(Path(out) / CSV, res["rows"])
    _figure(Path(out), res["traces"])


def _figure(out: Path, traces: dict) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from hertz_head_drop import io
    fig, axes = plt.subplots(1, len(traces), figsize=(4.2 * len(traces), 3.4), squeeze=False)
    styles = {"reference": ("k", "-", 2.4), "head_contact": ("tab:green", "--", 1.4),
              "head_contact_scaled": ("tab:olive", "-", 1.0), "patch_for_this_fall": ("tab:blue", "-", 1.0),
              "isolated_export": ("tab:red", "-", 1.0), "mimo_own": ("tab:gray", "-", 1.0)}
    for ax, (label, tr) in zip(axes[0], traces.items()):
        for name in SETUPS:
            if name in tr:
                t, a = tr[name]
                c, ls, lw = styles[name]
                ax.plot(t, a, color=c, ls=ls, lw=lw, label=name)
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("time from head touchdown [ms]")
        ax.set_ylabel("head acceleration along the floor normal [g]")
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    io.save_figure(out / FIGURE, fig)
    plt.close(fig)


def markdown(res: dict) -> list[str]:
    from hertz_head_drop.compare.report import md_table
    df = res["rows"]
    L = ["## Whole-body falls (MIMo, an 18-month infant body, with the 11-month law)", "",
         "MIMo (trieschlab/MIMo, MIT; 10.9 kg, head a 73.5 mm sphere on a three-hinge neck, eyes as collision "
         f"spheres) falls on a plane floor at timestep {TIMESTEP_S:g} s with its actuators passive. **MIMo is 18 months; the "
         "paper's oldest law is 11 months**, so this section uses the 11-month law (k on the aluminium plate): it "
         "shows how a contact set-up departs from that law in a whole-body fall, not an 18-month head's response. "
         "Each set-up starts from the same state; the reference is the same model with the native head-floor "
         "contact switched off and F = k x^1.5 applied each step. Departures are (set-up / reference - 1) x 100; "
         "F/(k x^1.5) is given at the force peak and as its range where F > 25 % of the peak; m_eff is the "
         "effective mass at the head's contact point (touchdown, and its range over the pulse). `meets_targets`: "
         "ratio within 2 % at the peak and 5 % over the pulse, peak, pulse and compression within 2 %, HIC15 within "
         "5 % (issue 23); `head_contact` is the reference's own law, zero by construction.", ""]
    if res.get("quick"):
        L += ["(`quick=True`: the head-first fall only.)", ""]
    cols = ["fall", "setup", "m_eff_touchdown_kg", "m_eff_min_kg", "m_eff_max_kg", "force_law_ratio_at_peak",
            "force_law_ratio_min", "force_law_ratio_max", "peak_accel_g", "peak_accel_g_dep_pct",
            "pulse_width_ms_dep_pct", "max_compression_mm_dep_pct", "hic15_dep_pct", "meets_targets"]
    shown = df[cols].copy()
    for c in cols[2:-1]:
        shown[c] = shown[c].map(lambda v: f"{v:.4g}" if isinstance(v, float) and math.isfinite(v) else
                                ("inf" if isinstance(v, float) and math.isinf(v) else ""))
    L += [md_table(shown), "", f"![head acceleration in each fall]({FIGURE})", ""]
    if res["notes"]:
        L += ["Notes:", ""] + [f"- {n}" for n in res["notes"]] + [""]
    return L


def glance(res: dict) -> list[str]:
    df = res["rows"]
    L = ["Whole-body falls (MIMo, 11-month law; signed worst departure from the exact force law in the same fall, "
         f"over {df.fall.nunique()} fall(s)):", ""]
    for setup in SETUPS[:-1]:
        d = df[df.setup == setup]
        if not len(d):
            continue
        parts = []
        for q, lab in (("peak_accel_g", "peak"), ("pulse_width_ms", "pulse"), ("max_compression_mm", "compression"),
                       ("hic15", "HIC15")):
            x = d[f"{q}_dep_pct"]
            w = x.loc[x.abs().idxmax()] if x.notna().any() else math.nan
            parts.append(f"{lab} {w:+.1f} %")
        L.append(f"- `{setup}`: " + ", ".join(parts))
    return L + [""]


SECTION = worker_section("whole_body_falls", "Whole-body falls", (CSV, FIGURE), compute, write, markdown, glance,
                         report_order=50, run_order=90, engine="mujoco", job_cost_s=25.0)
