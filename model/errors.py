"""Typed errors of the friction model (``trispec.model``).

Every model function raises one of these with a message saying what was wrong and
what is allowed, in the style of MNE's ``_check_option``.
"""

from __future__ import annotations


class ModelInputError(ValueError):
    """An input to a model function is outside its allowed range or has a bad value."""


class ConvergenceError(RuntimeError):
    """An iterative model solve (root find, fixed point) did not converge."""


def check_option(name: str, value, allowed, error: type = ModelInputError) -> None:
    """Raise ``error`` unless ``value`` is one of ``allowed``: the one "Invalid value" message.

    Parameters
    ----------
    name : str
        Parameter name, quoted in the message.
    value : object
        The value given.
    allowed : iterable
        The allowed values.
    error : type, default ModelInputError
        The exception class to raise (a subclass of ``ValueError``).
    """
    allowed = tuple(allowed)
    if value not in allowed:
        raise error(
            f"Invalid value for the {name!r} parameter. Allowed values are "
            f"{', '.join(repr(a) for a in allowed)}, but got {value!r} instead."
        )
