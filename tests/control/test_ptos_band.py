"""PTOS's friction feed-forward inside a simulator's friction band (``band``): moving away from the target there, the
friction of the push's sign; everywhere else the velocity's, as without a band."""

from __future__ import annotations

import pytest

from tmc_mujoco.control.ptos import PTOS
from tmc_mujoco.core.axis import AxisModel

AXIS = AxisModel(-0.5, 0.25, 20.0, -12.0, coulomb=1.5)
BAND = 1e-3


@pytest.mark.parametrize("e", [2e-4, -3e-5, 1e-6, -2e-6])
@pytest.mark.parametrize("v", [5e-4, -5e-4, 2e-3, -2e-3, 1e-6, -1e-6])
def test_the_band_changes_only_the_friction_of_a_slow_move_away(e, v):
    plain, banded = PTOS(AXIS, 1e-3, 0.5, 50.0), PTOS(AXIS, 1e-3, 0.5, 50.0, band=BAND)
    for ctl in (plain, banded):
        ctl.set_target(0.0)
    u_plain, u_band = plain(-e, v), banded(-e, v)  # position -e: the target lies e ahead
    assert AXIS.u_min < min(u_plain, u_band) and max(u_plain, u_band) < AXIS.u_max  # unclipped: the rule shows
    if v * e < 0.0 and abs(v) <= BAND:
        # the friction taken with the push's sign (toward the target here) instead of the velocity's
        assert u_band - u_plain == pytest.approx(2.0 * AXIS.coulomb * (1.0 if e > 0.0 else -1.0), abs=1e-12)
    else:
        assert u_band == u_plain
