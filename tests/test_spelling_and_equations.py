"""One spelling (American ``-ize``) for identifiers and accepted values, the double
pendulum's former ``task="stabilise"`` kept as a deprecated alias, and the diver's
equations written once (the env's metrics are the model's definitions)."""

import ast
import pathlib
import re
import warnings

import gymnasium as gym
import numpy as np
import pytest

import uact_gym
from uact_gym.envs import double_pendulum, two_k_pi
from uact_gym.models import diver as diver_model

PACKAGE = pathlib.Path(uact_gym.__file__).parent
#: British ``-ise``/``-isation`` forms of the ``-ize`` verbs this field uses
BRITISH = re.compile(
    r"(stabil|synchron|normal|initial|vector|serial|parametr|linear|factor|summar|recogn|optim|random|organ|"
    r"minim|maxim|discret|real|character|visual|penal|regular|special|general|util|symmetr|central|custom|"
    r"standard|author|final|categor|memo|emphas|apolog|critic)is(e|ed|es|er|ers|ing|ation|ations)(?![a-z])",
    re.IGNORECASE,
)


def rollout(task, seed=3, steps=150):
    env = gym.make("UAct/DoublePendulum-v0", task=task)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    chunks = [obs.tobytes()]
    for _ in range(steps):
        # a joint PD on the upright plus random torques: a long episode that visits many states
        torque = -300.0 * obs[1:3] - 60.0 * obs[3:5] + rng.uniform(-5.0, 5.0, size=2)
        obs, reward, terminated, truncated, _ = env.step(torque.astype(np.float32))
        chunks += [obs.tobytes(), np.float64(reward).tobytes(), bytes([terminated, truncated])]
        if terminated or truncated:
            break
    return env.unwrapped.task.name, b"".join(chunks)


def test_former_task_name_warns_naming_the_new_one_and_gives_the_same_rollout():
    with pytest.warns(DeprecationWarning, match="'stabilize'"):
        old_task, old = rollout("stabilise")
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        warnings.filterwarnings("ignore", message=".*is out of date")  # Gymnasium's notice that -v1 exists
        new_task, new = rollout("stabilize")
    assert old_task == new_task == "stabilize"
    assert old == new
    assert len(new) == 151 * 9 * 4 + 150 * 10  # all 150 steps ran (9 float32s, a reward and two flags each)


def test_stabilize_is_the_documented_and_default_task():
    assert double_pendulum.TASKS == ("stabilize", "track")
    assert "stabilize" in two_k_pi.TASKS
    assert gym.make("UAct/DoublePendulum-v0").unwrapped.task.name == "stabilize"
    doc = double_pendulum.DoublePendulumEnv.__doc__
    assert '``task="stabilize"``' in doc and '``task="stabilise"``' not in doc
    with pytest.raises(ValueError, match="task"):
        gym.make("UAct/DoublePendulum-v0", task="stabilse")


def _docstring_nodes(tree):
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
                yield first.value


def _deprecated_alias_keys(tree):
    """The keys of ``DEPRECATED_* = {...}`` tables: the old spellings kept on purpose."""
    for node in ast.walk(tree):
        if (isinstance(node, ast.Assign) and isinstance(node.value, ast.Dict)
                and any(isinstance(t, ast.Name) and t.id.startswith("DEPRECATED_") for t in node.targets)):
            yield from node.value.keys


def british_spellings(source: str) -> list[str]:
    """Identifiers and string values (not docstrings, not comments) of ``source`` spelled -ise."""
    tree = ast.parse(source)
    skip = {id(n) for n in _docstring_nodes(tree)} | {id(n) for n in _deprecated_alias_keys(tree)}
    words = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in skip:
            words.append(node.value)
        elif isinstance(node, ast.Name):
            words.append(node.id)
        elif isinstance(node, ast.Attribute):
            words.append(node.attr)
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            words.append(node.name)
        elif isinstance(node, ast.arg):
            words.append(node.arg)
        elif isinstance(node, ast.keyword) and node.arg:
            words.append(node.arg)
        elif isinstance(node, ast.alias):
            words.append(node.asname or node.name)
    return [match.group(0) for word in words for match in BRITISH.finditer(word)]


def test_the_spelling_check_sees_identifiers_and_values_but_not_prose():
    source = ('"""We stabilise prose."""\n'
              'DEPRECATED_TASKS = {"stabilise": "stabilize"}\n'
              'def synchronised(normalise=1):\n    """Docstrings may say initialise."""\n'
              '    return f(task="stabilise", linearisation=normalise)  # comments: vectorised\n')
    assert sorted(british_spellings(source)) == sorted(["synchronised", "normalise", "normalise", "stabilise", "linearisation"])


def test_no_identifier_or_accepted_value_in_the_package_is_spelled_ise():
    found = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        words = british_spellings(path.read_text(encoding="utf-8"))
        if words:
            found[str(path.relative_to(PACKAGE))] = words
    assert found == {}


def test_no_equation_has_a_second_fast_spelling():
    """The equations live once: no ``*_fast`` twin anywhere in the package."""
    names = [node.name for path in PACKAGE.rglob("*.py") for node in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
             if isinstance(node, (ast.FunctionDef, ast.ClassDef)) and node.name.endswith("_fast")]
    assert names == []


def test_diver_metrics_are_the_models_definitions_of_the_state():
    """The env's feet–hands gap is |hands − feet| of ``joint_positions`` exactly, and its
    angular momentum the link sum ``Σ mᵢ (rᵢ − r_c) × (ṙᵢ − ṙ_c) + Iᵢ θ̇ᵢ`` (to round-off),
    at every step of a seeded episode under random torques."""
    env = gym.make("UAct/Diver-v0", L1=0.8, m3=12.0)
    p = env.unwrapped.params
    env.reset(seed=5)
    rng = np.random.default_rng(5)
    for _ in range(40):
        _, _, terminated, truncated, info = env.step(rng.uniform(-40.0, 40.0, size=2).astype(np.float32))
        q, qd = info["state"][:5], info["state"][5:]
        ends = diver_model.joint_positions(q, p)
        assert info["metrics"]["feet_hands_gap"] == np.linalg.norm(ends["hands"] - ends["feet"])
        r = diver_model.link_centres(q, p)
        v, omega = diver_model.link_velocities(q, qd, p)
        d, dv = r - p.masses @ r / p.total_mass, v - p.masses @ v / p.total_mass
        H = np.sum(p.masses * (d[:, 0] * dv[:, 1] - d[:, 1] * dv[:, 0])) + p.inertias @ omega
        assert info["metrics"]["angular_momentum"] == pytest.approx(H, rel=1e-12, abs=1e-12)
        if terminated or truncated:
            break
