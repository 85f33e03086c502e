"""What an env accepts as input and what its limits mean (issue 9 items 8, 12–16, 24):
every constructor kwarg and every physical parameter checked for type and range, with a
``ValueError`` naming it and nothing built; unknown names answered with the accepted ones;
per-episode params that define the spaces refused; ``max_episode_steps`` and ``episode_time``
one limit; ``"human"`` rendering without a display; ``dt``; finite observation bounds."""

import math
import pickle
import re
import subprocess
import sys
import warnings

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import uact_gym
from uact_gym import baselines
from uact_gym.envs.mujoco_base import MujocoSimEnv
from uact_gym.envs.pymunk_base import PymunkEnv

ENV_IDS = sorted(uact_gym.ENV_IDS)
FLOAT = ("1.0", True, None, 1j, [1.0])  # wrong types for a real number
INT = (2.5, 2.0, "2", True, None)  # wrong types for a count

# kwarg -> (wrong-typed values, out-of-range values), shared by every env unless overridden
COMMON = {
    "control_period": (FLOAT, (0.0, -0.01, math.nan, math.inf)),
    "episode_time": (("1.0", True, 1j), (0.0, -1.0, math.nan)),
    "render_mode": ((1, ["human"], True), ("rgb", "Human")),
    "render_size": ((160, "160x120", (160.5, 120), (160, None), (True, 120)), ((0, 0), (160, -1), (10**6, 120))),
    "substeps": (INT, (0, -1)),
    "solver_iterations": (INT, (0, -3)),
    "timestep": (FLOAT, (0.0, -0.001, math.nan)),
    "integrator": ((1, None, ["RK4"]), ("RK5", "rk4")),
    "success": ((1, None, True), ("window", "Held")),
    "success_window": (("1", True), (-1.0, math.nan)),
}
PER_ENV = {
    "UAct/Unicycle-v0": {
        "scenario": ((True, 1.0, "1"), (0, 4)),
        "wheel_speed_command": (FLOAT, (math.nan, math.inf)),
        "speed_schedule": ((5, "ab", [(1.0, "2")], [1.0, 2.0]), ([(-1.0, 1.0)], [(2.0, 1.0), (1.0, 0.0)], [(0.0, math.nan)])),
        "max_torque": (FLOAT, (0.0, -1.0)),
        "fall_angle": (FLOAT, (0.0, 2.0)),
        "initial_lean": (FLOAT, (-0.1, 1.0)),
        "initial_rate": (FLOAT, (-0.1,)),
        "speed_scale": (FLOAT, (0.0,)),
        "success_lean": (FLOAT, (0.0, 0.5)),
        "success_speed": (FLOAT, (0.0, -0.1)),
        "success_speed_fraction": (FLOAT, (-0.1, math.nan)),
    },
    "UAct/HeavyTop-v0": {
        "tilt_range": ((-1, "ab", (0.1, "0.2"), (0.1, None)), ((-0.1, 0.2), (0.3, 0.2), (0.1, 2.0), (0.1, 0.2, 0.3))),
        "spin_fraction": (FLOAT, (-0.1, 1.5)),
        "max_torque": (FLOAT, (0.0,)),
        "max_rotor_speed": (FLOAT, (0.0,)),
        "fall_angle": (FLOAT, (0.0, 4.0)),
        "success_tilt": (FLOAT, (-0.1, 2.0)),
        "tilt_scale": (FLOAT, (0.0,)),
    },
    "UAct/Diver-v0": {
        "task": ((1, None, ["entry"]), ("dive",)),
        "t_f": (FLOAT, (0.0, -1.0)),
        "takeoff_spin": (FLOAT, (math.nan,)),
        "takeoff_velocity": ((1.0, "ab", ("0", 1.0), (True, 1.0)), ((math.nan, 0.0), (0.0, 1.0, 2.0))),
        "profile_amplitude": ((1.0, "ab", (None, 1.0)), ((3.0, 0.0), (0.0, math.inf), (1.0,))),
        "entry_angle": (FLOAT, (math.nan,)),
        "max_torque": (FLOAT, (0.0,)),
        "joint_limit": (FLOAT, (0.0, 4.0)),
        "reset_noise_scale": (FLOAT, (-0.1,)),
        "success_tracking": (FLOAT, (0.0, -0.1)),
        "success_entry_angle": (FLOAT, (0.0, math.nan)),
        "success_entry_limbs": (FLOAT, (0.0, -0.1)),
        "episode_time": (("1.0", True, 1j), (0.0, 2.0, math.inf)),
    },
    "UAct/DoublePendulum-v0": {
        "task": ((1, None), ("track_it",)),
        "amplitude": ((0.5, "ab", ("0.5", 0.5)), ((2.0, 0.0), (0.5, 0.5, 0.5))),
        "frequency": (FLOAT, (-1.0, math.nan)),
        "phase": ((0.0, "ab", (None, 0.0)), ((math.nan, 0.0), (0.0,))),
        "initial_angle": (FLOAT, (-0.1, 2.0)),
        "max_torque": (FLOAT, (0.0,)),
        "fall_angle": (FLOAT, (0.0, 4.0)),
        "success_error": (FLOAT, (0.0, 2.0)),
    },
    "UAct/2kPi-v0": {
        "task": ((1, None), ("swing",)),
        "actuation": ((1, None), ("position",)),
        "hold_time": (FLOAT, (-1.0,)),
        "initial_tilt": (FLOAT, (-0.1, 0.6)),
        "workspace_radius": (FLOAT, (0.0,)),
        "position_scale": (FLOAT, (0.0,)),
        "reward": ((1, None), ("gated", "V0")),
        "success_tilt": (FLOAT, (0.0, 4.0)),
        "success_distance": (FLOAT, (0.0,)),
        "cardan_range": (("1.0", True, 1j), (0.0, -0.1, 1.6, math.nan, math.inf)),
    },
    "UAct/CartPendulumSync-v0": {
        "n_carts": (INT, (0, -2)),
        "amplitude": (FLOAT, (0.0, 2.0)),
        "period": (FLOAT, (0.0,)),
        "force_limit": (FLOAT, (0.0,)),
        "angle_spread": (FLOAT, (-0.1, 1.0)),
        "rate_spread": (FLOAT, (-0.1,)),
        "position_spread": (FLOAT, (-0.1, 5.0)),
        "max_angle": (FLOAT, (0.1, 2.0)),
        "track_half_length": (FLOAT, (0.0,)),
        "distance_scale": (FLOAT, (0.0,)),
        "reward": ((1, None, True), ("Approach", "v2")),
        "approach_scale": (FLOAT, (0.0, -1.0)),
        "swing_scale": (FLOAT, (0.0, -1.0)),
        "force_cost": (FLOAT, (-0.1,)),
        "success_distance": (FLOAT, (0.0,)),
        "success_amplitude": (FLOAT, (0.0, 1.0)),
        "success_period": (FLOAT, (0.0, 1.0)),
        "success_sync": (FLOAT, (0.0,)),
    },
    "UAct/SphericalPendulum-v0": {
        "amplitude": (FLOAT, (0.0, 2.0)),
        "period": (FLOAT, (0.0,)),
        "force_limit": (FLOAT, (0.0,)),
        "angle_spread": (FLOAT, (-0.1, 1.0)),
        "out_of_plane_spread": (FLOAT, (-0.1, 1.0)),
        "rate_spread": (FLOAT, (-0.1,)),
        "position_spread": (FLOAT, (-0.1, 5.0)),
        "max_tilt": (FLOAT, (0.1, 2.0)),
        "arena_half_size": (FLOAT, (0.0,)),
        "distance_scale": (FLOAT, (0.0,)),
        "reward": ((1, None, True), ("Approach", "v2")),
        "approach_scale": (FLOAT, (0.0, -1.0)),
        "swing_scale": (FLOAT, (0.0, -1.0)),
        "force_cost": (FLOAT, (-0.1,)),
        "success_distance": (FLOAT, (0.0,)),
        "success_amplitude": (FLOAT, (0.0, 1.0)),
        "success_period": (FLOAT, (0.0, 1.0)),
        "success_out_of_plane": (FLOAT, (0.0,)),
    },
}


def env_class(env_id):
    return gym.spec(env_id).entry_point if callable(gym.spec(env_id).entry_point) else \
        gym.envs.registration.load_env_creator(gym.spec(env_id).entry_point)


def param_cases(params_cls):
    """(field, bad values) of every physical parameter, from its annotation and bounds."""
    nominal = params_cls()
    for name in params_cls.field_names():
        value = getattr(nominal, name)
        if isinstance(value, bool):
            yield name, (1, 0, "True", None, 1.0)
            continue
        bad = ["1.0", True, 1j, math.nan, math.inf]
        if name != "rotor_height":  # the one optional field
            bad.append(None)
        bound = params_cls._bounds.get(name)
        if bound is not None and bound.low is not None:
            bad += [bound.low - 1.0] + ([bound.low] if bound.low_open else [])
        if bound is not None and bound.high is not None:
            bad += [bound.high + 1.0] + ([bound.high] if bound.high_open else [])
        yield name, tuple(bad)


def named_as_word(name):
    return re.compile(rf"(?<![\w]){re.escape(name)}(?![\w])")


@pytest.fixture
def nothing_built(monkeypatch):
    """Building a simulator fails the test: a bad input must be refused before it."""
    def refuse(self):
        raise AssertionError("a simulator was built for a bad input")

    monkeypatch.setattr(PymunkEnv, "_build_sim", refuse)
    monkeypatch.setattr(MujocoSimEnv, "_build_sim", refuse)


def test_the_table_covers_every_kwarg_of_every_env():
    for env_id in ENV_IDS:
        cls = env_class(env_id)
        named = set(cls.accepted_kwargs()) - set(cls.params_cls.field_names())
        assert named == set(PER_ENV[env_id]) | (named & set(COMMON)), (env_id, named - set(PER_ENV[env_id]) - set(COMMON))


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_every_kwarg_refuses_wrong_types_and_out_of_range_values_naming_it(env_id, nothing_built):
    cls = env_class(env_id)
    named = [n for n in cls.accepted_kwargs() if n not in cls.params_cls.field_names()]
    cases = [(n, v) for n in named for v in sum(({**COMMON, **PER_ENV[env_id]}[n]), ())]
    cases += [(n, v) for n, values in param_cases(cls.params_cls) for v in values]
    for name, value in cases:  # the class itself: gym.make fails on its own for a non-str render_mode
        with pytest.raises(ValueError, match=named_as_word(name)):
            cls(**{name: value})


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_reset_params_refuse_wrong_types_and_ranges_naming_them(env_id):
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    for name, values in param_cases(env.params_cls):
        for value in values:
            with pytest.raises(ValueError, match=named_as_word(name)):
                env.reset(options={"params": {name: value}})
    assert env.params == env.nominal_params


def test_numpy_scalars_are_real_numbers_and_counts():
    env = gym.make("UAct/CartPendulumSync-v0", n_carts=np.int64(2), M=np.float32(1.5), amplitude=np.float64(0.1),
                   substeps=np.int32(20)).unwrapped
    assert (env.n_carts, env.nominal_params.M, env.substeps) == (2, 1.5, 20)
    assert type(env.nominal_params.M) is float and type(env.substeps) is int


def test_listed_examples_raise_value_errors_naming_the_input():
    for env_id, kwargs, name in [
        ("UAct/Unicycle-v0", dict(M="98"), "M"), ("UAct/Unicycle-v0", dict(M=None), "M"),
        ("UAct/Unicycle-v0", dict(M=True), "M"), ("UAct/Unicycle-v0", dict(substeps=2.5), "substeps"),
        ("UAct/Unicycle-v0", dict(render_size=(0, 0)), "render_size"),
        ("UAct/HeavyTop-v0", dict(control_period=math.nan), "control_period"),
        ("UAct/2kPi-v0", dict(control_period=math.nan), "control_period"),
        ("UAct/SphericalPendulum-v0", dict(control_period="0.01"), "control_period"),
        ("UAct/HeavyTop-v0", dict(tilt_range=-1), "tilt_range"),
        ("UAct/2kPi-v0", dict(rod_mass=0.0), "rod_mass"), ("UAct/2kPi-v0", dict(rod_mass=1e-12), "rod_mass"),
    ]:
        with pytest.raises(ValueError, match=named_as_word(name)):
            gym.make(env_id, **kwargs)


def test_two_k_pi_rod_mass_bound_is_what_mujoco_compiles():
    """The pendulum needs I_C >= ROD_AXIAL_INERTIA / 2 (a rigid body's triangle inequality):
    just above the bound MuJoCo compiles and runs, and a reset to a rod below it is refused."""
    from uact_gym.envs.two_k_pi import ROD_AXIAL_INERTIA
    from uact_gym.models import two_k_pi as model

    light = 1e-8  # kg: I_C ≈ rod_mass L²/3 ≈ 5.3e-10 kg·m², just above 5e-10
    assert 2 * model.Params(rod_mass=light).I_C > ROD_AXIAL_INERTIA > 2 * model.Params(rod_mass=light / 2).I_C
    env = gym.make("UAct/2kPi-v0", rod_mass=light).unwrapped
    env.reset(seed=0)
    env.step(np.zeros(3))
    with pytest.raises(ValueError, match=named_as_word("rod_mass")):
        env.reset(options={"params": {"rod_mass": light / 2}})


@pytest.mark.parametrize("env_id", ["UAct/HeavyTop-v0", "UAct/2kPi-v0", "UAct/SphericalPendulum-v0"])
def test_mujoco_envs_accept_the_documented_integrator(env_id):
    assert "``integrator``" in env_class(env_id).__doc__
    env = gym.make(env_id, integrator="implicitfast").unwrapped
    env.reset(seed=0)
    assert env.model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert gym.make(env_id).unwrapped.integrator == "RK4"


# ---------------------------------------------------------------------- unknown names (item 15)
def test_unknown_kwarg_lists_every_accepted_name_and_suggests_the_closest():
    with pytest.raises(ValueError) as error:
        gym.make("UAct/Unicycle-v0", scenrio=3)
    assert isinstance(error.value, TypeError)  # what Python raises for an unexpected keyword
    message = str(error.value)
    assert "did you mean 'scenario'" in message
    for name in env_class("UAct/Unicycle-v0").accepted_kwargs():
        assert repr(name) in message, name
    with pytest.raises(ValueError, match="did you mean 'max_joint_speed'"):
        gym.make("UAct/2kPi-v0", max_joint_sped=5.0)


def test_unknown_reset_names_are_answered_with_the_closest():
    env = gym.make("UAct/Unicycle-v0").unwrapped
    with pytest.raises(ValueError, match=r"'MM' \(did you mean 'M'"):
        env.reset(options={"params": {"MM": 90.0}})
    with pytest.raises(ValueError, match=r"did you mean 'params'"):
        env.reset(options={"parms": {"M": 90.0}})
    two_k_pi = gym.make("UAct/2kPi-v0").unwrapped
    with pytest.raises(ValueError, match=r"did you mean 'force'"):
        two_k_pi.reset(options={"push": {"time": 0.1, "forse": (1.0, 0.0, 0.0)}})
    for push in ("kick", {"force": (1.0, "0", 0.0)}, {"force": (1.0, 0.0)}, {"time": None, "force": (1.0, 0.0, 0.0)}):
        with pytest.raises(ValueError, match="push"):
            two_k_pi.reset(options={"push": push})


# ---------------------------------------------------------------------- params fixing the spaces (item 12)
def test_two_k_pi_refuses_a_per_episode_action_bound_and_keeps_bound_clip_and_reward_one():
    env = gym.make("UAct/2kPi-v0").unwrapped
    with pytest.raises(ValueError, match=named_as_word("max_joint_speed")):
        env.reset(options={"params": {"max_joint_speed": 6.0}})
    env.reset(options={"params": {"max_joint_torque": 30.0}})  # velocity servos: a physical limit, allowed
    assert env.model.actuator_forcerange[0, 1] == 30.0
    torque = gym.make("UAct/2kPi-v0", actuation="torque").unwrapped
    with pytest.raises(ValueError, match=named_as_word("max_joint_torque")):
        torque.reset(options={"params": {"max_joint_torque": 30.0}})
    slow = gym.make("UAct/2kPi-v0", max_joint_speed=6.0).unwrapped  # as a constructor kwarg: one bound
    slow.reset(seed=0)
    assert slow.action_space.high.tolist() == [6.0] * 3 and slow.model.actuator_ctrlrange[:, 1].tolist() == [6.0] * 3
    _, reward, _, _, info = slow.step(np.full(3, 60.0))
    assert info["reward_terms"]["effort"] == pytest.approx(0.0)  # full effort at the (clipped) bound


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_every_param_that_changes_a_space_is_fixed_per_episode(env_id):
    base = gym.make(env_id).unwrapped
    fixed = set(base.fixed_params())
    for name in base.params_cls.field_names():
        value = getattr(base.nominal_params, name)
        if isinstance(value, bool) or not isinstance(value, float) or value == 0.0:
            continue
        try:
            other = gym.make(env_id, **{name: 1.05 * value}).unwrapped
        except ValueError:
            continue
        changes_space = other.action_space != base.action_space or other.observation_space != base.observation_space
        assert changes_space == (name in fixed), name


# ---------------------------------------------------------------------- episode limits (item 13)
def run_controlled(env, limit=20000):
    controller = baselines.make(env)
    obs, _ = env.reset(seed=0)
    for k in range(1, limit + 1):
        obs, _, terminated, truncated, _ = env.step(controller.predict(obs, deterministic=True)[0])
        if terminated or truncated:
            return k, terminated, truncated
    return limit, False, False


def test_registered_step_limits_are_the_default_episode_times():
    for env_id in ENV_IDS:
        base = gym.make(env_id).unwrapped
        expected = math.ceil(round(base.episode_time / base.control_period, 6))
        assert gym.spec(env_id).max_episode_steps == uact_gym.MAX_EPISODE_STEPS[env_id] == expected
        assert base.max_episode_steps == expected and gym.make(env_id).spec.max_episode_steps == expected


@pytest.mark.parametrize("kwargs, steps", [
    ({}, 1000),                                # as before: 10 s
    (dict(max_episode_steps=5000), 5000),      # Gymnasium's limit, beyond the default episode time
    (dict(max_episode_steps=300), 300),
    (dict(episode_time=2.0), 200),             # the env's time, Gymnasium's limit to match
    (dict(episode_time=15.0), 1500),
    (dict(control_period=0.02), 500),          # 10 s at the coarser period
    (dict(max_episode_steps=-1), 1000),        # no TimeLimit: the env's own limit
])
def test_max_episode_steps_and_episode_time_are_one_limit(kwargs, steps):
    env = gym.make("UAct/Unicycle-v0", **kwargs)
    assert env.spec.max_episode_steps == (None if kwargs.get("max_episode_steps") == -1 else steps)
    assert run_controlled(env) == (steps, False, True)
    assert run_controlled(env.unwrapped) == (steps, False, True)  # the env's own limit agrees
    twin = pickle.loads(pickle.dumps(env))
    assert run_controlled(twin) == (steps, False, True)


def test_episode_time_inf_leaves_the_limit_to_gymnasium():
    from uact_gym.envs.unicycle import UnicycleEnv

    assert run_controlled(UnicycleEnv(episode_time=math.inf), limit=1200) == (1200, False, False)
    assert run_controlled(gym.make("UAct/Unicycle-v0", episode_time=math.inf)) == (1000, False, True)


def test_the_dive_cannot_be_lengthened_past_water_entry():
    with pytest.raises(ValueError, match=named_as_word("max_episode_steps")):
        gym.make("UAct/Diver-v0", max_episode_steps=5000)
    assert gym.make("UAct/Diver-v0", max_episode_steps=100).unwrapped.max_episode_steps == 100


def test_vector_envs_take_the_limit():
    # an explicit max_episode_steps wins over an explicit episode_time (0.05 s = 5 steps)
    envs = gym.make_vec("UAct/HeavyTop-v0", num_envs=2, vectorization_mode="sync", max_episode_steps=7,
                        episode_time=0.05, spin_fraction=0.0, tilt_range=(0.05, 0.06))
    envs.reset(seed=0)
    truncated = [envs.step(np.zeros((2, 2)))[3].tolist() for _ in range(7)]
    assert truncated == [[False, False]] * 6 + [[True, True]]


# ---------------------------------------------------------------------- human rendering (item 14)
def run_headless(code):
    env = {k: v for k, v in __import__("os").environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "MUJOCO_GL", "MPLBACKEND")}
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)


def test_mujoco_human_rendering_without_display_is_a_clear_error_not_an_abort():
    result = run_headless(
        "import gymnasium as gym, uact_gym\n"
        "try:\n"
        "    env = gym.make('UAct/HeavyTop-v0', render_mode='human'); env.reset(seed=0)\n"
        "except ValueError as e:\n"
        "    print('refused:', e)\n")
    assert result.returncode == 0, result.stderr[-2000:]
    assert "refused:" in result.stdout and "DISPLAY" in result.stdout and "rgb_array" in result.stdout


def test_pymunk_human_rendering_without_display_warns_once():
    result = run_headless(
        "import warnings, numpy as np, gymnasium as gym, uact_gym\n"
        "warnings.simplefilter('always')\n"
        "env = gym.make('UAct/DoublePendulum-v0', render_mode='human')\n"
        "with warnings.catch_warnings(record=True) as caught:\n"
        "    warnings.simplefilter('always')\n"
        "    env.reset(seed=0)\n"
        "    for _ in range(5): env.step(np.zeros(2))\n"
        "print([str(w.message) for w in caught if 'human' in str(w.message)])\n")
    assert result.returncode == 0, result.stderr[-2000:]
    shown = eval(result.stdout.strip().splitlines()[-1])
    assert len(shown) == 1 and "cannot open a window" in shown[0]


# ---------------------------------------------------------------------- dt (item 16)
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_dt_is_the_control_period_and_read_only(env_id):
    env = gym.make(env_id).unwrapped
    assert env.dt == env.control_period > 0
    with pytest.raises(AttributeError):
        env.dt = 1.0
    period = 2 * env.control_period
    assert gym.make(env_id, control_period=period).unwrapped.dt == period


# ---------------------------------------------------------------------- spaces and training (item 24)
#: env id, kwargs -> observation entries with a finite low / high bound
FINITE_BOUNDS = [
    ("UAct/Unicycle-v0", {}, [], []),
    ("UAct/Unicycle-v0", dict(speed_schedule=[(2.0, 3.0), (5.0, -1.0)]), [3], [3]),
    ("UAct/HeavyTop-v0", {}, [3, 4, 5], [3, 4, 5]),
    ("UAct/Diver-v0", {}, [0, 7, 8, 9, 10], [0, 7, 8, 9, 10]),
    ("UAct/Diver-v0", dict(task="entry", profile_amplitude=(1.0, -0.5)), [0, 7, 8, 9, 10], [0, 7, 8, 9, 10]),
    ("UAct/DoublePendulum-v0", {}, [0], []),
    ("UAct/DoublePendulum-v0", dict(task="track"), [0, 5, 6, 7, 8], [5, 6, 7, 8]),
    ("UAct/2kPi-v0", {}, [6, 7, 8, 12], [6, 7, 8]),
    ("UAct/CartPendulumSync-v0", {}, [], []),
    ("UAct/SphericalPendulum-v0", {}, [], []),
]


@pytest.mark.parametrize("env_id, kwargs, low, high", FINITE_BOUNDS)
def test_physically_bounded_observations_have_finite_bounds_they_keep(env_id, kwargs, low, high):
    env = gym.make(env_id, **kwargs)
    space = env.observation_space
    assert np.flatnonzero(np.isfinite(space.low)).tolist() == low
    assert np.flatnonzero(np.isfinite(space.high)).tolist() == high
    policies = [baselines.make(env), None]
    for seed, policy in enumerate(policies * 2):
        obs, _ = env.reset(seed=seed)
        assert space.contains(obs)
        rng = np.random.default_rng(seed)
        for _ in range(400):
            action = rng.uniform(env.action_space.low, env.action_space.high) if policy is None else \
                policy.predict(obs, deterministic=True)[0]
            obs, _, terminated, truncated, _ = env.step(action)
            assert space.contains(obs), (obs, space)
            if terminated or truncated:
                break


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_docstring_says_how_to_train_with_stock_sb3_and_checker_warns_only_of_the_documented(env_id):
    from gymnasium.utils.env_checker import check_env

    doc = env_class(env_id).__doc__
    assert "RescaleAction(gymnasium.make(env_id), -1.0, 1.0)" in doc and "max_episode_steps" in doc
    env = gym.make(env_id).unwrapped  # (made outside: an earlier version's id warns that a later one exists)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=True)
    messages = {re.sub(r"\x1b\[\d+m", "", str(w.message)) for w in caught}
    allowed = ("symmetric and normalized space", "is infinity", "is -infinity")
    assert all(any(a in m for a in allowed) for m in messages), messages


@pytest.mark.parametrize("env_id", [i for i in ENV_IDS if env_class(i).push_body is not None])
def test_apply_impulse_refuses_malformed_pushes_naming_them(env_id):
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    dim = 2 if isinstance(env, PymunkEnv) else 3
    for bad in ("ab", ["1"] * dim, [True] * dim, [math.nan] * dim, [1.0] * (dim + 1), np.ones((1, dim))):
        with pytest.raises(ValueError, match="linear impulse"):
            env.apply_impulse(bad)
    with pytest.raises(ValueError, match="angular impulse"):
        env.apply_impulse(np.zeros(dim), "0" if dim == 2 else ["0"] * 3)


def test_two_k_pi_runs_past_its_default_episode_time_with_its_controller():
    from uact_gym.envs.two_k_pi import TwoKPiEnv

    for env, steps in ((gym.make("UAct/2kPi-v0", max_episode_steps=1500), 1500), (TwoKPiEnv(episode_time=math.inf), 1200)):
        k, terminated, truncated = run_controlled(env, limit=steps)
        assert (k, terminated) == (steps, False)
