"""Planning figures: ``plan()`` latency, vectorized ``min_time`` against ``np.log1p``, every controller per tick."""

from __future__ import annotations

import math

import numpy as np

from ...core.axis import AxisModel
from .timing import Spread, clock, interleaved, ratio

__all__ = ["PAPER_AXIS", "axes_of", "bench_controllers", "bench_min_time", "bench_plan", "bench_plan_pair", "gantry",
           "bench_sync_limited", "random_states"]

PAPER_AXIS = AxisModel(1.0, 2.0, 3.0)


def gantry():
    """The gantry demo: ``(scenario, compiled model, identified axes)``."""
    from ... import scenario as scen
    from ...sim.run import prepare

    s = scen.load(scen.resolve("gantry"))
    m, ids = prepare(s)
    return s, m, ids


def random_states(axis: AxisModel, n: int, rng, pos_scale: float, vel_scale: float):
    """``n`` positions [m] and velocities [m/s] uniform in the scales, velocities inside the feasible band."""
    lo, hi = axis.velocity_bounds
    v_lo, v_hi = max(-vel_scale, 0.9 * lo), min(vel_scale, 0.9 * hi)
    return rng.uniform(-pos_scale, pos_scale, n), rng.uniform(v_lo, v_hi, n)


def axes_of(ids):
    """(label, model, position scale [m], velocity scale [m/s]) of the benchmark axes: the paper's, the gantry's."""
    out = [("paper", PAPER_AXIS, 5.0, 6.0)]
    for name, ident in ids.items():
        out.append((f"gantry {name}", ident.model, 0.5, 1.0))
    return out


def bench_plan(axes, n_calls: int, rng, batch: int = 100) -> Spread:
    """µs per scalar ``plan()`` call: batches of ``batch`` calls on random states, ``n_calls`` in all spread over
    ``axes``; the spread is over the batches' means."""
    per_axis = max(batch, n_calls // len(axes))
    per_call = []
    for _, axis, ps, vs in axes:
        x1, x2 = random_states(axis, per_axis, rng, ps, vs)
        states = list(zip(x1.tolist(), x2.tolist(), strict=True))
        for s in states[:batch]:  # warm-up
            axis.plan(s)
        plan = axis.plan
        for i in range(0, per_axis - batch + 1, batch):
            chunk = states[i:i + batch]
            t0 = clock()
            for s in chunk:
                plan(s)
            per_call.append((clock() - t0) / len(chunk))
    return Spread.of(per_call).scaled(1e6)


def bench_plan_pair(plain, limited, n_calls: int, rng, repeats: int) -> tuple[Spread, Spread, Spread]:
    """µs per scalar ``plan()`` call on two versions of the same axes (``plain`` and ``limited``: the same list of
    (label, model, position scale, velocity scale) with and without friction), on the same random states,
    interleaved: each round times every state once on each version.

    Returns:
        ``(plain µs, limited µs, limited over plain)``, :class:`Spread` over the rounds.
    """
    per_axis = max(1, n_calls // len(plain))
    calls = {"plain": [], "limited": []}
    for (_, m0, ps, vs), (_, m1, _, _) in zip(plain, limited, strict=True):
        x1, x2 = random_states(m1, per_axis, rng, ps, vs)  # feasible on both (friction only widens the band)
        states = list(zip(x1.tolist(), x2.tolist(), strict=True))
        calls["plain"] += [(m0.plan, s) for s in states]
        calls["limited"] += [(m1.plan, s) for s in states]

    def per_call(cs):
        def once():
            t0 = clock()
            for plan, s in cs:
                plan(s)
            return (clock() - t0) / len(cs)
        return once

    t = interleaved({name: per_call(cs) for name, cs in calls.items()}, repeats)
    return (Spread.of(t["plain"]).scaled(1e6), Spread.of(t["limited"]).scaled(1e6),
            ratio(t["limited"], t["plain"]))


def bench_sync_limited(axes, n_cases: int, rng, repeats: int) -> tuple[Spread, Spread, Spread]:
    """µs per ``plan_synchronized()`` on three axes with caps and friction (``axes``: (label, model, position
    scale, velocity scale)), interleaved with the axes' own three ``plan()`` calls on the same states; states within
    the caps (beyond one T*(lambda) is not monotone), moves that friction lets synchronize.

    Returns:
        ``(plan_synchronized µs, three plan() µs, the first over the second)``, :class:`Spread` over the rounds.
    """
    from ...core.sync import SyncError, plan_synchronized

    models = [m for _, m, _, _ in axes]
    cases = []
    while len(cases) < n_cases:
        x0s = []
        for _, m, ps, vs in axes:
            x1, x2 = random_states(m, 1, rng, ps, min(vs, 0.9 * m.v_max))
            x0s.append((float(x1[0]), float(x2[0])))
        targets = [float(rng.uniform(-ps, ps)) for _, _, ps, _ in axes]
        try:
            plan_synchronized(models, x0s, targets)
        except SyncError:  # friction bounds the slow-down of a moving axis: not a case to time
            continue
        cases.append((x0s, targets))

    def sync():
        t0 = clock()
        for x0s, targets in cases:
            plan_synchronized(models, x0s, targets)
        return (clock() - t0) / len(cases)

    def own():
        t0 = clock()
        for x0s, targets in cases:
            for m, x0, target in zip(models, x0s, targets, strict=True):
                m.plan(x0, target)
        return (clock() - t0) / len(cases)

    t = interleaved({"sync": sync, "own": own}, repeats)
    return Spread.of(t["sync"]).scaled(1e6), Spread.of(t["own"]).scaled(1e6), ratio(t["sync"], t["own"])


def bench_min_time(axis: AxisModel, n: int, rng, repeats: int, pos_scale: float, vel_scale: float):
    """``min_time`` on ``n`` random states, interleaved with ``np.log1p`` on as many values.

    Returns:
        ``(states/s, min_time over log1p)``, both :class:`Spread`.
    """
    x1, x2 = random_states(axis, n, rng, pos_scale, vel_scale)
    y = rng.uniform(0.0, 10.0, n)

    def timed(fn, *args):
        def once():
            t0 = clock()
            fn(*args)
            return clock() - t0
        return once

    t = interleaved({"min_time": timed(axis.min_time, x1, x2), "log1p": timed(np.log1p, y)}, repeats)
    return Spread.of([n / s for s in t["min_time"]]), ratio(t["min_time"], t["log1p"])


def bench_controllers(repeats: int, period: float = 1e-3) -> dict[str, Spread | str]:
    """µs per controller call on the paper move, fed the states each controller meets on the plant it plans on.

    The plant is the axis's zero-order-hold map (the map the exact law is given): a first pass steps it under the
    controller's own outputs, the timed passes replay those states to fresh controllers (built untimed), which,
    being deterministic, decide the same inputs. States sampled off the continuous optimum instead would miss the
    map by the continuous plan's mid-tick switch, which a law that measures its plant takes for a load: not a tick
    any run makes. A string where a controller fails."""
    from ...control import CONTROLLERS, make_controller
    from ...core.discrete import TickMap

    x0, target = (-3.0, 5.0), 2.0
    n_ticks = math.ceil(PAPER_AXIS.plan(x0, target).duration / period) + 10  # the landing and a few ticks at rest
    plant = TickMap.zero_order_hold(PAPER_AXIS.a, PAPER_AXIS.b, period)
    out: dict[str, Spread | str] = {}
    for name in CONTROLLERS:
        try:
            ctl = make_controller(name, PAPER_AXIS, period)
        except Exception as exc:  # noqa: BLE001 - a controller that cannot be built is reported, not fatal
            out[name] = f"{type(exc).__name__}: {exc}"
            continue
        ctl.set_target(target)
        states, (x, v) = [], x0
        for _ in range(n_ticks):
            states.append((x, v))
            x, v = plant.advance(x, v, ctl(x, v), 1)
        times = []
        for _ in range(repeats + 1):  # the first pass warms caches
            ctl = make_controller(name, PAPER_AXIS, period)
            ctl.set_target(target)
            t0 = clock()
            for x1, x2 in states:
                ctl(x1, x2)
            times.append((clock() - t0) / len(states))
        out[name] = Spread.of(times[1:]).scaled(1e6)
    return out
