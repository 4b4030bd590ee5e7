"""Argument checks shared by the config dataclasses and the env kwargs.

The project's rule: bad input gets a one-line ValueError naming the argument and the value;
nothing is coerced. A bool is not a number (``True`` is not 1.0) and a string is not a flag
(``"no"`` is not False); a complex number is not a real one.

:func:`check_fields` applies that rule to every field of a frozen config dataclass from its
type hints (``float``, ``float | None``, ``int``, ``bool``, ``str``, ``Literal[...]`` and
nested dataclasses), so each config states only its ranges on top.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import types
from collections.abc import Iterable
from typing import Any, Literal, Union, get_args, get_origin, get_type_hints

import numpy as np

_REAL = (int, float, np.integer, np.floating)
_FLAG = (bool, np.bool_)


def show(value: Any, limit: int = 80) -> str:
    """``repr(value)`` on one line, shortened to about ``limit`` characters (a 400-digit
    integer or a long list still names itself in an error message)."""
    text = " ".join(repr(value).split())
    return text if len(text) <= limit else f"{text[: limit - 20]}...{text[-12:]}"


def is_real(value: Any) -> bool:
    """True for an int or float (numpy ones included), False for a bool or anything else."""
    return isinstance(value, _REAL) and not isinstance(value, _FLAG)


def real(name: str, value: Any) -> float:
    """``value`` as a finite float; ValueError naming ``name`` and the value otherwise."""
    if not is_real(value):
        raise ValueError(f"{name}={show(value)} is not a number")
    try:
        out = float(value)
    except OverflowError:
        raise ValueError(f"{name}={show(value)} is too large") from None
    if not math.isfinite(out):
        raise ValueError(f"{name}={show(value)} must be finite")
    return out


def non_negative(name: str, value: Any) -> float:
    """:func:`real`, and >= 0."""
    out = real(name, value)
    if out < 0:
        raise ValueError(f"{name}={show(value)} must be >= 0")
    return out


def flag(name: str, value: Any) -> bool:
    """``value`` as a bool; ValueError naming ``name`` unless it is a bool (numpy's too)."""
    if not isinstance(value, _FLAG):
        raise ValueError(f"{name}={show(value)} must be True or False")
    return bool(value)


def integer(name: str, value: Any) -> int:
    """``value`` as an int; ValueError naming ``name`` unless it is an int (not a bool)."""
    if isinstance(value, _FLAG) or not isinstance(value, int | np.integer):
        raise ValueError(f"{name}={show(value)} must be an integer")
    return int(value)


@functools.cache
def _hints(cls: type) -> dict[str, Any]:
    return get_type_hints(cls)


def _check(name: str, hint: Any, value: Any) -> None:
    origin = get_origin(hint)
    if origin in (Union, types.UnionType):
        options = get_args(hint)
        if value is None and type(None) in options:
            return
        errors = []
        for option in (o for o in options if o is not type(None)):
            try:
                return _check(name, option, value)
            except ValueError as err:
                errors.append(err)
        if errors:
            raise errors[0]
    elif origin is Literal:
        choices = get_args(hint)
        if not isinstance(value, str) or value not in choices:
            raise ValueError(f"{name}={show(value)} must be one of {choices}")
    elif hint is float:
        real(name, value)
    elif hint is bool:
        flag(name, value)
    elif hint is int:
        integer(name, value)
    elif hint is str:
        if not isinstance(value, str):
            raise ValueError(f"{name}={show(value)} must be a string")
    elif isinstance(hint, type) and dataclasses.is_dataclass(hint):
        if not isinstance(value, hint):
            raise ValueError(f"{name}={show(value)} must be a {hint.__name__}")


def check_fields(obj: Any, label: str | None = None) -> None:
    """Check every field of the dataclass ``obj`` against its type hint (see the module
    docstring); ValueError ``"<label>.<field>=<value> ..."`` for the first bad one. Fields of
    other types (tuples, arrays) are left to the class's own checks."""
    cls = type(obj)
    prefix = f"{cls.__name__ if label is None else label}."
    hints = _hints(cls)
    for f in dataclasses.fields(obj):
        _check(prefix + f.name, hints[f.name], getattr(obj, f.name))


def check_non_negative(obj: Any, names: Iterable[str], label: str | None = None) -> None:
    """:func:`non_negative` on each field ``names`` of the dataclass ``obj``: ValueError
    ``"<label>.<field>=<value> must be ..."`` for the first that is not finite and >= 0."""
    prefix = f"{type(obj).__name__ if label is None else label}."
    for name in names:
        non_negative(prefix + name, getattr(obj, name))


__all__ = [
    "check_fields",
    "check_non_negative",
    "flag",
    "integer",
    "is_real",
    "non_negative",
    "real",
    "show",
]
