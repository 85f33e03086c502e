"""The protocol's robustness axes, their fixed levels, and the perturbation each level is.

=============  =====================================================  ======================
axis           a level is                                             levels
=============  =====================================================  ======================
``model``      one physical parameter × the level in the plant (the   0.75, 0.80 … 1.25 (11)
               controller keeps its nominal model); each parameter
               is its own cell, the level's success their mean
``model_joint``every parameter × U(1 − s, 1 + s) per episode, drawn   s = 0, 0.01 … 0.10 (11)
               independently (``RandomizeParams``)
``obs_noise``  Gaussian noise on every measured observation entry,   0, 0.0025, 0.005, 0.01,
               std = the level × its block's range (see below)        0.02, 0.03, 0.05, 0.075,
                                                                      0.1, 0.15 (10)
``act_noise``  Gaussian noise on the action, std = the level × the    0, 0.01, 0.02, 0.05, 0.1,
               bound (``ActionNoise``)                                0.15, 0.2, 0.3, 0.4, 0.5
``actuator``   the applied action = the level × the commanded one     0.5, 0.6 … 1.5 (11)
               (``ActuatorGain``)
``delay``      the action applied that many ms late, in whole         0 … 40 ms, whole periods
               control periods (``ActionDelay``)                      (≤ 9 levels)
``push``       impulses of the level's size (N·s) in random           0 … push_max (9, evenly)
               horizontal directions at random times, ``push_rate``
               per second (``RandomPushes``)
``encoder``    the spec's angle blocks quantized at the level (rad    0 and 1, 2, 5 … 200 counts
               per count), their rates the difference quotient        of 0.000628 rad (9)
               (``Encoder``)
=============  =====================================================  ======================

The nominal level (1 on ``model`` and ``actuator``, 0 elsewhere) is not run again: it is the
nominal episodes themselves, so every axis's curve passes through the same point.

Model parameters: every real-valued field of the env's ``Params`` except those that define
the spaces (``fixed_params``), those equal to 0 (a factor changes nothing), the spec's
``model_exclude``, and those the model refuses at 0.75 or 1.25; the scorecard lists what
was left out and why.

Observation-noise scale: each block's range is the largest, over its entries, of max − min
of that entry over the reference controller's nominal episodes (the same seeds): noise
relative to the motion the task actually has, one scale per physical quantity (a vector's
entries share it), and deterministic. A block that does not move gets none, nor do the
spec's ``unmeasured`` blocks (a clock, a command, a reference the controller computes from
the task: no sensor reads them). A layout-less env treats each entry as its own block.

Reduced levels (``levels="reduced"``, for quick checks and tests): each axis's nominal and
its last level only.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Sequence

import numpy as np

from uact_gym.benchmark.specs import BenchmarkSpec

#: axis names, in the scorecard's order
AXES = ("model", "model_joint", "obs_noise", "act_noise", "actuator", "delay", "push", "encoder")

MODEL_FACTORS = (0.75, 0.8, 0.85, 0.9, 0.95, 1.0, 1.05, 1.1, 1.15, 1.2, 1.25)
JOINT_SPREADS = (0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09, 0.1)
OBS_NOISE = (0.0, 0.0025, 0.005, 0.01, 0.02, 0.03, 0.05, 0.075, 0.1, 0.15)
ACT_NOISE = (0.0, 0.01, 0.02, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5)
ACTUATOR = (0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5)
MAX_DELAY_S = 0.040
DELAY_LEVELS = 9
PUSH_LEVELS = 9

LEVEL_SETS = ("full", "reduced")


@dataclasses.dataclass(frozen=True)
class Cell:
    """One perturbed condition: ``axis`` at ``level`` (``variant``: the parameter of a
    ``model`` cell), as a wrapper spec and reset options (data, for any worker)."""

    axis: str
    level: float
    variant: str | None = None
    wrapper: Any = None
    reset_options: dict | None = None


@dataclasses.dataclass
class Context:
    """What the axes need to know about the env (built once by :func:`context`)."""

    spec: BenchmarkSpec
    control_period: float
    nominal_params: Any
    model_params: tuple[str, ...]
    model_excluded: dict[str, str]
    pushable: bool
    layout: Any  # ObservationLayout or None
    obs_size: int
    #: per-entry std scale of ``obs_noise`` (set from the nominal episodes, see the module docstring)
    obs_scale: tuple[float, ...] | None = None


def context(env: Any, spec: BenchmarkSpec) -> Context:
    """The :class:`Context` of a made env (``gymnasium.make``'d, nominal)."""
    from uact_gym.wrappers.perturbations import scalable_parameters

    base = env.unwrapped
    nominal = base.nominal_params
    fixed = set(base.fixed_params())
    excluded = dict(spec.model_exclude)
    unknown = set(excluded) - set(nominal.field_names())
    if unknown:
        raise ValueError(f"model_exclude names unknown parameters {sorted(unknown)}")
    chosen = []
    for name in scalable_parameters(nominal):
        if name in excluded:
            continue
        if name in fixed:
            excluded[name] = "defines the observation or action space (fixed per env)"
        elif getattr(nominal, name) == 0:
            excluded[name] = "zero: a factor changes nothing"
        elif not _admits(nominal, name, (MODEL_FACTORS[0], MODEL_FACTORS[-1])):
            excluded[name] = f"the model refuses it at ×{MODEL_FACTORS[0]} or ×{MODEL_FACTORS[-1]}"
        else:
            chosen.append(name)
    layout = getattr(base, "observation_layout", None)
    unknown_blocks = [name for name in spec.unmeasured if layout is None or name not in layout]
    if unknown_blocks:
        raise ValueError(f"the spec's unmeasured blocks {unknown_blocks} are not in the observation layout "
                         f"{list(layout.names) if layout is not None else None}")
    return Context(spec=spec, control_period=float(base.control_period), nominal_params=nominal,
                   model_params=tuple(chosen), model_excluded=excluded,
                   pushable=bool(getattr(base, "disturbance_bodies", ())),
                   layout=layout, obs_size=int(env.observation_space.shape[0]))


def _admits(nominal: Any, name: str, factors: Sequence[float]) -> bool:
    try:
        for factor in factors:
            nominal.replace(**{name: getattr(nominal, name) * factor})
    except ValueError:
        return False
    return True


def observation_scale(ctx: Context, low: np.ndarray, high: np.ndarray) -> tuple[float, ...]:
    """Per-entry std scale of ``obs_noise``: each block's range (module docstring) from
    the per-entry extremes ``low``/``high`` ``(n_obs,)`` of the nominal episodes."""
    span = np.asarray(high, dtype=np.float64) - np.asarray(low, dtype=np.float64)
    if span.shape != (ctx.obs_size,) or not np.all(np.isfinite(span)):
        raise ValueError(f"observation extremes must be {ctx.obs_size} finite numbers each")
    scale = span.copy()
    if ctx.layout is not None:
        for block in ctx.layout:
            part = ctx.layout.slice(block.name)
            scale[part] = 0.0 if block.name in ctx.spec.unmeasured else np.max(span[part])
    return tuple(float(v) for v in scale)


@dataclasses.dataclass(frozen=True)
class Axis:
    """One axis: its name, what a level means (``label``), its nominal level, whether it
    runs both ways from it (a factor) or one (a size from 0), and the unit a level is
    written with (``unit``: ``" ms"``, ``"×"``...)."""

    name: str
    label: str
    nominal: float
    two_sided: bool = False
    unit: str = ""

    def levels(self, ctx: Context, level_set: str = "full") -> tuple[float, ...]:
        levels = self._levels(ctx)
        if level_set == "reduced":
            return (self.nominal, levels[-1])
        if level_set != "full":
            raise ValueError(f"unknown level set {level_set!r}; use one of {LEVEL_SETS}")
        return levels

    def not_applicable(self, ctx: Context) -> str | None:
        """Why the axis does not apply to the env, or ``None`` when it does."""
        return None

    def cells(self, level: float, ctx: Context) -> list[Cell]:
        """The cells of a level other than the nominal."""
        raise NotImplementedError

    def _levels(self, ctx: Context) -> tuple[float, ...]:
        raise NotImplementedError


class _Fixed(Axis):
    """An axis with the same levels on every env and one wrapper per level."""

    def __init__(self, name: str, label: str, nominal: float, levels: tuple[float, ...], wrapper: str, argument: str,
                 two_sided: bool = False, unit: str = ""):
        super().__init__(name, label, nominal, two_sided, unit)
        object.__setattr__(self, "_values", levels)
        object.__setattr__(self, "_wrapper", (wrapper, argument))

    def _levels(self, ctx):
        return self._values

    def cells(self, level, ctx):
        path, argument = self._wrapper
        return [Cell(self.name, level, wrapper={path: {argument: level}})]


class _Model(Axis):
    def _levels(self, ctx):
        return MODEL_FACTORS

    def not_applicable(self, ctx):
        return None if ctx.model_params else "no physical parameter admits ±25 %"

    def cells(self, level, ctx):
        return [Cell(self.name, level, name, reset_options={"params": {name: getattr(ctx.nominal_params, name) * level}})
                for name in ctx.model_params]


class _ModelJoint(Axis):
    def _levels(self, ctx):
        return JOINT_SPREADS

    def not_applicable(self, ctx):
        return None if ctx.model_params else "no physical parameter admits ±25 %"

    def cells(self, level, ctx):
        multipliers = {name: (1.0 - level, 1.0 + level) for name in ctx.model_params}
        return [Cell(self.name, level, wrapper={"uact_gym.wrappers.RandomizeParams": {"multipliers": multipliers}})]


class _ObsNoise(Axis):
    def _levels(self, ctx):
        return OBS_NOISE

    def cells(self, level, ctx):
        if ctx.obs_scale is None:
            raise ValueError("obs_noise needs the observation scale of the nominal episodes (Context.obs_scale)")
        std = [level * s for s in ctx.obs_scale]
        return [Cell(self.name, level, wrapper={"uact_gym.wrappers.ObservationNoise": {"std": std}})]


class _Delay(Axis):
    def _levels(self, ctx):
        most = int(math.floor(MAX_DELAY_S / ctx.control_period + 1e-9))
        steps = np.unique(np.round(np.linspace(0, most, min(most + 1, DELAY_LEVELS))).astype(int))
        return tuple(round(1000.0 * int(k) * ctx.control_period, 9) for k in steps)

    def cells(self, level, ctx):
        steps = int(round(level / 1000.0 / ctx.control_period))
        return [Cell(self.name, level, wrapper={"uact_gym.wrappers.ActionDelay": {"steps": steps}})]


class _Push(Axis):
    def _levels(self, ctx):
        top = ctx.spec.push_max or 0.0
        return tuple(float(v) for v in np.round(np.linspace(0.0, top, PUSH_LEVELS), 9))

    def not_applicable(self, ctx):
        if not ctx.pushable:
            return "the env declares no disturbance bodies"
        return None if ctx.spec.push_max else "the spec sets no push_max"

    def cells(self, level, ctx):
        return [Cell(self.name, level, wrapper={"uact_gym.wrappers.RandomPushes": {"magnitude": level,
                                                                                    "rate": ctx.spec.push_rate}})]


class _Encoder(Axis):
    def _levels(self, ctx):
        return tuple(ctx.spec.encoder_resolutions)

    def not_applicable(self, ctx):
        if not ctx.spec.encoder:
            return "no observed angle an encoder would measure (the spec names no encoder blocks)"
        if ctx.layout is None:
            return "the env declares no observation layout"
        missing = [name for pair in ctx.spec.encoder for name in pair if name is not None and name not in ctx.layout]
        if missing:
            raise ValueError(f"the spec's encoder blocks {missing} are not in the layout {list(ctx.layout.names)}")
        return None

    def cells(self, level, ctx):
        return [Cell(self.name, level, wrapper={"uact_gym.wrappers.Encoder": {
            "resolution": level, "blocks": dict(ctx.spec.encoder)}})]


#: every axis by name (see the module docstring)
AXIS = {
    "model": _Model("model", "parameter factor (one at a time)", 1.0, two_sided=True, unit="×"),
    "model_joint": _ModelJoint("model_joint", "joint spread ± (all parameters)", 0.0, unit=" spread"),
    "obs_noise": _ObsNoise("obs_noise", "observation noise std / block range", 0.0, unit=" of range"),
    "act_noise": _Fixed("act_noise", "action noise std / bound", 0.0, ACT_NOISE, "uact_gym.wrappers.ActionNoise", "std",
                        unit=" of bound"),
    "actuator": _Fixed("actuator", "actuator factor (applied / commanded)", 1.0, ACTUATOR,
                       "uact_gym.wrappers.ActuatorGain", "factor", two_sided=True, unit="×"),
    "delay": _Delay("delay", "action delay [ms]", 0.0, unit=" ms"),
    "push": _Push("push", "push impulse [N·s]", 0.0, unit=" N·s"),
    "encoder": _Encoder("encoder", "encoder resolution [rad]", 0.0, unit=" rad"),
}

__all__ = ["AXES", "AXIS", "Axis", "Cell", "Context", "LEVEL_SETS", "context", "observation_scale"]
