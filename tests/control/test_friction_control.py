"""Control of frictional axes beyond the nominal plant: the friction-compensated final approach and the controllers
that refuse friction (the refit under model error on MuJoCo's map is in tests/sim/test_friction_refit.py)."""

from __future__ import annotations

import dataclasses

import pytest

from tmc_mujoco.control.lut import LutSampled
from tmc_mujoco.control.ptos import PTOS
from tmc_mujoco.core.axis import AxisModel
from tmc_mujoco.core.discrete import TickMap
from tmc_mujoco.errors import InvalidParameter


def _settle(controller, plant: TickMap, x0, target, ticks):
    controller.set_target(target)
    x, v = x0, 0.0
    for _ in range(ticks):
        x, v = plant.advance(x, v, controller(x, v), 1)
    return x - target, v


def test_ptos_compensates_the_friction_instead_of_stalling():
    axis = AxisModel(-0.5, 1.0, 5.0, coulomb=0.75)
    plant = TickMap.zero_order_hold(axis.a, axis.b, 1e-3, coulomb=axis.coulomb)
    err, v = _settle(PTOS(axis, 1e-3, alpha=0.5, k2=50.0), plant, 0.0, 0.1, 3000)
    assert abs(err) <= 1e-9 and abs(v) <= 1e-9
    # the same loop blind to the friction stalls where its input no longer beats it: k1*|e|/b <= coulomb
    blind = PTOS(dataclasses.replace(axis, coulomb=0.0), 1e-3, alpha=0.5, k2=50.0)
    err, v = _settle(blind, plant, 0.0, 0.1, 3000)
    k1 = blind.linear_zone["k1_pos"]
    assert v == 0.0 and 1e-6 < abs(err) <= axis.coulomb * axis.b / k1 * (1 + 1e-9)


def test_lookup_table_law_refuses_caps_and_friction():
    for axis in (AxisModel(-0.5, 1.0, 5.0, coulomb=0.75), AxisModel(-0.5, 1.0, 5.0, v_max=0.3)):
        with pytest.raises(InvalidParameter, match=r"^the lookup-table law \(paper Remark 3\) has no velocity cap "
                                                   r"or dry friction; .*use the exact controller$"):
            LutSampled(axis, 1e-3)
