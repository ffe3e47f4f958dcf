"""Error hierarchy: every user-facing failure is a ``TmcError`` with a one-line message."""


class TmcError(Exception):
    """Base class of every error this package raises on purpose."""


class InvalidParameter(TmcError, ValueError):
    """A parameter or input value is outside what is allowed."""


class InfeasibleStateError(TmcError, ValueError):
    """The target cannot be reached from the given state (a > 0, velocity outside the band)."""


class ModelError(TmcError, ValueError):
    """An MJCF model does not have the structure the decoupled controller needs."""


class ScenarioError(TmcError, ValueError):
    """A scenario file is malformed or names something that does not exist."""


class RunFailed(TmcError, RuntimeError):
    """A simulation ran but its result cannot be trusted: MuJoCo reported a warning (a reset after divergence, a
    bad acceleration, a full constraint buffer, a non-finite input) or a contact acted on a selected axis."""


class MissingExtraError(TmcError):
    """A feature needs an optional dependency that is not installed; the message names the extra to install."""


class SyncError(TmcError, ArithmeticError):
    """A synchronized plan cannot be computed to the required accuracy."""


class OutputConflict(TmcError, ValueError):
    """Two outputs that would be the same file, or an output that would replace an input."""
