"""Checks of the arguments users pass (actions, seeds, CoMs, limits): strict types, errors naming the argument."""

from __future__ import annotations

import math
import numbers
import reprlib
from typing import Any

import numpy as np
import numpy.typing as npt

from compush.sim.scenario import config_error

__all__ = [
    "UsageError",
    "com_option",
    "describe",
    "integer",
    "is_real",
    "numeric_array",
    "real",
    "seed_value",
    "to_float",
]


class UsageError(ValueError):
    """A user's input that cannot be used as given: an agent spec that names nothing loadable,
    a run file that is not one, an optional dependency that is not installed. The command line
    prints its message without a traceback and exits with status 2."""


# Error messages show the offending value, but never a whole array or a huge string.
_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = 60


def describe(value: Any) -> str:
    """``value`` for an error message: its (shortened) repr and its type."""
    return f"{_REPR.repr(value)} ({type(value).__name__})"


def is_real(value: Any) -> bool:
    """A real number: int, float, NumPy int and float scalars; not a bool (``numbers.Real``
    counts ``True`` as 1, which as an action, a limit or a coordinate is a bug, not a number)."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def to_float(value: Any) -> float:
    """``float(value)``, an int too large for a float becoming +-inf (then refused as non-finite)."""
    try:
        return float(value)
    except OverflowError:
        return math.inf if value > 0 else -math.inf


def real(value: Any, name: str) -> float:
    """``value`` as a float if it is a real number (see :func:`is_real`), else ``TypeError``."""
    if not is_real(value):
        raise TypeError(f"{name} must be a real number, got {describe(value)}")
    return to_float(value)


def integer(value: Any, name: str, minimum: int | None = None) -> int:
    """``value`` as an int if it is a ``numbers.Integral`` (NumPy ints too; not a bool, not a
    float, however whole), at least ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        at_least = "" if minimum is None else f" >= {minimum}"
        raise TypeError(f"{name} must be an integer{at_least}, got {describe(value)}")
    v = int(value)
    if minimum is not None and v < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {v}")
    return v


def seed_value(seed: Any, name: str = "seed") -> int | None:
    """A reset seed: None, or an integer >= 0 (Gymnasium's ``np_random`` refuses negatives)."""
    return None if seed is None else integer(seed, name, 0)


def numeric_array(value: Any, name: str) -> npt.NDArray[Any]:
    """``value`` as an array of real numbers: a real number, or an array or (nested) sequence of
    them. NumPy int, uint and float dtypes pass as they are; an object array passes (as
    float64) only when every element is a real number. Bools, complex numbers, strings, None
    and other objects raise ``TypeError`` naming ``name``; ragged sequences ``ValueError``."""
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError) as e:  # ragged nesting, or an object NumPy cannot take
        raise ValueError(f"{name} must be a real number or an array of them, got {describe(value)}") from e
    kind = arr.dtype.kind
    if kind in "fiu":
        return arr
    if kind == "O" and arr.size and all(is_real(v) for v in arr.flat):
        # Python ints beyond int64 (NumPy keeps them as objects) or mixed scalar types.
        return np.array([to_float(v) for v in arr.flat], dtype=np.float64).reshape(arr.shape)
    what = f"dtype {arr.dtype}" if isinstance(value, np.ndarray) else describe(value)
    raise TypeError(f"{name} must be a real number or a numeric array (int or float), got {what}")


def com_option(com: Any, name: str = "reset option `com`") -> tuple[float, float] | None:
    """A CoM option: None, or (x, y) as a tuple, a list or a shape-(2,) numeric array of finite
    real numbers [m]. A set (no order) or a dict (whose keys would be read) is a TypeError."""
    if com is None:
        return None
    expected = f"{name} must be two finite numbers (x, y) [m, payload frame]"
    if isinstance(com, np.ndarray):
        if com.dtype.kind not in "fiu":
            raise TypeError(f"{expected}, got an array of dtype {com.dtype}")
        if com.shape != (2,):
            raise config_error(f"{expected}, got an array of shape {com.shape}", "com")
        values: list[Any] = com.tolist()
    elif isinstance(com, list | tuple):
        if len(com) != 2:
            raise config_error(f"{expected}, got {len(com)} values: {_REPR.repr(com)}", "com")
        values = list(com)
        for v in values:
            if not is_real(v):
                raise TypeError(f"{expected}, got {_REPR.repr(com)} (the value {describe(v)})")
    else:
        raise TypeError(f"{expected} as a tuple, a list or an array, got {describe(com)}")
    x, y = to_float(values[0]), to_float(values[1])
    if not (math.isfinite(x) and math.isfinite(y)):
        raise config_error(f"{expected}, got {_REPR.repr(com)}", "com")
    return x, y
