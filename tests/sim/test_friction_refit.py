"""The exact law's refit of a frictional map under model error, on the one-tick map MuJoCo steps (identified from
an inline 2 kg slide with dry friction): it lands after one correction and recovers the plant's friction.
"""
from __future__ import annotations

import mujoco
import pytest

from tmc_mujoco.control.exact import ExactSampled
from tmc_mujoco.sim.model import identify_axes
from tmc_mujoco.sim.plant import identify_tick_map

# a 2 kg slide, damping 1 N*s/m, gear 2, friction 1.5 N (0.75 in units of the input), RK4 at 1 ms
XML = """<mujoco><option timestep="0.001" integrator="RK4" gravity="0 0 0" noslip_iterations="20"/>
  <worldbody><body><joint name="x" type="slide" axis="1 0 0" damping="1.0" frictionloss="1.5"/>
    <inertial pos="0 0 0" mass="2" diaginertia="0.01 0.01 0.01"/></body></worldbody>
  <actuator><motor joint="x" gear="2" ctrlrange="-5 5"/></actuator></mujoco>"""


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
