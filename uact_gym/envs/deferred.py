"""``info["metrics"]`` with values computed when first read: :class:`Deferred` (one
computation, captured at the step) and :class:`Metrics` (the dict that holds them). An env's
``_metrics`` may return a ``Deferred`` for a costly metric; the base puts the metrics in a
``Metrics`` then, so that a trainer that never reads them never pays for them, while every
reader sees the floats an eager dict would hold."""

from __future__ import annotations

import functools
from typing import Any, Callable, Mapping


class Deferred:
    """A value of ``info["metrics"]`` computed when the metrics are first read (not on every
    step: a trainer that never reads them never pays): ``fn(*args)`` returns a mapping
    metric name -> value for each metric that holds this object (one call may serve
    several). ``fn`` must be a pure function of ``args``, captured at the step (the state
    array, frozen params, an immutable orbit): never the simulator or the env's attributes,
    which the next step changes."""

    __slots__ = ("fn", "args", "_values")

    def __init__(self, fn: Callable[..., Mapping[str, Any]], *args: Any):
        self.fn, self.args, self._values = fn, args, None

    def value(self, name: str) -> float:
        if self._values is None:
            self._values = self.fn(*self.args)
        return float(self._values[name])


class Metrics(dict):
    """``info["metrics"]`` when some values are :class:`Deferred`: a dict whose keys (and
    ``len``, ``in``) are there from the start and whose values are computed, all at once,
    on the first read of any of them. Every way of reading values (indexing, ``get``,
    ``values``, ``items``, iteration into ``dict(...)``/``{**m}``/``update``, comparison,
    ``repr``, pickling, JSON) sees only the computed floats, equal to the eager dict's (the
other values, too, become floats then: a ``Metrics`` takes the env's raw values). A
    pickle is a plain dict; a copy (``copy``, ``copy.copy``, ``copy.deepcopy``) is a
    ``Metrics`` sharing the deferred values (they are computed once, for both)."""

    #: whether the values are still to be computed; a class default, so that ``Metrics(values)``
    #: is dict's own constructor (no Python ``__init__`` on every step)
    _pending = True

    def _fill(self) -> "Metrics":
        if self._pending:
            self._pending = False
            for name, value in list(dict.items(self)):  # every value a float, as the eager dict's
                dict.__setitem__(self, name, value.value(name) if type(value) is Deferred else float(value))
        return self

    def __getitem__(self, name):
        return dict.__getitem__(self._fill(), name)

    def __iter__(self):  # defined here so that dict(m), {**m} and update(m) read through __getitem__
        return dict.__iter__(self)

    def __eq__(self, other):
        if isinstance(other, Metrics):
            other._fill()
        return dict.__eq__(self._fill(), other)

    def __ne__(self, other):
        equal = self.__eq__(other)
        return equal if equal is NotImplemented else not equal

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return dict.__repr__(self._fill())

    def __reduce__(self):
        return dict, (dict(self._fill()),)

    def __reduce_ex__(self, protocol):
        return self.__reduce__()

    def __copy__(self) -> "Metrics":
        # still deferred: SB3's DummyVecEnv deep-copies every info at every step
        copy = Metrics(dict.items(self))  # the stored values (dict.copy would read through __getitem__)
        if not self._pending:
            copy._pending = False
        return copy

    def __deepcopy__(self, memo) -> "Metrics":
        return self.__copy__()  # the values are floats or Deferred (never changed: shared)

    def __or__(self, other):
        return dict.__or__(dict(self._fill()), other)

    def __ror__(self, other):
        return dict.__or__(dict(other), dict(self._fill()))


def _filling(name: str) -> Callable:
    method = getattr(dict, name)

    @functools.wraps(method)
    def filled(self, *args, **kwargs):
        return method(self._fill(), *args, **kwargs)

    return filled


# the rest of dict's methods that read or write values, each after filling
for _name in ("get", "values", "items", "pop", "popitem", "setdefault", "update", "__setitem__",
              "__delitem__", "__ior__", "__reversed__"):
    setattr(Metrics, _name, _filling(_name))
Metrics.copy = Metrics.__copy__


__all__ = ["Deferred", "Metrics"]
