"""The Hertz figures of the paper's studies, redrawn: the Aprica histories (its Figures 1-3), E and k
against age (Figure 10), the soft surfaces (Figure 9), the infant corridors (Tables 5-8) and the 2 m
drops (Figures 4-6). No text of their own: the studies in *The paper reproduced* and *Model
building* show them. They need no engine, so the main process draws them while the workers run."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from hertz_head_drop import io  # noqa: E402
from hertz_head_drop.calibration import paper_model  # noqa: E402
from hertz_head_drop.compare.aprica import test_values  # noqa: E402
from hertz_head_drop.compare.report import ENGINE_COLOURS, legend_below, legend_right, subject_age_label  # noqa: E402
from hertz_head_drop.compare.sections import Section  # noqa: E402
from hertz_head_drop.engines.hertz import HertzEngine  # noqa: E402
from hertz_head_drop.scenes import G_MPS2, registry  # noqa: E402

FIGURES = ("figures/aprica_history.png", "figures/age_properties.png", "figures/table11_soft_surfaces.png",
           "figures/infant_corridors.png", "figures/drops_2m.png")


def fig_aprica_history(out_dir):
    s = registry.scenario("aprica_steel_base")
    test = test_values()
    peak_g, pulse_ms, comp_mm = (test[q] for q in ("peak_accel_g", "pulse_width_ms", "max_compression_mm"))
    fig, axs = plt.subplots(1, 3, figsize=(13, 3.6))
    for eng, style in ((HertzEngine(contact_gravity=False), "--"), (HertzEngine(contact_gravity=True), "-")):
        tr = eng.simulate(s)
        lab = "Hertz Eq. 1 (no gravity)" if not eng.contact_gravity else "Hertz with gravity"
        col = ENGINE_COLOURS[eng.name]
        axs[0].plot(tr.t_s * 1e3, tr.a_mps2 / G_MPS2, style, color=col, label=lab)
        axs[1].plot(tr.t_s * 1e3, tr.v_mps, style, color=col, label=lab)
        axs[2].plot(tr.t_s * 1e3, tr.x_m * 1e3, style, color=col, label=lab)
    tc = ENGINE_COLOURS["test"]
    # the test gives a peak and a pulse width, not a history: the peak drawn at mid-pulse
    axs[0].plot([pulse_ms / 2], [peak_g], "o", color=tc, label=f"test peak {peak_g:g} g (Table 2)")
    axs[0].errorbar([pulse_ms / 2], [0.06 * peak_g], xerr=[pulse_ms / 2], fmt="none", color=tc, capsize=4, lw=1.5,
                    label=f"test pulse width {pulse_ms:g} ms (Table 2)")
    axs[2].axhline(comp_mm, color=tc, lw=0.8, label=f"test max compression {comp_mm:g} mm (Table 2)")
    for ax, yl, title in zip(axs, ("head acceleration [g]", "compression rate dx/dt [m/s]", "compression [mm]"),
                             ("Acceleration (cf. Figure 1)", "Velocity (cf. Figure 2)", "Compression (cf. Figure 3)")):
        ax.set_xlabel("time since contact [ms]"); ax.set_ylabel(yl); ax.set_title(title); ax.grid(alpha=0.3)
    fig.suptitle("Aprica 2.4 head, 0.376 m onto steel")
    fig.tight_layout()
    legend_below(fig, axs)
    return io.save_figure(out_dir / "figures" / "aprica_history.png", fig)


def fig_age_properties(out_dir, mb: pd.DataFrame):
    ages = np.linspace(0, 11, 111)
    fig, axs = plt.subplots(1, 2, figsize=(10, 3.6))
    for src, style in (("paper", "--"), ("ours", "-")):
        k, e = paper_model.properties_at_age(ages, source=src)
        axs[0].plot(ages, k / 1e6, style, label=f"linear interpolation ({src})")
        axs[1].plot(ages, e / 1e6, style, label=f"linear interpolation ({src})")
    pg = paper_model.PAPER_GROUPS
    axs[0].plot([v[0] for v in pg.values()], [v[1] / 1e6 for v in pg.values()], "s", color=ENGINE_COLOURS["paper_model"], label="paper stated")
    axs[1].plot([v[0] for v in pg.values()], [v[2] / 1e6 for v in pg.values()], "s", color=ENGINE_COLOURS["paper_model"], label="paper stated")
    ours = mb[mb.reading == "A5a_velocity_ratio_appendix"]
    age = ours.group.map(lambda g: pg[g][0])
    axs[0].plot(age, ours.stiffness_N_per_m1p5 / 1e6, "o", mfc="none", color="k", label="our model building (A-5a, velocity kept)")
    axs[1].plot(age, ours.modulus_Pa / 1e6, "o", mfc="none", color="k", label="our model building (A-5a, velocity kept)")
    axs[0].set_ylabel("contact stiffness k [MN/m^1.5]"); axs[1].set_ylabel("head modulus E [MPa]")
    for ax in axs:
        ax.set_xlabel("age [months]"); ax.grid(alpha=0.3)
    fig.suptitle("Contact stiffness and modulus vs age (cf. Figure 10)")
    fig.tight_layout()
    legend_below(fig, axs, ncol=4)
    return io.save_figure(out_dir / "figures" / "age_properties.png", fig)


def fig_table11(out_dir, rep: pd.DataFrame):
    t = rep[rep.table == "Table 11"]
    fig, ax = plt.subplots(figsize=(6, 4))
    for surf, mk in (("concrete", "o"), ("hard_foam", "s")):
        d = t[t.surface == surf].sort_values("height_m")
        ax.plot(d.height_m * 100, d.ours_gravity, mk + "-", color="k", label=f"ours (gravity) {surf}")
        ax.plot(d.height_m * 100, d.paper_model, mk + "--", color=ENGINE_COLOURS["paper_model"], label=f"paper Hertz {surf}")
        ax.plot(d.height_m * 100, d.test_mean, mk + ":", color=ENGINE_COLOURS["li2013_fe"], label=f"Li et al. 2013 FE {surf}")
    ax.set_xlabel("drop height [cm]"); ax.set_ylabel("peak acceleration [g]"); ax.grid(alpha=0.3)
    legend_right(ax)
    ax.set_title("P12M (5 mo) onto concrete and hard foam (cf. Figure 9, Table 11)", fontsize=10)
    return io.save_figure(out_dir / "figures" / "table11_soft_surfaces.png", fig)


def _age_months(subject: str) -> float:
    try:
        return float(registry.subject_record(subject)["age_months"] or "nan")
    except Exception:
        return float("nan")


def fig_corridors(out_dir, rep: pd.DataFrame):
    t = rep[rep.table.isin(["Table 5", "Table 6", "Table 7", "Table 8"]) & (rep.quantity == "peak_accel_g")]
    t = t.assign(age=t.subject.map(_age_months)).sort_values(["height_m", "age", "subject"])
    fig, ax = plt.subplots(figsize=(14, 4))
    x = np.arange(len(t))
    ax.errorbar(x, t.test_mean, yerr=t.test_sd.fillna(0), fmt="o", color=ENGINE_COLOURS["test"], capsize=3, label="test mean +- SD")
    ax.plot(x, t.paper_model, "s", mfc="none", color=ENGINE_COLOURS["paper_model"], label="paper model")
    ax.plot(x, t.ours_gravity, "x", color="k", label="ours (gravity)")
    ax.set_xticks(x, [f"{s}\n{a:g}\n{round(h * 100)} cm" for s, a, h in zip(t.subject, t.age, t.height_m)], fontsize=7)
    ax.set_xlabel("subject / age in months (as printed in Tables 5-8; neonate = group mean) / drop height")
    ax.set_ylabel("peak acceleration [g]"); ax.grid(alpha=0.3)
    legend_right(ax)
    ax.set_title("Infant 15/30 cm drops on aluminium: model vs test corridor (Tables 5-8)")
    return io.save_figure(out_dir / "figures" / "infant_corridors.png", fig)


def fig_2m(out_dir):
    fig, ax = plt.subplots(figsize=(7, 4))
    test_peak = {"P12M": 158, "P14M": 155, "P15F": 147}  # Table 9 (heads fractured)
    for subj, col in zip(test_peak, ("tab:blue", "tab:orange", "tab:green")):
        tr = HertzEngine(contact_gravity=True).simulate(registry.scenario(f"{subj}_aluminium_200cm"))
        ax.plot(tr.t_s * 1e3, tr.a_mps2 / G_MPS2, color=col, label=f"{subject_age_label(subj)} Hertz")
        ax.axhline(test_peak[subj], color=col, ls=":", lw=1, label=f"{subject_age_label(subj)} test peak (fractured)")
    ax.set_xlabel("time since contact [ms]"); ax.set_ylabel("head acceleration [g]"); ax.grid(alpha=0.3)
    legend_right(ax); ax.set_title("2 m drops (cf. Table 9, Figures 4-6)")
    return io.save_figure(out_dir / "figures" / "drops_2m.png", fig)


def run(ctx):
    out, rep, mb = ctx.out, ctx.get("paper_reproduction", "table"), ctx.get("model_building")
    ctx.step("fig:aprica_history", lambda: fig_aprica_history(out))
    if mb is not None:
        ctx.step("fig:age_properties", lambda: fig_age_properties(out, mb))
    if rep is not None:
        ctx.step("fig:table11", lambda: fig_table11(out, rep))
        ctx.step("fig:corridors", lambda: fig_corridors(out, rep))
    ctx.step("fig:2m", lambda: fig_2m(out))


SECTION = Section("paper_figures", "The paper's figures", FIGURES, run_order=40, run=run)
