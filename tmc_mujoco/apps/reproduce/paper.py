"""The paper's Section IV: the example as stated (the problem, not results) and the numbers the paper reports.

:data:`PAPER_REPORTED` holds the only hand-typed results of the reproduction; every other number in the report is
recomputed. The rest of this module is the problem statement: axis, initial state, reference eq. (25), disturbance
and model mismatch of Table 2.
"""

from __future__ import annotations

# --------------------------------------------------------------------------------------------------------------------
# THE PAPER'S REPORTED NUMBERS: the only hand-typed values of the reproduction (Section IV text, Table 1, Table 2).
PAPER_REPORTED = {
    "source": "paper Section IV: text ('the minimum time is 2.5545 seconds'), Table 1, Table 2",
    "T_star": 2.5545,  # [s] "corresponding to y_ref(t) = 2, the minimum time is 2.5545 seconds"
    "table1": {  # "Comparison of some control indexes", interval 0 < t < 8
        "proposed": {"settling_time": 2.5545, "peak_output": 2.7559, "peak_control": 3.0},
        "lqr": {"settling_time": 5.6280, "peak_output": 3.1055, "peak_control": 0.5019},
    },
    "table2": {  # "Robustness of the proposed controller", interval 0 < t < 8
        "nominal": {"settling_time": 2.5545, "peak_output": 2.7559},
        "uncertain": {"settling_time": 2.8780, "peak_output": 3.1111},
    },
}
# --------------------------------------------------------------------------------------------------------------------

# The example (paper Section IV); these are the problem statement, not results.
A, B, U_MAX = 1.0, 2.0, 3.0  # a [1/s], b [m/s^2 per unit of u], u_max [units of u]
X0 = (-3.0, 5.0)  # ([m], [m/s])
REFERENCE = ((0.0, 2.0), (8.0, 3.0), (12.0, 0.0))  # eq. (25): (time [s], set-point [m])
HORIZON = 20.0  # [s]
MIN_HORIZON = 8.0  # [s] shortest horizon: the tables' interval 0 < t < 8 simulated whole
MAX_HORIZON = 1000.0  # [s] longest horizon: 10^6 ticks per run at 1 ms, about 50 runs
WINDOW = (0.0, 8.0)  # the tables' interval 0 < t < 8 [s]
DISTURBANCE = {"start": 4.0, "stop": 5.0, "amplitude": 2.0}  # torque disturbance: an external force, in units of u
MISMATCH = 1.2  # +20 % on a and b inside the controller
