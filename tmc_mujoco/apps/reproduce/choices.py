"""Choices of this reproduction that the paper does not fix (each is stated in the report)."""

from __future__ import annotations

from .paper import U_MAX

AGREE_REL = 5e-4  # a number "agrees" if within 0.05 % of the paper's (about one 1 ms tick on T*)
BAND = 0.02  # settling band: 2 % of the step
LQR_Q = (1.0, 1.0)  # designed LQR: Q = diag(1, 1), R = 1 (stable from x0 when saturated)
LQR_R = 1.0
LQR_AGGRESSIVE_Q = (1.0 / 0.05**2, 1.0 / 0.5**2)  # Bryson: 5 cm, 0.5 m/s, full input: loses the unstable axis
LQR_AGGRESSIVE_R = 1.0 / U_MAX**2
CHATTER_PERIODS = (0.001, 0.005, 0.010)  # [s]
TANH_KS = (10.0, 100.0, 1000.0)  # [s/m]
BL_DELTA = 0.01  # [m] boundary-layer half-width of paper-band and paper-sat
PTOS_ALPHA, PTOS_K2 = 0.9, 20.0  # [-], [1/s]
LUT_SIZES = (17, 65, 257, 1025)  # points per branch in the error study
LUT_RUNS = ((257, True), (257, False), (17, False))  # (size, cubic) simulated
STEADY_WINDOW = 1.0  # [s] steady-state error: max |x1 - target| over the last second of the move
SIGNIFICANT_U = 1e-3  # sign changes of u with |u| <= this fraction of u_max are not counted as significant
