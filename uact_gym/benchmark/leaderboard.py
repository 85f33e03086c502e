"""The leaderboard: one markdown table over the scorecards of a folder (every env, every
policy), with each env's figure copied next to it.

    python train/compare.py --scorecards runs/eval --readme

Every ``scorecard.json`` under the folder is read (links followed once); per env and policy
the newest full-protocol scorecard counts (``timing.created_utc``; reduced runs are quick
checks, not scores, and are skipped), so an env's policies may come from separate runs (of
the same levels; e.g. the agents with fewer episodes per level), drawn in one figure. Rows:
env (system-table order), policy (``analytic`` first), nominal success with its Wilson
95 % interval, performance IQM, robustness, the weakest axis with its breaking point, and a
link to the env's figure.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from uact_gym.benchmark import figure, scorecard


def find(folder: Path) -> list[Path]:
    """Every ``scorecard.json`` under ``folder``, each file once (a ``latest`` link and
    its target are one file)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ValueError(f"no folder {folder} to read scorecards from")
    seen, found = set(), []
    for path in sorted(folder.rglob("scorecard.json")):
        real = path.resolve()
        if real not in seen:
            seen.add(real)
            found.append(path)
    return found


def newest_per_env(paths: list[Path]) -> tuple[dict[str, tuple[Path, dict[str, Any]]], list[str]]:
    """``({env_id: (path, scorecard)}, notes)``: per env, the newest full scorecard of each
    of its policies, merged into one scorecard of the env (its ``policies`` from the
    several runs, each entry keeping its own ``episodes`` per level; ``path`` the newest
    file), and one note per file skipped (reduced levels, unreadable, other levels)."""
    newest: dict[tuple[str, str], tuple[tuple[str, str], Path, dict[str, Any]]] = {}
    notes = []
    for path in paths:
        try:
            card = scorecard.read(path)
        except ValueError as error:
            notes.append(str(error))
            continue
        if card["level_set"] != "full":
            notes.append(f"{path}: {card['level_set']} levels, not a score (skipped)")
            continue
        key = (card["timing"].get("created_utc") or "", str(path))
        for label in card["policies"]:
            slot = (card["env_id"], label)
            if slot not in newest or key > newest[slot][0]:
                newest[slot] = (key, path, card)
    chosen: dict[str, tuple[Path, dict[str, Any]]] = {}
    for (env_id, label), (key, path, card) in sorted(newest.items(), key=lambda item: item[1][0]):
        entry = dict(card["policies"][label], episodes=card["episodes"])
        if env_id not in chosen:
            merged = dict(card, policies={})
            chosen[env_id] = (path, merged)
        merged_path, merged = chosen[env_id]
        if merged["protocol"]["axes"] != card["protocol"]["axes"]:
            notes.append(f"{path}: {env_id} {label} ran other levels than the env's other scorecards (skipped)")
            continue
        merged["policies"][label] = entry
        chosen[env_id] = (path, merged)  # the newest file of the env
    return chosen, notes


def figure_name(env_id: str) -> str:
    """The file name of an env's figure in the docs: ``UAct_HeavyTop-v1.png``."""
    return env_id.replace("/", "_") + ".png"


def env_order(env_id: str) -> tuple[int, str]:
    """Sort key: the system table's order (any version of a system together), unknown ids last."""
    from uact_gym import systems

    ids = [row.env_id.rsplit("-v", 1)[0] for row in systems.SYSTEMS]
    stem = env_id.rsplit("-v", 1)[0]
    return (ids.index(stem) if stem in ids else len(ids), env_id)


def rows(chosen: dict[str, tuple[Path, dict[str, Any]]], link_prefix: str = "") -> list[str]:
    """The table's lines (header included)."""
    lines = ["| env | policy | success [95 % CI] | performance (IQM) | robustness | weakest axis (breaking point) "
             "| episodes / level | figure |", "|---|---|---|---|---|---|---|---|"]
    for env_id in sorted(chosen, key=env_order):
        path, card = chosen[env_id]
        link = f"[figure]({link_prefix}{figure_name(env_id)})"
        for label in sorted(card["policies"], key=lambda name: (name != "analytic", name)):
            entry = card["policies"][label]
            name = entry.get("method", label)
            nominal = entry["nominal"]
            episodes = entry.get("episodes", card["episodes"])
            if nominal is None:
                lines.append(f"| `{env_id}` | {name} | failed | — | — | — | {episodes} | {link} |")
                continue
            s = nominal["success"]
            weakest = entry["weakest_axis"]
            weak = "—" if weakest is None else scorecard.weakest_text(card, weakest)
            rob = "—" if entry["robustness"] is None else f"{entry['robustness']:.2f}"
            lines.append(f"| `{env_id}` | {name} | {100 * s['mean']:.0f} % [{100 * s['ci'][0]:.0f}, "
                         f"{100 * s['ci'][1]:.0f}] | {nominal['performance']['iqm']:.2f} | {rob} | {weak} | {episodes} "
                         f"| {link} |")
    return lines


def collect(folder: Path, figures_to: Path) -> tuple[dict[str, tuple[Path, dict[str, Any]]], list[str]]:
    """``(newest_per_env, notes)`` of the scorecards under ``folder``, each env's figure
    copied into ``figures_to`` as :func:`figure_name`; ``ValueError`` if no full
    scorecard is found."""
    chosen, notes = newest_per_env(find(folder))
    if not chosen:
        raise ValueError(f"no full-protocol scorecard under {folder}" + (f" ({'; '.join(notes)})" if notes else ""))
    figures_to = Path(figures_to)
    figures_to.mkdir(parents=True, exist_ok=True)
    for env_id, (_, card) in chosen.items():  # one figure per env, a line per policy of every run
        figure.save(card, figures_to / figure_name(env_id))
    return chosen, notes


def table(chosen: dict[str, tuple[Path, dict[str, Any]]], link_prefix: str = "") -> str:
    """The leaderboard's markdown: :func:`rows` (figure links ``link_prefix`` + the figure's
    name) and a note on what the columns mean."""
    note = ("\n\nSeeded episodes per level as the column says; success is each env's `is_success` at "
            "the last step, performance the IQM of success × (1 − mean tanh(cost / normalizer)), robustness the mean "
            "success over the axes' levels (docs/benchmark.md). Produced by `python train/compare.py --scorecards "
            "<folder> --readme` from the scorecards of `uact-eval ENV --benchmark`.\n")
    return "\n".join(rows(chosen, link_prefix)) + note


__all__ = ["collect", "figure_name", "find", "newest_per_env", "rows", "table"]
