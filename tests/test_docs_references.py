"""Every document the project's code, tests and docs point at ships with it.

A mention of a Markdown file (``something.md``) in any text file under ``uact_gym/``,
``tests/``, ``train/``, ``benchmarks/``, ``docs/`` or in ``README.md`` must name a file
that exists: relative to the repository root (``docs/reference/unicycle.md``), relative to
the mentioning file's folder (a link inside ``docs/``), or — for a bare file name — a file
of that name anywhere in the repository. External URLs and name patterns
(``<algo>/README.md``, ``{name}.md``, ``*.md``) are not paths. The design notes and source
texts the project was written from live outside the repository, so their names (the
design notes' file, the ``shared`` and ``seeds`` folders) must not appear at all. This file
is not scanned: its examples name broken references on purpose.
"""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCANNED = ("uact_gym", "tests", "train", "benchmarks", "docs")
TEXT_SUFFIXES = {".py", ".md", ".yml", ".yaml", ".toml", ".txt", ".cfg", ".ini", ".json", ".sh", ".rst"}
SKIPPED_PARTS = {"__pycache__", ".pytest_cache"}

#: a path-like token ending in .md, whole word, with an optional URL scheme in front
MD_MENTION = re.compile(r"(?<![\w./<>{}*-])((?:[a-z][a-z0-9+.-]*://)?[\w./<>{}*-]+\.md)(?![\w-])")
#: names of things outside the repository
OUTSIDE = re.compile(r"\bDESIGN\.md\b|(?<![\w.-])shared/|(?<![\w.-])seeds/")


def scanned_files() -> list[Path]:
    files = [ROOT / "README.md"]
    for folder in SCANNED:
        for path in sorted((ROOT / folder).rglob("*")):
            if (path.is_file() and path.suffix in TEXT_SUFFIXES and not SKIPPED_PARTS & set(path.parts)
                    and path != Path(__file__).resolve()):
                files.append(path)
    return files


def markdown_basenames() -> set[str]:
    names = {"README.md"}
    for folder in SCANNED:
        names.update(p.name for p in (ROOT / folder).rglob("*.md"))
    return names


def resolves(mention: str, source: Path, basenames: set[str]) -> bool:
    if "://" in mention or any(c in mention for c in "<>{}*"):
        return True  # a URL or a name pattern, not a path
    if (ROOT / mention).is_file() or (source.parent / mention).is_file():
        return True
    return "/" not in mention and mention in basenames


def broken_references() -> list[str]:
    basenames = markdown_basenames()
    found = []
    for path in scanned_files():
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        where = path.relative_to(ROOT)
        for number, line in enumerate(text.splitlines(), start=1):
            for match in MD_MENTION.finditer(line):
                if not OUTSIDE.search(match.group(1)) and not resolves(match.group(1), path, basenames):
                    found.append(f"{where}:{number}: {match.group(1)} does not exist")
            for match in OUTSIDE.finditer(line):
                found.append(f"{where}:{number}: mentions {match.group(0)!r}, which is outside the repository")
    return found


def test_every_markdown_reference_exists_and_nothing_outside_is_named():
    broken = broken_references()
    assert not broken, f"{len(broken)} broken reference(s):\n" + "\n".join(broken)


#: a repository path named in the documentation (``uact_gym/baselines/transverse.py``, ``docs/reference/``)
CODE_PATH = re.compile(r"(?<![\w./<>{}*-])((?:uact_gym|tests|train|benchmarks|scripts|requirements|docs)/[\w./<>{}*-]*[\w/])")


def test_every_repository_path_the_documentation_names_exists():
    """The docs pages and the README point readers at modules and tests by path; a renamed
    or moved file must take its mentions along. Name patterns (``<system>.py``) are skipped."""
    missing = []
    for path in [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]:
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
            for match in CODE_PATH.finditer(line):
                named = match.group(1)
                if not any(c in named for c in "<>{}*") and not (ROOT / named).exists():
                    missing.append(f"{path.relative_to(ROOT)}:{number}: {named}")
    assert not missing, "paths that do not exist:\n" + "\n".join(missing)


def test_the_documentation_index_lists_every_document():
    """``docs/README.md`` links every Markdown file under ``docs/`` (a new page gets a line)."""
    index = (ROOT / "docs" / "README.md").read_text(encoding="utf-8")
    linked = {match.group(1) for match in re.finditer(r"\]\(([^)#]+\.md)\)", index)}
    pages = {p.relative_to(ROOT / "docs").as_posix() for p in (ROOT / "docs").rglob("*.md")} - {"README.md"}
    assert not pages - linked, f"not listed in docs/README.md: {sorted(pages - linked)}"


@pytest.mark.parametrize("text, broken", [
    ("spec ``systems/unicycle.md``", True),              # the old, unshipped location
    ("see docs/reference/unicycle.md", False),
    ("Spec (no_such_system.md): ...", True),
    ("Writes ``comparison.md``", False),                 # bare name of a shipped file
    ("https://example.org/guide.md", False),              # external URL
    ("<algo>/<Env>_1/README.md", False),                  # a name pattern
    ("as in DESIGN.md says", True),
    ("read ../shared/systems", True),
    ("the seeds/README", True),
    ("paired seeds on 1000-1009", False),
])
def test_the_scanner_tells_broken_from_shipped(text, broken):
    """The rules above on single lines, so the main test cannot pass by finding nothing."""
    source = ROOT / "tests" / "example.py"
    basenames = markdown_basenames()
    bad = [m.group(1) for m in MD_MENTION.finditer(text) if not resolves(m.group(1), source, basenames)]
    bad += [m.group(0) for m in OUTSIDE.finditer(text)]
    assert bool(bad) is broken, bad
