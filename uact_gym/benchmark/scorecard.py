"""The scorecard of a benchmark run: ``scorecard.json`` (the numbers) and ``scorecard.md``
(the same, for reading).

Per policy: nominal success (mean, Wilson 95 % interval), performance (IQM of the episode
scores, bootstrap 95 % interval; mean cost of each kind), each applicable axis's success
per level, its mean and breaking point, the robustness score (the mean over the axes of
each axis's mean success) and the weakest axis (the lowest mean). Everything but the
``timing`` section (wall-clock, µs per action, backend, workers, creation time, commit)
depends only on the seeds: two runs of the same command give the same scorecard apart from
``timing``.
"""

from __future__ import annotations

import datetime
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from uact_gym.benchmark.axes import AXES, AXIS
from uact_gym.benchmark.protocol import BenchmarkResult
from uact_gym.benchmark.scores import (BREAKING_SUCCESS, COSTS, breaking_point, costs_used, performance,
                                       performance_summary, robustness, success_summary)

SCORECARD_VERSION = 1


def _rate(outcomes) -> float | None:
    return None if outcomes is None else float(np.mean([o.success for o in outcomes]))


def axis_curve(result: BenchmarkResult, label: str, axis_name: str) -> dict[str, Any]:
    """One axis of one policy: ``levels``, ``success`` per level (``None`` where a unit
    failed), ``mean_success``, ``breaking_point``; ``model`` adds ``per_parameter`` (each
    parameter's success per level) and ``per_parameter_breaking_point``."""
    axis = AXIS[axis_name]
    levels = result.levels[axis_name]
    nominal = _rate(result.nominal.get(label))
    success: list[float | None] = []
    per_parameter: dict[str, list[float | None]] = {name: [] for name in result.ctx.model_params}
    for level in levels:
        if level == axis.nominal:
            success.append(nominal)
            for name in per_parameter:
                per_parameter[name].append(nominal)
            continue
        if axis_name == "model":
            rates = [_rate(result.cells.get((label, axis_name, level, name))) for name in result.ctx.model_params]
            for name, rate in zip(result.ctx.model_params, rates):
                per_parameter[name].append(rate)
            success.append(None if any(r is None for r in rates) else float(np.mean(rates)))
        else:
            success.append(_rate(result.cells.get((label, axis_name, level, None))))
    complete = all(s is not None for s in success)
    curve: dict[str, Any] = {
        "levels": list(levels), "success": success, "complete": complete,
        "mean_success": float(np.mean(success)) if complete else None,
        "breaking_point": breaking_point(levels, success, axis.nominal, axis.two_sided) if complete else None,
    }
    if axis_name == "model":
        curve["per_parameter"] = per_parameter
        curve["per_parameter_breaking_point"] = {
            name: breaking_point(levels, rates, axis.nominal, axis.two_sided) if None not in rates else None
            for name, rates in per_parameter.items()}
    return curve


def nominal_summary(result: BenchmarkResult, label: str) -> dict[str, Any] | None:
    """Success, performance and mean costs of the nominal episodes (``None`` if they failed)."""
    outcomes = result.nominal.get(label)
    if outcomes is None:
        return None
    normalizers = result.spec.normalizers.as_dict()
    scores = [performance(o.success, o.costs(), normalizers) for o in outcomes]
    costs = {}
    for name in COSTS:
        values = np.array([getattr(o, name) for o in outcomes], dtype=np.float64)
        costs[name] = float(np.mean(values[np.isfinite(values)])) if np.isfinite(values).any() else None
    return {"success": success_summary([o.success for o in outcomes]), "performance": performance_summary(scores),
            "costs": costs, "costs_used": costs_used(outcomes), "episode_scores": scores}


def policy_method(env_id: str, argument: str) -> str:
    """What the leaderboard calls a policy: ``analytic``, a shipped agent's training method
    (``td3+dagger``: :func:`uact_gym.agents.zoo.method`), a training run's method for the
    run's own agent file (``ppo+residual``), or the argument itself (another file)."""
    from uact_gym.agents import zoo
    from uact_gym.agents.sb3 import ALGORITHMS
    from uact_gym.evaluation.policies import run_method

    if argument.lower() in (a.lower() for a in ALGORITHMS):
        try:
            return zoo.method(env_id, argument)
        except (OSError, ValueError):
            return argument
    if argument.endswith(".zip"):
        return run_method(Path(argument)) or argument
    return argument


def build(result: BenchmarkResult, extra_timing: dict[str, Any] | None = None) -> dict[str, Any]:
    """The scorecard (a JSON-ready dict) of a run; see the module docstring."""
    protocol = {
        "axes": {name: {"label": AXIS[name].label, "unit": AXIS[name].unit, "nominal": AXIS[name].nominal,
                        "two_sided": AXIS[name].two_sided, "levels": list(result.levels[name])}
                 for name in AXES if name in result.levels},
        "not_applicable": {name: result.not_applicable[name] for name in AXES if name in result.not_applicable},
        "model_parameters": list(result.ctx.model_params),
        "model_excluded": dict(sorted(result.ctx.model_excluded.items())),
        "obs_noise_scale": list(result.ctx.obs_scale) if result.ctx.obs_scale is not None else None,
        "breaking_success": BREAKING_SUCCESS,
    }
    policies = {}
    for label, argument in result.labels.items():
        curves = {name: axis_curve(result, label, name) for name in AXES if name in result.levels}
        complete = result.nominal.get(label) is not None and all(c["complete"] for c in curves.values())
        entry: dict[str, Any] = {"policy": argument, "method": policy_method(result.env_id, argument), "nominal": nominal_summary(result, label), "axes": curves,
                                 "complete": complete, "robustness": None, "weakest_axis": None}
        if complete and curves:
            entry["robustness"] = robustness({n: c["success"] for n, c in curves.items()})
            weakest = min(curves, key=lambda n: (curves[n]["mean_success"], AXES.index(n)))
            entry["weakest_axis"] = {"axis": weakest, "mean_success": curves[weakest]["mean_success"],
                                     "breaking_point": curves[weakest]["breaking_point"]}
        policies[label] = entry
    timing = {
        "wall_clock_s": result.seconds, "backend": result.backend, "workers": result.workers,
        "us_per_action": {label: (1e6 * float(np.mean([o.seconds_per_action for o in result.nominal[label]]))
                                  if result.nominal.get(label) else None) for label in result.labels},
        "created_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        **(extra_timing or {}),
    }
    return _plain({
        "scorecard_version": SCORECARD_VERSION, "env_id": result.env_id, "env_kwargs": result.env_kwargs,
        "level_set": result.level_set, "episodes": len(result.seeds), "seeds": result.seeds,
        "spec": result.spec.as_dict(), "protocol": protocol, "policies": policies,
        "failures": [{"unit": f.unit.describe(), "error": f.error} for f in result.failures],
        "timing": timing,
    })


def _plain(value: Any) -> Any:
    """JSON types; NaN and ±inf as ``None`` (strict JSON has no NaN)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def without_timing(card: dict[str, Any]) -> dict[str, Any]:
    """The scorecard without its ``timing`` section (what repeats exactly)."""
    return {k: v for k, v in card.items() if k != "timing"}


# ------------------------------------------------------------------ files
def write_json(card: dict[str, Any], path: Path) -> Path:
    path.write_text(json.dumps(card, indent=1, allow_nan=False) + "\n")
    return path


def read(path: Path) -> dict[str, Any]:
    """A ``scorecard.json`` (``ValueError`` if it is not one of this version)."""
    try:
        card = json.loads(Path(path).read_text())
    except (OSError, ValueError) as error:
        raise ValueError(f"cannot read scorecard {path}: {error}") from None
    if not isinstance(card, dict) or card.get("scorecard_version") != SCORECARD_VERSION:
        raise ValueError(f"{path} is not a version-{SCORECARD_VERSION} scorecard")
    return card


def format_breaking_point(point: Any, unit: str = "") -> str:
    """``"0.3"``, ``"never"``, ``"low 0.8 / high never"`` (a two-sided axis: each direction)."""
    def one(value):
        return "never" if value is None else f"{value:g}{unit}"

    if isinstance(point, dict):
        if point["below"] is None and point["above"] is None:
            return "never"
        return f"low {one(point['below'])} / high {one(point['above'])}"
    return one(point)


def weakest_text(card: dict[str, Any], weakest: dict[str, Any]) -> str:
    """``"delay (20 ms)"``: a policy's weakest axis and its breaking point, with the unit."""
    unit = card["protocol"]["axes"].get(weakest["axis"], {}).get("unit", "")
    return f"{weakest['axis']} ({format_breaking_point(weakest['breaking_point'], unit)})"


def _pct(value: float | None) -> str:
    return "—" if value is None else f"{100 * value:.0f} %"


def markdown(card: dict[str, Any], figure: str | None = None) -> str:
    """``scorecard.md``: the summary, each axis's curve, breaking points, and the protocol."""
    lines = [f"# Benchmark scorecard: `{card['env_id']}`", ""]
    lines += [f"{card['episodes']} seeded episodes per level (seeds {card['seeds'][0]}–{card['seeds'][-1]}), "
              f"{card['level_set']} levels. Success: the env's `is_success` at the last step. Performance: IQM of "
              "success × (1 − mean tanh(cost / normalizer)). Robustness: mean over the axes of each axis's mean "
              f"success. Breaking point: the first level, away from nominal, with success below "
              f"{100 * card['protocol']['breaking_success']:.0f} %.", ""]
    timing = card["timing"]
    lines += ["| policy | success [95 % CI] | performance IQM [95 % CI] | robustness | weakest axis (breaking point) "
              "| µs / action |", "|---|---|---|---|---|---|"]
    for label, entry in card["policies"].items():
        nominal = entry["nominal"]
        if nominal is None:
            lines.append(f"| {label} | failed | — | — | — | — |")
            continue
        s, p = nominal["success"], nominal["performance"]
        weakest = entry["weakest_axis"]
        weak = "—" if weakest is None else weakest_text(card, weakest)
        rob = "—" if entry["robustness"] is None else f"{entry['robustness']:.2f}"
        us = timing["us_per_action"].get(label)
        lines.append(f"| {label} | {_pct(s['mean'])} [{_pct(s['ci'][0])}, {_pct(s['ci'][1])}] | {p['iqm']:.2f} "
                     f"[{p['ci'][0]:.2f}, {p['ci'][1]:.2f}] | {rob} | {weak} | "
                     f"{'—' if us is None else f'{us:.0f}'} |")
    lines += ["", "## Nominal costs (means over the episodes)", "",
              "| policy | " + " | ".join(COSTS) + " |", "|---|" + "---|" * len(COSTS)]
    norms = card["spec"]["normalizers"]
    for label, entry in card["policies"].items():
        if entry["nominal"] is not None:
            costs = entry["nominal"]["costs"]
            lines.append(f"| {label} | " + " | ".join("—" if costs[c] is None else f"{costs[c]:.3g}" for c in COSTS) + " |")
    lines.append("| *normalizer* | " + " | ".join(f"{norms[c]:.3g}" for c in COSTS) + " |")
    if figure:
        lines += ["", f"![success vs level per axis]({figure})"]
    lines += ["", "## Axes: success per level", ""]
    for name, axis in card["protocol"]["axes"].items():
        lines += [f"### `{name}`: {axis['label']}", "",
                  "| policy | " + " | ".join(f"{v:g}" for v in axis["levels"]) + " | mean | breaking point |",
                  "|---|" + "---|" * (len(axis["levels"]) + 2)]
        for label, entry in card["policies"].items():
            curve = entry["axes"][name]
            mean = "—" if curve["mean_success"] is None else f"{100 * curve['mean_success']:.0f} %"
            lines.append(f"| {label} | " + " | ".join(_pct(v) for v in curve["success"]) +
                         f" | {mean} | {format_breaking_point(curve['breaking_point'], axis.get('unit', ''))} |")
        if name == "model":
            for label, entry in card["policies"].items():
                curve = entry["axes"][name]
                for parameter, rates in curve["per_parameter"].items():
                    point = curve.get("per_parameter_breaking_point", {}).get(parameter)
                    mean = "—" if None in rates else f"{100 * sum(rates) / len(rates):.0f} %"
                    lines.append(f"| {label}: `{parameter}` | " + " | ".join(_pct(v) for v in rates) +
                                 f" | {mean} | {format_breaking_point(point, axis.get('unit', ''))} |")
        lines.append("")
    protocol = card["protocol"]
    if protocol["not_applicable"]:
        lines += ["Not applicable: " + "; ".join(f"`{k}` ({v})" for k, v in protocol["not_applicable"].items()) + ".", ""]
    lines += [f"Model parameters: {', '.join(f'`{p}`' for p in protocol['model_parameters']) or 'none'}."]
    if protocol["model_excluded"]:
        lines += ["Left out: " + "; ".join(f"`{k}` ({v})" for k, v in protocol["model_excluded"].items()) + "."]
    lines += ["", f"Spec: {card['spec']['why']}", ""]
    if card["failures"]:
        lines += ["## Failed units", ""] + [f"- {f['unit']}: {f['error']}" for f in card["failures"]] + [""]
    lines += [f"Wall-clock {timing['wall_clock_s']:.1f} s ({timing['backend']}, {timing['workers']} workers)."]
    return "\n".join(lines) + "\n"


__all__ = ["SCORECARD_VERSION", "axis_curve", "build", "format_breaking_point", "markdown", "nominal_summary", "read",
           "weakest_text", "without_timing", "write_json"]
