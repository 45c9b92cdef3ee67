"""One exception tree for quadarm.

Every error a user can cause derives from :class:`QuadarmError`; the CLI prints its message as
one line and exits with code 2, never with a traceback.
"""

from __future__ import annotations


class QuadarmError(Exception):
    """Base class of every error quadarm raises on purpose."""


class ConfigError(QuadarmError, ValueError):
    """A configuration value is out of range or unknown.

    The message names the value and what would be valid.
    """


class UnknownNameError(ConfigError, KeyError):
    """A name (mount, joint, frame, experiment) is not known; the message lists the valid names."""

    def __str__(self) -> str:  # KeyError would otherwise quote the message
        return str(self.args[0]) if self.args else ""


class NotApplicable(ConfigError):
    """The experiment cannot run on this robot as it is built (its arm does not reach what the
    experiment needs): a property of the robot, not a bad value. The CLI refuses it as any
    :class:`ConfigError`; a reproduction lists the case as not applicable, not as a failure."""


class DescriptionError(QuadarmError):
    """A robot description file is missing or does not parse."""


class SolverError(QuadarmError):
    """A numerical solver failed where no fallback exists."""


def _num(x: float) -> str:
    """A bound for a message: ``10.0`` stays ``10.0``, ``4.428571428571429`` becomes ``4.42857``."""
    if isinstance(x, int) or float(x).is_integer():
        return repr(x)
    return f"{x:.6g}"


def check_range(name: str, value: float, low: float, high: float, unit: str = "") -> float:
    """Return ``value`` if ``low <= value <= high``, else raise :class:`ConfigError` naming it."""
    if not (low <= value <= high):
        u = f" {unit}" if unit else ""
        raise ConfigError(
            f"{name}={value!r}{u} is out of range; valid: {_num(low)} … {_num(high)}{u}"
        )
    return value


def check_positive(name: str, value: float, unit: str = "") -> float:
    """Return ``value`` if it is finite and > 0, else raise :class:`ConfigError` naming it."""
    if not (value > 0 and value < float("inf")):
        u = f" {unit}" if unit else ""
        raise ConfigError(f"{name}={value!r}{u} must be a finite positive number")
    return value
