"""check_model's figures: head acceleration against time and contact force against compression,
one panel per drop height, each stage's curve beside the reference it is graded against.

The isolated stages (``as_given``, ``applied``) are graded against the age group's Hertz law
with the head's mass (one curve, "Hertz (infant law)"); the ``whole_model`` stage against the
exact force law F = k x^1.5 applied in the same whole model, which has more mass behind the head
and so a lower peak than the isolated Hertz drop: that reference is drawn too
("force-law reference (whole model)"), so a whole-model curve is read against the curve its
table's ``hertz`` column comes from (issue 25: the curve lay below the isolated Hertz curve
while its table said +19.7 % against its own reference).

:func:`panels` returns the data each panel is drawn from (the test reads it back);
:func:`write_figures` draws exactly those curves.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from hertz_head_drop import io
from hertz_head_drop.scenes import G_MPS2

CLIP_FACTOR = 3.0   # figures: y-range capped at this multiple of the Hertz peak
FILES = ("figures/check_accel.png", "figures/check_force_compression.png")
STYLES = {"as_given": "--", "applied": ":", "whole_model": "-."}
WHOLE_REF_LABEL = "force-law reference (whole model)"


def _window(tr, ref) -> np.ndarray:
    """The samples drawn of a trace: from 1 ms before touchdown to the end of its own force pulse
    (+10 %, at least 1.5 Hertz pulses) plus 5 ms, so a pulse longer than Hertz's is not cut off."""
    on = np.flatnonzero(tr.force_N > 0)
    t_end = max(ref.t_s[-1] * 1.5, float(tr.t_s[on[-1]]) * 1.1 if len(on) else 0.0, 0.0) + 5e-3
    return (tr.t_s > -1e-3) & (tr.t_s < t_end)


def _curve(label: str, stage: str, kind: str, tr, sel, style: str, colour) -> dict:
    return {"label": label, "stage": stage, "kind": kind, "style": style, "colour": colour,
            "t_ms": tr.t_s[sel] * 1e3, "a_g": tr.a_mps2[sel] / G_MPS2, "x_mm": tr.x_m[sel] * 1e3,
            "F_N": tr.force_N[sel]}


def panels(runs: dict, head_name: str) -> dict[float, list[dict]]:
    """height (m) -> the curves of its two panels in drawing order, each a dict of label, stage,
    kind ("reference" or "model"), line style, colour and the arrays drawn: t_ms, a_g (head
    acceleration, g), x_mm (compression), F_N (contact force). ``runs``: stage -> the
    :class:`compare.check_stages.Checker` run (``traces``: height -> (trace, its reference))."""
    from hertz_head_drop.compare.report import ENGINE_COLOURS
    out = {}
    for h in sorted({h for r in runs.values() for h in r["traces"]}):
        ref = next(r["traces"][h][1] for r in runs.values() if h in r["traces"])
        curves = [_curve("Hertz (infant law)", "", "reference", ref, np.ones(len(ref.t_s), bool), "-",
                         ENGINE_COLOURS["hertz"])]
        for stage, r in runs.items():
            if h not in r["traces"]:
                continue
            tr, own_ref = r["traces"][h]
            col = (ENGINE_COLOURS.get(tr.engine) if stage == "as_given" else
                   "tab:purple" if stage == "whole_model" else "tab:green")
            if "whole" in r:   # graded against the force law in the same whole model, not the isolated Hertz law
                curves.append(_curve(WHOLE_REF_LABEL, stage, "reference", own_ref, _window(own_ref, ref), "-",
                                     "plum"))
            curves.append(_curve(f"{head_name} {stage}", stage, "model", tr, _window(tr, ref),
                                 STYLES.get(stage, "-."), col))
        out[h] = curves
    return out


def _draw(ax, curves, xkey: str, ykey: str):
    """One panel: every curve, a model curve above CLIP_FACTOR x the Hertz peak clipped (and said so)."""
    hertz_pk = float(np.max(curves[0][ykey]))
    for c in curves:
        clipped = c["kind"] == "model" and float(np.max(c[ykey], initial=-np.inf)) > CLIP_FACTOR * hertz_pk
        ax.plot(c[xkey], c[ykey], c["style"], color=c["colour"],
                label=c["label"] + (f" (clipped at {CLIP_FACTOR:g}x Hertz peak)" if clipped else ""))
        if clipped:
            ax.set_ylim(-0.05 * CLIP_FACTOR * hertz_pk, CLIP_FACTOR * hertz_pk)


def write_figures(out: Path, runs: dict, head_name: str) -> list[str]:
    """Draw :func:`panels` into ``out/figures``; returns the figures' paths relative to ``out``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    data = panels(runs, head_name)
    n = max(len(data), 1)
    fig, axs = plt.subplots(1, n, figsize=(4.2 * n, 3.5), squeeze=False)
    fig2, axs2 = plt.subplots(1, n, figsize=(4.2 * n, 3.5), squeeze=False)
    for i, (h, curves) in enumerate(data.items()):
        _draw(axs[0, i], curves, "t_ms", "a_g")
        _draw(axs2[0, i], curves, "x_mm", "F_N")
        axs[0, i].set(title=f"{h:g} m", xlabel="time since contact [ms]", ylabel="head acceleration [g]")
        axs2[0, i].set(title=f"{h:g} m", xlabel="compression [mm]", ylabel="contact force [N]", xlim=(0, None))
        for ax in (axs[0, i], axs2[0, i]):
            ax.grid(alpha=0.3)
            # below the axes: a legend inside covers the curves and tick labels of long traces
            ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.18), frameon=False)
    io.save_figure(out / FILES[0], fig)
    io.save_figure(out / FILES[1], fig2)
    return list(FILES)
