"""The exact law's hand-over to its final approach: after more than six sign changes of its input within one move
(a limit cycle: the plant is not the map it plans on) the rest of the move is PTOS's, with the braking curve
discounted to alpha = 0.5 and a velocity loop of 0.05/h (the documented constants of control/exact_constants.py);
a new move starts counting again. States alternating across the target at rest flip the input every tick."""

from __future__ import annotations

import pytest

from tmc_mujoco.control.exact import ExactSampled
from tmc_mujoco.control.ptos import PTOS
from tmc_mujoco.core.axis import AxisModel
from tmc_mujoco.core.discrete import TickMap

H = 0.01


def _state(k: int) -> tuple[float, float]:
    return (0.05 if k % 2 == 0 else -0.05), 0.0


@pytest.mark.parametrize(("a", "b"), [(-1.0, 1.0), (0.0, -2.0), (0.5, 1.0)])
def test_the_seventh_sign_change_hands_the_move_over(a, b):
    model = AxisModel(a, b, 2.0, -1.5)
    law = ExactSampled(model, H, tick_map=TickMap.zero_order_hold(a, b, H))
    law.set_target(0.0)
    signs = []
    for k in range(7):  # the first input sets the sign, the next six change it
        u = law(*_state(k))
        signs.append(u > 0.0)
        assert not law.approach_engaged, k
    assert all(s != t for s, t in zip(signs, signs[1:], strict=False))  # it did flip every tick
    ptos = PTOS(model, H, alpha=0.5, k2=0.05 / H)
    ptos.set_target(0.0)
    u = law(*_state(7))
    assert law.approach_engaged
    assert u == pytest.approx(ptos(*_state(7)), rel=1e-12)


def test_a_new_move_counts_again():
    model = AxisModel(-1.0, 1.0, 2.0, -1.5)
    law = ExactSampled(model, H, tick_map=TickMap.zero_order_hold(-1.0, 1.0, H))
    law.set_target(0.0)
    for k in range(7):
        law(*_state(k))
    law.set_target(0.0)
    for k in range(7):
        law(*_state(k))
        assert not law.approach_engaged, k
    law(*_state(7))
    assert law.approach_engaged
