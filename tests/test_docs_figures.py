"""Every repository path the docs cite as evidence exists: backticked paths and markdown links under
benchmarks/, models/, samples/ and docs/ (from the repository root), links relative to their page,
and paths relative to a page's own folder (`runtime-2026-12-15/...` in benchmarks/README.md)."""

from __future__ import annotations

import itertools
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PREFIXES = ("benchmarks/", "models/", "samples/", "docs/")
_FENCE = re.compile(r"^\s*(```|~~~)")
_SPAN = re.compile(r"(?<!`)`([^`\n]+)`(?!`)")
_LINK = re.compile(r"\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
_PATHLIKE = re.compile(r"^[\w.\-{},*/]+$")
_DATED_FILE = re.compile(r"^[\w.\-{},*]*20\d\d-\d\d-\d\d[\w.\-{},*]*\.(txt|json|jsonl|md|png|log|csv)$")


def doc_pages(root: Path = ROOT) -> list[Path]:
    """The pages whose citations are checked: README.md, models/README.md, CONTRIBUTING.md,
    docs/*.md and every benchmarks/**/*.md."""
    pages = [root / "README.md", root / "models" / "README.md", root / "CONTRIBUTING.md"]
    pages += sorted((root / "docs").glob("*.md")) + sorted((root / "benchmarks").rglob("*.md"))
    return [p for p in pages if p.is_file()]


def _prose(text: str) -> str:
    """The page without its fenced code blocks (example commands name outputs, not evidence)."""
    out, fenced = [], False
    for line in text.splitlines():
        if _FENCE.match(line):
            fenced = not fenced
            continue
        if not fenced:
            out.append(line)
    return "\n".join(out)


def _expand_braces(pattern: str) -> list[str]:
    """`a{1,2}b` -> [`a1b`, `a2b`] (nested braces are not used in the docs)."""
    parts = re.split(r"\{([^{}]*)\}", pattern)
    choices = [[p] if i % 2 == 0 else p.split(",") for i, p in enumerate(parts)]
    return ["".join(c) for c in itertools.product(*choices)]


def _exists(base: Path, pattern: str) -> bool:
    """Whether every brace expansion of ``pattern`` names (or, with ``*``, matches) a path under ``base``."""
    for one in _expand_braces(pattern.rstrip("/")):
        if "*" in one:
            if not list(base.glob(one)):
                return False
        elif not (base / one).exists():
            return False
    return True


def cited_paths(page: Path, root: Path = ROOT) -> list[tuple[str, list[Path]]]:
    """(citation, the folders it may be relative to) for each repository path ``page`` cites:
    backticked spans that are a path under PREFIXES (root), a path whose first part lies beside the
    page (the page's folder), or a dated raw-output file name (beside the page or under
    benchmarks/ and models/); markdown links (the page's folder, or root for PREFIXES)."""
    text = _prose(page.read_text(encoding="utf-8"))
    here = page.parent
    found: list[tuple[str, list[Path]]] = []
    for span in _SPAN.findall(text):
        span = span.strip()
        if not _PATHLIKE.match(span) or span.startswith(("/", "-")):
            continue
        if span.startswith(PREFIXES):
            found.append((span, [root]))
        elif "/" in span and not span.startswith(".") and (here / span.split("/")[0]).exists() and here != root:
            found.append((span, [here]))
        elif "/" not in span and _DATED_FILE.match(span):
            found.append((span, [here, root, *[d for d in (root / "benchmarks", root / "models") if d.is_dir()]]))
    for target in _LINK.findall(text):
        target = target.split("#")[0]
        if not target or re.match(r"^[a-z]+:", target):
            continue
        resolved = (here / target).resolve()
        if root.resolve() not in resolved.parents and resolved != root.resolve():
            continue  # outside the repository (a reading pointer, not a repository path)
        found.append((target, [here]))
    return found


def missing_citations(page: Path, root: Path = ROOT) -> list[str]:
    """The citations of ``page`` that name nothing in the repository."""
    bad = []
    for citation, bases in cited_paths(page, root):
        dated_name = "/" not in citation and _DATED_FILE.match(citation)
        if any(_exists(b, citation) for b in bases):
            continue
        if dated_name and any(_exists(b, "**/" + citation) for b in bases[2:]):
            continue
        bad.append(citation)
    return bad


@pytest.mark.parametrize("page", doc_pages(), ids=lambda p: str(p.relative_to(ROOT)))
def test_every_cited_path_exists(page: Path) -> None:
    assert missing_citations(page) == [], f"{page.relative_to(ROOT)} cites paths not in the repository"


def test_the_check_finds_a_made_up_path(tmp_path: Path) -> None:
    (tmp_path / "benchmarks" / "runs-2026-12-01").mkdir(parents=True)
    (tmp_path / "benchmarks" / "runs-2026-12-01" / "a.txt").write_text("raw\n")
    (tmp_path / "benchmarks" / "runs-2026-12-01" / "b-1.txt").write_text("raw\n")
    (tmp_path / "models").mkdir()
    page = tmp_path / "benchmarks" / "README.md"
    page.write_text("Measured: `benchmarks/runs-2026-12-01/a.txt`, `runs-2026-12-01/b-{1,2}.txt`,\n"
                    "[raw](runs-2026-12-01/a.txt), `benchmarks/runs-2026-12-01/*.txt`,\n"
                    "`benchmarks/made-up-2026-12-24-0000.txt`, [gone](runs-2026-12-01/c.txt),\n"
                    "`made-up-2026-12-24-0001.txt`, `benchmarks/nothing-*/`\n"
                    "```\nundemon-train --out models/not-there\n```\n`--out models/not-there` as a command\n")
    assert missing_citations(page, tmp_path) == [
        "runs-2026-12-01/b-{1,2}.txt", "benchmarks/made-up-2026-12-24-0000.txt", "made-up-2026-12-24-0001.txt",
        "benchmarks/nothing-*/", "runs-2026-12-01/c.txt"]
    (tmp_path / "benchmarks" / "runs-2026-12-01" / "b-2.txt").write_text("raw\n")
    (tmp_path / "benchmarks" / "made-up-2026-12-24-0000.txt").write_text("raw\n")
    (tmp_path / "models" / "made-up-2026-12-24-0001.txt").write_text("raw\n")
    (tmp_path / "benchmarks" / "nothing-1").mkdir()
    (tmp_path / "benchmarks" / "runs-2026-12-01" / "c.txt").write_text("raw\n")
    assert missing_citations(page, tmp_path) == []
