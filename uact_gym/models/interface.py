"""The declared interface of a system: its observation as named blocks, and what a
controller is given about an env.

Each system's model module defines ``observation_layout(task) -> ObservationLayout``: the
blocks of the observation vector in order, each with a size, a unit and bounds (what
Gymnasium v5's ``observation_structure`` and dm_control's named observations say, as code).
The env sizes its observation space from it; controllers, figures and wrappers read an
observation by block name through slices computed once::

    layout = heavy_top.observation_layout(task)
    omega = obs[layout.slice("omega")]          # (3,) rad/s

A layout is plain data (JSON through :meth:`ObservationLayout.as_dict`), recorded with
episodes and shipped agents so that a changed layout is detected.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Iterator, Mapping, Sequence

import numpy as np


def _bound_tuple(value: float | Sequence[float], size: int, what: str) -> tuple[float, ...]:
    values = (float(value),) * size if np.ndim(value) == 0 else tuple(float(v) for v in value)
    if len(values) != size or any(math.isnan(v) for v in values):
        raise ValueError(f"{what} must be a number or {size} numbers (not NaN), got {value!r}")
    return values


@dataclasses.dataclass(frozen=True)
class ObservationBlock:
    """One named block of an observation vector.

    Attributes:
        name: identifier (``"omega"``, ``"reference_angles"``), unique in its layout.
        size: number of entries (≥ 1).
        unit: SI unit of the entries (``"rad/s"``, ``"1"`` for dimensionless).
        description: one line.
        low, high: bounds of the entries (a number for all, or one per entry); ±inf where
            not physically bounded. Equal bounds (a constant entry) are allowed; the env's
            space leaves such entries unbounded, as Gymnasium's checker asks.
    """

    name: str
    size: int
    unit: str
    description: str = ""
    low: float | tuple[float, ...] = -math.inf
    high: float | tuple[float, ...] = math.inf

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise ValueError(f"an observation block's name must be an identifier, got {self.name!r}")
        if not isinstance(self.size, int) or isinstance(self.size, bool) or self.size < 1:
            raise ValueError(f"observation block {self.name!r}: size must be a positive int, got {self.size!r}")
        low = _bound_tuple(self.low, self.size, f"observation block {self.name!r}: low")
        high = _bound_tuple(self.high, self.size, f"observation block {self.name!r}: high")
        if any(lo > hi for lo, hi in zip(low, high)):
            raise ValueError(f"observation block {self.name!r}: low {low} exceeds high {high}")
        object.__setattr__(self, "low", low)
        object.__setattr__(self, "high", high)


@dataclasses.dataclass(frozen=True)
class ObservationLayout:
    """The blocks of an observation vector, in order (see the module docstring)."""

    blocks: tuple[ObservationBlock, ...]

    def __post_init__(self) -> None:
        blocks = tuple(self.blocks)
        names = [b.name for b in blocks]
        if not blocks or len(set(names)) != len(names):
            raise ValueError(f"an observation layout needs blocks with unique names, got {names}")
        object.__setattr__(self, "blocks", blocks)
        slices, start = {}, 0
        for block in blocks:
            slices[block.name] = slice(start, start + block.size)
            start += block.size
        object.__setattr__(self, "_slices", slices)
        object.__setattr__(self, "_size", start)

    @property
    def size(self) -> int:
        """Length of the observation vector."""
        return self._size

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(b.name for b in self.blocks)

    def __iter__(self) -> Iterator[ObservationBlock]:
        return iter(self.blocks)

    def __contains__(self, name: object) -> bool:
        return name in self._slices

    def _known(self, name: str) -> str:
        if name not in self._slices:
            raise KeyError(f"no observation block {name!r}; the blocks: {list(self.names)}")
        return name

    def block(self, name: str) -> ObservationBlock:
        return self.blocks[self.names.index(self._known(name))]

    def slice(self, name: str) -> slice:
        """The entries of block ``name`` in the observation vector."""
        return self._slices[self._known(name)]

    def index(self, name: str) -> int:
        """The position of a one-entry block ``name``."""
        block = self.block(name)
        if block.size != 1:
            raise ValueError(f"observation block {name!r} has {block.size} entries; use slice({name!r})")
        return self._slices[name].start

    def get(self, observation: np.ndarray, name: str) -> np.ndarray:
        """Block ``name`` of ``observation`` (last axis: ``(..., size)``)."""
        return np.asarray(observation)[..., self.slice(name)]

    def split(self, observation: np.ndarray) -> dict[str, np.ndarray]:
        """``{block name: entries}`` of one observation (or a batch, last axis)."""
        obs = np.asarray(observation)
        if obs.shape[-1] != self.size:
            raise ValueError(f"an observation of this layout has {self.size} entries, got shape {obs.shape}")
        return {name: obs[..., s] for name, s in self._slices.items()}

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(low, high)``, float64 ``(size,)``, as the blocks declare them."""
        low = np.array([v for b in self.blocks for v in b.low], dtype=np.float64)
        high = np.array([v for b in self.blocks for v in b.high], dtype=np.float64)
        return low, high

    def structure(self) -> dict[str, int]:
        """``{block name: size}`` in order (Gymnasium v5's ``observation_structure``)."""
        return {b.name: b.size for b in self.blocks}

    def entry_names(self) -> tuple[str, ...]:
        """One name per entry: the block's name, with ``[i]`` for blocks of several entries."""
        return tuple(b.name if b.size == 1 else f"{b.name}[{i}]" for b in self.blocks for i in range(b.size))

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready: ``{"blocks": [{name, size, unit, description, low, high}, ...]}``
        (infinite bounds as ``None``)."""
        def plain(values):
            return [None if math.isinf(v) else v for v in values]

        return {"blocks": [dict(name=b.name, size=b.size, unit=b.unit, description=b.description,
                                low=plain(b.low), high=plain(b.high)) for b in self.blocks]}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "ObservationLayout":
        """The inverse of :meth:`as_dict`."""
        blocks = []
        for row in data["blocks"]:
            low = tuple(-math.inf if v is None else v for v in row["low"])
            high = tuple(math.inf if v is None else v for v in row["high"])
            blocks.append(ObservationBlock(row["name"], int(row["size"]), row["unit"], row.get("description", ""), low, high))
        return cls(tuple(blocks))

    def differences(self, other: "ObservationLayout") -> list[str]:
        """What differs from ``other`` (names, order, sizes, units, bounds), one line each;
        empty when the two describe the same observation."""
        if self == other:
            return []
        lines = []
        if self.names != other.names:
            lines.append(f"blocks {list(other.names)} -> {list(self.names)}")
        for block in self.blocks:
            if block.name in other and other.block(block.name) != block:
                was = other.block(block.name)
                for attr in ("size", "unit", "low", "high"):
                    if getattr(was, attr) != getattr(block, attr):
                        lines.append(f"{block.name}.{attr}: {getattr(was, attr)!r} -> {getattr(block, attr)!r}")
        return lines or ["descriptions differ"]


def layout(*blocks: ObservationBlock) -> ObservationLayout:
    """``ObservationLayout(blocks)``, for writing layouts as a list of blocks."""
    return ObservationLayout(tuple(blocks))


@dataclasses.dataclass(frozen=True)
class ControlSpec:
    """What a controller is told about the env it acts on (besides ``Params`` and ``Task``):
    the observation's layout, the action bounds (physical units, float64 ``(n_act,)``) and
    the control period (s). ``uact_gym.baselines.make`` builds it from an env; a controller
    can be built without one from ``ControlSpec(layout, low, high, period)``."""

    layout: ObservationLayout
    action_low: np.ndarray
    action_high: np.ndarray
    control_period: float

    def __post_init__(self) -> None:
        low = np.array(self.action_low, dtype=np.float64).reshape(-1)
        high = np.array(self.action_high, dtype=np.float64).reshape(-1)
        if low.shape != high.shape or not np.all(low <= high) or not np.all(np.isfinite(low) & np.isfinite(high)):
            raise ValueError(f"action bounds must be finite, of one shape, low <= high; got {low}, {high}")
        if not (isinstance(self.control_period, (int, float)) and self.control_period > 0 and math.isfinite(self.control_period)):
            raise ValueError(f"control_period must be a positive number of seconds, got {self.control_period!r}")
        low.setflags(write=False)
        high.setflags(write=False)
        object.__setattr__(self, "action_low", low)
        object.__setattr__(self, "action_high", high)
        object.__setattr__(self, "control_period", float(self.control_period))

    @property
    def observation_dim(self) -> int:
        return self.layout.size

    @property
    def action_dim(self) -> int:
        return self.action_low.shape[0]


__all__ = ["ObservationBlock", "ObservationLayout", "ControlSpec", "layout"]
