"""Shared machinery for the frozen ``Params`` and ``Task`` dataclasses of every system.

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


def check_choice(name: str, value: Any, choices: tuple) -> Any:
    """Return the one of ``choices`` equal to ``value`` and of its kind (an int choice is not
    matched by ``True`` or ``1.0``, a str by a list), else raise ``ValueError`` naming it."""
    for choice in choices:
        if _same_kind(value, choice) and choice == value:
            return choice
    raise ValueError(f"parameter {name!r} must be one of {choices}, got {value!r} ({type(value).__name__})")


def _same_kind(value: Any, choice: Any) -> bool:
    if choice is None or value is None:
        return value is None and choice is None
    if isinstance(choice, bool) or isinstance(value, (bool, np.bool_)):
        return isinstance(value, (bool, np.bool_)) and isinstance(choice, bool)
    if isinstance(choice, numbers.Integral):
        return isinstance(value, numbers.Integral)
    return isinstance(value, type(choice))


@dataclasses.dataclass(frozen=True)
class Settings:
    """Base of a frozen, validated group of named settings (a model's ``Params``, a
    system's ``Task``): each field is checked against its annotation when the value is made
    (and so by :meth:`replace`), and a value never changes.

    Checked annotations: ``float``, ``int``, ``bool``, ``str`` and ``tuple[float, ...]``
    (a vector, stored as a tuple of floats), each optionally ``| None``. Subclasses declare

    * ``_bounds``: field -> :class:`Bound` (per entry for a vector);
    * ``_choices``: field -> the allowed values (``str`` fields and any field with a
      finite set of values);
    * ``_lengths``: vector field -> its length (default: the length of its default);
    * ``_check``: relations between fields (raise ``ValueError`` naming the fields).
    """

    _bounds: ClassVar[Mapping[str, Bound]] = {}
    _choices: ClassVar[Mapping[str, tuple]] = {}
    _lengths: ClassVar[Mapping[str, int]] = {}
    #: the noun used in error messages ("parameter(s) of Params", "setting(s) of Task")
    _what: ClassVar[str] = "parameter"

    def __init_subclass__(cls, **kwargs: Any) -> None:
        """A subclass's ``_bounds``, ``_choices`` and ``_lengths`` extend its parents'."""
        super().__init_subclass__(**kwargs)
        for name in ("_bounds", "_choices", "_lengths"):
            inherited: dict = {}
            for klass in reversed(cls.__mro__[1:]):
                inherited.update(klass.__dict__.get(name, {}))
            setattr(cls, name, {**inherited, **cls.__dict__.get(name, {})})

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            object.__setattr__(self, field.name, self._checked_field(field, value))
        self._check()

    @classmethod
    def _field_types(cls) -> dict[str, Any]:
        types = cls.__dict__.get("_resolved_types")
        if types is None:
            types = typing.get_type_hints(cls)
            cls._resolved_types = types
        return types

    def _checked_field(self, field: dataclasses.Field, value: Any) -> Any:
        """``value`` checked against the field's annotation, ``_choices`` and ``_bounds``;
        ``ValueError`` names the field."""
        name = field.name
        if name in self._choices:
            return check_choice(name, value, tuple(self._choices[name]))
        hint = self._field_types()[name]
        args = typing.get_args(hint)
        if type(None) in args and typing.get_origin(hint) is not tuple:
            (hint,) = [a for a in args if a is not type(None)]
            if value is None:
                return None
        if hint is bool:
            return check_bool(name, value)
        if hint is int:
            return check_int(name, value, self._bounds.get(name))
        if hint is float:
            return check_value(name, value, self._bounds.get(name))
        if hint is str:
            if not isinstance(value, str):
                raise ValueError(f"parameter {name!r} must be a string, got {_describe(value)}")
            return value
        if typing.get_origin(hint) is tuple and typing.get_args(hint) == (float, ...):
            return check_vector(name, value, self._vector_length(field), self._bounds.get(name))
        return value

    def _vector_length(self, field: dataclasses.Field) -> int:
        if field.name in self._lengths:
            return self._lengths[field.name]
        return len(field.default)

    def _check(self) -> None:
        """Cross-field constraints; override in subclasses."""

    def _require(self, name: str, bound: Bound) -> None:
        """Raise ``ValueError`` naming ``name`` unless its value (each entry of a vector) lies
        in ``bound`` (for ranges that depend on other fields, in :meth:`_check`)."""
        value = getattr(self, name)
        for entry in value if isinstance(value, tuple) else (value,):
            check_value(name, entry, bound)

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(cls))

    def replace(self, **changes: Any) -> "Settings":
        """A copy with ``changes`` applied (checked); unknown names raise ``ValueError``."""
        unknown = sorted(set(changes) - set(self.field_names()), key=str)
        if unknown:
            raise ValueError(unknown_names_message(f"{self._what}(s) of {type(self).__name__}", unknown, self.field_names()))
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


@dataclasses.dataclass(frozen=True)
class ModelParams(Settings):
    """Base of every model's physical parameters (frozen: a Params value never changes).

    Subclasses set ``_bounds`` for per-field ranges and may override ``_check`` for
    relations between fields (raise ``ValueError`` naming the parameters).
    """


@dataclasses.dataclass(frozen=True)
class ModelTask(Settings):
    """Base of every system's ``Task``: the settings of the task shared by the env, its
    controller and its figures (goal, tolerances, start distribution, bounds, reward
    scales), beside the model's ``Params``. A system whose task has variants names them in a
    ``name`` field (the env's ``task`` keyword argument)."""

    #: what ``info["is_success"]`` means: ``"step"``, the task's criterion at that step (the
    #: ``-v0`` ids); ``"held"``, the task's tolerance held without a break for the last
    #: ``success_window`` seconds (the ``-v1`` ids; ``info["metrics"]["held_time"]`` says for how long)
    success: str = "step"
    #: seconds the tolerance must hold under ``success="held"`` (``None``: the system's default)
    success_window: float | None = None

    _what: ClassVar[str] = "task setting"
    _choices: ClassVar[Mapping[str, tuple]] = {"success": ("step", "held")}
    _bounds: ClassVar[Mapping[str, Bound]] = {"success_window": NONNEGATIVE}

    def _checked_field(self, field: dataclasses.Field, value: Any) -> Any:
        if field.name == "name" and "name" in self._choices:  # errors name the env's kwarg, ``task``
            return check_choice("task", value, tuple(self._choices["name"]))
        return super()._checked_field(field, value)
