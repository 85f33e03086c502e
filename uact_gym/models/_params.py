"""Shared machinery for the frozen ``Params`` dataclasses of every model.

A model's ``Params`` subclasses :class:`ModelParams`, declares its fields with defaults
and units, and lists its constraints in ``_bounds`` (a field name -> ``(low, high)``
open/closed interval spec) and, for relations between fields, in ``_check``.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import numbers
import typing
from typing import Any, ClassVar, Iterable, Mapping

import numpy as np


@dataclasses.dataclass(frozen=True)
class Bound:
    """An interval for one parameter; ``None`` ends are unbounded."""

    low: float | None = None
    high: float | None = None
    low_open: bool = True
    high_open: bool = True

    def contains(self, value: float) -> bool:
        if self.low is not None and (value <= self.low if self.low_open else value < self.low):
            return False
        if self.high is not None and (value >= self.high if self.high_open else value > self.high):
            return False
        return True

    def describe(self) -> str:
        lo = "(-inf" if self.low is None else ("(" if self.low_open else "[") + f"{self.low:g}"
        hi = "inf)" if self.high is None else f"{self.high:g}" + (")" if self.high_open else "]")
        return f"{lo}, {hi}"


POSITIVE = Bound(low=0.0)
NONNEGATIVE = Bound(low=0.0, low_open=False)


def _describe(value: Any) -> str:
    return f"{value!r} ({type(value).__name__})"


def _real(name: str, value: Any) -> float:
    """``value`` as a float if it is a real number: a Python or NumPy int or float (or a 0-d
    array of one); not a bool, str, None, complex or anything else."""
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ValueError(f"parameter {name!r} must be a real number, got {_describe(value)}")
    return float(value)


def check_value(name: str, value: Any, bound: Bound | None = None, *, allow_inf: bool = False) -> float:
    """Return ``value`` as a float, or raise ``ValueError`` naming ``name`` and the range.

    ``value`` must be a real number (int or float, NumPy's included; not bool, str, None or
    complex), not NaN, finite unless ``allow_inf``, and inside ``bound``."""
    number = _real(name, value)
    if math.isnan(number) or (math.isinf(number) and not allow_inf):
        raise ValueError(f"parameter {name!r} must be finite, got {value!r}")
    if bound is not None and not bound.contains(number):
        raise ValueError(f"parameter {name!r} = {number:g} is outside its allowed range {bound.describe()}")
    return number


def check_int(name: str, value: Any, bound: Bound | None = None) -> int:
    """Return ``value`` as an int, or raise ``ValueError``: it must be an integer (Python's or
    NumPy's; not a bool, nor a float even if integral, such as 2.0 or 2.5) inside ``bound``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise ValueError(f"parameter {name!r} must be an integer, got {_describe(value)}")
    number = int(value)
    if bound is not None and not bound.contains(number):
        raise ValueError(f"parameter {name!r} = {number} is outside its allowed range {bound.describe()}")
    return number


def check_bool(name: str, value: Any) -> bool:
    """Return ``value`` as a bool, or raise ``ValueError`` unless it is ``True``/``False``
    (NumPy's included; 0, 1 and strings are refused)."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"parameter {name!r} must be True or False, got {_describe(value)}")
    return bool(value)


def check_vector(name: str, value: Any, length: int, bound: Bound | None = None) -> tuple[float, ...]:
    """``value`` as a tuple of ``length`` floats, each checked as by :func:`check_value`; a
    flat sequence or 1-D array is required, or ``ValueError`` names ``name``."""
    if isinstance(value, (str, bytes, Mapping)) or np.ndim(value) != 1 or len(value) != length:
        raise ValueError(f"parameter {name!r} must be a sequence of {length} real numbers, got {value!r}")
    return tuple(check_value(name, v, bound) for v in value)


def unknown_names_message(what: str, unknown: Iterable[str], known: Iterable[str]) -> str:
    """``"unknown <what> 'x' (did you mean 'y'?); accepted: [...]"`` for each unknown name,
    the closest accepted names suggested by ``difflib``."""
    known = list(known)
    parts = []
    for name in sorted(unknown, key=str):
        close = difflib.get_close_matches(str(name), [str(k) for k in known], n=3)
        hint = f" (did you mean {' or '.join(repr(c) for c in close)}?)" if close else ""
        parts.append(f"{name!r}{hint}")
    return f"unknown {what} {', '.join(parts)}; accepted: {known}"


class UnknownArgumentError(TypeError, ValueError):
    """An unknown keyword argument: a ``TypeError`` as Python raises for one, and a
    ``ValueError`` as every other bad input to an env."""


@dataclasses.dataclass(frozen=True)
class ModelParams:
    """Base of every model's physical parameters (frozen: a Params value never changes).

    Subclasses set ``_bounds`` for per-field ranges and may override ``_check`` for
    relations between fields (raise ``ValueError`` naming the parameters).
    """

    _bounds: ClassVar[Mapping[str, Bound]] = {}

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            object.__setattr__(self, field.name, self._checked_field(field.name, value))
        self._check()

    @classmethod
    def _field_types(cls) -> dict[str, Any]:
        types = cls.__dict__.get("_resolved_types")
        if types is None:
            types = typing.get_type_hints(cls)
            cls._resolved_types = types
        return types

    def _checked_field(self, name: str, value: Any) -> Any:
        """``value`` checked against the field's annotation (``float``, ``int``, ``bool``,
        optionally ``| None``) and its ``_bounds``; ``ValueError`` names the field."""
        hint = self._field_types()[name]
        args = typing.get_args(hint)
        optional = type(None) in args
        if optional:
            (hint,) = [a for a in args if a is not type(None)]
            if value is None:
                return None
        if hint is bool:
            return check_bool(name, value)
        if hint is int:
            return check_int(name, value, self._bounds.get(name))
        if hint is float:
            return check_value(name, value, self._bounds.get(name))
        return value

    def _check(self) -> None:
        """Cross-field constraints; override in subclasses."""

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(cls))

    def replace(self, **changes: Any) -> "ModelParams":
        """A copy with ``changes`` applied; unknown names raise ``ValueError``."""
        unknown = sorted(set(changes) - set(self.field_names()), key=str)
        if unknown:
            raise ValueError(unknown_names_message(f"parameter(s) of {type(self).__name__}", unknown, self.field_names()))
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)
