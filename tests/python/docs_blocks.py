"""The fenced code blocks of README.md and docs/*.md, and which of them are marked runnable.

A block is runnable when the line `<!-- runnable -->` comes before its opening fence (only blank
lines between); a block after `<!-- output -->` is what the nearest runnable block above it
prints. docs/testing.md describes the convention; tests/python/test_readme.py runs the blocks.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from helpers import REPO

RUNNABLE = "<!-- runnable -->"
OUTPUT = "<!-- output -->"
LANGUAGES = ("python", "sh", "lua")
FENCE = re.compile(r"^(`{3,}|~{3,})\s*([\w+-]*)")


@dataclass
class Block:
    page: str  # path relative to the repository root
    line: int  # 1-based line of the opening fence
    lang: str
    code: str
    marker: str | None  # RUNNABLE, OUTPUT or None
    expected: str | None = field(default=None)  # the output block of a runnable block

    @property
    def id(self) -> str:
        return f"{self.page}:{self.line}"


def doc_pages() -> list[Path]:
    """README.md and every Markdown page of docs/ (the pages whose blocks the tests run)."""
    return [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]


def blocks_of(path: Path) -> tuple[list[Block], list[str]]:
    """Every fenced block of the page, and the problems with its markers (a marker that is not
    followed by a block, a runnable block of a language without a runner, an output block
    with no runnable block before it)."""
    lines = path.read_text(encoding="utf-8").splitlines()
    page = path.relative_to(REPO).as_posix()
    blocks: list[Block] = []
    problems: list[str] = []
    pending: tuple[str, int] | None = None  # a marker waiting for its block
    i = 0
    while i < len(lines):
        stripped = lines[i].strip()
        m = FENCE.match(stripped)
        if m:
            fence, lang = m.group(1), m.group(2)
            end = i + 1
            while end < len(lines) and not lines[end].strip().startswith(fence):
                end += 1
            code = "\n".join(lines[i + 1 : end]) + "\n"
            blocks.append(Block(page, i + 1, lang, code, pending[0] if pending else None))
            pending = None
            i = end + 1
            continue
        if stripped in (RUNNABLE, OUTPUT):
            if pending:
                problems.append(f"{page}:{pending[1]}: {pending[0]} is not followed by a code block")
            pending = (stripped, i + 1)
        elif stripped and pending:
            problems.append(f"{page}:{pending[1]}: {pending[0]} is not followed by a code block")
            pending = None
        i += 1
    if pending:
        problems.append(f"{page}:{pending[1]}: {pending[0]} is not followed by a code block")
    last_runnable: Block | None = None
    for b in blocks:
        if b.marker == RUNNABLE:
            if b.lang not in LANGUAGES:
                problems.append(f"{b.id}: a runnable block must be one of {LANGUAGES}, not `{b.lang}`")
            last_runnable = b
        elif b.marker == OUTPUT:
            if last_runnable is None or last_runnable.expected is not None:
                problems.append(f"{b.id}: an output block without a runnable block before it")
            else:
                last_runnable.expected = b.code
    return blocks, problems


def all_blocks() -> tuple[list[Block], list[str]]:
    blocks: list[Block] = []
    problems: list[str] = []
    for path in doc_pages():
        b, p = blocks_of(path)
        blocks += b
        problems += p
    return blocks, problems


def runnable_blocks() -> list[Block]:
    return [b for b in all_blocks()[0] if b.marker == RUNNABLE]
