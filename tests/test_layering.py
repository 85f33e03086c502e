"""The layering rule (docs/architecture.md): ``models/`` imports nothing else of the
package; ``envs/`` and ``baselines/`` import ``models/`` and never each other. Read from the
source's import statements (module level and inside functions), so a lazy import counts."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "uact_gym"


def imported_modules(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return {n for n in names if n.startswith("uact_gym")}


FORBIDDEN = {
    "models": ("uact_gym.envs", "uact_gym.baselines", "uact_gym.evaluation", "uact_gym.systems", "uact_gym.agents",
               "uact_gym.wrappers", "uact_gym.benchmark", "uact_gym.execution"),
    "envs": ("uact_gym.baselines", "uact_gym.evaluation", "uact_gym.agents", "uact_gym.benchmark"),
    "baselines": ("uact_gym.envs", "uact_gym.evaluation", "uact_gym.agents", "uact_gym.benchmark"),
}


@pytest.mark.parametrize("layer", sorted(FORBIDDEN))
def test_a_layer_imports_only_what_lies_below_it(layer):
    offending = {}
    for path in sorted((PACKAGE / layer).glob("*.py")):
        bad = {m for m in imported_modules(path) if m.startswith(FORBIDDEN[layer])}
        if bad:
            offending[path.name] = sorted(bad)
    assert not offending, offending


def test_the_check_sees_imports():
    """The parser finds both kinds of import statement (else the test above passes vacuously)."""
    found = imported_modules(PACKAGE / "baselines" / "__init__.py")
    assert "uact_gym.systems" in found and "uact_gym.models.interface" in found
