"""The tolerances and counts of the exact sampled law (:mod:`.exact`), each with the reason for its value."""

# Relative slack on the bounds when accepting a tick plan. A plan that rides a bound for many ticks needs exactly
# the bound; rounding puts it a few ulps beyond, and the clipped input's error (1e-9 of one tick) stays inside the
# rest band.
BOUND_SLACK = 1e-9
# At rest within this band (relative to the move's position and velocity scales, at least 1 m and 1 m/s) the hold
# input is applied, so rounding noise never flips the sign of u. The landing error is set by the representation of the
# target: one ulp of position, amplified by the dead-beat gain (~1/(b h^2)), is ~1e-13 m/s. On an unstable axis (a > 0)
# that drift grows like e^(a t) and is corrected (one dead-beat pair) only once it leaves the band: ~8/a seconds later.
REST_TOL = 1e-9
# A frictional axis slower than this (relative to the move's velocity scale) whose friction stops it within the
# rest band is at rest too: chasing the last 1e-8 m/s with inputs of +-the friction would only hunt.
FRICTION_REST = 1e-6
# On a friction law the refit fitted (an approximation of the simulator's near standstill) the band a slow axis may
# coast into and count as at rest, relative to the move's position scale: a landing planned on that law from closer
# than this misses by more than it gains (measured on MuJoCo: a two-tick pair at the bounds, 1e-5 m off, and a limit
# cycle of the final approach), and the metrics' arrival band, 1e-6 m, is wider still.
FITTED_REST = 1e-7
# How closely (relative to the move's scales) the measured state must follow the plan for it to be kept.
FOLLOW_TOL = 1e-12
# The last tick of the final arc is planned again from the measured state, so the landing pair absorbs the
# rounding accumulated along the arc.
ARC_MARGIN = 1
# On the plant it plans on the law changes the sign of u at most twice per move (the switch, and possibly the landing
# tick); a disturbance or a small model error adds a re-plan or two, each with its own switch. More changes than this
# mean a limit cycle (the plant is not the map it plans on): the law then hands the rest of the move to a final
# approach that tolerates it, PTOS on the same model with the braking curve discounted to APPROACH_ALPHA and a
# velocity loop of APPROACH_K2_TICKS/h, wide enough that a gain off by a factor 2 either way stays stable.
MAX_SIGN_CHANGES = 6
APPROACH_ALPHA = 0.5
APPROACH_K2_TICKS = 0.05
# The final approach's load estimate follows each tick's by this fraction (a gain error off by a factor 2 either
# way keeps the observer's loop stable: its gain times the plant's over the model's stays below 2).
APPROACH_OBSERVER = 0.5
# Before that, when a re-plan follows a tick whose velocity was not the map's prediction, the law fits the velocity
# map v+ = beta*v + delta*u + c to the last FIT_TICKS ticks it saw (least squares). If those ticks hold two inputs
# (with one, a gain error and a constant load cannot be told apart), c is the map's own (no load acted) and the fit
# explains every tick to FIT_TOL of the input's effect, the law plans on the fitted map from then on: a model error
# in a or b is measured rather than endured, and the penalty shrinks with the error. Once per controller: a later
# departure is a disturbance, which the re-plans absorb.
FIT_TICKS = 32
FIT_MIN_TICKS = 12
FIT_TOL = 1e-7
# The fallback keeps an unstable axis's velocity this fraction of the band's width inside its edge (see _inside_band).
EDGE_MARGIN = 1e-12
# A promise to hold the rest input is renewed this often (the check then runs on the states reached).
REST_HOLD_TICKS = 1000
# How many ticks below and beyond ceil(T*/h) the tick planner searches before it falls back: the discrete plant an
# integrator steps can need a tick less or more than the continuous T* (semi-implicit Euler moves h*b*u*h further per
# tick than the zero-order hold of the continuous axis).
FEWER_TICKS = 2
EXTRA_TICKS = 3
# A simulator's dry friction near zero velocity (TickMap.soft) is piecewise affine in the two free inputs of a tick
# plan: Newton from the sliding solution settles in a few iterations once it stays in one piece.
SOFT_TOL = 1e-13
SOFT_LEAD = 4
# Ticks to go below which a tick plan is refined on the friction law even while the plant departs from the map
# (above, the refinement, ~1.4 ms, would be repeated every tick for a landing the departures undo).
SOFT_NEAR = 12
# A steady load (a payload, a cable chain, a tilted base) shifts the plant's input: it steps u + load. The exact map
# predicts each tick's velocity, so a tick whose velocity misses the prediction (made with the load as estimated)
# tells the load: the miss over the map's gain. Every plan is made on the bounds shifted by the estimate, where the law
# is exact again. A model error misses too, so a miss is taken for a load only where a model error cannot explain it
# (see _estimate): suddenly under a held input, or the same from two ticks under different inputs; from two ticks
# under one input (a gain error looks the same) only provisionally. The misses are measured beyond four times the
# follow tolerance: a tick that follows a plan (each state within the tolerance of it) never moves the estimate, so
# a promise that holds is not broken by it.
LOAD_TOL = 4.0 * FOLLOW_TOL
# A provisional load is confirmed by the first tick under a new input if that tick tells it to this fraction of the
# larger bound (a gain error g misses by g times the input's change, a fraction g of the bounds; a load learned in the
# friction's band is known to ~1e-9 of them).
LOAD_CONFIRM = 1e-6
# Slower than this (relative to the move's velocity scale) an axis is near rest for the load estimate under model error.
LOAD_REST = 1e-3
# A gain error below this fraction is taken for a load (a drift error changes what a tick tells with v, by ~|da|*v/b).
LOAD_GAIN = 1e-3
# Two ticks whose inputs differ by this fraction of the larger bound and that tell the same load rule out a gain error.
LOAD_DISTINCT = 1e-3
# Two ticks' loads agree when within this fraction of the larger bound (a constant load on the map's own plant: to
# rounding, ~1e-12; a drift error's miss changes by ~|da|*u*h per tick, 1e-4 of the bound).
LOAD_AGREE = 1e-9
# A load estimate below this fraction of the larger bound is none: a tick tells a constant load to ~1e-12 of the bounds,
# so what is left of a load that came and went (or of a fitted constant) below this is rounding, and an input held at
# it would be a sign the plant never felt (and one that differs from machine to machine).
LOAD_ZERO = 1e-10
