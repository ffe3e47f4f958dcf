"""Outputs of the bundled runs are the stored ones, compared as data with stated tolerances (tests/golden_compare.py):
a refactor that changes a number beyond rounding, a key, a count or a table fails here; the last digits a machine's
libm or MuJoCo build changes do not. Regenerate with tests/apps/golden/regen.py only for intended changes."""

import copy
import json
import math
from pathlib import Path

import pytest
from golden_cases import CASES, produce, sweep_case_table
from golden_compare import differences, text_differences

GOLDEN = Path(__file__).parent / "golden"


def _stored(name):
    return json.loads((GOLDEN / f"{name}.json").read_text())


# reproduce is the longest (20 s, the whole Section IV study); the other cases run in the README's command
@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n == "reproduce" else n
                                  for n in sorted(CASES)])
def test_output_is_the_stored_one(name):
    diffs = differences(_stored(name), produce(name))
    assert not diffs, "\n".join(diffs[:20])


def test_sweep_case_table_is_the_stored_one():
    diffs = text_differences((GOLDEN / "sweep_case3.txt").read_text(), sweep_case_table())
    assert not diffs, "\n".join(diffs)


def _floats(value, path=()):
    """(path, value) of every float in a parsed JSON document."""
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _floats(v, (*path, k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from _floats(v, (*path, i))
    elif isinstance(value, float):
        yield path, value


def _set(doc, path, value):
    for k in path[:-1]:
        doc = doc[k]
    doc[path[-1]] = value


@pytest.mark.parametrize("name", sorted(CASES))
def test_what_another_machine_changes_passes(name):
    """The failure seen on a fresh machine: a stored 0.0 coming out as 1.3e-241, floats off in their last digits.
    Every float of the stored file is moved by a few ulps (or zero to a denormal-scale value): no difference."""
    doc = _stored(name)
    noisy = copy.deepcopy(doc)
    for i, (path, v) in enumerate(_floats(doc)):
        _set(noisy, path, 1.3030658943826303e-241 if v == 0.0 else v * (1 + (-1) ** i * 8 * 2.2e-16))
    assert list(_floats(doc)), "the case stores no floats"
    assert differences(doc, noisy) == []


def _where(path):
    return "$" + "".join(f"[{k}]" if isinstance(k, int) else f".{k}" for k in path)


@pytest.mark.parametrize("name", sorted(CASES))
def test_a_real_change_fails(name):
    """The tolerance is no blanket: a sample of the stored floats, each moved by 1e-9 of itself (at least 1e-9), one
    at a time, is reported at its path; so are an extra key and a missing one."""
    doc = _stored(name)
    floats = list(_floats(doc))
    for path, v in floats[:: max(1, len(floats) // 25)]:
        changed = copy.deepcopy(doc)
        _set(changed, path, v + max(1e-9 * abs(v), 1e-9))
        diffs = differences(doc, changed)
        assert len(diffs) == 1 and diffs[0].startswith(_where(path) + ":"), diffs
    changed = copy.deepcopy(doc)
    changed["__extra__"] = 1
    assert differences(doc, changed) == ["$: unexpected keys ['__extra__']"]
    key = sorted(doc)[0]
    del changed[key], changed["__extra__"]
    assert differences(doc, changed) == [f"$: missing keys [{key!r}]"]


def test_comparison_rules_by_hand():
    assert differences({"a": [1, 2.0]}, {"a": [1, 2.0 + 1e-13]}) == []
    assert differences({"a": 0.0}, {"a": 5e-11}) == []
    assert differences({"a": -3.16e-11}, {"a": -3.33e-11}) == []  # one landing under model error, two machines
    assert differences({"a": 0.0}, {"a": 5e-10}) != []
    assert differences({"n": 3}, {"n": 4}) != []
    assert differences({"s": "ok"}, {"s": "not_arrived"}) != []
    assert differences({"x": None}, {"x": 0.0}) != []
    assert differences({"x": True}, {"x": 1}) != []
    assert differences([1.0, 2.0], [1.0]) != []
    assert differences({"x": math.nan}, {"x": math.nan}) == []
    assert differences({"x": math.inf}, {"x": 1e308}) != []


def test_printed_tables_by_hand():
    stored = "axis x  0.573191  -9.71e-13  2\n"
    assert text_differences(stored, "axis x  0.573192  -9.72e-13  2\n") == []
    assert text_differences(stored, "axis x  0.573194  -9.71e-13  2\n") != []
    assert text_differences(stored, "axis x  0.573191  -9.71e-13  3\n") != []
    assert text_differences(stored, "axis y  0.573191  -9.71e-13  2\n") != []


_ANOTHER_MACHINE = r"""
import json, sys
sys.path.insert(0, sys.argv[1])
from golden_cases import CASES, produce
print(json.dumps({name: produce(name) for name in sorted(CASES)}))
"""


@pytest.mark.slow
def test_the_stored_outputs_hold_on_another_cpu_kernel(tmp_path):
    """Another machine, made here: numpy's SIMD kernels switched off (NPY_DISABLE_CPU_FEATURES) change exp and
    log1p in their last bits, as a CPU without AVX does; that alone made a bitwise comparison of `reproduce` fail.
    The comparison as data passes."""
    import os
    import subprocess
    import sys

    try:
        from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__
    except ImportError:  # numpy moved its private names: the perturbed-copy tests still stand
        pytest.skip("this numpy does not say which SIMD kernels it dispatches to")
    found = [f for f in __cpu_dispatch__ if __cpu_features__.get(f)]
    if not found:
        pytest.skip("this CPU runs numpy's baseline kernels only: nothing to switch off")
    env = {**os.environ, "NPY_DISABLE_CPU_FEATURES": " ".join(found)}
    out = subprocess.run([sys.executable, "-c", _ANOTHER_MACHINE, str(Path(__file__).parents[1])], env=env,
                         capture_output=True, text=True, check=True, cwd=tmp_path)
    produced = json.loads(out.stdout)
    diffs = [d for name in sorted(CASES) for d in differences(_stored(name), produced[name], where=name)]
    assert not diffs, "\n".join(diffs[:20])
