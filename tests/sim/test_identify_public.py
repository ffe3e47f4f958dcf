"""``AxisModel.from_physical`` against the identification of the bundled gantry (the numbers written in
models/cartesian3.xml), and ``tmc.identify_axes`` from a path or a compiled model, refusals in one line."""

import math

import mujoco
import pytest

import tmc_mujoco as tmc
from tmc_mujoco.resources import models_dir

G = 9.81  # MuJoCo's default gravity [m/s^2]
# From models/cartesian3.xml: inertial masses 12 (x carriage), 6 (y), 3 (z) kg, armature 0.05 / 0.03 / 0.02 kg;
# damping 20 / 8 / 4 N*s/m; motor ctrlrange +-60 / +-40 / +-50 with gear 1 (ctrl = force [N]); frictionloss
# 2.0 / 1.2 / 1.5 N. The z axis carries its 3 kg against gravity (armature carries no weight).
PHYSICAL = {
    "x": dict(mass=12 + 6 + 3 + 0.05, damping=20.0, force_max=60.0, frictionloss=2.0),
    "y": dict(mass=6 + 3 + 0.03, damping=8.0, force_max=40.0, frictionloss=1.2),
    "z": dict(mass=3 + 0.02, damping=4.0, force_max=50.0, frictionloss=1.5, gravity=-3 * G),
}


def test_from_physical_is_the_identification_of_the_bundled_gantry():
    ids = tmc.identify_axes(models_dir() / "cartesian3.xml", ["x", "y", "z"])
    for name, phys in PHYSICAL.items():
        axis = tmc.AxisModel.from_physical(**phys)
        found = ids[name].model
        for attr in ("a", "b", "u_max", "u_min", "coulomb", "acc_pos", "acc_neg", "friction_acc"):
            assert math.isclose(getattr(axis, attr), getattr(found, attr), rel_tol=1e-12), (name, attr)
        assert axis.plan((0.0, 0.0), 0.1).duration == pytest.approx(found.plan((0.0, 0.0), 0.1).duration, rel=1e-12)


def test_from_physical_hand_values():
    # 2 kg, 4 N*s/m, +-10 N, 1 N friction, 5 N of load pushing up: u in [-10 + 5, 10 + 5] above the hold -5 N
    axis = tmc.AxisModel.from_physical(2.0, 4.0, force_max=10.0, frictionloss=1.0, v_max=0.5, gravity=5.0)
    assert (axis.a, axis.b, axis.u_max, axis.u_min, axis.coulomb, axis.v_max) == (-2.0, 0.5, 15.0, -5.0, 1.0, 0.5)
    assert tmc.AxisModel.from_physical(1.0, force_max=3.0, force_min=-1.0).u_min == -1.0
    assert tmc.AxisModel.from_physical(1.0, force_max=3.0).v_max == math.inf


@pytest.mark.parametrize("kwargs, match", [
    (dict(mass=0.0, force_max=1.0), "mass must be > 0 kg, got 0.0"),
    (dict(mass=1.0, force_max=10.0, gravity=-20.0), r"hold force 20.0 N .* must lie strictly inside"),
    (dict(mass=1.0, force_max=float("nan")), "force_max must be a finite number"),
    (dict(mass=1.0, force_max=1.0, frictionloss=2.0), "coulomb = 2.0 must be below both bounds"),
])
def test_from_physical_refuses_in_one_line(kwargs, match):
    with pytest.raises(tmc.InvalidParameter, match=match) as info:
        tmc.AxisModel.from_physical(**kwargs)
    assert "\n" not in str(info.value)


def test_identify_axes_takes_a_compiled_model_and_names_the_refusal():
    m = mujoco.MjModel.from_xml_path(str(models_dir() / "cartesian3.xml"))
    ids = tmc.identify_axes(m, {"up": "z"})
    assert list(ids) == ["up"] and ids["up"].hold == pytest.approx(3 * G, rel=1e-12)
    with pytest.raises(tmc.ModelError, match="joint 'q' not found; joints: x, y, z"):
        tmc.identify_axes(m, ["q"])
    with pytest.raises(tmc.ModelError, match="cannot load model .*: file not found"):
        tmc.identify_axes("no_such_model.xml", ["x"])
