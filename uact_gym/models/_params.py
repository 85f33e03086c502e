"""Shared machinery for the frozen ``Params`` dataclasses of every model.

A model's ``Params`` subclasses :class:`ModelParams`, declares its fields with defaults
and units, and lists its constraints in ``_bounds`` (a field name -> ``(low, high)``
open/closed interval spec) and, for relations between fields, in ``_check``.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, ClassVar, Mapping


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


def check_value(name: str, value: Any, bound: Bound | None = None) -> float:
    """Return ``value`` as a float, or raise ``ValueError`` naming ``name`` and the range."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"parameter {name!r} must be a real number, got {value!r}") from None
    if not math.isfinite(number):
        raise ValueError(f"parameter {name!r} must be finite, got {value!r}")
    if bound is not None and not bound.contains(number):
        raise ValueError(f"parameter {name!r} = {number:g} is outside its allowed range {bound.describe()}")
    return number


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
            if isinstance(value, (bool, str)) or value is None:
                continue
            object.__setattr__(self, field.name, check_value(field.name, value, self._bounds.get(field.name)))
        self._check()

    def _check(self) -> None:
        """Cross-field constraints; override in subclasses."""

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(cls))

    def replace(self, **changes: Any) -> "ModelParams":
        """A copy with ``changes`` applied; unknown names raise ``ValueError``."""
        unknown = sorted(set(changes) - set(self.field_names()))
        if unknown:
            raise ValueError(
                f"unknown parameter(s) {unknown} for {type(self).__name__}; known: {list(self.field_names())}"
            )
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)
