"""The envs' per-step fast paths give the same bits as the clear versions they stand in for
(the rollout fingerprints check whole episodes; these check many states, edge values included)."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from uact_gym.models import double_pendulum as dp


def _states(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    states = rng.uniform(-4.0, 4.0, size=(n, 4)) * rng.choice([1e-9, 1e-3, 1.0, 10.0], size=(n, 4))
    return np.vstack([states, np.zeros(4), [np.pi, -np.pi, 0.0, -0.0]])


@pytest.mark.parametrize("params", [dp.Params(), dp.Params(l1=0.7, l2=1.3, m1=0.4, m2=2.5, g=9.0)])
def test_double_pendulum_energy_and_tip_height_are_the_clear_versions_bit_for_bit(params):
    for state in _states(500):
        q, qd = state[:2], state[2:]
        energy, tip_height = dp.energy_and_tip_height(q, qd, params)
        assert energy.hex() == dp.energy(q, qd, params).hex()
        assert tip_height.hex() == float(dp.elbow_and_tip(q, params)[1][1]).hex()


def test_double_pendulum_mass_matrix_gives_the_rods_kinetic_energy():
    """½ q̇ᵀ M(q) q̇ is the sum of the two rods' translational and rotational energies."""
    p = dp.Params(l1=0.7, l2=1.3, m1=0.4, m2=2.5)
    for state in _states(200, seed=1):
        q, qd = state[:2], state[2:]
        velocities, rates = dp.link_velocities(q, qd, p)
        rods = sum(0.5 * m * v @ v + 0.5 * inertia * w**2
                   for m, inertia, v, w in zip((p.m1, p.m2), p.inertias, velocities, rates))
        assert 0.5 * qd @ dp.mass_matrix(q, p) @ qd == pytest.approx(rods, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("reaction", [False, True])
def test_unicycle_friction_law_is_friction_torques_bit_for_bit(reaction):
    from uact_gym.models import unicycle as uni

    p = uni.Params(mu_theta=0.3, c_theta=0.2, mu_phi=0.05, c_phi=0.4, bearing_reaction=reaction)
    law = uni.friction_law(p)
    rng = np.random.default_rng(2)
    rates = rng.uniform(-5.0, 5.0, size=(500, 2)) * rng.choice([1e-6, 1e-3, 1.0], size=(500, 2))
    for theta_dot, phi_dot in [*rates.tolist(), (0.0, 0.0), (-0.0, 0.0), (1.0, 1.0)]:
        fast = law(theta_dot, phi_dot)
        clear = uni.friction_torques(p, theta_dot, phi_dot)
        assert [v.hex() for v in fast] == [float(v).hex() for v in clear]
    # and the law is friction: it opposes the bearing's relative rate
    assert law(1.0, 0.0)[0] > 0.0 > law(-1.0, 0.0)[0]


@pytest.mark.parametrize("n", [1, 2, 3, 5, 7, 8, 12])
def test_mean_square_is_numpys_mean_of_squares_bit_for_bit(n):
    from uact_gym.envs.orbit_task import mean_square

    rng = np.random.default_rng(n)
    for _ in range(2000):
        values = rng.uniform(-1.0, 1.0, size=n) * rng.choice([1e-8, 1e-3, 1.0, 3.0], size=n)
        assert mean_square(values).hex() == float(np.mean(values**2)).hex()
        scale = float(rng.choice([1.0, 0.7, 3.0, 150.0]))
        assert mean_square(values, scale).hex() == float(np.mean((values / scale) ** 2)).hex()
    assert mean_square(np.full(n, -0.5)) == 0.25
    assert mean_square(np.full(n, -0.5), 0.5) == 1.0


@pytest.mark.parametrize("env_id, kwargs", [("UAct/SphericalPendulum-v1", {}), ("UAct/CartPendulumSync-v1", {}),
                                            ("UAct/CartPendulumSync-v1", {"n_carts": 2, "amplitude": 0.15})])
def test_affine_transverse_coordinates_are_the_general_ones_bit_for_bit(env_id, kwargs):
    import gymnasium as gym

    import uact_gym  # noqa: F401

    env = gym.make(env_id, **kwargs)
    orbit = env.unwrapped.orbit
    rng = np.random.default_rng(3)
    size = 2 * orbit.n
    for state in rng.uniform(-0.5, 0.5, size=(300, size)) * rng.choice([1e-7, 1e-2, 1.0], size=(300, size)):
        fast = orbit._affine_transverse_coordinates(state)
        assert fast.tobytes() == orbit._transverse_coordinates(state).tobytes()
        assert fast.shape == (orbit.dim,)
    # on the orbit itself every coordinate vanishes (up to the tabulated invariant)
    for t in np.linspace(0.0, orbit.period, 7):
        assert np.allclose(orbit._affine_transverse_coordinates(orbit.state(t)), 0.0, atol=1e-6)
    env.close()


def test_space_stepper_is_space_step_bit_for_bit_and_defers_to_it_when_pymunk_has_work():
    import functools

    import pymunk

    from uact_gym.envs.pymunk_base import space_stepper

    def scene():
        space = pymunk.Space()
        space.gravity = (0.0, -9.81)
        body = pymunk.Body(1.0, 0.1)
        body.position, body.angular_velocity = (0.3, 1.0), 2.0
        space.add(body, pymunk.Circle(body, 0.1), pymunk.PivotJoint(space.static_body, body, (0.0, 1.0)))
        return space, body

    (plain, a), (fast, b) = scene(), scene()
    assert space_stepper(fast) == fast.step  # a body added since the last step: pymunk checks it
    for _ in range(200):
        plain.step(1e-3)
        space_stepper(fast)(1e-3)
    assert isinstance(space_stepper(fast), functools.partial)
    assert (tuple(a.position), tuple(a.velocity), a.angle) == (tuple(b.position), tuple(b.velocity), b.angle)
    fast.add_post_step_callback(lambda space, key: None, "key")
    assert space_stepper(fast) == fast.step
    fast.step(1e-3)
    fast.on_collision(1, 2)
    assert space_stepper(fast) == fast.step


@pytest.mark.parametrize("n_bodies", [1, 2, 3, 4])
def test_held_torque_substeps_are_body_torque_and_space_step_bit_for_bit(n_bodies):
    """pymunk_base._step_held_torques (the link envs' substep loop, unrolled for 2 and 3
    bodies) sets each torque before each step as ``body.torque = t; space.step(dt)`` does."""
    import pymunk

    from uact_gym.envs import pymunk_links as links
    from uact_gym.envs.pymunk_base import _step_held_torques, idle_space

    def chain():
        space = pymunk.Space()
        space.gravity = (0.0, -9.81)
        bodies, previous = [], space.static_body
        for i in range(n_bodies):
            body = links.add_rod(space, 1.0 + i, 0.1 + 0.05 * i, 1.0, 0.02, (0, 0, 0), 1)
            body.position, body.angle = (0.0, 0.5 + i), 0.1 * (i + 1)
            links.add_pivot(space, previous, body, (0.0, 0.5) if i else (0.0, 0.0), (0.0, -0.5))
            bodies.append(body)
            previous = body
        space.step(1e-3)  # pymunk's first step checks the new bodies
        return space, bodies

    (plain, clear), (fast, quick) = chain(), chain()
    rng = np.random.default_rng(n_bodies)
    for torques in rng.uniform(-50.0, 50.0, size=(100, n_bodies)).tolist():
        for _ in range(10):
            for body, torque in zip(clear, torques):
                body.torque = torque
            plain.step(1e-3)
        handle = idle_space(fast)
        assert handle is not None
        _step_held_torques(handle, 1e-3, 10, links.held_torques(links.body_handles(quick), torques))
    for a, b in zip(clear, quick):
        assert [*a.position, *a.velocity, a.angle, a.angular_velocity] == [*b.position, *b.velocity, b.angle, b.angular_velocity]
        assert (a.torque, b.torque) == (0.0, 0.0)  # Chipmunk cleared them after the last step


def test_double_pendulum_held_torques_are_the_models_body_torques_bit_for_bit():
    import gymnasium as gym

    import uact_gym  # noqa: F401

    env = gym.make("UAct/DoublePendulum-v0")
    env.reset(seed=0)
    base = env.unwrapped
    rng = np.random.default_rng(4)
    for action in rng.uniform(-150.0, 150.0, size=(300, 2)) * rng.choice([1e-9, 1e-3, 1.0], size=(300, 2)):
        held = [torque for _, torque in base._hold(action)]
        assert [t.hex() for t in held] == [float(t).hex() for t in dp.body_torques(action)]
    env.close()


def test_metrics_dict_computes_deferred_values_on_first_read_and_reads_as_a_plain_dict():
    import copy
    import json
    import pickle

    from uact_gym.envs.deferred import Deferred, Metrics

    calls = []

    def both(a, b):
        calls.append((a, b))
        return {"x": a + b, "y": a * b}

    def lazy():
        later = Deferred(both, 2.0, 3.0)
        return Metrics({"a": 1, "x": later, "y": later, "b": np.float64(4.0)})  # the env's raw values

    eager = {"a": 1.0, "x": 5.0, "y": 6.0, "b": 4.0}
    m = lazy()
    assert len(m) == 4 and list(m) == list(eager) and "y" in m and not calls  # keys cost nothing
    reads = [lambda m: m["x"], lambda m: m.get("y"), lambda m: list(m.values()), lambda m: list(m.items()),
             dict, lambda m: {**m}, lambda m: {0: 0} | m, lambda m: m | {}, repr, json.dumps,
             lambda m: pickle.loads(pickle.dumps(m)), lambda m: m == eager, lambda m: eager == m,
             lambda m: not m != eager]
    for read in reads:
        m, calls[:] = lazy(), []
        out = read(m)
        assert calls == [(2.0, 3.0)]  # one call fills every deferred value
        assert dict.__eq__(m, eager) and all(type(v) is float for v in dict.values(m))
        assert out is not False and "Deferred" not in repr(out)
    m = lazy()
    target = {}
    target.update(m)
    assert target == eager and type(pickle.loads(pickle.dumps(m))) is dict
    assert lazy() == lazy() and lazy() != {**eager, "a": 2.0}
    # copies (SB3's DummyVecEnv deep-copies each info) stay deferred and share one computation
    m, calls[:] = lazy(), []
    copies = [copy.copy(m), copy.deepcopy(m), m.copy(), copy.deepcopy({"metrics": m})["metrics"]]
    assert not calls and all(isinstance(c, Metrics) for c in copies)
    assert all(c == eager for c in copies) and m == eager and calls == [(2.0, 3.0)]


@pytest.mark.parametrize("env_id, kwargs", [
    ("UAct/DoublePendulum-v0", {"task": "track"}), ("UAct/CartPendulumSync-v0", {}), ("UAct/SphericalPendulum-v0", {}),
    ("UAct/Diver-v0", {}), ("UAct/HeavyTop-v0", {}), ("UAct/2kPi-v0", {}), ("UAct/2kPi-v0", {"task": "stabilize"}),
    ("UAct/CartPendulumSync-v1", {"n_carts": 12})])
def test_metrics_read_after_the_episode_are_those_read_at_each_step(env_id, kwargs):
    """Deferred metrics capture what they need at the step: read long after (later steps, a
    reset with other params) they are the values an eager read gave."""
    import gymnasium as gym

    import uact_gym  # noqa: F401

    def run(read_now: bool) -> list[dict]:
        env = gym.make(env_id, **kwargs)
        env.action_space.seed(5)
        infos = []
        for episode, params in enumerate((None, {"g": 9.5})):
            _, info = env.reset(seed=episode, options=None if params is None else {"params": params})
            infos.append(dict(info["metrics"]) if read_now else info["metrics"])
            for _ in range(40):
                _, _, terminated, truncated, info = env.step(0.3 * env.action_space.sample())
                infos.append(dict(info["metrics"]) if read_now else info["metrics"])
                if terminated or truncated:
                    break
        env.close()
        return infos

    now, later = run(True), run(False)
    assert len(now) == len(later)
    for a, b in zip(now, later):
        assert list(a) == list(b) and [v.hex() for v in a.values()] == [float(v).hex() for v in b.values()]


@pytest.mark.parametrize("env_id", ["UAct/DoublePendulum-v0", "UAct/Diver-v0"])
def test_joint_separation_is_pymunks_anchor_distance_bit_for_bit(env_id):
    import gymnasium as gym

    import uact_gym  # noqa: F401

    env = gym.make(env_id)
    env.reset(seed=1)
    env.action_space.seed(1)
    base = env.unwrapped
    separations = []
    for _ in range(60):
        env.step(env.action_space.sample())
        clear = max((j.a.local_to_world(j.anchor_a) - j.b.local_to_world(j.anchor_b)).length for j in base._joints)
        assert base.joint_separation().hex() == float(clear).hex()
        separations.append(clear)
    assert max(separations) > 0.0  # the solver drifts: not a comparison of zeros
    env.close()


@pytest.mark.parametrize("bounds", [None, ([-1.5, -150.0], [1.5, 150.0]), ([-150.0, 0.0], [150.0, 150.0])])
def test_action_check_clips_as_numpys_maximum_then_minimum_bit_for_bit(bounds, monkeypatch):
    """Both paths: an action in the band every bound contains (a float64 copy) and one
    outside it (the clip ufunc), against the clear version; equal, unequal and a zero bound
    (no band: every action clipped)."""
    import gymnasium as gym

    import uact_gym  # noqa: F401
    from uact_gym.envs import base as base_module

    env = gym.make("UAct/DoublePendulum-v0")
    base = env.unwrapped
    if bounds is not None:
        base.action_space = gym.spaces.Box(np.float32(bounds[0]), np.float32(bounds[1]), dtype=np.float32)
    low, high = base.action_space.low, base.action_space.high
    clipped = []
    monkeypatch.setattr(base_module, "_clip", lambda *args, **kwargs: clipped.append(1) or np.clip(*args, **kwargs))
    rng = np.random.default_rng(6)
    calls = 0
    for _ in range(500):
        scale = rng.choice([1e-9, 1.0, 10.0, 100.0])
        action = rng.uniform(-1.0, 1.0, 2) * high * scale
        action[rng.integers(2)] = rng.choice([high[0], low[0], high[1], low[1], 0.0, -0.0, 149.99999999999997, 1.5000001])
        for given in (action, action.astype(np.float32), np.round(action).astype(np.int64), action.tolist()):
            clear = np.minimum(np.maximum(np.asarray(given), low, dtype=np.float64), high)
            checked = base._check_action(given)
            calls += 1
            assert checked.dtype == np.float64 and checked.tobytes() == clear.tobytes()
            assert checked is not given
            if isinstance(given, np.ndarray) and given.dtype == np.float64:
                assert not np.shares_memory(checked, given)
    if bounds is not None and bounds[0][1] == 0.0:
        assert len(clipped) == calls  # no band
    else:
        assert 0.05 * calls < len(clipped) < 0.95 * calls  # both paths taken
    env.close()


@pytest.mark.parametrize("env_id", ["UAct/SphericalPendulum-v1", "UAct/CartPendulumSync-v1"])
def test_orbit_distance_is_numpys_norm_of_the_transverse_coordinates_bit_for_bit(env_id):
    import gymnasium as gym

    import uact_gym  # noqa: F401

    env = gym.make(env_id)
    orbit = env.unwrapped.orbit
    rng = np.random.default_rng(7)
    size = 2 * orbit.n
    for state in rng.uniform(-0.5, 0.5, size=(300, size)) * rng.choice([1e-7, 1e-2, 1.0], size=(300, size)):
        clear = float(np.linalg.norm(orbit.transverse_coordinates(state)))
        assert orbit.orbit_distance(state).hex() == clear.hex()
    env.close()


@pytest.mark.parametrize("n_carts", [1, 3, 12])
def test_cart_pendulum_state_read_is_the_per_cart_arctan2_bit_for_bit(n_carts):
    import gymnasium as gym

    import uact_gym  # noqa: F401

    env = gym.make("UAct/CartPendulumSync-v0", n_carts=n_carts)
    env.reset(seed=0)
    base = env.unwrapped
    rng = np.random.default_rng(8)

    def clear_state() -> list[float]:  # one np.arctan2 call per cart, on pymunk's properties
        x, theta, x_dot, theta_dot = [], [], [], []
        for cart, bob in zip(base.carts, base.bobs):
            (rx, ry), (vx, vy) = bob.position - cart.position, bob.velocity - cart.velocity
            x.append(cart.position.x)
            theta.append(float(np.arctan2(rx, ry)))
            x_dot.append(cart.velocity.x)
            theta_dot.append((vx * ry - vy * rx) / (rx * rx + ry * ry))
        return x + theta + x_dot + theta_dot

    for _ in range(200):
        state = rng.uniform(-1.0, 1.0, 4 * n_carts) * rng.choice([1e-9, 1e-3, 1.0, 3.0], 4 * n_carts)
        base.set_state(state)
        for _ in range(2):
            assert [v.hex() for v in base.get_state().tolist()] == [v.hex() for v in clear_state()]
            env.step(rng.uniform(-5.0, 5.0, n_carts))
    env.close()


@pytest.mark.parametrize("amplitude", [(2.0, 2.0), (0.3, -1.7), (0.0, 1e-9)])
def test_diver_shape_and_rate_are_the_profiles_floats_bit_for_bit(amplitude):
    from uact_gym.models import diver

    t_f = 1.5
    times = [*np.linspace(-0.1, t_f + 0.1, 997).tolist(), 0.0, t_f, t_f / 2.0, -0.0, np.nextafter(t_f, 2.0)]
    for t in times:
        phi_d, phi_d_dot = diver.sine_squared_shape_and_rate(t, t_f, amplitude)
        clear = diver.sine_squared_profile(t, t_f, np.array(amplitude))
        assert [v.hex() for v in (*phi_d, *phi_d_dot)] == [float(v).hex() for v in (*clear[0], *clear[1])]
        assert (phi_d, phi_d_dot) == diver.sine_squared_profile_values(t, t_f, amplitude)[:2]


def test_diver_reward_is_the_sum_of_its_terms_bit_for_bit():
    """The "profile" reward returns effort + tracking for ``float(sum(terms.values()))``
    (0 + effort + tracking): the same bits, with actions at the bounds (zero effort), at zero
    and random, and states far off the profile (the tracking term underflows to 0)."""
    import gymnasium as gym

    import uact_gym  # noqa: F401

    env = gym.make("UAct/Diver-v0", joint_limit=3.1)
    env.action_space.seed(2)
    base = env.unwrapped
    bound = env.action_space.high
    actions = [bound, -bound, np.array([bound[0], -bound[1]]), np.zeros(2, dtype=np.float32)]
    seen_zero_effort = seen_zero_tracking = False
    for seed in range(3):
        env.reset(seed=seed)
        for k in range(60):
            action = actions[k % 4] if k % 5 else env.action_space.sample()
            _, reward, terminated, truncated, info = env.step(action)
            terms = info["reward_terms"]
            assert reward.hex() == float(sum(terms.values())).hex()
            seen_zero_effort |= terms["effort"] == 0.0
            seen_zero_tracking |= terms["tracking"] == 0.0
            state = base.get_state()
            state[3:5] += 40.0  # far off the profile: exp underflows
            far, far_terms = base._reward(state, base._check_action(action))
            assert far.hex() == float(sum(far_terms.values())).hex()
            seen_zero_tracking |= far_terms["tracking"] == 0.0
            if terminated or truncated:
                break
    assert seen_zero_effort and seen_zero_tracking
    env.close()


def test_diver_step_success_is_the_running_max_of_the_tracking_error():
    """``_is_success`` ("profile", ``success="step"``) reads the running max that ``_metrics``
    has just updated: ``is_success`` is max(tracking_error so far, reset included) <
    ``success_tracking`` at every step, through the reference's tracked flight into random
    torques that break it."""
    import gymnasium as gym

    import uact_gym  # noqa: F401
    from uact_gym import baselines

    env = gym.make("UAct/Diver-v0")
    controller = baselines.make(env)
    env.action_space.seed(3)
    obs, info = env.reset(seed=3)
    tolerance = env.unwrapped.task.success_tracking
    running = info["metrics"]["tracking_error"]
    assert info["is_success"] == (running < tolerance)
    seen = set()
    for k in range(100):
        action = controller.predict(obs, episode_start=k == 0)[0] if k < 40 else env.action_space.sample()
        obs, _, terminated, truncated, info = env.step(action)
        running = max(running, info["metrics"]["tracking_error"])
        assert info["is_success"] == (running < tolerance and "failure" not in info)
        seen.add(info["is_success"])
        if terminated or truncated:
            break
    assert seen == {True, False}
    env.close()


@pytest.mark.parametrize("env_id", ["UAct/SphericalPendulum-v0", "UAct/CartPendulumSync-v0"])
def test_orbit_reward_is_the_sum_of_its_terms_bit_for_bit(env_id):
    """The orbit tasks' reward returns upright + orbit + force for
    ``float(sum(terms.values()))`` (0 + upright + orbit + force): the same bits, also with the
    upright term 0 (tilted past the limit), zero force and the orbit term underflowing."""
    import gymnasium as gym

    import uact_gym  # noqa: F401

    env = gym.make(env_id)
    env.action_space.seed(4)
    base = env.unwrapped
    seen = set()
    for seed in range(2):
        env.reset(seed=seed)
        for k in range(40):
            action = np.zeros(env.action_space.shape, dtype=np.float32) if k % 3 == 0 else env.action_space.sample()
            _, reward, terminated, truncated, info = env.step(action)
            assert reward.hex() == float(sum(info["reward_terms"].values())).hex()
            for shift in (0.0, 1.0, 1e4):  # tilted and far off the orbit
                state = base.get_state()
                state[len(state) // 2 - 1] += shift
                value, terms = base._reward(state, base._check_action(action))
                assert value.hex() == float(sum(terms.values())).hex()
                seen |= {name for name, term in terms.items() if term == 0.0}
            if terminated or truncated:
                break
    assert seen == {"upright", "orbit", "force"}
    env.close()


@pytest.mark.parametrize("reward", ["v0", "upright_gated"])
def test_two_k_pi_reward_is_the_sum_of_its_terms_bit_for_bit(reward):
    """2kPi's reward returns upright + position + effort for ``float(sum(terms.values()))``:
    the same bits, at the steps and with the pendulum's β turned by π, and with full torques
    (the effort term 0)."""
    import gymnasium as gym

    import uact_gym  # noqa: F401

    env = gym.make("UAct/2kPi-v0", reward=reward)
    env.action_space.seed(5)
    base = env.unwrapped
    env.reset(seed=5)
    seen_zero = False
    for k in range(30):
        action = env.action_space.high if k % 4 == 0 else env.action_space.sample()
        _, value, terminated, _, info = env.step(action)
        assert value.hex() == float(sum(info["reward_terms"].values())).hex()
        state = base.get_state()
        state[4] += math.pi  # β turned by π: another direction of the pendulum
        flipped, terms = base._reward(state, base._check_action(action))
        assert flipped.hex() == float(sum(terms.values())).hex()
        seen_zero |= min(abs(t) for t in terms.values()) < 1e-3
        if terminated:
            break
    assert seen_zero
    env.close()


def test_two_k_pi_failure_names_the_first_joint_out_of_range():
    """The joint-range test on three floats at once gives the loop's answer: no failure in
    range, else "joint limit <first joint out of range>"."""
    import gymnasium as gym

    import uact_gym  # noqa: F401

    env = gym.make("UAct/2kPi-v0")
    env.reset(seed=0)
    base = env.unwrapped
    state = base.get_state()
    ranges = base._joint_ranges
    assert base._failure(state.copy()) is None
    for out in ([0], [1], [2], [1, 2], [0, 2], [0, 1, 2]):
        for side in (0, 1):
            bad = state.copy()
            for j in out:
                bad[j] = ranges[j][side] + (0.1 if side else -0.1)
            assert base._failure(bad) == f"joint limit {base._ARM_JOINTS[out[0]]}"
            at_bound = state.copy()
            at_bound[out[0]] = ranges[out[0]][side]  # the bound itself is out (strict range)
            assert base._failure(at_bound) == f"joint limit {base._ARM_JOINTS[out[0]]}"
    env.close()


@pytest.mark.parametrize("task", ["swingup", "cycle"])
def test_two_k_pi_tilt_and_on_target_are_the_clear_versions_bit_for_bit(task):
    """The per-state kinematics keep the tilt acos(u_z), which the metrics and the success
    test toward +k read (1.0 * u_z is u_z); toward −k (the cycle after its fall starts) the
    angle is computed as before. Clear: u from models.two_k_pi.cardan_direction_rate."""
    import gymnasium as gym

    import uact_gym  # noqa: F401
    from uact_gym.models import two_k_pi as model

    env = gym.make("UAct/2kPi-v0", task=task)
    env.reset(seed=0)
    base = env.unwrapped
    rng = np.random.default_rng(9)
    seen = set()
    for k in range(400):
        state = base.get_state() + rng.normal(0.0, 1.0, 10) * rng.choice([1e-9, 1e-2, 1.0, 3.0])
        base.time = base.fall_start + 0.1 if k % 2 and task == "cycle" else 0.0
        sign = base._target_sign()
        u = model.cardan_direction_rate(state[0:3], state[5:8], state[3], state[4], state[8], state[9], base.params)[0]
        S = model.arm_forward(state[0:3], base.params)
        tilt = math.acos(max(-1.0, min(1.0, float(u[2]))))
        angle = math.acos(max(-1.0, min(1.0, sign * float(u[2]))))
        assert base._metrics(state)["tilt"].hex() == tilt.hex()
        assert base._on_target(state) == base.task.on_target(angle, float(np.linalg.norm(S)))
        state[3] = math.pi * (k % 3 == 0) + rng.normal(0.0, 0.05)  # near upright or hanging: some on target
        state[0:3], state[4:] = base.params.nominal_arm_angles, 0.0
        on = base._on_target(state)
        u = model.cardan_direction_rate(state[0:3], state[5:8], state[3], state[4], state[8], state[9], base.params)[0]
        assert on == base.task.on_target(math.acos(max(-1.0, min(1.0, sign * float(u[2])))),
                                         float(np.linalg.norm(model.arm_forward(state[0:3], base.params))))
        seen.add((sign, on))
    assert {(1.0, True), (1.0, False)} <= seen
    assert task == "swingup" or {(-1.0, True), (-1.0, False)} <= seen
    env.close()


@pytest.mark.parametrize("env_id", ["UAct/SphericalPendulum-v0", "UAct/CartPendulumSync-v0"])
def test_state_observation_is_numpys_float32_asarray_bit_for_bit(env_id):
    """``state.astype(np.float32)`` is ``np.asarray(state, dtype=np.float32)``: the same cast,
    rounding, overflow to ±inf (which ends the episode) and signed zeros, in a new array."""
    import gymnasium as gym

    import uact_gym  # noqa: F401

    env = gym.make(env_id)
    env.reset(seed=0)
    base = env.unwrapped
    n = len(base.state_names)
    rng = np.random.default_rng(10)
    states = rng.normal(size=(500, n)) * 10.0 ** rng.integers(-45, 45, size=(500, n))
    with np.errstate(over="ignore"):
        for state in [*states, np.zeros(n), -np.zeros(n), np.full(n, 3.4028235677973366e38)]:
            obs = base._observation(state)
            assert obs.dtype == np.float32 and obs is not state
            assert obs.tobytes() == np.asarray(state, dtype=np.float32).tobytes()
    env.close()


def _exp_arguments() -> np.ndarray:
    """10⁶ arguments −d/distance_scale of the orbit reward's exponential (d ≥ 0): near 0,
    over the range where the term matters, and on to underflow (subnormal and 0 results)."""
    rng = np.random.default_rng(5)
    return np.concatenate([-rng.exponential(1.0, 400_000), -rng.uniform(0.0, 50.0, 300_000),
                           -rng.uniform(0.0, 746.0, 300_000), [0.0, -0.0, -5e-324, -708.4, -745.1, -746.0]])



#: NumPy's float64 exp of the arguments in file argv[1] into file argv[2], with the dispatch
#: targets of argv[3] disabled by NPY_DISABLE_CPU_FEATURES (checked: reported off)
_NUMPY_EXP_WITHOUT = """
import sys
import numpy as np
from numpy._core._multiarray_umath import __cpu_features__
assert not any(__cpu_features__[name] for name in sys.argv[3].split())
x = np.load(sys.argv[1])
one_at_a_time = [float(np.exp(v)) for v in x[::10].tolist()]  # np.exp of one float, as the reward called it
np.savez(sys.argv[2], array=np.exp(x), one_at_a_time=one_at_a_time)
"""


def test_numpys_float64_exp_is_maths_exp_bit_for_bit_without_its_avx512_kernel(tmp_path):
    """Why the orbit reward calls math.exp: NumPy's float64 exp is the C library's exp (as
    math.exp) except where NumPy dispatches its AVX-512 kernel (a CPU with AVX-512). With
    those dispatch targets disabled (what a machine without AVX-512 runs) it gives
    math.exp's bits on 10⁶ of the reward's arguments, for an array and for single floats;
    the AVX-512 kernel (where this CPU has it) is within 1 ulp of math.exp."""
    import os
    import subprocess
    import sys

    try:
        from numpy._core._multiarray_umath import __cpu_dispatch__
    except ImportError:  # NumPy < 2
        from numpy.core._multiarray_umath import __cpu_dispatch__

    avx512 = " ".join(name for name in __cpu_dispatch__ if "AVX512" in name or name == "X86_V4")
    x = _exp_arguments()
    np.save(tmp_path / "x.npy", x)
    subprocess.run([sys.executable, "-c", _NUMPY_EXP_WITHOUT, str(tmp_path / "x.npy"), str(tmp_path / "exp.npz"), avx512],
                   env=dict(os.environ, NPY_DISABLE_CPU_FEATURES=avx512), check=True)
    without = np.load(tmp_path / "exp.npz")
    exact = np.array([math.exp(v) for v in x.tolist()])
    assert np.array_equal(without["array"].view(np.int64), exact.view(np.int64))
    assert np.array_equal(without["one_at_a_time"].view(np.int64), exact[::10].view(np.int64))
    assert np.abs(np.exp(x).view(np.int64) - exact.view(np.int64)).max() <= 1


@pytest.mark.parametrize("how", ["deepcopy", "pickle"])
def test_episode_limit_steps_its_wrapped_env_directly_and_a_copy_its_own(how):
    """EpisodeLimit's step is the wrapped env's step itself (no layer of its own per step):
    the same outputs as stepping the wrapped env, and a copy of the whole stack steps its copy
    (never the original's env)."""
    import copy
    import pickle

    import gymnasium as gym

    import uact_gym  # noqa: F401
    from uact_gym.envs.limits import EpisodeLimit

    env = gym.make("UAct/SphericalPendulum-v0", max_episode_steps=30)
    assert type(env) is EpisodeLimit and env.step == env.env.step
    env.reset(seed=0)
    action = np.array([1.0, -0.5], dtype=np.float32)
    for _ in range(5):
        env.step(action)
    twin = copy.deepcopy(env) if how == "deepcopy" else pickle.loads(pickle.dumps(env))
    assert twin.step == twin.env.step and twin.env is not env.env
    time = env.unwrapped.time
    outputs = [twin.step(action) for _ in range(25)]
    assert env.unwrapped.time == time and twin.unwrapped.time > time  # the copy stepped its own env
    assert outputs[-1][3] and not any(out[3] for out in outputs[:-1])  # truncated at step 30, by TimeLimit
    for out in outputs:
        assert np.array_equal(out[0], env.step(action)[0])


@pytest.mark.parametrize("params", [{}, {"upper_arm_length": 0.3, "forearm_length": 0.31, "shoulder_offset": 0.2}])
def test_two_k_pi_state_kinematics_are_cardan_kinematics_and_arm_forward_bit_for_bit(params):
    """model.state_kinematics (one call per step) gives cardan_direction_rate's u, u̇ and
    arm_forward's S, float for float, signed zeros included; the env's |S − O| is
    np.linalg.norm(S)'s to rounding: NumPy's dot runs the CPU's BLAS kernel, which may fuse
    the multiply-adds, the env's sum of squares is IEEE's anywhere; each is within ≈ 2 units
    of roundoff of the exact norm (three squares summed, the error halved by the root, plus
    the root's own rounding), so the two within 4 ulp (equal on the CPU the rollouts were
    recorded on)."""
    import gymnasium as gym

    import uact_gym  # noqa: F401
    from uact_gym.models import two_k_pi as model

    p = model.Params(**params)
    rng = np.random.default_rng(10)
    states = rng.uniform(-4.0, 4.0, size=(2000, 10)) * rng.choice([0.0, 1e-9, 1e-3, 1.0, 10.0], size=(2000, 10))
    states = np.vstack([states, np.zeros(10), -np.zeros(10), np.r_[p.nominal_arm_angles, math.pi, 0.0, np.zeros(5)]])
    for state in states:
        u, u_dot, S = model.state_kinematics(state.tolist(), p)
        clear_u, clear_u_dot = model.cardan_direction_rate(state[0:3], state[5:8], state[3], state[4], state[8], state[9], p)
        assert [v.hex() for v in (*u, *u_dot, *S)] == [
            float(v).hex() for v in (*clear_u, *clear_u_dot, *model.arm_forward(state[0:3], p))]
    env = gym.make("UAct/2kPi-v0", **params)
    base = env.unwrapped
    for state in states:
        norm = float(np.linalg.norm(model.arm_forward(state[0:3], p)))
        assert abs(base._kinematics(state).s_distance - norm) <= 4 * np.spacing(norm)
    env.close()


@pytest.mark.parametrize("env_id", ["UAct/2kPi-v0", "UAct/SphericalPendulum-v0", "UAct/HeavyTop-v0"])
def test_qpos_qvel_reader_is_numpys_concatenate_bit_for_bit(env_id):
    """mujoco_base.qpos_qvel_reader's function (one strided view's flatten where nq == nv)
    returns np.concatenate((qpos, qvel)): a new float64 array of the same bits, at every step,
    in a copy (its own data's) and after a rebuild with other params; where nq != nv (the
    heavy top's free joint) it is concatenate itself."""
    import copy
    import pickle

    import gymnasium as gym

    import uact_gym  # noqa: F401
    from uact_gym.envs.mujoco_base import qpos_qvel_reader

    env = gym.make(env_id)
    base = env.unwrapped
    env.reset(seed=0)
    env.action_space.seed(1)

    def check(b):
        read = qpos_qvel_reader(b.data)
        for reader in (read, b._read_qpos_qvel):
            out = reader()
            clear = np.concatenate((b.data.qpos, b.data.qvel))
            assert out.dtype == np.float64 and out.flags.owndata and out.flags.writeable
            assert out.tobytes() == clear.tobytes()
            out[:] = np.nan  # a new array: the simulator is untouched
            assert np.concatenate((b.data.qpos, b.data.qvel)).tobytes() == clear.tobytes()
        return read

    read = check(base)
    assert (type(read) is not functools.partial) == (base.model.nq == base.model.nv)
    for k in range(30):
        env.step(env.action_space.sample())
        check(base)
    base.data.qvel[-1] = -0.0
    check(base)
    for twin in (copy.deepcopy(env), pickle.loads(pickle.dumps(env))):
        check(twin.unwrapped)
        twin.step(env.action_space.sample())
        assert twin.unwrapped.get_state().tobytes() != base.get_state().tobytes()
        check(base)
    env.reset(seed=1, options={"params": {"g": 9.0}})  # a rebuilt model
    check(base)
    env.close()


def test_bad_state_counter_view_is_the_three_bad_state_warnings():
    """MujocoSimEnv reads the bad-state warnings' counters as one live slice of
    data.warning.number: its sum is the sum of the BADQPOS, BADQVEL and BADQACC counters
    (as the three read one by one), whatever the other warnings count, also after a copy."""
    import copy

    import gymnasium as gym
    import mujoco

    import uact_gym  # noqa: F401

    env = gym.make("UAct/2kPi-v0")
    env.reset(seed=0)
    for base in (env.unwrapped, copy.deepcopy(env.unwrapped)):
        bad = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADQACC)
        for k in range(len(base.data.warning)):
            base.data.warning[k].number += k + 1
            assert sum(base._bad_state_counts.tolist()) == sum(base.data.warning[int(w)].number for w in bad)
    env.close()


def test_per_state_trusts_the_steps_own_state_within_the_step_only(monkeypatch):
    """Within a step, per_state computes once per step for the step's own state array (kept
    without its bytes); once the step has returned, that entry is never reused: the same
    array changed in place, or any other array, is recomputed, and the values are those of
    the clear computation."""
    import gymnasium as gym

    import uact_gym  # noqa: F401
    from uact_gym.models import two_k_pi as model

    env = gym.make("UAct/2kPi-v0")
    base = env.unwrapped
    env.reset(seed=0)
    calls = []
    real = model.state_kinematics
    monkeypatch.setattr(model, "state_kinematics", lambda x, p: calls.append(1) or real(x, p))
    for k in range(5):
        env.step(np.array([0.5, -0.3, 0.2], dtype=np.float32))
        assert len(calls) == k + 1 and base._step_state is None
    stepped, kin = base._per_state__kinematics[0], base._per_state__kinematics[3]
    assert base._kinematics(stepped) == kin and len(calls) == 6  # after the step: recomputed, the same
    stepped[3] += 0.5
    assert base._kinematics(stepped).u != kin.u and len(calls) == 7
    assert base._kinematics(stepped) is base._kinematics(stepped) and len(calls) == 7  # outside a step: by bytes
    env.close()


def test_hermite_interpolant_is_the_integer_constant_formula_bit_for_bit():
    """models.orbits._Hermite (float constants) against the cubic Hermite formula written
    with small integer constants, value and slope, inside, at and beyond the grid."""
    from uact_gym.models.orbits import _Hermite

    rng = np.random.default_rng(15)
    grid = np.linspace(-0.9, 1.3, 41)
    values, slopes = rng.normal(0.0, 3.0, grid.size), rng.normal(0.0, 30.0, grid.size)
    hermite = _Hermite(grid, values, slopes)
    v, step = values.tolist(), float(grid[1] - grid[0])
    d = (slopes * step).tolist()

    def clear(x: float) -> tuple[float, float]:
        u = (x - float(grid[0])) / step
        if u <= 0.0 or u >= len(grid) - 1:
            return v[0 if u <= 0.0 else -1], 0.0
        i = int(u)
        f = u - i
        f2, f3 = f * f, f * f * f
        value = (2 * f3 - 3 * f2 + 1) * v[i] + (f3 - 2 * f2 + f) * d[i] + (3 * f2 - 2 * f3) * v[i + 1] + (f3 - f2) * d[i + 1]
        slope = ((6 * f2 - 6 * f) * (v[i] - v[i + 1]) + (3 * f2 - 4 * f + 1) * d[i] + (3 * f2 - 2 * f) * d[i + 1]) / step
        return value, slope

    xs = np.concatenate([rng.uniform(-1.5, 2.0, 20000), grid, grid + 1e-12, [-0.0, 0.0, -5.0, 5.0]]).tolist()
    for x in xs:
        value, slope = clear(x)
        assert hermite(x).hex() == value.hex()
        assert [w.hex() for w in hermite.value_and_slope(x)] == [value.hex(), slope.hex()]


@pytest.mark.parametrize("env_id", ["UAct/2kPi-v0", "UAct/SphericalPendulum-v0", "UAct/HeavyTop-v0"])
def test_mujoco_control_write_is_the_sliced_assignment_bit_for_bit(env_id):
    """MujocoSimEnv._set_control's ``ctrl[...] = action`` leaves data.ctrl as ``ctrl[:] = action``
    does (signed zeros, the bounds, tiny values), in the env and in a copy (its own data's view)."""
    import copy

    import gymnasium as gym

    import uact_gym  # noqa: F401

    env = gym.make(env_id)
    env.reset(seed=0)
    base = env.unwrapped
    high = base.action_space.high.astype(np.float64)
    rng = np.random.default_rng(16)
    for k in range(60):
        action = rng.uniform(-1.0, 1.0, high.size) * high * rng.choice([1e-300, 1e-9, 1.0])
        action[rng.integers(high.size)] = rng.choice([-0.0, 0.0, high[0], -high[0]])
        target = copy.deepcopy(base) if k % 10 == 0 else base
        clear = np.zeros_like(target.data.ctrl)
        clear[:] = action
        target._set_control(action)
        assert target.data.ctrl.tobytes() == clear.tobytes()
    env.close()


def test_spherical_pendulum_tilt_failure_and_upright_term_are_the_max_min_versions_bit_for_bit():
    """SphericalPendulum's tilt fraction ((max(|ε₁|, |ε₂|) / max_tilt)²), failure test (max of
    the tilt and of |x₁|, |x₂| against their limits) and the orbit reward's upright term
    (0.3 (1 − min(1, tilt fraction))) written without max/min calls: the same floats and
    outcomes on finite states, ties, signed zeros and the limits themselves."""
    import gymnasium as gym

    import uact_gym  # noqa: F401
    from uact_gym.envs.orbit_task import UPRIGHT_WEIGHT

    env = gym.make("UAct/SphericalPendulum-v0")
    env.reset(seed=0)
    base = env.unwrapped
    task = base.task
    rng = np.random.default_rng(17)
    edges = [0.0, -0.0, task.max_tilt, -task.max_tilt, task.arena_half_size, -task.arena_half_size, 0.3, -0.3]
    outcomes = set()
    for k in range(3000):
        state = rng.uniform(-1.0, 1.0, 8) * rng.choice([1e-9, 0.5, 1.0, 5.0], 8)
        state[rng.integers(4, size=2)] = rng.choice(edges, 2)
        x1, x2, eps1, eps2 = state[:4].tolist()
        fraction = (max(abs(eps1), abs(eps2)) / task.max_tilt) ** 2
        assert base._tilt_fraction(state).hex() == fraction.hex()
        clear = ("pendulum fell" if max(abs(eps1), abs(eps2)) > task.max_tilt
                 else "puck left the arena" if max(abs(x1), abs(x2)) > task.arena_half_size else None)
        assert base._failure(state) == clear
        outcomes.add(clear)
        upright = base._reward(state, np.zeros(2))[1]["upright"]
        assert upright.hex() == (UPRIGHT_WEIGHT * (1.0 - min(1.0, fraction))).hex()
    assert outcomes == {None, "pendulum fell", "puck left the arena"}
    env.close()
