"""docs/DESIGN.md: every "docs/DESIGN.md section N" cited in the tree names a section it has, no
citation of the document under another path, and no file points outside the repository to a
shared folder."""

from __future__ import annotations

import os
import re
from functools import cache
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DESIGN = ROOT / "docs" / "DESIGN.md"
SKIP_DIRS = {".git", "__pycache__", ".pytest_cache", ".ruff_cache", "build", "dist", "node_modules"}
MAX_BYTES = 2_000_000  # larger files are data (models, videos, split lists), not prose or code
CITATION = re.compile(r"docs/DESIGN\.md\s+section\s+(\d+)")
ANY_CITATION = re.compile(r"DESIGN\.md\s+section\s+\d+")
# spelled in two parts so that this file does not match itself
OUTSIDE = ("../" + "shared", "/work/" + "shared")


def _skipped_dir(name: str) -> bool:
    return name in SKIP_DIRS or name.startswith(".venv") or name.endswith(".egg-info")


@cache
def _text_files() -> tuple[tuple[Path, str], ...]:
    """(path, text) of every text file of the tree (read once for all the tests)."""
    files = []
    for folder, dirs, names in os.walk(ROOT):
        dirs[:] = sorted(d for d in dirs if not _skipped_dir(d))
        for name in sorted(names):
            path = Path(folder) / name
            if path.is_symlink() or path.stat().st_size > MAX_BYTES:
                continue
            try:
                files.append((path, path.read_text(encoding="utf-8")))
            except (UnicodeDecodeError, OSError):
                continue  # binary
    return tuple(files)


def _sections() -> set[int]:
    return {int(m) for m in re.findall(r"^## (\d+)\. \S", DESIGN.read_text(encoding="utf-8"), re.MULTILINE)}


def test_design_sections_are_numbered_in_order() -> None:
    numbers = [int(m) for m in re.findall(r"^## (\d+)\.", DESIGN.read_text(encoding="utf-8"), re.MULTILINE)]
    assert numbers and numbers == list(range(1, len(numbers) + 1))


def test_every_citation_names_an_existing_section() -> None:
    sections = _sections()
    cited, wrong, elsewhere = 0, [], []
    for path, text in _text_files():
        rel = path.relative_to(ROOT)
        for match in CITATION.finditer(text):
            cited += 1
            if int(match.group(1)) not in sections:
                wrong.append(f"{rel}: {match.group(0)}")
        for match in ANY_CITATION.finditer(text):
            if text[max(0, match.start() - 5):match.start()] != "docs/":
                elsewhere.append(f"{rel}: {match.group(0)}")
    assert cited >= 10, "the package's modules cite docs/DESIGN.md"
    assert wrong == [], f"sections {sorted(sections)} exist"
    assert elsewhere == [], "cite the design document as docs/DESIGN.md"


def test_no_file_points_to_a_shared_folder_outside_the_repository() -> None:
    found = [f"{path.relative_to(ROOT)}: {needle}" for path, text in _text_files() for needle in OUTSIDE
             if needle in text]
    assert found == []


def test_contributing_starts_from_the_design_document() -> None:
    lines = [ln for ln in (ROOT / "CONTRIBUTING.md").read_text(encoding="utf-8").splitlines() if ln.strip()]
    assert "docs/DESIGN.md" in lines[1]  # the first line under the title
