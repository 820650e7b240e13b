"""Exceptions with messages that name what was wrong."""


class ParameterError(ValueError):
    """A parameter is missing, of the wrong type or out of range; the message names it."""


class InstabilityError(RuntimeError):
    """The run produced NaN/Inf, lost particles through a wall or drifted in density."""


class CapacityError(RuntimeError):
    """The fixed-capacity particle arrays would overflow; the message says how much is needed."""
