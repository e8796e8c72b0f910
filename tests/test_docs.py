"""The project's documents hold what its code relies on: the paper's errata are cited from
``docs/errata.md`` (the project's own), never from a file outside the repository."""

from __future__ import annotations

import re

from conftest import REPO

ERRATA = REPO / "docs" / "errata.md"
CITED_FROM = ("src", "scripts", "docs", "tests")
SUFFIXES = {".py", ".md", ".cpp", ".hpp", ".txt", ".yaml"}


def _project_files():
    for top in CITED_FROM:
        for path in sorted((REPO / top).rglob("*")):
            if path.is_file() and path.suffix in SUFFIXES and path.resolve() != ERRATA.resolve():
                yield path


def test_no_file_cites_an_errata_note_outside_the_repository():
    """Item 10: "ERRATA.md item 3" pointed at a note of a shared folder the project lacks."""
    me = "test_docs.py"
    bad = []
    for path in _project_files():
        if path.name == me:
            continue
        for n, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
            if re.search(r"\bERRATA\b", line):
                bad.append(f"{path.relative_to(REPO)}:{n}: {line.strip()}")
    assert not bad, "cite docs/errata.md instead:\n" + "\n".join(bad)


def test_every_cited_errata_item_exists():
    items = set(re.findall(r"^## (\d+)\. ", ERRATA.read_text(encoding="utf-8"), re.M))
    assert {"1", "3", "6", "9"} <= items
    cited = {}
    for path in _project_files():
        text = path.read_text(encoding="utf-8", errors="replace")
        for num in re.findall(r"docs/errata\.md\W{0,3}\s+items?\s+(\d+)", text):
            cited.setdefault(num, str(path.relative_to(REPO)))
    assert cited, "nothing cites docs/errata.md"
    missing = {n: where for n, where in cited.items() if n not in items}
    assert not missing, f"cited errata items with no section in docs/errata.md: {missing}"
