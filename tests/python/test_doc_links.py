"""The links of the front page and the manual resolve: every relative link of README.md, docs/*.md
and the pages docs/README.md links to names a file or directory a clone has, and every `#anchor`
names a heading (GitHub's anchor rule) of the page it points into. And the front page stays short.

No dependency beyond the standard library: the Markdown is read with a few regular expressions
(links and headings outside code, which is all these pages use).
"""

from __future__ import annotations

import re
import shutil
import subprocess
import unicodedata
from pathlib import Path

import pytest

from helpers import REPO

README_MAX_LINES = 250  # the front page must not grow back into the manual (issue 24)

FENCE = re.compile(r"^\s*(`{3,}|~{3,})")
INLINE_CODE = re.compile(r"(`+)(.+?)\1")
LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
REFERENCE = re.compile(r"^\s{0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s+\"[^\"]*\")?\s*$")
HTML_LINK = re.compile(r"""<(?:a|img)\b[^>]*?\b(?:href|src)\s*=\s*["']([^"']+)["']""", re.I)
HTML_ANCHOR = re.compile(r"""<a\b[^>]*?\b(?:id|name)\s*=\s*["']([^"']+)["']""", re.I)
HEADING = re.compile(r"^\s{0,3}(#{1,6})\s+(.*?)\s*#*\s*$")
SCHEME = re.compile(r"^[a-z][a-z0-9+.-]*:", re.I)


def prose_lines(text: str):
    """(line number, line) of the lines outside fenced code blocks."""
    fence = None
    for n, line in enumerate(text.splitlines(), 1):
        m = FENCE.match(line)
        if fence:
            if m and m.group(1)[0] == fence[0] and len(m.group(1)) >= len(fence):
                fence = None
            continue
        if m:
            fence = m.group(1)
            continue
        yield n, line


def github_anchor(heading: str) -> str:
    """The anchor GitHub gives a heading: the rendered text in lower case, every character but
    letters, digits, `_`, `-` and spaces dropped, spaces turned into hyphens."""
    text = INLINE_CODE.sub(lambda m: m.group(2), heading)
    text = re.sub(r"!?\[((?:[^\[\]]|\[[^\]]*\])*)\]\([^)]*\)", r"\1", text)  # a link: its text
    text = re.sub(r"<[^>]+>", "", text)  # HTML tags
    keep = []
    for ch in text.lower():
        cat = unicodedata.category(ch)
        if ch in " -_" or cat[0] in "LNM" or cat == "Pc":
            keep.append(ch)
    return "".join(keep).replace(" ", "-")


def anchors_of(path: Path) -> set[str]:
    """The anchors of a Markdown page: its headings' (`-1`, `-2`, ... for repeats) and the
    explicit `<a id=...>` / `<a name=...>`."""
    seen: dict[str, int] = {}
    anchors: set[str] = set()
    for _, line in prose_lines(path.read_text(encoding="utf-8")):
        anchors.update(HTML_ANCHOR.findall(line))
        m = HEADING.match(line)
        if not m:
            continue
        slug = github_anchor(m.group(2))
        n = seen.get(slug, 0)
        seen[slug] = n + 1
        anchors.add(slug if n == 0 else f"{slug}-{n}")
    return anchors


def links_of(path: Path) -> list[tuple[int, str]]:
    """(line number, target) of every link and image of the page, outside code."""
    found = []
    for n, line in prose_lines(path.read_text(encoding="utf-8")):
        line = INLINE_CODE.sub("", line)
        found += [(n, t) for t in LINK.findall(line)]
        found += [(n, t) for t in HTML_LINK.findall(line)]
        m = REFERENCE.match(line)
        if m:
            found.append((n, m.group(1)))
    return found


def manual_pages() -> list[Path]:
    """README.md, docs/*.md and the Markdown pages docs/README.md (the index) links to."""
    pages = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
    index = REPO / "docs" / "README.md"
    for _, target in links_of(index):
        if SCHEME.match(target):
            continue
        path = (index.parent / target.split("#", 1)[0]).resolve()
        if path.suffix == ".md" and path.is_file() and path not in pages:
            pages.append(path)
    return pages


def _ignored_by_git(root: Path, paths: list[Path]) -> set[Path]:
    """The paths git ignores (a fresh clone does not have them); empty when git is not there."""
    git = shutil.which("git")
    if git is None or not paths:
        return set()
    proc = subprocess.run(
        [git, "-C", str(root), "check-ignore", "--stdin"],
        input="\n".join(str(p) for p in paths),
        capture_output=True,
        text=True,
    )
    if proc.returncode not in (0, 1):  # 1: none ignored; 128: not a repository
        return set()
    return {Path(line).resolve() for line in proc.stdout.splitlines() if line}


def broken_links(pages: list[Path], root: Path = REPO) -> list[str]:
    root = root.resolve()
    problems = []
    targets: list[tuple[str, Path]] = []
    for page in pages:
        where = page.resolve().relative_to(root).as_posix()
        for n, target in links_of(page):
            if SCHEME.match(target) or target.startswith("//"):
                continue  # web links are not checked (no network in the suite)
            file_part, _, anchor = target.partition("#")
            dest = (page.parent / file_part).resolve() if file_part else page
            label = f"{where}:{n}: ({target})"
            if root not in dest.parents and dest != root:
                problems.append(f"{label} points outside the repository")
                continue
            if not dest.exists():
                problems.append(f"{label}: {dest.relative_to(root)} does not exist")
                continue
            targets.append((label, dest))
            if anchor:
                if dest.suffix != ".md" or not dest.is_file():
                    problems.append(f"{label}: an anchor into something that is not a Markdown page")
                elif anchor not in anchors_of(dest):
                    problems.append(f"{label}: no heading with the anchor #{anchor} in {dest.name}")
    ignored = _ignored_by_git(root, [d for _, d in targets])
    problems += [f"{label} is ignored by git (a clone does not have it)" for label, d in targets if d in ignored]
    return problems


def test_github_anchor_rule():
    assert github_anchor("FMI 3.0: the same model, with event mode and early return") == (
        "fmi-30-the-same-model-with-event-mode-and-early-return"
    )
    assert github_anchor("The braking run of the default scenario: `default_run.py`") == (
        "the-braking-run-of-the-default-scenario-default_runpy"
    )
    assert github_anchor("6. Closed-form rocking after the first stop") == "6-closed-form-rocking-after-the-first-stop"
    assert github_anchor("Platforms: Linux, Windows, macOS in one FMU") == "platforms-linux-windows-macos-in-one-fmu"


def test_the_link_check_finds_broken_links(tmp_path):
    """The check itself: a missing file, a missing anchor and a link inside code (not a link)."""
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "other.md").write_text("# Other\n\n## 1. Conventions and states\n", encoding="utf-8")
    page = tmp_path / "docs" / "probe.md"
    page.write_text(
        "# Probe\n\n## Two words\n\n[ok](#two-words) [ok](other.md#1-conventions-and-states) [ok](../docs/)\n"
        "[bad](no-such-page.md) [bad](#no-such-heading) `[code](not-checked.md)`\n\n"
        "```\n[code](also-not-checked.md)\n```\n",
        encoding="utf-8",
    )
    problems = broken_links([page], root=tmp_path)
    assert len(problems) == 2, problems
    assert "no-such-page.md does not exist" in problems[0]
    assert "#no-such-heading" in problems[1]


def test_links_of_the_front_page_and_the_manual_resolve():
    pages = manual_pages()
    names = {p.relative_to(REPO).as_posix() for p in pages}
    assert {"README.md", "docs/README.md", "docs/MODEL.md", "docs/variables.md"} <= names
    assert {"study/README.md", "hoist/README.md", "BENCHMARKS.md"} <= names  # linked from the index
    problems = broken_links(pages)
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize(
    "page", sorted(p.name for p in (REPO / "docs").glob("*.md") if p.name != "README.md"),
)
def test_every_manual_page_is_in_the_index_and_on_the_front_page(page):
    index = {t.split("#", 1)[0] for _, t in links_of(REPO / "docs" / "README.md")}
    front = {t.split("#", 1)[0] for _, t in links_of(REPO / "README.md")}
    assert page in index, f"docs/README.md does not link docs/{page}"
    assert f"docs/{page}" in front, f"README.md's table of contents does not link docs/{page}"


def test_readme_stays_a_front_page():
    lines = (REPO / "README.md").read_text(encoding="utf-8").splitlines()
    assert len(lines) < README_MAX_LINES, f"README.md has {len(lines)} lines; move text to docs/"
