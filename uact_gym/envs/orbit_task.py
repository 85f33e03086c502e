"""The task shared by the orbital-stabilization envs (CartPendulumSync, SphericalPendulum):
reach and stay on a periodic target orbit ``self.orbit`` (a ``models.orbits.VHCOrbit``).

A mixin for an engine base whose ``task_cls`` is a ``models.orbits.OrbitTask``: it derives
``self.orbit`` from the task and params in :meth:`OrbitTaskEnv._configure`; the env
implements :meth:`OrbitTaskEnv._tilt_fraction`, :meth:`OrbitTaskEnv._swing_angles` and
:meth:`OrbitTaskEnv._shape_error` and adds its own metrics to
:meth:`OrbitTaskEnv._orbit_metrics`.

Under ``success="held"`` (the ``-v1`` ids) the task is measured from the trajectory, not
from the orbit: :class:`SwingMeter` records the turning points of each swing angle, and a
step is on task while every swing's last amplitude and period are within the task's
tolerances of the requested ones and the orbit's shape holds (:meth:`OrbitTaskEnv._task_held`),
for one period. Why not the orbit distance: the paper's controller stabilizes the orbit of
its own (nominal) model; under a model error the true model's orbit (the one the distance
is measured from) is another one, which no controller built on the nominal model aims
at, so the distance stays large however well the requested oscillation is kept.

Rewards (``task.reward``). The default, ``"upright_orbit"``, is ``0.3 (1 − tilt fraction) +
0.7 exp(−d/distance_scale) − force_cost · mean((u/force_limit)²)``, d the orbit distance.
Its orbit term is below 10⁻³ for three starts in four (the start spread lies at d ≈
0.3–1.8, 5–95 %), so a learner far away sees mostly the uprightness term, largest for a
pendulum held upright and still: PPO and residual PPO settled there (docs/learning.md).
``"approach"`` (:meth:`OrbitTaskEnv._shaped_reward`, as the two below) replaces the uprightness term by a
broad one, ``0.3 exp(−d/approach_scale)``, and multiplies by the effort factor ``1 −
force_cost · mean((u/force_limit)²)``, so the reward grows from the start to the orbit and
never falls below 0. Measured: PPO's hover moves in to the upright at rest — which the
transverse metric puts only (2π·amplitude/period)² ≈ 0.063 from the orbit (its invariant
I ≈ ω²(a² − A²) of a swing of amplitude a), so rest still earns 0.65 of a step. ``"swing"``
gates ``0.3 + 0.7 exp(−d/distance_scale)`` by
``exp(−e/swing_scale)``, e the mean relative error of the swing's amplitude (the
``amplitude`` metric; 1 at rest), times the effort factor: rest earns e⁻⁵ of it.
Measured: PPO drives the carts off their tracks within 2.7 s under it (with γ = 0.995 and
0.999 alike). ``"swing_approach"`` gates the approach reward, whose broad term falls as the
carts leave the orbit's shape: the same end (the reward is ≈ 0 until the gate opens, so
ending the episode costs nothing). ``"upright_swing"`` keeps the default's uprightness term
(staying up pays 0.3 per step) and gates only the broad orbit term, so rest earns 0.3 and
the orbit ≈ 1: PPO stays up and on the track, and games the gate. The gate's amplitude is
the reduced orbit's through (θ, θ̇), exact on the virtual constraint only; off it a fast
small swing (0.03–0.15 rad at 0.8–2.7 s periods, for 0.2 rad at 5 s) reads as 0.11–0.19 rad
(docs/learning.md). ``"upright_measured"`` (needs ``success="held"``) has the same
structure and a gate that reads the swing the held success measures: the amplitude and
period of the last turning points (:meth:`OrbitTaskEnv._measured_swing_error`), which no
motion but the requested swing opens. It lags the swing (a turn counts once the angle has
come back by :data:`TURN_HYSTERESIS` of the amplitude) and depends on the episode's past,
not on the observed state alone. Measured: PPO hovers under it (with ``swing_scale`` 0.2
and 0.5), never making one measured swing of the requested kind (docs/learning.md).
"""

from __future__ import annotations

import math

import numpy as np

from uact_gym.envs.base import per_state
from uact_gym.envs.deferred import Deferred
from uact_gym.models.orbits import VHCOrbit

#: share of the per-step reward that rewards staying up, whatever the orbit distance: far
#: from the orbit exp(−d/scale) is ~0 everywhere and gives a learner no signal at all
UPRIGHT_WEIGHT = 0.3  # also the weight of the other rewards' broad term (approach, swing)
#: a turning point of a swing angle counts once the angle has come back from it by this
#: share of the requested amplitude (wiggles of a noisy swing near its peak are no turns)
TURN_HYSTERESIS = 0.25
#: the swing measurement is stale (off task) once the last turning point is older than this
#: share of the requested period (a swing within tolerance turns every half period, and a
#: turn is counted about 0.12 periods after it)
STALE_AFTER = 0.75


def mean_square(values: np.ndarray, scale: float = 1.0) -> float:
    """``float(np.mean((values / scale) ** 2))``: below 8 entries as floats (the same
    quotients and squares, summed one at a time from 0 as NumPy's pairwise sum does below 8,
    and the same division, so the same bits: tests/test_fast_paths.py), without NumPy's
    per-call cost; else NumPy's."""
    n = len(values)
    if n == 2:  # the path below for two entries, unrolled (0 + a² is a²: a² is never -0.0)
        a, b = values.tolist()
        a, b = a / scale, b / scale
        return (a * a + b * b) / 2
    if 0 < n < 8:
        quotients = [v / scale for v in values.tolist()]
        return sum([q * q for q in quotients]) / n
    return float(np.mean((values / scale) ** 2))


class SwingMeter:
    """The turning points of swing angles (as many as the first sample has), measured one
    sample at a time.

    A maximum of angle θ is the largest sample since the last minimum (the first, on a
    tie), counted once θ has come back ``hysteresis`` (rad) below it, and a minimum
    likewise; the first turn after the start is not counted (the start is no turning
    point). Per angle, from its counted turns (``None`` until measured): ``amplitude[i]``
    = half the distance between the last maximum and the last minimum (rad), ``period[i]``
    = the time between the last two turns of the same kind (maxima or minima, whichever
    turned last; s), ``last_turn[i]`` = the time of the last turn (s). Plain floats and the
    measurements kept as they change: about 1 µs per angle and sample.
    """

    __slots__ = ("hysteresis", "amplitude", "period", "last_turn", "_direction", "_extreme", "_extreme_time", "_turns")

    def __init__(self, hysteresis: float):
        self.hysteresis = float(hysteresis)
        self.amplitude: list[float | None] = []
        self.period: list[float | None] = []
        self.last_turn: list[float | None] = []
        #: per angle: +1 seeking a maximum, −1 a minimum, 0 either (before the first turn)
        self._direction: list[int] = []
        #: per angle [running maximum, running minimum] before the first turn, then
        #: [running extreme of the current direction, unused]
        self._extreme: list[list[float]] | None = None
        self._extreme_time: list[float] = []
        #: per angle {+1: (time, value) of the last maximum, −1: of the last minimum}
        self._turns: list[dict[int, tuple[float, float]]] = []

    def update(self, time: float, angles: list[float]) -> None:
        """Take the sample of the angles (rad) at ``time`` (s); samples come in time order."""
        if self._extreme is None:
            count = len(angles)
            self._extreme = [[a, a] for a in angles]
            self._extreme_time = [time] * count
            self._direction, self._turns = [0] * count, [{} for _ in range(count)]
            self.amplitude, self.period, self.last_turn = [None] * count, [None] * count, [None] * count
            return
        h = self.hysteresis
        for i, angle in enumerate(angles):
            direction, extreme = self._direction[i], self._extreme[i]
            if direction == 0:
                if angle > extreme[0]:
                    extreme[0] = angle
                elif angle < extreme[1]:
                    extreme[1] = angle
                if extreme[0] - angle >= h or angle - extreme[1] >= h:
                    self._direction[i] = -1 if extreme[0] - angle >= h else 1
                    extreme[0] = angle
                    self._extreme_time[i] = time
            elif direction * (angle - extreme[0]) > 0.0:
                extreme[0] = angle
                self._extreme_time[i] = time
            elif direction * (extreme[0] - angle) >= h:
                self._turn(i, direction, self._extreme_time[i], extreme[0])
                self._direction[i] = -direction
                extreme[0] = angle
                self._extreme_time[i] = time

    def _turn(self, i: int, kind: int, time: float, value: float) -> None:
        turns = self._turns[i]
        previous = turns.get(kind)
        if previous is not None:
            self.period[i] = time - previous[0]
        turns[kind] = (time, value)
        other = turns.get(-kind)
        if other is not None:
            self.amplitude[i] = 0.5 * kind * (value - other[1])
        self.last_turn[i] = time

    def within(self, time: float, amplitude: float, period: float, amplitude_tolerance: float,
               period_tolerance: float) -> bool:
        """Whether every angle's amplitude and period are measured, fresh (the last turn at
        most :data:`STALE_AFTER` periods before ``time``) and within the relative tolerances
        of ``amplitude`` (rad) and ``period`` (s); ``False`` before any sample."""
        if not self.period:
            return False
        for measured, last, cycle in zip(self.amplitude, self.last_turn, self.period):
            if cycle is None or measured is None or _stale(last, time, period):
                return False
            if abs(measured - amplitude) > amplitude_tolerance * amplitude or abs(cycle - period) > period_tolerance * period:
                return False
        return True

    def error(self, time: float, amplitude: float, period: float) -> float:
        """The mean over the angles of ``(e_a + e_T) / 2``, the relative errors ``|a −
        amplitude| / amplitude`` and ``|T − period| / period`` of the measured swing at
        ``time``: either is 1 while not measured, both while the measurement is stale (as in
        :meth:`within`), so rest, or a swing that stopped, reads 1 and the requested swing 0;
        1 before any sample."""
        if not self.amplitude:
            return 1.0
        total = 0.0
        for measured, cycle, last in zip(self.amplitude, self.period, self.last_turn):
            if _stale(last, time, period):
                total += 1.0
                continue
            amplitude_error = 1.0 if measured is None else abs(measured - amplitude) / amplitude
            period_error = 1.0 if cycle is None else abs(cycle - period) / period
            total += 0.5 * (amplitude_error + period_error)
        return total / len(self.amplitude)


def _stale(last_turn: float | None, time: float, period: float) -> bool:
    """Whether a swing whose last turn was at ``last_turn`` (s; ``None``: none yet) has no
    fresh measurement at ``time``: more than :data:`STALE_AFTER` periods ago."""
    return last_turn is None or time - last_turn > STALE_AFTER * period


def orbit_phase(orbit: VHCOrbit, state: np.ndarray) -> dict[str, float]:
    """The ``phase`` metric: the orbit time of ``state`` as a fraction of the period."""
    return {"phase": orbit.project(state) / orbit.period}


class OrbitTaskEnv:
    """Reward ``0.3 (1 − tilt fraction) + 0.7 exp(−d/distance_scale) − force_cost ·
    mean((u/force_limit)²)``, d the distance of the state to the target orbit, in
    ``[−force_cost, 1]`` (``reward="upright_orbit"``, the default); with ``reward="approach"``
    ``(0.3 exp(−d/approach_scale) + 0.7 exp(−d/distance_scale)) (1 − force_cost ·
    mean((u/force_limit)²))``, in ``[0, 1]``; with ``reward="swing"``
    the same factor times ``exp(−e/swing_scale) (0.3 + 0.7 exp(−d/distance_scale))``, ``e`` the
    swing's relative amplitude error; with ``reward="swing_approach"`` the approach reward
    times that gate; with ``reward="upright_swing"`` the default's uprightness term and the
    gated broad term (all four: :meth:`_shaped_reward`); success while d <
    ``success_distance`` (``success="step"``), or the requested swing held for one period (``success="held"``: :meth:`_task_held`); the
    settings are ``self.task``'s."""

    #: the target orbit of the current task and params (set by :meth:`_configure`)
    orbit: VHCOrbit
    #: under ``success="held"``: the swing measurement of the episode (new at each reset)
    _swings: SwingMeter | None = None

    def _configure(self) -> None:
        super()._configure()
        self.orbit = self.task.target_orbit(self.params)

    def _tilt_fraction(self, state: np.ndarray) -> float:
        """How far the pendulum(s) lean toward the fall limit: 0 upright, 1 at the limit."""
        raise NotImplementedError

    def _reward(self, state: np.ndarray, action: np.ndarray) -> tuple[float, dict[str, float]]:
        task = self.task
        if task.reward != "upright_orbit":  # one comparison on the default's path
            return self._shaped_reward(state, action)
        upright = self._upright_term(state)
        # math.exp, NumPy's exp but for its AVX-512 kernel, which differs by 1 ulp in ≈ 5 % of
        # arguments and slows the next MuJoCo step (tests/test_fast_paths.py)
        orbit = (1.0 - UPRIGHT_WEIGHT) * math.exp(-self._orbit_distance(state) / task.distance_scale)
        force = -task.force_cost * mean_square(action, task.force_limit)
        # sum(terms.values()) is 0 + upright + orbit + force: upright ≥ +0.0, so the same bits
        # without the 0 (tests/test_fast_paths.py)
        return upright + orbit + force, {"upright": upright, "orbit": orbit, "force": force}

    def _upright_term(self, state: np.ndarray) -> float:
        """``0.3 (1 − tilt fraction)``, the fraction capped at 1 (the default reward's and
        ``"upright_swing"``'s term for staying up)."""
        tilt = self._tilt_fraction(state)
        return UPRIGHT_WEIGHT * (1.0 - (tilt if tilt < 1.0 else 1.0))  # min(1.0, tilt)'s choice, without its call

    def _shaped_reward(self, state: np.ndarray, action: np.ndarray) -> tuple[float, dict[str, float]]:
        """The rewards in [0, 1], each times the effort factor ``1 − force_cost ·
        mean((u/force_limit)²)``; d the orbit distance, ``g = exp(−e/swing_scale)`` the gate
        of the mean relative amplitude error ``e`` of :meth:`_swing_amplitudes` (1 at rest, 0
        on the orbit):

        - ``reward="approach"``: ``0.3 e^(−d/approach_scale) + 0.7 e^(−d/distance_scale)``;
        - ``reward="swing"``: ``g (0.3 + 0.7 e^(−d/distance_scale))``;
        - ``reward="swing_approach"``: ``g (0.3 e^(−d/approach_scale) + 0.7 e^(−d/distance_scale))``;
        - ``reward="upright_swing"``: ``0.3 (1 − tilt fraction) + 0.7 g e^(−d/approach_scale)``;
        - ``reward="upright_measured"``: the same with the gate of the measured swing,
          ``g = exp(−e/swing_scale)``, ``e`` of :meth:`_measured_swing_error` (amplitude and
          period from the turning points, 1 at rest, 0 on the requested swing).

        As the summands ``approach`` (the broad term, gated or not), ``swing`` (the gated
        constant ``0.3 g``; under ``"upright_swing"`` and ``"upright_measured"`` the gated broad term) or ``upright``,
        ``orbit`` (the narrow term) and ``force`` (≤ 0, what the effort factor takes off the
        others)."""
        task = self.task
        distance = self._orbit_distance(state)
        gate = 1.0
        if task.reward == "upright_measured":
            gate = math.exp(-self._measured_swing_error() / task.swing_scale)
        elif task.reward != "approach":
            amplitudes = self._swing_amplitudes(state)
            error = sum([abs(a - task.amplitude) for a in amplitudes]) / (len(amplitudes) * task.amplitude)
            gate = math.exp(-error / task.swing_scale)
        if task.reward in ("upright_swing", "upright_measured"):
            upright = self._upright_term(state)
            swing = (1.0 - UPRIGHT_WEIGHT) * gate * math.exp(-distance / task.approach_scale)
            force = -(upright + swing) * task.force_cost * mean_square(action, task.force_limit)
            return upright + swing + force, {"upright": upright, "swing": swing, "force": force}
        constant = task.reward == "swing"
        broad = UPRIGHT_WEIGHT * (1.0 if constant else math.exp(-distance / task.approach_scale)) * gate
        orbit = (1.0 - UPRIGHT_WEIGHT) * gate * math.exp(-distance / task.distance_scale)
        force = -(broad + orbit) * task.force_cost * mean_square(action, task.force_limit)
        return broad + orbit + force, {"swing" if constant else "approach": broad, "orbit": orbit, "force": force}

    def _measured_swing_error(self) -> float:
        """:meth:`SwingMeter.error` of the episode's swing against the task's amplitude and
        period (the meter takes this step's sample after the reward, so it is the last
        step's)."""
        task = self.task
        return self._swings.error(self.time, task.amplitude, task.period)

    def _swing_amplitudes(self, state: np.ndarray) -> list[float]:
        """The amplitude (rad) of the reduced orbit through each swing angle and its rate,
        ``orbit.amplitude_of`` (as the ``amplitude`` metric)."""
        raise NotImplementedError

    def _orbit_metrics(self, state: np.ndarray) -> dict[str, float]:
        """Distance to the orbit and phase on it (fraction of a period; computed when the
        metrics are read)."""
        return {
            "orbit_distance": self._orbit_distance(state),
            "phase": Deferred(orbit_phase, self.orbit, state),
        }

    def _is_success(self, state: np.ndarray) -> bool:
        return self._orbit_distance(state) < self.task.success_distance

    @per_state
    def _orbit_distance(self, state: np.ndarray) -> float:
        """``orbit.orbit_distance(state)``, once per step (reward, metrics and success read it)."""
        return self.orbit.orbit_distance(state)

    # ------------------------------------------------------------------ success="held"
    def _swing_angles(self, state: np.ndarray) -> list[float]:
        """The swing angle(s) whose amplitude and period the task asks for, rad (plain floats)."""
        raise NotImplementedError

    def _shape_error(self, state: np.ndarray, angles: list[float]) -> float:
        """How far the state departs from the orbit's shape (rad), compared with the task's
        ``_shape_tolerance`` field; ``angles``: :meth:`_swing_angles` of the state."""
        raise NotImplementedError

    def _on_reset(self, options) -> None:
        super()._on_reset(options)
        if self._held_success:
            self._swings = SwingMeter(TURN_HYSTERESIS * self.task.amplitude)

    def measured_swing(self) -> dict[str, list[float | None]]:
        """The episode's swing so far, measured from its turning points as the held success
        measures it (:class:`SwingMeter`): per swing angle the last ``amplitude`` (rad) and
        ``period`` (s), ``None`` where not measured yet. What the pendulums do, whatever the
        reward read (the swing gate's amplitude assumes the virtual constraint holds).
        ``ValueError`` under ``success="step"``, which keeps no meter, and before the first
        reset."""
        if not self._held_success:
            raise ValueError('measured_swing needs success="held" (the -v1 ids): success="step" keeps no swing meter')
        swings = self._swings
        if swings is None:
            raise ValueError("measured_swing before the first reset: no episode has started")
        return {"amplitude": list(swings.amplitude), "period": list(swings.period)}  # the reset's sample made the lists

    def _task_held(self, state: np.ndarray) -> bool:
        """The requested oscillation, measured from the trajectory: every swing's last
        amplitude within ``success_amplitude`` and its last period within ``success_period``
        (relative) of the task's, measured fresh (:class:`SwingMeter`), and the shape error
        below the task's shape tolerance at this step."""
        task = self.task
        angles = self._swing_angles(state)
        self._swings.update(self.time, angles)
        return (self._shape_error(state, angles) < getattr(task, task._shape_tolerance)
                and self._swings.within(self.time, task.amplitude, task.period, task.success_amplitude, task.success_period))

    def _default_success_window(self) -> float:
        """One period of the task (s)."""
        return self.task.period
