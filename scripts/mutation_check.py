#!/usr/bin/env python
"""Mutation check: do the tests catch the bugs that matter?

Each entry of :data:`MUTATIONS` plants one plausible defect (a dropped term, a flipped sign,
a wrong constant, an off-by-one, a component mix-up, ...) in the models, envs, baselines,
wrappers, evaluation or training code. One at a time, the defect is applied to a private
copy of the working tree (tracked and untracked-but-not-ignored files), the tests that
should see it run there (``PYTHONPATH`` points at the copy, so its ``uact_gym`` is the one
imported, not the editable install), and the mutation is reported *killed* (the tests
fail) or *survived* (they pass). The copy is restored after each mutation.

    .venv/bin/python scripts/mutation_check.py                 # all (3–10 min on 2 cores, by load)
    .venv/bin/python scripts/mutation_check.py --list          # the catalogue
    .venv/bin/python scripts/mutation_check.py --only sweep-case-folded-name --only g-9.8-double-pendulum
    .venv/bin/python scripts/mutation_check.py --check         # only check that every snippet is found

Before the mutations, every distinct test selection runs once on the unmutated copy
(skip with ``--no-baseline``): a selection that fails there would "kill" anything.

Exit status: 0 when every selected mutation is killed; 1 when one survived, its tests
failed on the unmutated copy, or its run errored; 2 when a snippet is not found exactly
once (the catalogue has fallen behind the code: update the entry). Not part of CI (too
slow); grow the list with each new feature.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


@dataclasses.dataclass(frozen=True)
class Mutation:
    """One planted defect: ``edits`` are ``(original, mutated)`` snippets of ``path``, each
    original found exactly once; ``tests`` (paths, with ``k`` a pytest ``-k`` expression)
    are the tests that should see it."""

    name: str
    path: str
    edits: tuple[tuple[str, str], ...]
    description: str
    tests: tuple[str, ...]
    k: str | None = None

    @property
    def selection(self) -> tuple[tuple[str, ...], str | None]:
        return self.tests, self.k


def m(name, path, original, mutated, description, tests, k=None, more=()):
    return Mutation(name, path, ((original, mutated), *more), description, tuple(tests.split()), k)


MUTATIONS: tuple[Mutation, ...] = (
    # ------------------------------------------------------------------ models
    m("unicycle-centripetal-dropped", "uact_gym/models/unicycle.py",
      "f_phi = -d_phi + p.M * p.r * p.l * theta_dot**2 * np.sin(theta)", "f_phi = -d_phi",
      "the unicycle's centripetal term M r l θ̇² sin θ dropped from the wheel equation",
      "tests/test_unicycle_model.py"),
    m("unicycle-friction-coefficient", "uact_gym/models/unicycle.py",
      "rolling = p.mu_phi * phi_dot + p.c_phi * smooth_sign(phi_dot)",
      "rolling = p.mu_theta * phi_dot + p.c_phi * smooth_sign(phi_dot)",
      "rolling friction uses the bearing's viscous coefficient μ_θ instead of μ_φ",
      "tests/test_unicycle_friction.py"),
    m("unicycle-bearing-reaction-sign", "uact_gym/models/unicycle.py",
      "rolling = rolling - bearing", "rolling = rolling + bearing",
      "the bearing friction's reaction on the wheel with the wrong sign",
      "tests/test_unicycle_model.py", k="bearing"),
    m("cart-pendulum-gravity-sign", "uact_gym/models/cart_pendulum.py",
      "-p.m * p.g * p.l * sin])", "p.m * p.g * p.l * sin])",
      "the cart-pendulum's gravity term with a flipped sign",
      "tests/test_cart_pendulum_model.py"),
    m("cart-pendulum-mass-missing-l", "uact_gym/models/cart_pendulum.py",
      "out[self._pend, self._pend] = p.m * p.l * p.l", "out[self._pend, self._pend] = p.m * p.l",
      "the pendulum's m l² entry of the mass matrix missing a factor l (invisible with l = 1)",
      "tests/test_orbits_transverse.py", k="reduced_coefficients"),
    m("heavy-top-gravity-sign", "uact_gym/models/heavy_top.py",
      "+ p.Mgh * np.cross(gamma, CHI)", "- p.Mgh * np.cross(gamma, CHI)",
      "the heavy top's gravity torque Mgh Γ × χ with a flipped sign",
      "tests/test_heavy_top_model.py"),
    m("diver-gravity-dropped", "uact_gym/models/diver.py",
      "m * g - (w1 * v1 * c1 + w2 * v2 * c2 + w3 * v3 * c3),", "0.0 * m * g - (w1 * v1 * c1 + w2 * v2 * c2 + w3 * v3 * c3),",
      "gravity dropped from the diver model's bias",
      "tests/test_diver_model.py tests/test_diver_sim.py"),
    m("spherical-coriolis-factor", "uact_gym/models/spherical_pendulum.py",
      "-ml * c2 * (2.0 * p.l * e1d * e2d * s2 + p.g * s1),", "-ml * c2 * (p.l * e1d * e2d * s2 + p.g * s1),",
      "the spherical pendulum's Coriolis term 2 l ε̇₁ε̇₂ sin ε₂ missing its factor 2",
      "tests/test_spherical_pendulum_model.py"),
    m("reduced-dynamics-coriolis-dropped", "uact_gym/models/orbits.py",
      "passive_rows @ (coriolis + mass @ ddphi)", "passive_rows @ (mass @ ddphi)",
      "β of the reduced dynamics α θ̈ + β θ̇² + γ = 0 without the Coriolis part",
      "tests/test_orbits_transverse.py tests/test_reduced_dynamics.py"),
    m("double-pendulum-reference-rate", "uact_gym/models/double_pendulum.py",
      "A * frequency * np.cos(arg)", "A * np.cos(arg)",
      "the double pendulum's reference rate θ̇_d missing its factor Ω",
      "tests/test_observation_layouts.py", k="DoublePendulum"),
    m("diver-profile-rate-factor", "uact_gym/models/diver.py",
      "rate, curvature = s * s, 2.0 * w * s * c,", "rate, curvature = s * s, w * s * c,",
      "the diver's profile rate φ̇_d missing its factor 2",
      "tests/test_observation_layouts.py", k="Diver"),
    m("two-k-pi-timing-2pct", "uact_gym/models/two_k_pi.py",
      "self.T = math.sqrt(-(self.r / self.g) * d2.imag)", "self.T = 1.02 * math.sqrt(-(self.r / self.g) * d2.imag)",
      "the 2kπ swing-up duration T 2 % long",
      "tests/test_two_k_pi_model.py"),
    m("g-9.8-double-pendulum", "uact_gym/models/double_pendulum.py",
      "    g: float = 9.81\n", "    g: float = 9.8\n",
      "g = 9.8 instead of 9.81 in one system's defaults",
      "tests/test_default_params.py"),
    m("unicycle-default-wheel-mass", "uact_gym/models/unicycle.py",
      "    m: float = 2.0\n", "    m: float = 2.5\n",
      "a wrong default (the unicycle's wheel mass)",
      "tests/test_default_params.py"),
    m("param-message-unnamed", "uact_gym/models/_params.py",
      'raise ValueError(f"parameter {name!r} must be finite, got {value!r}")',
      'raise ValueError(f"parameter must be finite, got {value!r}")',
      "a non-finite parameter's error no longer names it",
      "tests/test_env_api.py", k="bad_physical_parameter"),
    # ------------------------------------------------------------------ envs (physics, observations)
    m("unicycle-inertias-swapped", "uact_gym/envs/unicycle.py",
      "self.wheel = pymunk.Body(p.m, p.I_m)", "self.wheel = pymunk.Body(p.m, p.I_M)",
      "the unicycle's wheel and body inertias swapped in pymunk",
      "tests/test_unicycle_sim.py",
      more=(("self.body = pymunk.Body(p.M, p.I_M)", "self.body = pymunk.Body(p.M, p.I_m)"),)),
    m("unicycle-torque-5pct", "uact_gym/envs/unicycle.py",
      "_set_torque(wheel, torque + d_phi)", "_set_torque(wheel, 1.05 * torque + d_phi)",
      "the motor torque on the wheel 5 % too large",
      "tests/test_unicycle_sim.py"),
    m("unicycle-env-bearing-friction-10pct", "uact_gym/envs/unicycle.py",
      "_set_torque(body, d_theta - torque)", "_set_torque(body, 0.9 * d_theta - torque)",
      "the simulator applies 90 % of the bearing friction",
      "tests/test_unicycle_friction.py"),
    m("pymunk-one-substep-fewer", "uact_gym/envs/pymunk_base.py",
      """        for _ in range(self.substeps):
            apply_forces(held)
            step(dt)""", """        for _ in range(self.substeps - 1):
            apply_forces(held)
            step(dt)""",
      "pymunk envs take one physics substep fewer per control period",
      "tests/test_unicycle_sim.py tests/test_double_pendulum.py"),
    m("pymunk-held-torques-one-substep-fewer", "uact_gym/envs/pymunk_base.py",
      "_step_held_torques(handle, dt, self.substeps, held)", "_step_held_torques(handle, dt, self.substeps - 1, held)",
      "the link envs (held torques) take one physics substep fewer per control period",
      "tests/test_double_pendulum.py tests/test_diver_sim.py"),
    m("pymunk-held-torques-third-body-skipped", "uact_gym/envs/pymunk_base.py",
      """            _set_body_torque(body2, torque2)
            _set_body_torque(body3, torque3)""", """            _set_body_torque(body2, torque2)""",
      "the three-body substep loop (the diver) drops the third body's torque",
      "tests/test_diver_sim.py tests/test_fast_paths.py"),
    m("mujoco-one-step-fewer", "uact_gym/envs/mujoco_base.py",
      "mujoco.mj_step(self.model, self.data, self.frame_skip)", "mujoco.mj_step(self.model, self.data, self.frame_skip - 1)",
      "MuJoCo envs take one physics step fewer per control period",
      "tests/test_heavy_top_sim.py tests/test_spherical_pendulum_sim.py"),
    m("truncation-one-step-late", "uact_gym/envs/base.py",
      "and steps >= self.max_episode_steps", "and steps > self.max_episode_steps",
      "the env's own truncation one step after max_episode_steps",
      "tests/test_env_inputs.py", k="one_limit"),
    m("unicycle-schedule-one-step-late", "uact_gym/models/unicycle.py",
      "if time >= start - 1e-12:", "if time > start + 1e-12:",
      "a speed-schedule entry takes effect one step after its time",
      "tests/test_observation_layouts.py", k="Unicycle"),
    m("two-k-pi-servo-gain-20pct", "uact_gym/models/two_k_pi.py",
      "return joint_inertias(params) / params.speed_loop_time",
      "return joint_inertias(params) / (1.2 * params.speed_loop_time)",
      "the 2kπ velocity servos 20 % slower than the 66 ms speed loop",
      "tests/test_two_k_pi_sim.py", k="speed_loop"),
    m("double-pendulum-track-obs-swapped", "uact_gym/envs/double_pendulum.py",
      "cached = self._reference_cache = (self.time, task, (*theta_d.tolist(), *theta_d_dot.tolist()))",
      "cached = self._reference_cache = (self.time, task, (*theta_d.tolist()[::-1], *theta_d_dot.tolist()))",
      "the double pendulum's two reference angles swapped in the observation (task track)",
      "tests/test_observation_layouts.py", k="DoublePendulum"),
    m("diver-obs-reference-order", "uact_gym/envs/diver.py",
      "obs = [self.time, *x[2:5], *x[7:10], *phi_d, *phi_d_dot]",
      "obs = [self.time, *x[2:5], *x[7:10], *phi_d_dot, *phi_d]",
      "the diver's reference angles and rates swapped in the observation",
      "tests/test_observation_layouts.py", k="Diver"),
    m("unicycle-obs-ignores-schedule", "uact_gym/envs/unicycle.py",
      "return np.array([theta, theta_dot, phi_dot, self.task.commanded_speed(self.time)], dtype=np.float32)",
      "return np.array([theta, theta_dot, phi_dot, self.task.initial_command], dtype=np.float32)",
      "the unicycle observes the constant command, not the speed schedule's",
      "tests/test_observation_layouts.py", k="Unicycle"),
    m("heavy-top-obs-gamma-reversed", "uact_gym/envs/heavy_top.py",
      "np.concatenate([state[model.OMEGA], self._gamma(state), state[model.ROTOR_RATE]])",
      "np.concatenate([state[model.OMEGA], self._gamma(state)[::-1], state[model.ROTOR_RATE]])",
      "the heavy top's vertical Γ observed in reverse component order",
      "tests/test_observation_layouts.py", k="HeavyTop"),
    m("two-k-pi-obs-udot-reversed", "uact_gym/envs/two_k_pi.py",
      "u0, u1, u2, d0, d1, d2, self.time)", "u0, u1, u2, d2, d1, d0, self.time)",
      "2kπ's pendulum rate u̇ observed in reverse component order",
      "tests/test_observation_layouts.py", k="2kPi"),
    m("two-k-pi-on-target-tilt-toward-minus-k", "uact_gym/envs/two_k_pi.py",
      "angle = kin.tilt if sign == 1.0 else", "angle = kin.tilt if sign else",
      "2kπ's success test measures the angle from upright also when the cycle's target is hanging",
      "tests/test_fast_paths.py", k="on_target"),
    m("action-band-widest-high", "uact_gym/envs/base.py",
      "band_low, band_high = float(low.max()), float(high.min())",
      "band_low, band_high = float(low.max()), float(high.max())",
      "the action check's unclipped band reaches the largest upper bound, not the smallest (a component past its own bound passes unclipped)",
      "tests/test_fast_paths.py", k="action_check"),
    m("action-band-kept-at-a-zero-bound", "uact_gym/envs/base.py",
      "if not band_low < 0.0 < band_high:", "if not band_low <= 0.0 <= band_high:",
      "the action check's unclipped band kept where a bound is zero (a signed zero's clip taken for granted)",
      "tests/test_fast_paths.py", k="action_check"),
    m("spherical-failure-x2-ignored", "uact_gym/envs/spherical_pendulum.py",
      "if abs(x1) > task.arena_half_size or abs(x2) > task.arena_half_size:", "if abs(x1) > task.arena_half_size:",
      "the spherical pendulum's arena test forgets the puck's y position",
      "tests/test_fast_paths.py", k="spherical_pendulum_tilt"),
    m("hermite-slope-constant", "uact_gym/models/orbits.py",
      "(3.0 * f2 - 4.0 * f + 1.0) * d[i]", "(3.0 * f2 - 4.0 * f + 2.0) * d[i]",
      "the Hermite interpolant's slope with a wrong constant in the first derivative basis",
      "tests/test_fast_paths.py", k="hermite"),
    # ------------------------------------------------------------------ baselines
    m("transverse-feedback-sign", "uact_gym/baselines/transverse.py",
      "self.gain(tau) @ x)", "-self.gain(tau) @ x)",
      "the transverse-linearization feedback v = K x⊥ with a flipped sign",
      "tests/test_cart_pendulum_controller.py"),
    m("computed-torque-damping-sign", "uact_gym/baselines/computed_torque.py",
      "return qdd_d - 2.0 * zeta * omega * (np.asarray(qd_a) - qd_d)",
      "return qdd_d + 2.0 * zeta * omega * (np.asarray(qd_a) - qd_d)",
      "computed torque's derivative gain with a flipped sign",
      "tests/test_double_pendulum.py tests/test_diver_controller.py"),
    m("heavy-top-controller-gravity-sign", "uact_gym/baselines/controlled_lagrangian.py",
      "+ p.J2 * w3 * r2 + p.Mgh * g2", "+ p.J2 * w3 * r2 - p.Mgh * g2",
      "the controlled-Lagrangian law's f₁ with the gravity term's sign flipped",
      "tests/test_heavy_top_controller.py"),
    m("sliding-surface-sign", "uact_gym/baselines/sliding_mode.py",
      "s_total = s_theta + self.alpha * s_phi", "s_total = s_theta - self.alpha * s_phi",
      "the unicycle's total sliding surface S_T = S_TH − α S_PH",
      "tests/test_unicycle_controller.py"),
    m("sliding-alpha-bound-1pct", "uact_gym/baselines/sliding_mode.py",
      "if not 0.0 < alpha < alpha_max:", "if not 0.0 < alpha < 1.01 * alpha_max:",
      "the zero-dynamics bound on α accepts 1 % beyond it",
      "tests/test_unicycle_controller.py", k="alpha"),
    m("two-k-pi-tau2-20pct", "uact_gym/baselines/flatness_tracking.py",
      "PAPER_TAU2 = 0.225", "PAPER_TAU2 = 0.270",
      "the 2kπ controller's τ₂ 20 % off the paper's 225 ms",
      "tests/test_two_k_pi_reference_law.py"),
    m("two-k-pi-tau3-in-lambda2", "uact_gym/baselines/flatness_tracking.py",
      "self._pos_gain = -abs_sd / self.tau_s[2]", "self._pos_gain = -abs_sd / (1.2 * self.tau_s[2])",
      "the 2kπ position time constant τ₃ 20 % short in the law",
      "tests/test_two_k_pi_reference_law.py"),
    m("two-k-pi-speed-loop-20pct-in-law", "uact_gym/baselines/flatness_tracking.py",
      "self.eps = params.speed_loop_time", "self.eps = 1.2 * params.speed_loop_time",
      "the 2kπ controller's model of the speed loop ε 20 % off the robot's 66 ms",
      "tests/test_two_k_pi_reference_law.py"),
    m("two-k-pi-reference-one-step-ahead", "uact_gym/baselines/flatness_tracking.py",
      "k = min(max(int(round(o[self._t] / dt)), 0), self._n - 1)",
      "k = min(max(int(round(o[self._t] / dt)) + 1, 0), self._n - 1)",
      "the 2kπ controller reads its reference one step ahead",
      "tests/test_two_k_pi_reference_law.py"),
    # ------------------------------------------------------------------ wrappers
    m("action-noise-ignores-std", "uact_gym/wrappers/perturbations.py",
      "self.std = fraction * env.action_space.high.astype(np.float64)",
      "self.std = 0.05 * env.action_space.high.astype(np.float64)",
      "ActionNoise ignores its std argument (uses 5 % of the bound)",
      "tests/test_perturbation_strengths.py", k="action_noise"),
    m("observation-noise-components-reversed", "uact_gym/wrappers/perturbations.py",
      "self.rng.normal(0.0, 1.0, obs.shape) * self.std)", "self.rng.normal(0.0, 1.0, obs.shape) * self.std[::-1])",
      "ObservationNoise applies the per-component stds to the wrong components",
      "tests/test_perturbation_strengths.py", k="observation_noise"),
    m("action-delay-one-extra", "uact_gym/wrappers/perturbations.py",
      "self._queue, self._zeros_due = deque(), self.delay", "self._queue, self._zeros_due = deque(), self.delay + 1",
      "ActionDelay one period longer than requested",
      "tests/test_perturbation_strengths.py", k="delay"),
    m("random-pushes-double-rate", "uact_gym/wrappers/perturbations.py",
      "self.rng.random() < self.rate * base.control_period", "self.rng.random() < 2.0 * self.rate * base.control_period",
      "RandomPushes at twice the requested rate",
      "tests/test_perturbation_strengths.py", k="pushes"),
    m("random-pushes-half-magnitude", "uact_gym/wrappers/perturbations.py",
      "impulse = self.magnitude * np.array([np.cos(angle), np.sin(angle), 0.0])",
      "impulse = 0.5 * self.magnitude * np.array([np.cos(angle), np.sin(angle), 0.0])",
      "RandomPushes delivers half the requested impulse (spatial envs)",
      "tests/test_perturbation_strengths.py", k="pushes"),
    m("randomize-params-range-halved", "uact_gym/wrappers/perturbations.py",
      "getattr(nominal, name) * self.rng.uniform(lo, hi)", "getattr(nominal, name) * self.rng.uniform(lo, (lo + hi) / 2)",
      "RandomizeParams draws from the lower half of the range only",
      "tests/test_perturbation_strengths.py", k="randomize"),
    # ------------------------------------------------------------------ evaluation
    m("sweep-case-folded-name", "uact_gym/evaluation/sweep.py",
      "return {\"params\": {self.name: getattr(nominal_params, self.name) * value}}",
      "return {\"params\": {self.name.lower(): getattr(nominal_params, self.name.lower()) * value}}",
      "a parameter sweep scales the case-folded name (M -> the wheel mass m)",
      "tests/test_sweeps_match_direct_runs.py", k="parameter_sweep"),
    m("sweep-delay-off-by-one", "uact_gym/evaluation/sweep.py",
      "ActionDelay(env, steps=int(value))", "ActionDelay(env, steps=int(value) + 1)",
      "a delay sweep runs each value one period longer",
      "tests/test_sweeps_match_direct_runs.py", k="perturbation_sweep"),
    m("evaluate-seeds-skip", "uact_gym/evaluation/cli.py",
      "return list(range(self.seed, self.seed + self.episodes))",
      "return list(range(self.seed, self.seed + 2 * self.episodes, 2))",
      "uact-eval's episode i runs seed SEED + 2i instead of SEED + i",
      "tests/test_cli.py", k="writes_results"),
    m("evaluate-reference-seeds-skip", "uact_gym/evaluation/cli.py",
      "run_episode(env, policy, seed=seed + i,", "run_episode(env, policy, seed=seed + 2 * i,",
      "the serial reference cli.evaluate runs seed SEED + 2i instead of SEED + i",
      "tests/test_sweeps_match_direct_runs.py", k="parameter_sweep"),
    m("mujoco-impulse-overwrites-push", "uact_gym/envs/mujoco_base.py",
      "else rows[body] + impulse / self.timestep", "else impulse / self.timestep",
      "an impulse during an active push replaces it on the MuJoCo force row instead of adding",
      "tests/test_disturbances.py"),
    m("summary-max-is-mean", "uact_gym/evaluation/summary.py",
      '"max": np.nanmax,', '"max": np.nanmean,',
      "the evaluator's 'max' reduction computes a mean",
      "tests/test_summary_reductions.py"),
    m("summary-sample-std", "uact_gym/evaluation/summary.py",
      "float(np.nanstd(array)))", "float(np.nanstd(array, ddof=1)))",
      "the aggregate's spread with the sample instead of the population std",
      "tests/test_summary_reductions.py"),
    m("success-from-first-step", "uact_gym/evaluation/rollout.py",
      "    obs, info = env.reset(seed=seed, options=reset_options)\n",
      "    obs, info = env.reset(seed=seed, options=reset_options)\n    first_success = bool(info.get(\"is_success\", False))\n",
      "an episode's success read at its first step instead of its last",
      "tests/test_cli.py", k="writes_results",
      more=(("success=bool(info.get(\"is_success\", False)),", "success=first_success,"),)),
    # ------------------------------------------------------------------ training
    m("train-linear-schedule-reversed", "train/train.py",
      "return lambda progress_remaining: progress_remaining * initial",
      "return lambda progress_remaining: (1.0 - progress_remaining) * initial",
      "lin_<x> schedules rise from 0 to x instead of falling from x to 0",
      "tests/test_train_config.py"),
    m("train-run-keys-leak", "train/train.py",
      "algo_kwargs = {k: v for k, v in entry.items() if k not in RUN_KEYS}",
      "algo_kwargs = {k: v for k, v in entry.items() if k != \"n_timesteps\"}",
      "run settings (n_envs, env_kwargs, ...) leak into the algorithm's kwargs",
      "tests/test_train_config.py"),
    m("train-wrapper-kwargs-dropped", "train/train.py",
      "env = cls(env, **kwargs)", "env = cls(env)",
      "an env_wrapper entry applied without its kwargs",
      "tests/test_train_config.py"),
    m("train-schedule-zero-accepted", "train/train.py",
      "        if value < 1:\n            parser.error(f\"{flag} must be at least 1",
      "        if value < 0:\n            parser.error(f\"{flag} must be at least 1",
      "an evaluation or checkpoint schedule of 0 accepted (SB3 then evaluates at every step)",
      "tests/test_train_config.py", k="schedule_below_one"),
    m("two-k-pi-distance-term-dropped", "uact_gym/envs/two_k_pi.py",
      "math.sqrt(S0 * S0 + S1 * S1 + S2 * S2)", "math.sqrt(S0 * S0 + S1 * S1)",
      "2kπ's |S − O| without its vertical component",
      "tests/test_fast_paths.py", k="state_kinematics"),
    m("behaviour-ending-ignores-failure", "train/behaviour.py",
      'episodes[-1]["ended"] = episode.failure or ("success" if episode.success else "time")',
      'episodes[-1]["ended"] = "success" if episode.success else "time"',
      "behaviour.py reports a failed episode as one that ran out of time",
      "tests/test_behaviour.py", k="orbit_env"),
    m("variant-entropy-target-dropped", "train/hyperparams/entropy_zero/sac.yml",
      "  target_entropy: 0.0\n", "",
      "the entropy-target SAC entry loses its target and silently trains SB3's -dim(A)",
      "tests/test_training.py tests/test_train_config.py", k="named_entry or entropy_zero"),
    m("bench-subproc-unregistered", "benchmarks/bench_envs.py",
      'make_vec_env(f"uact_gym:{env_id}"', "make_vec_env(env_id",
      "the benchmark's SubprocVecEnv workers make an id nobody registered in them",
      "tests/test_bench_envs.py", k="trainer_view"),
    m("2kpi-cardan-range-reads-alpha", "uact_gym/envs/two_k_pi.py",
      "abs(kin.x[4]) >= cardan_range", "abs(kin.x[3]) >= cardan_range",
      "2kPi's Cardan range tests the first Cardan angle alpha instead of beta, the one at gimbal lock",
      "tests/test_two_k_pi_cardan.py"),
    m("2kpi-v2-without-its-range", "uact_gym/systems.py",
      '_TWO_K_PI_V1 + (("cardan_range", math.radians(80.0)),)', "_TWO_K_PI_V1",
      "2kPi-v2 registered without the Cardan range it exists for (v1 again)",
      "tests/test_two_k_pi_cardan.py", k="v2"),
)


# ---------------------------------------------------------------------- machinery
def repository_files() -> list[str]:
    """Tracked files and untracked ones git does not ignore (others' work in progress too)."""
    out = []
    for extra in ([], ["--others", "--exclude-standard"]):
        listing = subprocess.run(["git", "ls-files", "-z", *extra], cwd=ROOT, check=True, capture_output=True).stdout
        out += [p for p in listing.decode().split("\0") if p]
    return out


def make_copy() -> Path:
    copy = Path(tempfile.mkdtemp(prefix="uact-mutation-"))
    for rel in repository_files():
        source = ROOT / rel
        if source.is_file():
            target = copy / rel
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, target)
    return copy


def run_env(copy: Path) -> dict[str, str]:
    env = dict(os.environ, PYTHONPATH=str(copy), PYTHONDONTWRITEBYTECODE="1", MPLBACKEND="Agg",
               OMP_NUM_THREADS="1", MKL_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    env.pop("PYTEST_ADDOPTS", None)
    return env


def check_import_path(copy: Path) -> None:
    result = subprocess.run([sys.executable, "-c", "import uact_gym; print(uact_gym.__file__)"], cwd=copy,
                            env=run_env(copy), capture_output=True, text=True, check=True)
    imported = Path(result.stdout.strip()).resolve()
    if copy.resolve() not in imported.parents:
        raise SystemExit(f"mutation_check: the copy's uact_gym is not the one imported ({imported}); aborting")


def snippet_problems(root: Path, mutations) -> list[str]:
    """Every edit's original must occur exactly once in its file (else the list is stale)."""
    problems = []
    for mut in mutations:
        path = root / mut.path
        if not path.is_file():
            problems.append(f"{mut.name}: file {mut.path} not found")
            continue
        text = path.read_text()
        for original, mutated in mut.edits:
            count = text.count(original)
            if count != 1:
                problems.append(f"{mut.name}: snippet found {count} times in {mut.path}: {original.strip()!r}")
            if original == mutated:
                problems.append(f"{mut.name}: mutated snippet equals the original")
        for test in mut.tests:
            if not (root / test).is_file():
                problems.append(f"{mut.name}: test file {test} not found")
    return problems


def run_tests(copy: Path, selection, timeout: float) -> tuple[str, float, str]:
    """('pass' | 'fail' | 'broken' | 'timeout' | 'error', seconds, last lines of output)."""
    tests, k = selection
    command = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *tests]
    if k:
        command += ["-k", k]
    start = time.perf_counter()
    try:
        result = subprocess.run(command, cwd=copy, env=run_env(copy), capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return "timeout", time.perf_counter() - start, ""
    seconds = time.perf_counter() - start
    tail = "\n".join((result.stdout + result.stderr).strip().splitlines()[-3:])
    # pytest: 0 all passed, 1 some failed, 2 interrupted (e.g. an import error the mutation
    # caused: the tests did not pass), 5 nothing collected (a stale selection)
    status = {0: "pass", 1: "fail", 2: "broken"}.get(result.returncode, "error")
    return status, seconds, tail


def apply(copy: Path, mut: Mutation) -> str:
    path = copy / mut.path
    original_text = path.read_text()
    text = original_text
    for original, mutated in mut.edits:
        text = text.replace(original, mutated, 1)
    path.write_text(text)
    return original_text


def parse_args(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--list", action="store_true", help="print the mutations and their tests, run nothing")
    parser.add_argument("--check", action="store_true", help="only check that every snippet is found once")
    parser.add_argument("--only", action="append", default=[], metavar="NAME",
                        help="run only this mutation (repeatable; comma-separated names too)")
    parser.add_argument("--timeout", type=float, default=600.0, help="seconds per test run (default 600)")
    parser.add_argument("--no-baseline", action="store_true", help="skip running the selections unmutated first")
    parser.add_argument("--verbose", action="store_true", help="print the end of each test run's output")
    return parser.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(argv)
    names = [n for item in args.only for n in item.split(",") if n]
    known = {mut.name for mut in MUTATIONS}
    if len(known) != len(MUTATIONS):
        raise SystemExit("mutation_check: duplicate mutation names")
    unknown = sorted(set(names) - known)
    if unknown:
        print(f"mutation_check: unknown mutation(s) {unknown}; see --list", file=sys.stderr)
        return 2
    selected = [mut for mut in MUTATIONS if not names or mut.name in names]
    if args.list:
        for mut in selected:
            where = " ".join(mut.tests) + (f" -k {mut.k!r}" if mut.k else "")
            print(f"{mut.name:40s} {mut.path}\n    {mut.description}\n    tests: {where}")
        print(f"{len(selected)} mutations")
        return 0
    problems = snippet_problems(ROOT, MUTATIONS)  # all of them, so the list is kept in step
    if problems:
        print("mutation_check: the catalogue does not match the code:\n  " + "\n  ".join(problems), file=sys.stderr)
        return 2
    if args.check:
        print(f"all {len(MUTATIONS)} mutations' snippets found exactly once")
        return 0

    copy = make_copy()
    try:
        check_import_path(copy)
        broken: dict = {}
        if not args.no_baseline:
            for selection in dict.fromkeys(mut.selection for mut in selected):
                status, seconds, tail = run_tests(copy, selection, args.timeout)
                label = " ".join(selection[0]) + (f" -k {selection[1]}" if selection[1] else "")
                print(f"baseline  {status:8s} {seconds:6.1f} s  {label}", flush=True)
                if status != "pass":
                    broken[selection] = status
                    print("    " + tail.replace("\n", "\n    "), flush=True)
        results = []
        for mut in selected:
            if mut.selection in broken:
                results.append((mut, "invalid", 0.0))
                print(f"{'invalid':9s} {0.0:6.1f} s  {mut.name}: its tests fail unmutated", flush=True)
                continue
            original_text = apply(copy, mut)
            try:
                status, seconds, tail = run_tests(copy, mut.selection, args.timeout)
            finally:
                (copy / mut.path).write_text(original_text)
            verdict = {"fail": "killed", "broken": "killed", "timeout": "killed", "pass": "SURVIVED",
                       "error": "error"}[status]
            results.append((mut, verdict, seconds))
            note = {"timeout": " (timeout)", "broken": " (the tests could not run: import or collection error)"}
            print(f"{verdict:9s} {seconds:6.1f} s  {mut.name}: {mut.description}{note.get(status, '')}", flush=True)
            if verdict == "error" or args.verbose:
                print("    " + tail.replace("\n", "\n    "), flush=True)
    finally:
        shutil.rmtree(copy, ignore_errors=True)

    killed = sum(verdict == "killed" for _, verdict, _ in results)
    print(f"\n{'mutation':42s} {'result':9s} {'s':>6s}")
    for mut, verdict, seconds in results:
        print(f"{mut.name:42s} {verdict:9s} {seconds:6.1f}")
    print(f"\nkilled {killed} of {len(results)} ({100.0 * killed / max(len(results), 1):.0f} %)")
    return 0 if killed == len(results) else 1


if __name__ == "__main__":
    sys.exit(main())
