"""Fingerprints of rollouts, to check that a refactoring changes no observation, action,
reward or episode end: ``python scripts/rollout_fingerprint.py --write before.json`` on the
old code, then ``--compare before.json`` on the new (exit status 1 and the differing cases
listed when anything differs).

Each case is one id with task arguments, run for a few episodes at fixed seeds under the
reference controller and under seeded random actions; its fingerprint is a SHA-256 of every
observation, action, reward, termination and truncation flag, the info's state, metrics and
success, plus the observation and action spaces. ``--only`` restricts to ids containing a
string (e.g. ``--only 2kPi``). ``--ids latest`` runs the same cases on each system's latest
id (``uact_gym.LATEST_ENV_IDS``, e.g. ``-v1``) instead of ``-v0``.

``--write`` also keeps one SHA-256 per field of the rollout (observation, action, reward,
each metric and reward term...: :class:`Digests`), and ``--compare`` against such a file
names the fields a differing case differs in; files holding the rollout digests alone
(written before) compare as before.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys

import gymnasium as gym
import numpy as np

import uact_gym  # noqa: F401  (registers the ids)
from uact_gym import baselines

#: (id, kwargs, steps per episode): the default task of every id and its variants
CASES: tuple[tuple[str, dict, int], ...] = (
    ("UAct/Unicycle-v0", {}, 300),
    ("UAct/Unicycle-v0", {"scenario": 3}, 300),
    ("UAct/Unicycle-v0", {"speed_schedule": [(0.5, 2.0), (1.5, -1.0)], "wheel_speed_command": 1.0}, 300),
    ("UAct/HeavyTop-v0", {}, 300),
    ("UAct/HeavyTop-v0", {"spin_fraction": 0.2, "tilt_range": (0.1, 0.15), "h": 0.08}, 300),
    ("UAct/Diver-v0", {}, 150),
    ("UAct/Diver-v0", {"task": "entry"}, 150),
    ("UAct/Diver-v0", {"task": "entry", "t_f": 1.2, "entry_angle": 3.0}, 120),
    ("UAct/DoublePendulum-v0", {}, 300),
    ("UAct/DoublePendulum-v0", {"task": "track"}, 300),
    ("UAct/2kPi-v0", {}, 400),
    ("UAct/2kPi-v0", {"task": "stabilize"}, 300),
    ("UAct/2kPi-v0", {"actuation": "torque"}, 300),
    ("UAct/CartPendulumSync-v0", {}, 300),
    ("UAct/CartPendulumSync-v0", {"n_carts": 2, "amplitude": 0.15}, 300),
    ("UAct/SphericalPendulum-v0", {}, 300),
)
SEEDS = (0, 1)


class Digests:
    """The SHA-256 of a whole rollout (every value in order: the fingerprint) and one per
    field (``observation``, ``action``, ``reward``, ``terminated``, ``truncated``, ``state``,
    ``time``, ``is_success``, ``metrics.<name>``, ``reward_terms.<name>``, ``failure``,
    ``spaces``), to tell which field a difference is in. SHA-256 reads a stream, so feeding
    values one at a time gives the rollout digest of feeding them together."""

    def __init__(self):
        self.rollout = hashlib.sha256()
        self.fields: dict = {}  # field -> its hashlib.sha256 object

    def feed(self, field: str, *arrays) -> None:
        for array in arrays:
            self.feed_bytes(field, np.ascontiguousarray(np.asarray(array, dtype=np.float64)).tobytes())

    def feed_bytes(self, field: str, data: bytes) -> None:
        self.rollout.update(data)
        if field not in self.fields:
            self.fields[field] = hashlib.sha256()
        self.fields[field].update(data)


def _info(digests: Digests, info: dict) -> None:
    digests.feed("state", info["state"])
    digests.feed("time", info["time"])
    digests.feed("is_success", float(info["is_success"]))
    for group in ("metrics", "reward_terms"):
        for name in sorted(info[group]):
            digests.feed(f"{group}.{name}", info[group][name])
    digests.feed_bytes("failure", str(info.get("failure")).encode())


def fingerprint(env_id: str, kwargs: dict, steps: int, policy: str) -> dict:
    """``{"rollout": SHA-256 of the whole rollout, "fields": {field: SHA-256}}`` (hex)."""
    digests = Digests()
    env = gym.make(env_id, **kwargs)
    digests.feed("spaces", env.observation_space.low, env.observation_space.high, env.action_space.low,
                 env.action_space.high)
    controller = baselines.make(env) if policy == "reference" else None
    for seed in SEEDS:
        obs, info = env.reset(seed=seed)
        digests.feed("observation", obs)
        _info(digests, info)
        rng = np.random.default_rng(seed)
        for t in range(steps):
            if controller is None:
                action = rng.uniform(env.action_space.low, env.action_space.high).astype(np.float32)
            else:
                action, _ = controller.predict(obs, episode_start=t == 0)
            obs, reward, terminated, truncated, info = env.step(action)
            digests.feed("action", action)
            digests.feed("observation", obs)
            digests.feed("reward", reward)
            digests.feed("terminated", float(terminated))
            digests.feed("truncated", float(truncated))
            _info(digests, info)
            if terminated or truncated:
                break
    env.close()
    return {"rollout": digests.rollout.hexdigest(), "fields": {k: v.hexdigest() for k, v in sorted(digests.fields.items())}}


def cases(ids: str) -> tuple[tuple[str, dict, int], ...]:
    """The cases for ``ids``: ``"v0"`` the table above, ``"latest"`` the same rows on each
    system's latest id (the table's ``-v0`` replaced by the id in ``uact_gym.LATEST_ENV_IDS``)."""
    if ids == "v0":
        return CASES
    if ids != "latest":
        raise ValueError(f"ids must be 'v0' or 'latest', got {ids!r}")
    latest = {env_id.rsplit("-v", 1)[0]: env_id for env_id in uact_gym.LATEST_ENV_IDS}
    return tuple((latest[env_id.rsplit("-v", 1)[0]], kwargs, steps) for env_id, kwargs, steps in CASES)


def all_fingerprints(only: str | None, ids: str = "v0") -> dict[str, dict]:
    out = {}
    for env_id, kwargs, steps in cases(ids):
        if only and only not in env_id:
            continue
        for policy in ("reference", "random"):
            key = f"{env_id} {json.dumps(kwargs, sort_keys=True)} {policy}"
            out[key] = fingerprint(env_id, kwargs, steps, policy)
            print(f"{out[key]['rollout'][:12]}  {key}", flush=True)
    return out


def _rollout(value: str | dict | None) -> str | None:
    """The rollout digest of a file's entry (files written before the fields were kept hold it alone)."""
    return value["rollout"] if isinstance(value, dict) else value


def differing_fields(before: dict, now: dict) -> list[str]:
    """The fields whose digests differ (or that one of the two lacks)."""
    names = sorted(set(before["fields"]) | set(now["fields"]))
    return [name for name in names if before["fields"].get(name) != now["fields"].get(name)]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--write", metavar="FILE")
    group.add_argument("--compare", metavar="FILE")
    parser.add_argument("--only", help="only the ids containing this string")
    parser.add_argument("--ids", choices=("v0", "latest"), default="v0",
                        help="the -v0 ids (default) or each system's latest id")
    args = parser.parse_args(argv)
    prints = all_fingerprints(args.only, args.ids)
    if args.write:
        with open(args.write, "w") as f:
            json.dump(prints, f, indent=1)
        return 0
    with open(args.compare) as f:
        before = json.load(f)
    differing = [k for k, v in prints.items() if _rollout(before.get(k)) != v["rollout"]]
    for key in differing:
        fields = differing_fields(before[key], prints[key]) if isinstance(before.get(key), dict) else None
        print(f"DIFFERS: {key}" + ("" if fields is None else f" (fields: {', '.join(fields)})"))
    print(f"{len(prints) - len(differing)}/{len(prints)} identical")
    return 1 if differing else 0


if __name__ == "__main__":
    sys.exit(main())
