"""Calibration: the paper's model building (head modulus and contact stiffness) and engine tuning."""

ERR_KEYS = ("peak_accel_err_pct", "pulse_width_err_pct", "max_compression_err_pct")


def worst_err_pct(achieved) -> float:
    """Largest |error vs Hertz| in % over the heights of a calibration's ``achieved`` rows
    (peak acceleration, pulse width, max compression)."""
    return max(abs(a[k]) for a in achieved for k in ERR_KEYS)
