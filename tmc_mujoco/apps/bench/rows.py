"""The benchmark's table: one row per figure, its median and spread, its ratio and, where there is one, its goal."""

from __future__ import annotations

import math
import os
import platform
from dataclasses import dataclass

import numpy as np

from .timing import Spread

__all__ = ["Row", "finite_json", "machine", "table"]


@dataclass
class Row:
    """One line of the table.

    Attributes:
        figure: what is measured.
        value: its median (None: not measured, the figure says why).
        unit: of ``value`` and ``spread``.
        ratio: the median figure over what it is compared with (``versus``), from medians of the same run.
        versus: what ``ratio`` compares with.
        goal: ``"<= 20µs"`` (on ``value``), ``"<= 1.8x"`` (on ``ratio``), ``">= ..."``; empty for none.
        spread: min and max over the repeats, in ``unit``.
        ratio_spread: min and max of the per-round ratios.
    """

    figure: str
    value: float | None
    unit: str
    ratio: float | None = None
    versus: str = ""
    goal: str = ""
    spread: tuple[float, float] | None = None
    ratio_spread: tuple[float, float] | None = None

    @classmethod
    def timed(cls, figure: str, value: Spread, unit: str, ratio: Spread | float | None = None, versus: str = "",
              goal: str = "") -> Row:
        """A row from a :class:`Spread` (and a ratio that may be one too)."""
        r, rs = (ratio.median, (ratio.min, ratio.max)) if isinstance(ratio, Spread) else (ratio, None)
        return cls(figure, value.median, unit, r, versus, goal, (value.min, value.max), rs)

    def met(self) -> str:
        if not self.goal or self.value is None:
            return ""
        op, target = self.goal.split()
        target = float(target.rstrip("xµs"))
        x = self.ratio if self.goal.endswith("x") else self.value
        ok = x <= target if op == "<=" else x >= target
        return "yes" if ok else "NO"


def machine() -> dict:
    """CPU model, core count and the versions the figures were measured with."""
    cpu = platform.processor() or "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    from ...sim.bare import mujoco_version

    try:
        import ruckig

        ruckig_version = getattr(ruckig, "__version__", "installed")
    except ImportError:
        ruckig_version = None
    return {"cpu": cpu, "nproc": os.cpu_count(), "python": platform.python_version(), "numpy": np.__version__,
            "mujoco": mujoco_version(), "ruckig": ruckig_version, "platform": platform.platform(),
            "loadavg_1min": os.getloadavg()[0]}


def _fmt(x: float | None) -> str:
    if x is None:
        return "-"
    if x == 0 or 1e-3 <= abs(x) < 1e6:
        return f"{x:.4g}"
    return f"{x:.3e}"


def _span(s: tuple[float, float] | None, suffix: str = "") -> str:
    return "" if s is None else f"{_fmt(s[0])}{suffix}–{_fmt(s[1])}{suffix}"


def table(rows: list[Row], mach: dict) -> str:
    """A Markdown table (fits a README as is), the machine on the first line."""
    lines = [f"machine: {mach['cpu']}, {mach['nproc']} CPUs, Python {mach['python']}, numpy {mach['numpy']}, "
             f"mujoco {mach['mujoco']}, ruckig {mach.get('ruckig') or 'not installed'}; load average "
             f"{mach.get('loadavg_1min', float('nan')):.2f} before the run", "",
             "| figure | median | min–max | unit | ratio | ratio min–max | vs | goal | met |",
             "|---|---:|---:|---|---:|---:|---|---|---|"]
    for r in rows:
        ratio = "" if r.ratio is None else f"{r.ratio:.3g}x"
        rs = "" if r.ratio_spread is None else f"{r.ratio_spread[0]:.3g}x–{r.ratio_spread[1]:.3g}x"
        lines.append(f"| {r.figure} | {_fmt(r.value)} | {_span(r.spread)} | {r.unit} | {ratio} | {rs} | {r.versus} "
                     f"| {r.goal} | {r.met()} |")
    return "\n".join(lines)


def finite_json(x):
    """JSON has no inf/nan: they become None; spreads become objects."""
    if isinstance(x, Spread):
        return finite_json(x.as_dict())
    if isinstance(x, dict):
        return {k: finite_json(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [finite_json(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x
