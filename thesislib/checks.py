"""Checks of the parameters every stage shares: seeds, counts, bounded numbers, environment.

One helper per kind of parameter, so a bad value gives the same clear ``ValueError`` (naming the
parameter and what to pass) wherever it enters: :func:`check_seed`, :func:`check_count`,
:func:`check_number` and :func:`env_count`. Bools are not numbers here (``seed=True`` is a
mistake, not seed 1), and a float is never truncated to an int.
"""

from __future__ import annotations

import math
import numbers
import os

import numpy as np

__all__ = ["check_seed", "check_count", "check_number", "env_count"]


def _is_int(value) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool | np.bool_)


def check_seed(value, name: str = "seed", *, generator: bool = False, optional: bool = False):
    """Return ``value`` as a seed: a non-negative int (Python or numpy integer, returned as
    ``int``), or, with ``generator=True``, also a ``numpy.random.Generator`` or ``SeedSequence``
    (returned as they are); ``None`` passes with ``optional=True``.

    Raises
    ------
    ValueError
        For anything else (``1.5``, ``True``, ``"1"``, ``-1``), naming ``name``.
    """
    if value is None and optional:
        return None
    if generator and isinstance(value, np.random.Generator | np.random.SeedSequence):
        return value
    if _is_int(value) and value >= 0:
        return int(value)
    kinds = "a non-negative integer" + (
        " or a numpy.random.Generator / SeedSequence" if generator else ""
    )
    raise ValueError(
        f"{name} must be {kinds}, got {value!r} ({type(value).__name__}); "
        f"pass e.g. {name}=0 (a float or bool is not truncated to a seed)"
    )


def check_count(value, name: str, minimum: int = 1) -> int:
    """Return ``value`` as an int ``>= minimum`` (a Python or numpy integer, not a bool or a
    float, not even ``2.0``), else raise a ``ValueError`` naming ``name``."""
    if _is_int(value) and value >= minimum:
        return int(value)
    what = "a positive integer" if minimum == 1 else f"an integer >= {minimum}"
    raise ValueError(f"{name} must be {what}, got {value!r} ({type(value).__name__})")


def check_number(
    value, name: str, minimum: float | None = None, maximum: float | None = None, hint: str = ""
) -> float:
    """Return ``value`` as a finite float in ``[minimum, maximum]`` (either bound optional),
    else raise a ``ValueError`` naming ``name`` (strings, bools, None and NaN are refused).
    ``hint`` is appended to the message (what the range means, what to pass)."""
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)
    v = float(value) if ok else math.nan
    if ok and math.isfinite(v):
        if (minimum is None or v >= minimum) and (maximum is None or v <= maximum):
            return v
    lo = "-inf" if minimum is None else f"{minimum:g}"
    hi = "inf" if maximum is None else f"{maximum:g}"
    msg = f"{name} must be a finite number in [{lo}, {hi}], got {value!r}"
    raise ValueError(f"{msg}; {hint}" if hint else msg)


def env_count(variable: str, default: int, what: str) -> int:
    """A positive integer from the environment variable ``variable`` (unset or empty:
    ``default``); anything else raises a ``ValueError`` naming the variable and what to set.
    ``what`` says what the number counts (for the message)."""
    raw = os.environ.get(variable, "").strip()
    if not raw:
        return default
    try:
        n = int(raw)
    except ValueError:
        n = 0
    if n < 1:
        raise ValueError(
            f"{variable}={raw!r} is not a positive integer: set it to the number of {what} "
            f"(e.g. {variable}=2) or unset it to use {default}"
        )
    return n
