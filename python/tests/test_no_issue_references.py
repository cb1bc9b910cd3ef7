"""Code comments, headers, docstrings and build files say why, not which issue or which note asked for it: no
reference to an issue number, and none to design notes outside the repository (they are not there for a reader of
the code). Checks every source, script and build file of the library, renderer, bindings, tools, tests and samples."""

import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parents[2]

# what is searched: the code, not docs/ (prose there may discuss a problem in its own words)
TREES = ["modules", "render", "python", "scripts", "samples", "tests", ".ci"]
TOP_FILES = ["Makefile", "CMakeLists.txt", "pyproject.toml"]
SUFFIXES = {".cpp", ".hpp", ".h", ".cc", ".py", ".pyi", ".sh", ".cmake", ".txt", ".toml", ".md", ".yml", ".yaml", ""}
SKIP_PARTS = {"__pycache__", "textures", "regressions", "corpus"}

PATTERNS = [
    (re.compile(r"\bissues?\s*#?\d+", re.IGNORECASE), "an issue number"),
    (re.compile(r"(?:^|[\s(\[,;])#\d+\b"), "an issue number (#N)"),
    (re.compile(r"\b(?:the|this|that|an?) issue'?s?\b(?! with)", re.IGNORECASE), "a reference to an issue"),
    (re.compile(r"\bissue's\b", re.IGNORECASE), "a reference to an issue"),
    (re.compile(r"\.\./shared\b|\bshared/(?:design|paper)\b|/work/(?:shared|main)\b"),
     "a file outside the repository"),
]


def searched_files():
    for name in TOP_FILES:
        if (ROOT / name).is_file():
            yield ROOT / name
    for tree in TREES:
        for path in sorted((ROOT / tree).rglob("*")):
            if not path.is_file() or SKIP_PARTS & set(path.relative_to(ROOT).parts):
                continue
            if path.suffix in SUFFIXES and (path.suffix or path.name in ("Makefile", "run")):
                if path.resolve() != pathlib.Path(__file__).resolve():
                    yield path


def find_references(text):
    hits = []
    for lineno, line in enumerate(text.splitlines(), 1):
        for pattern, what in PATTERNS:
            m = pattern.search(line)
            if m:
                hits.append((lineno, what, line.strip()))
                break
    return hits


def test_the_patterns_catch_what_they_are_for():
    caught = ["// issue 5 item 1", "# Issue 6: ASan", "Issue2TargetsAt", "(see #23)", "the issue's lens",
              "design notes in ../shared/paper/notes.md", "shared/design/architecture.md", "issues 2 and 5"]
    for line in caught:
        assert find_references(line), line
    passed = ["#include <vector>", "turntable.avi#000000", 'color = "#ff0000"', "# 1 px noise", "issued",
              "a tissue", "the format issues a warning"]
    for line in passed:
        assert not find_references(line), line


def test_no_issue_references_in_the_code():
    found = []
    for path in searched_files():
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        for lineno, what, line in find_references(text):
            found.append(f"{path.relative_to(ROOT)}:{lineno}: {what}: {line[:100]}")
    assert not found, ("say why in the comment instead of naming the issue or note:\n" + "\n".join(found))
