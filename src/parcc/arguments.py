"""Checks of the arguments that the public functions take, each refusal a :class:`UsageError` that names the
argument and what was given (``negation must be True or False, got 'false'``): a value of the wrong kind is
never read as another (the string ``"false"`` as true, ``"Apple"`` as the letters A, p, p, l, e)."""

from __future__ import annotations

import math
from numbers import Real
from typing import Any

from .errors import UsageError

__all__ = ["flag", "whole", "number", "names"]


def _given(value: Any) -> str:
    return f"{value!r} ({type(value).__name__})" if not isinstance(value, (bool, int, float)) else repr(value)


def flag(name: str, value: Any, *, optional: bool = False) -> bool | None:
    """``value`` if it is True or False (or None, when ``optional``)."""
    if value is None and optional:
        return None
    if not isinstance(value, bool):
        raise UsageError(f"{name} must be True or False{' or None' if optional else ''}, got {_given(value)}")
    return value


def whole(name: str, value: Any, *, least: int = 0) -> int:
    """``value`` if it is a whole number (not a bool) of at least ``least``."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise UsageError(f"{name} must be a whole number, got {_given(value)}")
    if value < least:
        raise UsageError(f"{name} must be at least {least}, got {value}")
    return value


def number(name: str, value: Any, *, above: float | None = None, most: float | None = None) -> float:
    """``value`` as a float if it is a finite real number (not a bool), more than ``above`` and at most
    ``most`` where they are given."""
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(float(value)):
        raise UsageError(f"{name} must be a finite number, got {_given(value)}")
    v = float(value)
    if (above is not None and not v > above) or (most is not None and not v <= most):
        lo = "" if above is None else f"more than {above:g}"
        hi = "" if most is None else f"at most {most:g}"
        raise UsageError(f"{name} must be {' and '.join(x for x in (lo, hi) if x)}, got {value!r}")
    return v


def names(name: str, value: Any) -> list[str] | None:
    """``value`` as a list of names if it is a list, tuple or set of strings (or None)."""
    if value is None:
        return None
    if isinstance(value, str) or not isinstance(value, (list, tuple, set, frozenset)) \
            or not all(isinstance(v, str) for v in value):
        raise UsageError(f"{name} must be a list of names, got {_given(value)}"
                         + (f" (for one name: [{value!r}])" if isinstance(value, str) else ""))
    return list(value)
