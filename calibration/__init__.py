"""Calibration: the paper's model building (head modulus and contact stiffness) and engine tuning."""
