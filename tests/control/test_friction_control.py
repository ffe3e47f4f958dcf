"""Control of frictional axes beyond the nominal plant: the friction-compensated final approach, the refit of a
frictional map under model error, and the controllers that refuse friction."""

from __future__ import annotations

import dataclasses

import mujoco
import pytest

from tmc_mujoco.control.exact import ExactSampled
from tmc_mujoco.control.lut import LutSampled
from tmc_mujoco.control.ptos import PTOS
from tmc_mujoco.core.axis import AxisModel
from tmc_mujoco.core.discrete import TickMap
from tmc_mujoco.errors import InvalidParameter
from tmc_mujoco.sim.model import identify_axes
from tmc_mujoco.sim.plant import identify_tick_map

# a 2 kg slide, damping 1 N*s/m, gear 2, friction 1.5 N (0.75 in units of the input), RK4 at 1 ms
XML = """<mujoco><option timestep="0.001" integrator="RK4" gravity="0 0 0" noslip_iterations="20"/>
  <worldbody><body><joint name="x" type="slide" axis="1 0 0" damping="1.0" frictionloss="1.5"/>
    <inertial pos="0 0 0" mass="2" diaginertia="0.01 0.01 0.01"/></body></worldbody>
  <actuator><motor joint="x" gear="2" ctrlrange="-5 5"/></actuator></mujoco>"""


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


@pytest.mark.parametrize("gain, damping", [(1.2, 1.0), (0.7, 1.5)])
def test_exact_law_refits_gain_and_friction_and_lands(gain, damping):
    m = mujoco.MjModel.from_xml_string(XML)
    ident = identify_axes(m, ["x"])["x"]
    plant = identify_tick_map(m, ident, 2e-3, m.qpos0)  # MuJoCo's own map, friction law included
    believed = identify_tick_map(m, ident, 2e-3, m.qpos0, damping_scale=damping, gain_scale=gain)
    law = ExactSampled(ident.model.scaled(damping, gain), 2e-3, tick_map=believed)
    x, v = 0.0, 0.0
    for i, target in enumerate((0.4, -0.2, 0.3)):
        law.set_target(target)
        for _ in range(1500):
            x, v = plant.advance(x, v, law(x, v), 1)
        # on the fitted friction law a slow axis coasts to rest within 1e-7 m (_FITTED_REST of the 1 m scale) rather
        # than being landed on that law, which on MuJoCo misses by more than it gains
        assert abs(x - target) <= 1e-7 and abs(v) <= 1e-9, (i, x - target, v)
    assert law.corrections == 1
    # the fit recovers the plant's own friction in input units: frictionloss / gear
    assert law.tick_map.coulomb == pytest.approx(1.5 / 2.0, rel=1e-6)
    assert (law.tick_map.beta, law.tick_map.delta) == pytest.approx((plant.beta, plant.delta), rel=1e-9)


def test_lookup_table_law_refuses_caps_and_friction():
    for axis in (AxisModel(-0.5, 1.0, 5.0, coulomb=0.75), AxisModel(-0.5, 1.0, 5.0, v_max=0.3)):
        with pytest.raises(InvalidParameter, match=r"^the lookup-table law \(paper Remark 3\) has no velocity cap "
                                                   r"or dry friction; .*use the exact controller$"):
            LutSampled(axis, 1e-3)
