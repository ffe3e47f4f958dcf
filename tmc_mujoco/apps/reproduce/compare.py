"""Each number the paper reports beside ours: agrees within :data:`~.choices.AGREE_REL`, and if not, why."""

from __future__ import annotations

from .choices import AGREE_REL
from .markdown import number_text


def _agrees(ours, paper) -> bool | None:
    if paper is None:
        return None
    if ours is None:
        return False
    return abs(ours - paper) <= AGREE_REL * abs(paper)


def comparisons(report: dict) -> list[dict]:
    """Each number the paper reports, beside ours, with agrees? and one line on why not."""
    ex = report["exact"]
    rep = report["paper_reported"]
    hyp = report["hypotheses"]
    t1 = {r["method"]: r for r in report["table1"]}
    t2 = {(r["method"], r["case"]): r for r in report["table2"]}
    not_expl = "not explained by the equations as written"
    d_pk, u_T = hyp["input_delay_matching_peak"], hyp["u_max_matching_T"]
    why_T = (f"the exact T* is {ex['T_star']:.7f} s (planner; checked by an independent scipy shooting solve in the "
             f"tests); {not_expl}: an input delay matching the paper's peak ({d_pk['delay'] * 1e3:.3f} ms) gives "
             f"T* = {d_pk['T_star']:.4f} s, a u_max matching its T* ({u_T['u_max']:.4f}) gives peak "
             f"{u_T['peak']:.4f} m; no single perturbation fits both")
    why_peak = (f"the peak is reached on the first arc (u = -u_max from x0, at t = {ex['peak_time']:.6f} s, before "
                f"the switch) and depends on no control-law detail; exact peak {ex['peak_output']:.6f} m; {not_expl}")
    rows = []

    def add(table, what, method, ours, paper, why):
        ok = _agrees(ours, paper)
        rows.append({"table": table, "quantity": what, "method": method, "ours": ours, "paper": paper,
                     "agrees": ok, "why": None if ok or ok is None else why})

    add("text", "minimum time T* [s]", "exact-plan", ex["T_star"], rep["T_star"], why_T)
    p1 = rep["table1"]["proposed"]
    for m in ("exact-plan", "paper-law", "exact-sampled"):
        r = t1[m]
        arr = r["arrival_time"]
        why_set = why_T if arr is not None else (
            "the sampled law of eq. (26) chatters around the target and never stays within 1e-6 (it never "
            "'arrives'); its 2 % settling time is " + f"{number_text(r['settling_time'])} s")
        add("1", "settling time [s] (paper's = its T*; ours: arrival)", m, arr, p1["settling_time"], why_set)
        add("1", "peak output [m]", m, r["peak_output"], p1["peak_output"], why_peak)
        add("1", "peak |u|", m, r["peak_control"], p1["peak_control"], not_expl)
    pl = rep["table1"]["lqr"]
    for m in ("lqr-eq27", "lqr-eq27-saturated", "lqr-eq27-unbounded-ode"):
        r = t1[m]
        add("1", "settling time [s] (2 % band)", m, r["settling_time"], pl["settling_time"],
            f"eq. (27) closes the loop to xi'' + 2 xi' + 2 xi = 0 (zeta = 0.707, omega = 1.41 rad/s); {not_expl}")
        add("1", "peak output [m]", m, r["peak_output"], pl["peak_output"], not_expl)
        add("1", "peak |u|", m, r["peak_control"], pl["peak_control"],
            f"|u(0)| = |-(x1(0) - 2) - 1.5 x2(0)| = 2.5 already exceeds 0.5019 from the equation itself; {not_expl}")
    p2 = rep["table2"]
    for m in ("paper-law", "exact-sampled"):
        for case in ("nominal", "uncertain"):
            r = t2[(m, case)]
            arr = r["arrival_time"]
            ours_set = arr if case == "nominal" and arr is not None else r["settling_time"]
            what = "settling time [s] (" + ("arrival" if ours_set is arr else "2 % band") + ")"
            why = why_T if case == "nominal" and arr is not None else not_expl
            add("2", what + f", {case}", m, ours_set, p2[case]["settling_time"], why)
            add("2", f"peak output [m], {case}", m, r["peak_output"], p2[case]["peak_output"],
                why_peak if case == "nominal" else not_expl)
    return rows
