"""Each controller declares the scenario options it reads; the scenario and the simulation take them from there."""

from __future__ import annotations

import inspect

import pytest

from tmc_mujoco import scenario as scen
from tmc_mujoco.control import CONTROLLERS, OPTION_KINDS, make_controller, option_kinds
from tmc_mujoco.core.axis import AxisModel
from tmc_mujoco.resources import scenarios_dir

AXIS = AxisModel(1.0, 2.0, 3.0)

# Typed here, not read from the code: every option key a scenario could set before the controllers declared them.
KNOWN = {"tanh_k": "number", "lqr_gains": "pair", "lqr_saturate": "bool", "lqr_pos_scale": "number",
         "lqr_vel_scale": "number", "bl_delta": "number", "ptos_alpha": "number", "ptos_k2": "number",
         "lut_size": "number", "lut_cubic": "bool"}


def test_the_declared_options_are_the_known_ones():
    assert option_kinds() == KNOWN
    assert scen._OPTION_KEYS == KNOWN


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_every_declared_option_is_an_init_keyword_with_a_default(name):
    cls = CONTROLLERS[name]
    params = inspect.signature(cls.__init__).parameters
    for key, opt in cls.options.items():
        assert opt.kind in OPTION_KINDS and opt.doc, key
        assert opt.param in params, (key, opt.param)
        assert params[opt.param].default is not inspect.Parameter.empty, key
    assert set(cls.option_defaults()) == set(cls.options)


def test_option_kwargs_map_keys_to_parameters_and_ignore_other_controllers_keys():
    values = {"tanh_k": 50.0, "bl_delta": 0.02, "lut_size": 65.0, "lut_cubic": False, "ptos_k2": 30.0}
    assert CONTROLLERS["paper-tanh"].option_kwargs(values) == {"k": 50.0}
    assert CONTROLLERS["paper-band"].option_kwargs(values) == {"k": 50.0, "delta": 0.02}
    assert CONTROLLERS["paper-sat"].option_kwargs(values) == {"delta": 0.02}
    assert CONTROLLERS["ptos"].option_kwargs(values) == {"k2": 30.0}
    lut = CONTROLLERS["lut"].option_kwargs(values)
    assert lut == {"table_size": 65, "cubic": False} and type(lut["table_size"]) is int  # a count, from a number
    assert CONTROLLERS["exact"].option_kwargs(values) == {} == CONTROLLERS["paper"].option_kwargs(values)


def test_defaults_come_from_the_signatures():
    assert CONTROLLERS["paper-band"].option_defaults() == {"bl_delta": 0.01, "tanh_k": 100.0}
    assert CONTROLLERS["lut"].option_defaults() == {"lut_size": 257, "lut_cubic": True}
    assert CONTROLLERS["lqr"].option_defaults()["lqr_gains"] is None


def test_a_scenario_option_reaches_the_controller():
    sc = scen.load(scenarios_dir() / "paper.toml")  # it sets lqr_pos_scale and lqr_vel_scale
    kwargs = CONTROLLERS["lqr"].option_kwargs(sc.options)
    assert kwargs == {"pos_scale": 1.0, "vel_scale": 2.0}
    ctl = make_controller("lqr", AXIS, 0.001, **kwargs)
    assert ctl.gains != make_controller("lqr", AXIS, 0.001).gains
