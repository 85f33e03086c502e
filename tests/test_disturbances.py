"""The one disturbance API (``UActEnv.apply_wrench``): what it delivers, on both engines.

A free rigid body on each engine (a pymunk puck under gravity, a MuJoCo free box under
gravity) checks the physics: the momentum changes by force × duration (+ the impulse, +
m g t), the angular momentum by torque × duration. The registered envs check the plumbing:
validation, the 2kPi push option and an impulse adding on MuJoCo's force row, copies taken
mid-push, and ``RandomPushes`` on every id.
"""

import copy
import dataclasses
import math
import pickle

import gymnasium as gym
import mujoco
import numpy as np
import pymunk
import pytest

import uact_gym
from uact_gym.envs.mujoco_base import MujocoSimEnv
from uact_gym.envs.pymunk_base import PymunkEnv
from uact_gym.models._params import ModelParams, ModelTask
from uact_gym.models.interface import ObservationBlock, layout
from uact_gym.wrappers import RandomPushes

G = 9.81


@dataclasses.dataclass(frozen=True)
class BodyParams(ModelParams):
    mass: float = 2.0
    inertia: float = 0.3


@dataclasses.dataclass(frozen=True)
class NoTask(ModelTask):
    """A free body has no task."""


class _FreeBody:
    """Hooks shared by the two free-body envs: the state is the engine's own, no action."""

    params_cls = BodyParams
    task_cls = NoTask
    action_names = ("unused",)
    disturbance_bodies = ("puck", "other")

    def _action_bound(self):
        return np.ones(1)

    def _initial_state(self):
        return np.zeros(len(self.state_names))

    def _observation(self, state):
        return state.astype(np.float32)

    def _reward(self, state, action):
        return 0.0, {}


class FreePuck(_FreeBody, PymunkEnv):
    """Two free pymunk bodies under gravity −g e_y (10 substeps of 1 ms per step)."""

    state_names = ("x", "y", "angle", "x_dot", "y_dot", "angle_dot")
    layout_of = staticmethod(lambda task: layout(ObservationBlock("state", 6, "SI")))
    option_defaults = {"substeps": 10, "control_period": 0.01, "episode_time": 10.0}

    def _build_space(self, space):
        space.gravity = (0.0, -G)
        self.puck = pymunk.Body(self.params.mass, self.params.inertia)
        self.other = pymunk.Body(1.0, 1.0)
        space.add(self.puck, self.other)

    def _apply_forces(self, action):
        pass

    def get_state(self):
        b = self.puck
        return np.array([b.position.x, b.position.y, b.angle, b.velocity.x, b.velocity.y, b.angular_velocity])

    def set_state(self, state):
        self.puck.position, self.puck.angle = (state[0], state[1]), state[2]
        self.puck.velocity, self.puck.angular_velocity = (state[3], state[4]), state[5]

    def momentum(self):
        """Linear (2,) and angular (1,) momentum of the puck, N·s and N·m·s."""
        b = self.puck
        return np.array([b.mass * b.velocity.x, b.mass * b.velocity.y]), np.array([b.moment * b.angular_velocity])


class FreeBox(_FreeBody, MujocoSimEnv):
    """Two free MuJoCo bodies (spherical inertia) under gravity −g e_z (5 steps of 2 ms)."""

    state_names = ("x", "y", "z", "vx", "vy", "vz")
    layout_of = staticmethod(lambda task: layout(ObservationBlock("state", 6, "SI")))
    option_defaults = {"timestep": 0.002, "control_period": 0.01, "episode_time": 10.0}

    def _model_xml(self):
        p = self.params
        return f"""<mujoco><option gravity="0 0 {-G}"/><worldbody>
          <body name="puck"><freejoint/><inertial pos="0 0 0" mass="{p.mass}" diaginertia="{p.inertia} {p.inertia} {p.inertia}"/></body>
          <body name="other" pos="1 0 0"><freejoint/><inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body>
        </worldbody></mujoco>"""

    def _set_control(self, action):
        pass

    def get_state(self):
        return np.concatenate([self.data.qpos[:3], self.data.qvel[:3]])

    def set_state(self, state):
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:3], self.data.qvel[:3] = state[:3], state[3:]
        mujoco.mj_forward(self.model, self.data)

    def momentum(self):
        """Linear (3,) and angular (3,) momentum of the puck (the latter about its centre of mass)."""
        m, d = self.model, self.data
        mujoco.mj_forward(m, d)
        mujoco.mj_subtreeVel(m, d)
        body = m.body("puck").id
        return m.body_subtreemass[body] * d.subtree_linvel[body].copy(), d.subtree_angmom[body].copy()


FREE = [FreePuck, FreeBox]


def gravity_impulse(env, seconds):
    """The impulse of gravity on the puck over ``seconds``, N·s (world, as the force)."""
    axis = np.zeros(env.wrench_shape[0])
    axis[-1] = -G * env.params.mass * seconds
    return axis


def torque_of(env, spatial):
    """A torque of the env's shape from a spatial one (planar: its z component)."""
    return np.asarray(spatial, dtype=np.float64)[-1:] if env.wrench_shape[1] == 1 else np.asarray(spatial, dtype=np.float64)


@pytest.mark.parametrize("env_cls", FREE)
@pytest.mark.parametrize("duration", [0.03, 0.0237, 0.0004])
def test_a_push_delivers_force_times_duration(env_cls, duration):
    """Δp = F·d + (gravity's impulse), ΔL = τ·d, for whole steps (0.03 s), a partial last
    physics step (0.0237 s) and a push shorter than one physics step (0.4 ms)."""
    env = env_cls()
    env.reset(seed=0)
    n_force = env.wrench_shape[0]
    force = np.array([3.0, -2.0, 1.5][:n_force])
    torque = torque_of(env, [0.4, -0.2, 0.7])
    p0, l0 = env.momentum()
    env.apply_wrench(force, torque, duration=duration)
    steps = 5  # 0.05 s: longer than every push
    for _ in range(steps):
        env.step(np.zeros(1))
    p1, l1 = env.momentum()
    np.testing.assert_allclose(p1 - p0, force * duration + gravity_impulse(env, steps * env.control_period),
                               rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(l1 - l0, torque * duration, rtol=1e-9, atol=1e-12)
    assert env._wrenches == ()  # finished pushes are dropped


@pytest.mark.parametrize("env_cls", FREE)
def test_a_push_acts_only_for_its_duration(env_cls):
    """Half-way through a 0.04 s push the momentum has changed by F·0.02 s (a push is
    spread over its duration, not delivered at once), and the other body felt nothing."""
    env = env_cls()
    env.reset(seed=0)
    force = np.full(env.wrench_shape[0], 2.0)
    p0, _ = env.momentum()
    env.apply_wrench(force, duration=0.04)
    env.step(np.zeros(1))
    env.step(np.zeros(1))
    p1, _ = env.momentum()
    np.testing.assert_allclose(p1 - p0, force * 0.02 + gravity_impulse(env, 0.02), rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("env_cls", FREE)
@pytest.mark.parametrize("duration", [None, 0, 0.0])
def test_an_impulse_changes_momentum_by_its_size(env_cls, duration):
    env = env_cls()
    env.reset(seed=0)
    impulse = np.array([0.3, 0.1, -0.2][: env.wrench_shape[0]])
    angular = torque_of(env, [0.05, 0.02, -0.04])
    p0, l0 = env.momentum()
    env.apply_wrench(impulse, angular, duration=duration)
    env.step(np.zeros(1))
    p1, l1 = env.momentum()
    np.testing.assert_allclose(p1 - p0, impulse + gravity_impulse(env, env.control_period), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(l1 - l0, angular, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("env_cls", FREE)
def test_a_push_and_an_impulse_at_the_same_time_add_up(env_cls):
    """An impulse during an active push adds to it: Δp = F·d + J (MuJoCo used to write the
    impulse over the push's force row and then zero it, losing the rest of the push)."""
    env = env_cls()
    env.reset(seed=0)
    n = env.wrench_shape[0]
    force, impulse = np.full(n, 4.0), np.array([0.0, 0.25, 0.5][:n])
    p0, _ = env.momentum()
    env.apply_wrench(force, duration=0.05)
    env.step(np.zeros(1))
    env.apply_impulse(impulse)  # the push is active over the whole next step
    env.apply_wrench(-0.5 * force, duration=0.01)  # and a second push, for that step only
    for _ in range(5):
        env.step(np.zeros(1))
    p1, _ = env.momentum()
    expected = force * 0.05 + impulse - 0.5 * force * 0.01 + gravity_impulse(env, 6 * env.control_period)
    np.testing.assert_allclose(p1 - p0, expected, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("env_cls", FREE)
def test_each_body_gets_its_own_push(env_cls):
    env = env_cls()
    env.reset(seed=0)
    force = np.full(env.wrench_shape[0], 1.0)
    p0, _ = env.momentum()
    env.apply_wrench(force, duration=0.02, body="other")
    env.step(np.zeros(1))
    env.step(np.zeros(1))
    p1, _ = env.momentum()
    np.testing.assert_allclose(p1 - p0, gravity_impulse(env, 0.02), rtol=1e-9, atol=1e-12)  # the puck: gravity only


def test_the_two_k_pi_push_option_and_an_impulse_add_on_the_force_row(monkeypatch):
    """2kPi: during the reset option's push, an impulse adds J / timestep to the force row
    on its first physics step, and the push goes on over every physics step of its window
    (before, the impulse overwrote the row and then zeroed it: the rest of that control
    period had no push)."""
    env = gym.make("UAct/2kPi-v0").unwrapped
    push = {"time": 0.008, "force": (0.0, 1.5, -0.5), "duration": 0.012}  # control steps 2, 3, 4
    env.reset(seed=0, options={"push": push})
    body = env.model.body("pendulum").id
    rows = []
    step = mujoco.mj_step

    def recording_step(m, d, nstep=1):
        for _ in range(nstep):
            rows.append(d.xfrc_applied[body].copy())
            step(m, d)

    monkeypatch.setattr(mujoco, "mj_step", recording_step)
    impulse = np.array([0.002, 0.0, 0.001])
    for k in range(7):
        if k == 3:
            env.apply_impulse(impulse)
        env.step(np.zeros(3))
    rows = np.array(rows).reshape(7, env.frame_skip, 6)
    expected = np.zeros_like(rows)
    expected[2:5, :, :3] = push["force"]
    expected[3, 0, :3] += impulse / env.timestep
    np.testing.assert_allclose(rows, expected, rtol=1e-15)


BAD_WRENCHES = [
    (dict(force="ab"), "force"),
    (dict(force=[True, False, True]), "force"),
    (dict(force=[1.0, math.nan, 0.0]), "force"),
    (dict(force=[1.0, math.inf, 0.0]), "force"),
    (dict(force=np.ones(4)), "force"),
    (dict(force=np.ones((1, 3))), "force"),
    (dict(torque=["0", "0", "0"]), "torque"),
    (dict(torque=[math.nan] * 3), "torque"),
    (dict(torque=np.ones(5)), "torque"),
    (dict(duration=-0.1), "duration"),
    (dict(duration=math.nan), "duration"),
    (dict(duration=math.inf), "duration"),
    (dict(duration="1"), "duration"),
    (dict(body="nobody"), "unknown disturbance body 'nobody'"),
    (dict(body=3), "unknown disturbance body 3"),
]


@pytest.mark.parametrize("env_cls", FREE)
@pytest.mark.parametrize("bad, message", BAD_WRENCHES)
def test_a_malformed_wrench_is_refused_naming_the_problem_before_anything_changes(env_cls, bad, message):
    env = env_cls()
    env.reset(seed=0)
    env.step(np.zeros(1))
    n_force, n_torque = env.wrench_shape
    arguments = dict(force=np.ones(n_force), torque=np.ones(n_torque), duration=0.05, body="puck")
    for key, value in bad.items():
        if key in ("force", "torque") and np.ndim(value) == 1 and len(value) == 3:
            value = value[: (n_force if key == "force" else n_torque)]  # the shape is right, the values are not
        arguments[key] = value
    twin = copy.deepcopy(env)
    with pytest.raises(ValueError, match=message):
        env.apply_wrench(**arguments)
    assert env._wrenches == ()
    for _ in range(3):
        assert env.step(np.zeros(1))[0].tobytes() == twin.step(np.zeros(1))[0].tobytes()


def test_an_env_without_disturbance_bodies_cannot_be_pushed():
    class Unpushable(FreePuck):
        disturbance_bodies = ()

    env = Unpushable()
    env.reset(seed=0)
    assert env.push_body is None
    for call in (lambda: env.apply_wrench([1.0, 0.0], duration=0.1), lambda: env.apply_impulse([1.0, 0.0])):
        with pytest.raises(ValueError, match="Unpushable cannot be pushed"):
            call()
    with pytest.raises(ValueError, match="cannot be pushed"):
        RandomPushes(env, magnitude=1.0)


def test_apply_impulse_is_apply_wrench_with_no_duration():
    """Bit for bit, on both engines (pymunk applies it now, MuJoCo over the next step's
    first physics step)."""
    for env_id, linear, angular in (("UAct/Unicycle-v0", [0.5, -0.2], 0.03),
                                    ("UAct/HeavyTop-v0", [0.01, 0.02, 0.0], [0.0, 0.001, 0.002])):
        a, b = gym.make(env_id).unwrapped, gym.make(env_id).unwrapped
        a.reset(seed=4)
        b.reset(seed=4)
        a.apply_impulse(linear, angular)
        b.apply_wrench(linear, angular)
        zero = np.zeros(a.action_space.shape)
        for _ in range(10):
            assert a.step(zero)[0].tobytes() == b.step(zero)[0].tobytes()


def rollout(env, n, seed=1):
    rng = np.random.default_rng(seed)
    return [env.step((0.1 * env.action_space.high * rng.uniform(-1, 1, env.action_space.shape)).astype(np.float32))[0]
            .tobytes() for _ in range(n)]


@pytest.mark.parametrize("env_id", ["UAct/Unicycle-v0", "UAct/DoublePendulum-v0", "UAct/2kPi-v0", "UAct/HeavyTop-v0"])
@pytest.mark.parametrize("duplicate", [copy.deepcopy, lambda env: pickle.loads(pickle.dumps(env))])
def test_a_copy_taken_mid_push_continues_bit_identically(env_id, duplicate):
    """Copies (pymunk: by replaying the episode) keep the active pushes, their remaining
    time and a pending impulse; the pushes are felt (the copy differs from an unpushed run)."""
    make = lambda: gym.make(env_id).unwrapped  # noqa: E731
    options = {"push": {"time": 0.02, "force": (0.0, 1.0, 0.0), "duration": 0.1}} if env_id == "UAct/2kPi-v0" else None
    env, unpushed = make(), make()
    env.reset(seed=3, options=options)
    unpushed.reset(seed=3)
    n_force, n_torque = env.wrench_shape
    env.apply_wrench(0.02 * np.ones(n_force), 0.001 * np.ones(n_torque), duration=20.5 * env.control_period)
    rollout(env, 8)
    rollout(unpushed, 8)
    env.apply_impulse(0.01 * np.ones(n_force))  # pending on MuJoCo
    twin = duplicate(env)
    assert twin._wrenches and len(twin._wrenches) == len(env._wrenches)
    ours, theirs = rollout(env, 25, seed=2), rollout(twin, 25, seed=2)
    assert ours == theirs
    assert ours != rollout(unpushed, 25, seed=2)


def test_a_reset_ends_every_push():
    env = gym.make("UAct/Unicycle-v0").unwrapped
    fresh = gym.make("UAct/Unicycle-v0").unwrapped
    env.reset(seed=0)
    env.apply_wrench([5.0, 0.0], duration=100.0)
    env.step(np.zeros(1))
    env.reset(seed=1)
    fresh.reset(seed=1)
    assert env._wrenches == ()
    assert rollout(env, 10) == rollout(fresh, 10)


@pytest.mark.parametrize("env_id", list(uact_gym.ENV_IDS))
def test_random_pushes_push_every_registered_id_by_its_declared_shape(env_id):
    """Every id declares bodies to push and its wrench shape; RandomPushes pushes the
    default body horizontally (±x planar, in the x-y plane spatial) and it is felt."""
    base = gym.make(env_id).unwrapped
    assert base.disturbance_bodies and base.push_body == base.disturbance_bodies[0]
    assert base.wrench_shape in ((2, 1), (3, 3))
    for body in base.disturbance_bodies:  # every declared body exists in the scene
        base.reset(seed=0)
        base.apply_wrench(np.zeros(base.wrench_shape[0]), duration=base.control_period, body=body)
        base.step(np.zeros(base.action_space.shape))
    env = RandomPushes(gym.make(env_id), magnitude=1e-3, rate=40.0 / base.control_period)  # every step
    plain = gym.make(env_id)
    env.reset(seed=0)
    plain.reset(seed=0)
    zero = np.zeros(env.action_space.shape, np.float32)
    pushes, differs = [], False
    for _ in range(5):
        obs, *_, info = env.step(zero)
        differs |= obs.tobytes() != plain.step(zero)[0].tobytes()
        pushes.append(info["push"])
    assert all(p is not None and p.shape == (base.wrench_shape[0],) for p in pushes)
    assert all(np.linalg.norm(p) == pytest.approx(1e-3) for p in pushes)
    if base.wrench_shape[0] == 2:
        assert all(p[1] == 0.0 for p in pushes)
    else:
        assert all(p[2] == 0.0 for p in pushes)
    assert differs


def test_random_pushes_read_the_wrench_shape_not_the_engine():
    """A planar env with no pymunk ``space`` gets planar pushes, a spatial one that has a
    ``space`` attribute gets spatial ones (the wrapper once told them apart by ``space``)."""

    class Recorder(gym.Env):
        observation_space = gym.spaces.Box(-1.0, 1.0, (1,))
        action_space = gym.spaces.Box(-1.0, 1.0, (1,))
        control_period = 0.01
        disturbance_bodies = ("b",)

        def __init__(self, shape, space):
            self.wrench_shape, self.pushed = shape, []
            if space:
                self.space = object()

        def reset(self, *, seed=None, options=None):
            return np.zeros(1, np.float32), {}

        def step(self, action):
            return np.zeros(1, np.float32), 0.0, False, False, {}

        def apply_wrench(self, force, torque=None, duration=None, body=None):
            self.pushed.append(np.asarray(force))

    for shape, space in (((2, 1), False), ((3, 3), True)):
        base = Recorder(shape, space)
        env = RandomPushes(base, magnitude=2.0, rate=100.0)
        env.reset(seed=0)
        for _ in range(20):
            env.step(np.zeros(1, np.float32))
        assert base.pushed and all(p.shape == (shape[0],) for p in base.pushed)
        assert any(p[1] != 0.0 for p in base.pushed) == (shape[0] == 3)
