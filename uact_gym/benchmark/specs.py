"""Per-system benchmark data: the task error, the score's normalizers, the push axis's
largest impulse, the encoder's blocks and resolutions, episodes per level.

Each system's row in ``uact_gym.systems`` names its spec (``benchmark=
"uact_gym.benchmark.specs:HEAVY_TOP"``), so adding a system touches one table; a spec's
``why`` says where each number comes from, and the scorecard repeats it.

The normalizers follow one rule, so that scores compare across systems:

* ``task_error``: the task's tolerance on that metric (an episode ending at the edge of the
  tolerance pays tanh(1) ≈ 0.76 on it);
* ``time_to_success``: half the episode (reaching the task at mid-episode pays tanh(1));
* ``effort`` and ``smoothness``: twice the reference controller's nominal mean (measured
  with ``python -m uact_gym.benchmark.calibrate ENV``, rounded to one figure): the
  reference pays tanh(0.5) ≈ 0.46 on each, a policy at half its cost tanh(0.25) ≈ 0.24;
* ``peak``: the bound (an action that saturates pays tanh(1)).

``push_max`` (N·s, the largest impulse of the ``push`` axis) is where the reference
controller's success falls below 50 % (``calibrate --push``), so the axis spans its
working range and one level beyond.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

#: the 2kπ robot's encoder: 10 000 counts per turn, rad
ENCODER_RESOLUTION = 2 * math.pi / 10_000

#: the ``encoder`` axis's levels: 0 (exact angles and rates, the nominal) and multiples of
#: :data:`ENCODER_RESOLUTION` up to 200 counts (0.126 rad)
ENCODER_RESOLUTIONS = tuple(k * ENCODER_RESOLUTION for k in (0, 1, 2, 5, 10, 20, 50, 100, 200))

#: pushes per second on the ``push`` axis (a Poisson process, as ``RandomPushes``)
PUSH_RATE = 0.5


@dataclasses.dataclass(frozen=True)
class Normalizers:
    """The nᵢ of the performance score (see the module docstring for the rule).

    Attributes:
        task_error: the task-error metric's units.  time_to_success: s.  effort: s.
        peak: fraction of the bound.  smoothness: fraction of the bound per control period.
    """

    task_error: float
    time_to_success: float
    effort: float
    smoothness: float
    peak: float = 1.0

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (value > 0 and math.isfinite(value)):
                raise ValueError(f"normalizer {field.name!r} must be a positive, finite number, got {value!r}")

    def as_dict(self) -> dict[str, float]:
        return {field.name: float(getattr(self, field.name)) for field in dataclasses.fields(self)}


@dataclasses.dataclass(frozen=True)
class BenchmarkSpec:
    """What the protocol needs to know about one system.

    Attributes:
        task_error: the ``info["metrics"]`` name whose final |value| is the task error.
        task_error_reduction: ``"final"`` (|value| at the last step) or ``"max"`` (the
            largest |value| over the episode: a tracking task).
        normalizers: the performance score's nᵢ.
        push_max: largest impulse of the ``push`` axis, N·s (``None``: the axis does not
            apply, e.g. a system that cannot be pushed).
        push_rate: pushes per second on the ``push`` axis.
        encoder: ``(angle block, its rate block or None)`` pairs of the observation layout
            that an encoder would measure (empty: the ``encoder`` axis does not apply).
        encoder_resolutions: the ``encoder`` axis's levels, rad per count (0 first).
        unmeasured: observation blocks that no sensor measures (a clock, a command, a
            reference computed from the task): the ``obs_noise`` axis leaves them exact.
        episodes: seeded episodes per level (and per parameter on the ``model`` axis).
        model_exclude: ``(parameter, why)`` pairs kept off the ``model`` axes (limits of
            the task's envelope rather than the plant's dynamics, ...).
        why: where the numbers come from (one paragraph, repeated in the scorecard).
    """

    task_error: str
    normalizers: Normalizers
    push_max: float | None
    why: str
    push_rate: float = PUSH_RATE
    encoder: tuple[tuple[str, str | None], ...] = ()
    encoder_resolutions: tuple[float, ...] = ENCODER_RESOLUTIONS
    episodes: int = 10
    model_exclude: tuple[tuple[str, str], ...] = ()
    task_error_reduction: str = "final"
    unmeasured: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        from uact_gym.benchmark.scores import TASK_ERROR_REDUCTIONS

        if not isinstance(self.task_error, str) or not self.task_error:
            raise ValueError(f"task_error must name a metric, got {self.task_error!r}")
        if self.task_error_reduction not in TASK_ERROR_REDUCTIONS:
            raise ValueError(f"task_error_reduction must be one of {TASK_ERROR_REDUCTIONS}, got "
                             f"{self.task_error_reduction!r}")
        if self.push_max is not None and not (self.push_max > 0 and math.isfinite(self.push_max)):
            raise ValueError(f"push_max must be a positive number of N·s or None, got {self.push_max!r}")
        if not (self.push_rate > 0 and math.isfinite(self.push_rate)):
            raise ValueError(f"push_rate must be a positive number of pushes per second, got {self.push_rate!r}")
        resolutions = self.encoder_resolutions
        if not resolutions or resolutions[0] != 0 or any(b <= a for a, b in zip(resolutions, resolutions[1:])):
            raise ValueError(f"encoder_resolutions must start at 0 and increase, got {resolutions!r}")
        if isinstance(self.episodes, bool) or not isinstance(self.episodes, int) or self.episodes < 1:
            raise ValueError(f"episodes must be a positive integer, got {self.episodes!r}")

    def as_dict(self) -> dict[str, Any]:
        return {"task_error": self.task_error, "task_error_reduction": self.task_error_reduction, "normalizers": self.normalizers.as_dict(), "push_max": self.push_max,
                "push_rate": self.push_rate, "encoder": [list(pair) for pair in self.encoder],
                "encoder_resolutions": list(self.encoder_resolutions), "episodes": self.episodes,
                "model_exclude": dict(self.model_exclude), "unmeasured": list(self.unmeasured), "why": self.why}


def spec_for(env_id: str) -> BenchmarkSpec:
    """The spec of ``env_id`` (any version) from its row in ``uact_gym.systems``;
    ``ValueError`` if the row names none."""
    from uact_gym import systems

    row = systems.get(env_id)
    reference = getattr(row, "benchmark", None)
    if not reference:
        raise ValueError(f"{env_id} has no benchmark spec (its row in uact_gym.systems names none)")
    spec = systems.resolve(reference)
    if not isinstance(spec, BenchmarkSpec):
        raise ValueError(f"{reference} is not a BenchmarkSpec")
    return spec


# ---------------------------------------------------------------------------- the systems
# Reference costs and push successes below: `python -m uact_gym.benchmark.calibrate ENV
# --episodes 6 --push ...` (the analytic controller, seeds 1000-1005; 4 episodes for the
# orbital systems) on the -v1 ids.

UNICYCLE = BenchmarkSpec(
    task_error="lean",
    normalizers=Normalizers(task_error=0.1, time_to_success=5.0, effort=0.8, smoothness=0.003),
    push_max=160.0,
    encoder=(("lean", "lean_rate"),),
    unmeasured=("speed_command",),
    why="Task error: |lean| at the end, normalized by the 0.1 rad upright tolerance of the -v1 task. Time: half "
        "the 10 s "
        "episode. Effort 0.8 s and smoothness 0.003 per period: twice the sliding-mode controller's nominal "
        "0.41 s and 0.0015. Encoder: the lean angle and its rate (the wheel's angle is not observed). Push "
        "max 160 N·s on the 100 kg rider and frame: the reference succeeds 83 % at 40, 50 % at 80 and 33 % at "
        "160 N·s (-v1).",
)

HEAVY_TOP = BenchmarkSpec(
    task_error="tilt",
    normalizers=Normalizers(task_error=0.1, time_to_success=5.0, effort=0.1, smoothness=0.002),
    push_max=0.8,
    why="Task error: the final tilt, normalized by the 0.1 rad held tolerance of the -v1 task. Time: half the "
        "10 s episode. Effort 0.1 s and smoothness 0.002 per period: twice the controlled-Lagrangian "
        "controller's nominal 0.046 s and 0.0008 (-v1). No encoder axis: the observation holds rates and the "
        "body vertical, no angle an encoder would measure. Push max 0.8 N·s on the 1 kg top: the reference "
        "succeeds 80 % at 0.4, 33 % at 0.6 and 0 % from 1 N·s (-v1).",
)

DIVER = BenchmarkSpec(
    task_error="tracking_error",
    task_error_reduction="max",
    normalizers=Normalizers(task_error=0.15, time_to_success=0.75, effort=0.25, smoothness=0.006),
    push_max=120.0,
    push_rate=2.0,
    encoder=(("theta", "theta_dot"), ("joint_angles", "joint_rates")),
    unmeasured=("time", "reference_angles", "reference_rates"),
    why="Task error: the largest joint-tracking error of the flight (the default 'profile' task), normalized by "
        "the 0.15 rad tolerance of the -v1 task (an 'entry' run would use entry_error at t_f and its 3° "
        "tolerance). Time: half the "
        "1.5 s flight. Effort 0.25 s and smoothness 0.006 per period: twice the computed-torque controller's "
        "nominal 0.125 s and 0.003. Pushes: 2 per second (a 1.5 s flight sees one push in 1.3 episodes at the "
        "default 0.5/s); push max 120 N·s on the 70 kg diver: the reference succeeds 100 % up to 40, 50 % at "
        "80 and 0 % from 120 N·s (-v1). Encoder: the "
        "trunk angle and the two joint angles with their rates.",
)

DOUBLE_PENDULUM = BenchmarkSpec(
    task_error="tracking_error",
    normalizers=Normalizers(task_error=0.25, time_to_success=2.5, effort=0.02, smoothness=0.001),
    push_max=30.0,
    encoder=(("angles", "rates"),),
    unmeasured=("time", "reference_angles", "reference_rates"),
    why="Task error: the final tracking error, normalized by the 0.25 rad held tolerance of the -v1 task. Time: "
        "half the 5 s episode. "
        "Effort 0.02 s and smoothness 0.001 per period: twice the computed-torque controller's nominal 0.0096 s "
        "and 0.00064 (the stabilize task starts near upright: the reference barely acts). Encoder: both joint "
        "angles and their rates. Push max 30 N·s: the reference succeeds 100 % at 3, 83 % at 10 and 0 % from "
        "30 N·s (-v1).",
)

TWO_K_PI = BenchmarkSpec(
    task_error="tilt",
    normalizers=Normalizers(task_error=0.05, time_to_success=2.0, effort=0.4, smoothness=0.003),
    push_max=0.1,
    encoder=(("joint_angles", "joint_rates"),),
    unmeasured=("time",),
    model_exclude=(("yaw_limit", "a joint limit of the task's envelope, not the plant's dynamics"),
                   ("shoulder_min", "a joint limit of the task's envelope"),
                   ("shoulder_max", "a joint limit of the task's envelope"),
                   ("elbow_min", "a joint limit of the task's envelope"),
                   ("elbow_max", "a joint limit of the task's envelope"),
                   ("max_joint_torque", "an actuator limit: the actuator axis covers the drives' strength")),
    why="Task error: the final tilt from the target vertical, normalized by the 0.05 rad tolerance of the -v1 "
        "task. Time: half "
        "the 4 s episode. Effort 0.4 s and smoothness 0.003 per period: twice the flatness controller's nominal "
        "0.19 s and 0.0016. Encoder: the three joint angles and rates (the robot's 10 000-count encoders, read "
        "every 4 ms as in the paper); the pendulum's direction is a unit vector, not an angle. Push max 0.1 N·s "
        "on the 0.11 kg pendulum: the reference succeeds 83 % at 0.01, 50 % at 0.03 and 17 % from 0.1 N·s (-v1).",
)

CART_PENDULUM_SYNC = BenchmarkSpec(
    task_error="sync_error",
    normalizers=Normalizers(task_error=0.04, time_to_success=10.0, effort=10.0, smoothness=0.007),
    push_max=0.4,
    encoder=(("theta", "theta_dot"),),
    why="Task error: the final synchronization error, normalized by the 0.04 rad tolerance of the -v1 task. "
        "Time: half the 20 s "
        "episode. Effort 10 s and smoothness 0.007 per period: twice the transverse-linearization controller's "
        "nominal 5.0 s and 0.0033. Encoder: the pendulum angles and rates (the carts' positions are linear, not "
        "angles). Push max 0.4 N·s: the reference succeeds 75 % at 0.1 and 0 % from 0.3 N·s (-v1, 4 "
        "episodes).",
)

SPHERICAL_PENDULUM = BenchmarkSpec(
    task_error="out_of_plane",
    normalizers=Normalizers(task_error=0.04, time_to_success=10.0, effort=5.0, smoothness=0.003),
    push_max=0.6,
    encoder=(("angles", "angle_rates"),),
    why="Task error: the final out-of-plane angle, normalized by the 0.04 rad tolerance of the -v1 task. Time: "
        "half the 20 s "
        "episode. Effort 5 s and smoothness 0.003 per period: twice the transverse-linearization controller's "
        "nominal 2.4 s and 0.0016. Encoder: the two pendulum angles and rates. Push max 0.6 N·s: the reference "
        "succeeds 100 % at 0.1, 25 % at 0.3 and 0 % from 1 N·s (-v1, 4 episodes).",
)

__all__ = ["BenchmarkSpec", "ENCODER_RESOLUTION", "ENCODER_RESOLUTIONS", "Normalizers", "PUSH_RATE", "spec_for",
           "CART_PENDULUM_SYNC", "DIVER", "DOUBLE_PENDULUM", "HEAVY_TOP", "SPHERICAL_PENDULUM", "TWO_K_PI", "UNICYCLE"]
