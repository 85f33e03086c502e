"""``uact-eval ENV --benchmark``: run the protocol for the command's policies and write the
scorecard into the run's folder.

    uact-eval UAct/HeavyTop-v1 --benchmark --policy analytic --policy ppo --workers 2
    uact-eval UAct/HeavyTop-v1 --benchmark --levels reduced --episodes 2      # a quick check

Writes ``scorecard.json``, ``scorecard.md``, ``scorecard.png`` (success vs level per axis,
one line per policy; not with ``--no-plots``) and ``summary.json`` (what was run, as for
every ``uact-eval`` run, and the list of files). Exit status as ``uact-eval``'s: 1 when
units failed (their cells are empty and listed; the files are still written).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from uact_gym.benchmark import figure, scorecard
from uact_gym.benchmark.protocol import run_benchmark

FILES = ("scorecard.json", "scorecard.md", "scorecard.png")


def run(config: Any, out: Path) -> int:
    """Run the benchmark of a checked ``cli.RunConfig`` (``config.benchmark``) into ``out``."""
    from uact_gym.evaluation import cli

    where = "this process" if config.workers == 1 and config.backend != "ray" else f"{config.backend}"
    print(f"{config.env_id}: benchmark ({config.level_set} levels, {config.episodes} episodes per level, {where})",
          file=sys.stderr)
    result = run_benchmark(config.env_id, config.policies, labels=config.labels, episodes=config.episodes,
                           seed=config.seed, level_set=config.level_set, env_kwargs=config.env_kwargs,
                           algo=config.algo, workers=config.workers, backend=config.backend, address=config.address)
    for failure in result.failures:
        print(f"uact-eval: {failure.unit.describe()}: {' '.join(failure.error.split())}", file=sys.stderr)
    card = scorecard.build(result)
    written = [scorecard.write_json(card, out / "scorecard.json")]
    picture = None
    if config.plots:
        picture = figure.save(card, out / "scorecard.png")
    (out / "scorecard.md").write_text(scorecard.markdown(card, picture.name if picture else None))
    written.append(out / "scorecard.md")
    if picture:
        written.append(picture)
    written.append(out / "summary.json")
    summary = {**cli.run_record(config), "benchmark": {"level_set": config.level_set},
               "failures": card["failures"], "files": [p.name for p in written]}
    (out / "summary.json").write_text(json.dumps(summary, indent=1, default=str))
    print(scorecard.markdown(card).split("\n## Nominal costs")[0])
    print(f"wrote {len(written)} files to {out}: " + ", ".join(p.name for p in written))
    if result.failures:
        print(f"uact-eval: {len(result.failures)} units failed (above); their cells are empty in {out}", file=sys.stderr)
        return 1
    return 0


__all__ = ["FILES", "run"]
