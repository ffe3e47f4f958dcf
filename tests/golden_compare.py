"""Stored outputs compared as data, never as text: floats differ between machines (libm, MuJoCo builds, CPU kernels)
in their last digits, and a value that is rounding noise around zero (a landing error of 0.0 on one machine and
1e-241 on another) is no change of behaviour.

Rules, applied recursively to parsed JSON:

- dicts: the same keys; lists: the same length; strings, booleans, None and integers: equal;
- floats (and an int stored where a float now is, or the reverse): ``|a - b| <= REL * max(|a|, |b|) + ABS``.

``ABS`` is an absolute floor for rounding noise around zero. The stored quantities are positions [m], velocities
[m/s], inputs and times [s] of order 1e-3..1e2, and landing errors of order 1e-11 m: those under model error are set
by the rounding of thousands of ticks before (an unstable axis on a fitted map), and two machines were seen to give
-3.16e-11 and -3.33e-11 m for one of them. 1e-10 absorbs that and is still ten thousand times below the arrival
tolerance (1e-6 m), so no change that matters to a run hides under it; a change of 1e-9 is reported.

Printed tables are compared the same way: the text with every number taken out must be equal, and each number must
agree within one unit of its last printed digit (a value on a rounding boundary may print either way).
"""

from __future__ import annotations

import math
import re

REL = 1e-12
ABS = 1e-10

_NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")


def _is_number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _close(a: float, b: float, rel: float, abs_: float) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    if math.isinf(a) or math.isinf(b):
        return a == b
    return abs(a - b) <= rel * max(abs(a), abs(b)) + abs_


def differences(expected, actual, rel: float = REL, abs_: float = ABS, where: str = "$") -> list[str]:
    """Every place where ``actual`` departs from ``expected`` beyond the tolerances, as ``"$.path: why"`` lines."""
    if isinstance(expected, dict) and isinstance(actual, dict):
        out = []
        missing, extra = sorted(set(expected) - set(actual)), sorted(set(actual) - set(expected))
        if missing:
            out.append(f"{where}: missing keys {missing}")
        if extra:
            out.append(f"{where}: unexpected keys {extra}")
        for k in sorted(set(expected) & set(actual)):
            out += differences(expected[k], actual[k], rel, abs_, f"{where}.{k}")
        return out
    if isinstance(expected, list) and isinstance(actual, list):
        if len(expected) != len(actual):
            return [f"{where}: {len(actual)} items, expected {len(expected)}"]
        out = []
        for i, (e, a) in enumerate(zip(expected, actual, strict=True)):
            out += differences(e, a, rel, abs_, f"{where}[{i}]")
        return out
    if isinstance(expected, int) and isinstance(actual, int) and not (
            isinstance(expected, bool) or isinstance(actual, bool)):
        return [] if expected == actual else [f"{where}: {actual}, expected {expected} (integers compare exactly)"]
    if _is_number(expected) and _is_number(actual):
        if _close(float(expected), float(actual), rel, abs_):
            return []
        return [f"{where}: {actual!r}, expected {expected!r} (tolerance {rel:g} relative + {abs_:g})"]
    if type(expected) is not type(actual) or expected != actual:
        return [f"{where}: {actual!r}, expected {expected!r}"]
    return []


def _last_digit_unit(token: str) -> float:
    mantissa, _, exponent = token.lower().partition("e")
    decimals = len(mantissa.partition(".")[2])
    return 10.0 ** (int(exponent or 0) - decimals)


def text_differences(expected: str, actual: str, rel: float = REL, abs_: float = ABS) -> list[str]:
    """Differences between two printed texts: the words exactly, each number within a unit of its last digit (and
    the same relative and absolute tolerances as :func:`differences`)."""
    skel_e, skel_a = _NUMBER.sub("#", expected), _NUMBER.sub("#", actual)
    if skel_e != skel_a:
        for i, (le, la) in enumerate(zip(skel_e.splitlines(), skel_a.splitlines(), strict=False)):
            if le != la:
                return [f"line {i + 1}: text differs: {la!r}, expected {le!r}"]
        return ["the texts have different numbers of lines"]
    out = []
    for i, (te, ta) in enumerate(zip(_NUMBER.findall(expected), _NUMBER.findall(actual), strict=True)):
        if "." not in te and "e" not in te.lower() and "." not in ta and "e" not in ta.lower():
            if int(te) != int(ta):
                out.append(f"number {i}: {ta}, expected {te} (integers compare exactly)")
            continue
        unit = max(_last_digit_unit(te), _last_digit_unit(ta))
        if not _close(float(te), float(ta), rel, unit * (1 + 1e-9) + abs_):
            out.append(f"number {i}: {ta}, expected {te} (within one unit of the last digit, {unit:g})")
    return out
