"""Episodes per second of one evaluation on each backend of ``uact_gym.execution``.

    python benchmarks/bench_parallel.py [--episodes 100] [--json out.json]

For one pymunk env (CartPendulumSync-v0) and one MuJoCo env (HeavyTop-v0), the reference
controller's ``--episodes`` episodes (seeds 0, 1, ...) on: 1 local worker (the plain
loop in this process), 2 local worker processes (joblib/loky), and a local Ray started
with 2 CPUs. All three run the same plan (units of at most 25 episodes), and the episodes
are checked to be identical across backends.

Reported per backend: its start-up cost, measured cold as the time to the first result of
an empty unit (a fresh loky pool; ``ray.init`` included for Ray), and per env the
wall-clock of the evaluation on the then warm backend (each worker still builds its env
and controller), its episodes/s and its speed-up over 1 worker. Speed is reported, never asserted: the machine is shared, only ratios
within one run mean something, and the load average is printed beside them; ``--repeat``
measures each backend several times in alternating order and keeps its fastest, which
filters out other processes' bursts on a shared machine.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from uact_gym.execution import episodes_of, plan_episode_units, run_episode_unit, run_units

ENVS = ("UAct/CartPendulumSync-v0", "UAct/HeavyTop-v0")
BACKENDS = (("1 worker", "loky", 1), ("2 workers (loky)", "loky", 2), ("Ray, 2 CPUs", "ray", 2))


def empty_unit(unit: int) -> int:
    """A unit that does nothing: its time to result is the backend's start-up."""
    return unit


def _fresh_loky() -> None:
    from joblib.externals.loky import get_reusable_executor

    get_reusable_executor().shutdown(wait=True, kill_workers=True)


def measure(name: str, backend: str, workers: int, episodes: int) -> dict:
    import ray

    _fresh_loky()
    started_ray = False
    tic = time.perf_counter()
    if backend == "ray":
        ray.init(num_cpus=workers, include_dashboard=False, logging_level="WARNING")
        started_ray = True
    try:
        warm = run_units(list(range(workers)), empty_unit, backend=backend, workers=workers, progress=False)
        startup = time.perf_counter() - tic if backend == "ray" else warm.first_result_s
        out = {"backend": name, "startup_s": startup, "envs": {}}
        for env_id in ENVS:
            units = plan_episode_units(env_id, "analytic", range(episodes), workers=2)
            report = run_units(units, run_episode_unit, backend=backend, workers=workers, progress=False)
            report.raise_for_failures()
            eps = episodes_of(report)
            out["envs"][env_id] = {"seconds": report.seconds, "episodes_per_s": len(eps) / report.seconds,
                                   "returns": [e.episode_return for e in eps], "units": len(units)}
        return out
    finally:
        if started_ray:
            ray.shutdown()


def _fastest(runs: list[dict]) -> dict:
    """The smallest start-up and, per env, the fastest evaluation over repeated runs."""
    best = dict(runs[0], startup_s=min(r["startup_s"] for r in runs), repeats=len(runs))
    best["envs"] = {env_id: min((r["envs"][env_id] for r in runs), key=lambda e: e["seconds"]) for env_id in ENVS}
    return best


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--repeat", type=int, default=1,
                        help="measure every backend this often, in alternating order, and keep each one's fastest")
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)
    load_before = os.getloadavg()
    runs: dict[str, list[dict]] = {name: [] for name, _, _ in BACKENDS}
    for repeat in range(args.repeat):
        for name, backend, workers in BACKENDS if repeat % 2 == 0 else BACKENDS[::-1]:
            runs[name].append(measure(name, backend, workers, args.episodes))
    results = [_fastest(runs[name]) for name, _, _ in BACKENDS]
    load_after = os.getloadavg()
    for env_id in ENVS:
        reference = results[0]["envs"][env_id]["returns"]
        for result in results[1:]:
            assert np.array_equal(result["envs"][env_id]["returns"], reference), f"{result['backend']} differs on {env_id}"

    from rich.console import Console
    from rich.table import Table

    serial = {env_id: results[0]["envs"][env_id]["seconds"] for env_id in ENVS}
    table = Table(title=f"{args.episodes} episodes per env, reference controller, best of {args.repeat}; load average "
                        f"{load_before[0]:.2f} before, {load_after[0]:.2f} after; {os.cpu_count()} cores")
    for column in ["backend", "start-up s"] + [f"{e.split('/')[1]} s (eps/s, ×)" for e in ENVS]:
        table.add_column(column, justify="right")
    for result in results:
        cells = [f"{r['seconds']:.1f} ({r['episodes_per_s']:.2f}, {serial[e] / r['seconds']:.2f}×)"
                 for e, r in result["envs"].items()]
        table.add_row(result["backend"], f"{result['startup_s']:.2f}", *cells)
    Console().print(table)
    print("identical episode returns on every backend: yes")
    if args.json:
        for result in results:
            for r in result["envs"].values():
                r.pop("returns")
        with open(args.json, "w") as handle:
            json.dump({"episodes": args.episodes, "load_before": load_before, "load_after": load_after,
                       "results": results}, handle, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
