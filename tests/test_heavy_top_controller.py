"""The Chang–Marsden controlled-Lagrangian controller on the heavy top: the matching, the
energy-Casimir function E_Φ and the results of ``docs/reference/heavy_top.md`` (the spec) in the MuJoCo env."""

import warnings

import numpy as np
import pytest

from uact_gym.models.interface import ControlSpec

from uact_gym import baselines
from uact_gym.baselines.controlled_lagrangian import (HeavyTopControlledLagrangian, gain_conditions,
                                                      make_heavy_top_controller)
from uact_gym.envs.heavy_top import HeavyTopEnv
from uact_gym.models import heavy_top as model
from uact_gym.evaluation.rollout import run_episode

#: the spins (rad/s) at which the spec states all the conditions hold for its gains
SPEC_SPINS = (0.0, 2.98, 6.05)


def _observation(z):
    """Reduced state [Ω, Γ, θ̇] -> the env's observation layout (identical here)."""
    return np.asarray(z, dtype=np.float64)


def _random_reduced_state(rng, spin=3.0):
    gamma = model.gamma_from_quaternion(model.tilt_quaternion(rng.uniform(0, 0.5), rng.uniform(0, 2 * np.pi)))
    return np.concatenate([rng.normal(size=3) * 0.5 + [0, 0, spin], gamma, rng.normal(size=2) * 10])


def _shaped_energy(controller, z, spin):
    return controller.shaped_energy(_observation(z), spin)


@pytest.fixture(scope="module")
def controller():
    return HeavyTopControlledLagrangian(model.Params(), action_bound=2.0)  # act() does not clip


def test_law_gives_the_matched_closed_loop(controller):
    """With the law, the plant's equations become Ω̇ᵢ = (fᵢ − uᵢ^diss/ρᵢ)/(λᵢ − Jᵢ/ρᵢ) and
    d𝒥ᵢ/dt = uᵢ^diss: the controlled Euler–Poincaré equations of l_τσρ (eqs. 17–20)."""
    p, rho, eps, c = controller.params, controller.rho, controller.eps, controller.c
    lam, J = np.array([p.lambda1, p.lambda2]), np.array([p.J1, p.J2])
    rng = np.random.default_rng(0)
    for _ in range(10):
        z = _random_reduced_state(rng)
        u = controller.act(_observation(z))
        omega_dot, rotor_acc = model.accelerations(p, z[0:3], z[3:6], z[6:8], u)
        f = model.momentum_rate(p, z[0:3], z[3:6], z[6:8])
        cm = model.controlled_momenta(p, z[0:3], z[6:8], rho)
        u_diss = c * (z[6:8] + cm / (eps * J))
        np.testing.assert_allclose(omega_dot[:2], (f[:2] - u_diss / rho) / (lam - J / rho), rtol=1e-9)
        cm_rate = J * omega_dot[:2] + J * rho * rotor_acc
        np.testing.assert_allclose(cm_rate, u_diss, rtol=1e-9, atol=1e-12)


def test_shaped_energy_rate_is_the_dissipation_square(controller):
    """dE_Φ/dt along the closed loop = Σ cᵢ(θ̇ᵢ + 𝒥ᵢ/(εᵢJᵢ))² (eq. 28), by differentiating
    E_Φ numerically along the closed-loop vector field."""
    p, rho, eps, c = controller.params, controller.rho, controller.eps, controller.c
    J = np.array([p.J1, p.J2])
    rng = np.random.default_rng(1)
    for _ in range(10):
        z = _random_reduced_state(rng)
        spin = model.equilibrium_spin(p, z[0:3], z[3:6], z[6:8]) * rng.uniform(0.9, 1.1)  # any level set
        zdot = model.reduced_rhs(0.0, z, controller.act(_observation(z)), p)
        step = 1e-7
        rate = (_shaped_energy(controller, z + step * zdot, spin) - _shaped_energy(controller, z - step * zdot, spin)) / (2 * step)
        cm = model.controlled_momenta(p, z[0:3], z[6:8], rho)
        expected = float(np.sum(c * (z[6:8] + cm / (eps * J)) ** 2))
        # central difference of a quartic along a curve: O(step²) error, far below 1e-5
        assert rate == pytest.approx(expected, rel=1e-5)


def _hessian(fn, z0, step=1e-4):
    n = len(z0)
    eye = np.eye(n) * step
    return np.array([[(fn(z0 + eye[i] + eye[j]) - fn(z0 + eye[i] - eye[j]) - fn(z0 - eye[i] + eye[j])
                       + fn(z0 - eye[i] - eye[j])) / (4 * step * step) for j in range(n)] for i in range(n)])


@pytest.mark.parametrize("spin", SPEC_SPINS)
def test_upright_spinning_top_is_a_strict_maximum_of_shaped_energy(controller, spin):
    upright = np.array([0.0, 0.0, spin, 0.0, 0.0, 1.0, 0.0, 0.0])
    fn = lambda z: _shaped_energy(controller, z, spin)  # noqa: E731
    step = 1e-4
    gradient = [(fn(upright + step * e) - fn(upright - step * e)) / (2 * step) for e in np.eye(8)]
    assert np.abs(gradient).max() < 1e-6  # critical point (finite-difference error ~1e-8)
    eigenvalues = np.linalg.eigvalsh(_hessian(fn, upright))
    # smallest |eigenvalue| at 6.05 rad/s is ≈ 9e-6 J·s², the difference error ≪ 1e-7
    assert eigenvalues.max() < -1e-7


def test_eps_bound_is_where_the_maximum_is_lost(controller):
    """Past the largest spin the conditions admit, the second variation of E_Φ is indefinite."""
    spin = controller.supported_spin * 1.02
    assert gain_conditions(controller.params, controller.rho, controller.eps, spin)
    upright = np.array([0.0, 0.0, spin, 0.0, 0.0, 1.0, 0.0, 0.0])
    eigenvalues = np.linalg.eigvalsh(_hessian(lambda z: _shaped_energy(controller, z, spin), upright))
    assert eigenvalues.max() > 0.0


@pytest.mark.parametrize("spin", SPEC_SPINS)
def test_spec_gains_meet_the_conditions_at_the_spec_spins(controller, spin):
    assert gain_conditions(controller.params, controller.rho, controller.eps, spin) == []


def _closed_loop(env, controller, tilt, direction, spin):
    episode = run_episode(env, controller, seed=0, reset_options={"state": env.start_state(tilt, direction, spin)})
    info = {"is_success": episode.success, **({"failure": episode.failure} if episode.failure else {})}
    return episode.states, episode.actions, info


@pytest.mark.parametrize("tilt", [0.05, 0.2])
@pytest.mark.parametrize("spin_fraction", [0.0, 0.25, 0.5])
def test_controller_brings_top_upright_spinning_with_rotors_at_rest(tilt, spin_fraction):
    # the default 10 s episode: the slowest case (0.2 rad at the largest default spin,
    # 4.95 rad/s, whose slowest closed-loop mode decays at ≈ 1.15/s) reaches 1e-3 rad after
    # ≈ 4.5 s and ≈ 2e-6 rad by 10 s; the others are far below
    env = HeavyTopEnv(episode_time=10.0)
    controller = baselines.make(env)
    spin = spin_fraction * env.params.critical_spin
    states, actions, info = _closed_loop(env, controller, tilt, 1.0, spin)
    p = env.params
    omega0, gamma0, rates0 = states[0][model.OMEGA], model.gamma_from_quaternion(states[0][model.QUAT]), states[0][model.ROTOR_RATE]
    spin_e = model.equilibrium_spin(p, omega0, gamma0, rates0)
    final = states[-1]
    assert "failure" not in info and info["is_success"]
    np.testing.assert_allclose(model.gamma_from_quaternion(final[model.QUAT]), [0, 0, 1], atol=1e-5)
    np.testing.assert_allclose(final[model.OMEGA], [0, 0, spin_e], atol=1e-4)
    np.testing.assert_allclose(final[model.ROTOR_RATE], 0.0, atol=1e-3)
    # the spec's peak effort and rotor speeds scale with the tilt (≈ 0.7 N·m, 24 rad/s at 0.15 rad)
    assert np.abs(actions).max() < 6.0 * tilt
    assert np.abs(states[:, model.ROTOR_RATE]).max() < 200.0 * tilt


@pytest.mark.parametrize("spin", [0.0, 2.5, 4.9])
def test_shaped_energy_never_decreases_along_the_closed_loop(spin):
    """E_Φ on the MuJoCo states, with the action held for one physics step (1 ms)."""
    env = HeavyTopEnv(control_period=0.001, episode_time=3.0)
    controller = baselines.make(env)
    states, _, _ = _closed_loop(env, controller, 0.15, 1.0, spin)
    energies = np.array([_state_shaped_energy(controller, s, states[0]) for s in states])
    # the theorem is for continuous feedback; holding u for 1 ms costs E_Φ at most ≈ 5e-8 of
    # its rise per step (measured; it shrinks like the period⁴), so 1e-6 is the tolerance
    rise = energies.max() - energies[0]
    assert rise > 1e-3
    assert np.diff(energies).min() > -1e-6 * rise
    # E_Φ climbs towards, and never beyond, its maximum E_Φ(e) = ½Ī₃(Ω₃ᵉ)² + Mgh
    spin_e = _spin_e(env.params, states[0])
    peak = 0.5 * env.params.I3bar * spin_e ** 2 + env.params.Mgh
    assert energies.max() <= peak + 1e-9
    assert peak - energies[-1] < 1e-2 * (peak - energies[0])


def test_shaped_energy_decreases_are_sampling_effects_that_vanish_with_the_period():
    worst = []
    for period in (0.002, 0.001):
        env = HeavyTopEnv(control_period=period, episode_time=3.0)
        controller = baselines.make(env)
        states, _, _ = _closed_loop(env, controller, 0.15, 1.0, 2.5)
        energies = np.array([_state_shaped_energy(controller, s, states[0]) for s in states])
        worst.append(-np.diff(energies).min())
    # halving the hold time divides the worst decrease by ≈ 16 (period⁴); a real loss in the
    # law would not shrink like this
    assert worst[1] < worst[0] / 8


def _spin_e(p, state):
    return model.equilibrium_spin(p, state[model.OMEGA], model.gamma_from_quaternion(state[model.QUAT]),
                                  state[model.ROTOR_RATE])


def _state_shaped_energy(controller, state, start):
    p = controller.params
    return model.shaped_energy(p, state[model.OMEGA], model.gamma_from_quaternion(state[model.QUAT]),
                               state[model.ROTOR_RATE], spin=_spin_e(p, start), rho=controller.rho,
                               eps=controller.eps, a1=controller.a1, a2=controller.a2)


@pytest.mark.parametrize(
    "overrides, match",
    [
        ({"rho": 0.2}, "rho1"),  # ρ > J/λ: positive closed-loop inertia
        ({"rho": (0.08, -0.01)}, "rho2"),
        ({"eps": 0.01}, "eps1"),
        ({"c": 0.0}, "c1"),
        ({"eps": -0.09}, "ε1"),  # below −ρ: fails at Ω₃ᵉ = 0
        ({"a1": -50.0}, "a1"),
    ],
)
def test_invalid_gains_raise_value_error(overrides, match):
    with pytest.raises(ValueError, match=match):
        HeavyTopControlledLagrangian(model.Params(), action_bound=2.0, **overrides)


def test_expected_spin_beyond_the_conditions_warns():
    """Built without an env, from (params, task, spec): a task whose spins exceed what the
    gains support warns."""
    task = model.Task(spin_fraction=0.8)  # up to 7.9 rad/s; the gains hold up to ≈ 6.5 rad/s
    spec = ControlSpec(model.observation_layout(task), -np.full(2, 2.0), np.full(2, 2.0), 0.01)
    with pytest.warns(UserWarning, match="Ω₃ᵉ"):
        make_heavy_top_controller(model.Params(), task, spec)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        make_heavy_top_controller(model.Params(), model.Task(), spec)  # default range: no warning


def test_controller_warns_at_an_observed_spin_outside_the_conditions(controller):
    fresh = HeavyTopControlledLagrangian(model.Params(), action_bound=2.0)
    obs = np.array([0.0, 0.0, 7.5, 0.0, 0.0, 1.0, 0.0, 0.0])
    with pytest.warns(UserWarning, match="outside"):
        fresh.act(obs)


def test_built_without_an_env_it_acts_as_the_env_made_one_and_reads_blocks_by_name():
    """From (Params, Task, ControlSpec) alone the controller gives the env-made one's
    torques; with the layout's blocks in another order (and the observation permuted to
    match) the same torques again, so no entry is read by its position."""
    import gymnasium as gym

    from uact_gym import baselines
    from uact_gym.models.interface import ObservationLayout

    env = gym.make("UAct/HeavyTop-v1")
    base = env.unwrapped
    made = baselines.make(env)
    alone = make_heavy_top_controller(model.Params(), model.Task(), baselines.control_spec(env))
    layout = base.observation_layout
    reordered = ObservationLayout(tuple(reversed(layout.blocks)))
    permuted = make_heavy_top_controller(model.Params(), model.Task(), ControlSpec(
        reordered, base.action_space.low, base.action_space.high, base.control_period))
    order = np.concatenate([np.arange(layout.size)[layout.slice(b.name)] for b in reordered.blocks])
    obs, _ = env.reset(seed=4)
    for step in range(50):
        action = made.predict(obs, episode_start=step == 0)[0]
        np.testing.assert_array_equal(alone.predict(obs, episode_start=step == 0)[0], action)
        np.testing.assert_array_equal(permuted.predict(obs[order], episode_start=step == 0)[0], action)
        obs, *_ = env.step(action)
    assert np.any(np.abs(action) > 0)
