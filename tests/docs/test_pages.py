"""The README and the user pages: short, without commit hashes or measurement history, and every
repository path they name exists."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
# the pages a user reads; docs/changelog.md holds the history, docs/architecture.md is the developers'
USER_PAGES = [ROOT / "README.md"] + sorted(p for p in (ROOT / "docs").glob("*.md")
                                           if p.name not in ("changelog.md", "architecture.md"))
# a word of 7 to 40 hex digits with at least one letter and one digit: an abbreviated or full commit
COMMIT = re.compile(r"\b(?=[0-9a-f]*[a-f])(?=[0-9a-f]*[0-9])[0-9a-f]{7,40}\b")
HISTORY = re.compile(r"\b(in a (slow|quiet) hour|this session|load average)\b", re.I)


def test_readme_is_short_and_keeps_the_quick_start_that_ci_runs():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 150
    quick = text.split("\n## Quick start\n", 1)[1].split("\n## ", 1)[0]
    fenced = re.findall(r"^```\n(.*?)\n```$", quick, re.M | re.S)
    assert len(fenced) == 2, "README: '## Quick start' holds the two fenced commands (.ci/run runs the second)"
    assert "pytest" in fenced[1]


def test_no_commit_hash_or_session_history_in_the_user_pages():
    found = []
    for page in USER_PAGES:
        for n, line in enumerate(page.read_text().splitlines(), 1):
            for m in list(COMMIT.finditer(line)) + list(HISTORY.finditer(line)):
                found.append(f"{page.relative_to(ROOT)}:{n}: {m.group(0)}")
    assert not found, "history belongs in docs/changelog.md:\n" + "\n".join(found)


def test_the_paths_the_pages_name_exist():
    """`scenarios/...`, `tests/...`, `benchmarks/...`, `master/...`, `fmus/...` and docs/X.md links."""
    missing = []
    for page in USER_PAGES + [ROOT / "docs" / "architecture.md"]:
        text = page.read_text()
        for m in re.finditer(r"(?<![\w/.])((?:scenarios|tests|benchmarks|master|fmus|docs)/[\w./-]*\w)", text):
            path = m.group(1)
            if (any(ch in path for ch in "*<>") or "__pycache__" in path or path.endswith("_")
                    or path.endswith((".fmu", ".ssp", ".csv", ".png", ".json", ".xml"))):
                continue  # patterns (`sine_{1,2,4}hz`) and files that builds and runs write
            if not (ROOT / path).exists() and not (page.parent / path).exists():
                missing.append(f"{page.relative_to(ROOT)}: {path}")
    assert not missing, "paths named in the docs that do not exist:\n" + "\n".join(missing)
