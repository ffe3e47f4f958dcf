"""AxisModel.min_time with a target other than 0: the rounding of x1 - target counts next to the switching curve.

Expected values: the 50-digit reference (tests/limits_ref.py) at the exact difference of the two floats.
"""

from __future__ import annotations

from decimal import Decimal, localcontext

import numpy as np
import pytest
from limits_ref import Ref

from tmc_mujoco.core.axis import AxisModel
from tmc_mujoco.errors import InvalidParameter

# acc_pos 2, acc_neg -1.5, friction 0.25 (b = 1): A -+ F exact in floats, as in the reference's 50 digits
AXIS = AxisModel(-0.5, 1.0, 2.0, -1.5, coulomb=0.25)
REF = Ref(-0.5, 2.0, -1.5, 0.25, None)


@pytest.mark.parametrize(("v", "target"), [
    # the rounding lands in x1's part of the difference, or in the target's (two_sum's two error terms)
    (0.7, 0.1), (-0.45, 0.1), (0.7, -0.3), (-0.45, -0.7), (1.5, 0.1), (-1.2, 0.1), (1.5, 0.3), (-1.2, 0.013),
])
def test_the_rounding_of_x1_minus_target_decides_next_to_the_curve(v, target):
    """x1 the float nearest target + Gamma(v): x1 - target is then off the curve by its own rounding (~1e-17), which
    moves T* like sqrt (~1e-9 relative) or not at all depending on the side; the low part of the difference is kept."""
    with localcontext() as c:
        c.prec = 50
        x1 = float(Decimal(target) + REF.curve(v))
        exact = Decimal(x1) - Decimal(target)
        assert exact != Decimal(x1 - target)  # the float difference rounds
        want = float(REF.min_time(exact, v))
    got = AXIS.min_time(np.array([x1]), np.array([v]), target)
    assert float(got[0]) == pytest.approx(want, rel=1e-12)
    assert float(AXIS.min_time(x1, v, target)) == pytest.approx(want, rel=1e-12)


def test_a_target_of_one_is_a_target_like_any_other():
    with localcontext() as c:
        c.prec = 50
        x1 = float(Decimal(1.0) + REF.curve(1.5))  # ~0.36: x1 - 1 rounds
        exact = Decimal(x1) - Decimal(1.0)
        assert exact != Decimal(x1 - 1.0)
        want = float(REF.min_time(exact, 1.5))
    assert float(AXIS.min_time(x1, 1.5, 1.0)) == pytest.approx(want, rel=1e-12)


def test_only_the_target_at_rest_is_at_the_target():
    # x1 on the target and moving, or at rest away from it: neither takes zero time nor is refused
    t = AXIS.min_time(np.array([0.5, 0.5, 0.9]), np.array([0.0, 0.3, 0.0]), 0.5)
    want = [0.0, float(REF.min_time(Decimal(0), 0.3)), float(REF.min_time(Decimal(0.9) - Decimal(0.5), 0.0))]
    np.testing.assert_allclose(t, want, rtol=1e-12)


@pytest.mark.parametrize(("x1", "x2", "t_str"), [(1e-310, 0.0, "7.07e-156"), (0.0, 1e-310, "5e-311")])
def test_next_to_the_target_but_not_on_it_too_small_to_plan(x1, x2, t_str):
    # at rest 1e-310 m off (T* of order sqrt(d/A), ~7e-156 s), or on it at 1e-310 m/s (T* of order v/A): below
    # the representable range, refused; only the target at rest itself is 0
    with pytest.raises(InvalidParameter, match=rf"^state 0 .*T\* ~ {t_str} s, too small to plan"):
        AXIS.min_time(np.array([x1]), np.array([x2]))
    assert float(AXIS.min_time(0.0, 0.0)) == 0.0
