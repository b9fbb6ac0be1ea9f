"""The one parser of the code blocks of README.md and the guides in docs/ (used by test_docs_pages.py).

A page's blocks run top to bottom in one namespace, as a reader who works
through the page would run them. ``python`` blocks are executed, ``toml``
blocks must be scene files the package reads, and the lines of ``bash``
blocks that start with ``afm-ehd`` run through :func:`afm_ehd.cli.main.main`.
A block preceded by ``<!-- docs-test: skip REASON -->`` is not run; the
reason is required. Other languages (``text``, ``console``...) are output
shown to the reader and are returned for comparisons.
"""
from __future__ import annotations

import re
import shlex
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

_FENCE = re.compile(r"^```\s*(\{[^}]*\}|[\w-]*)\s*$")  # ```python, or a MyST directive ```{toctree}
_SKIP = re.compile(r"<!--\s*docs-test:\s*skip\b\s*(.*?)\s*-->")


@dataclass(frozen=True)
class Block:
    """One fenced code block of a page."""

    page: str
    heading: str       # the nearest ``#``/``##`` heading above it
    language: str
    code: str
    line: int          # 1-based line of the opening fence
    skip: str | None   # the reason given in a docs-test skip marker, or None

    @property
    def cli_lines(self) -> list[list[str]]:
        """The ``afm-ehd`` command lines of a bash block, as argument lists without the program name."""
        if self.language != "bash":
            return []
        out = []
        for raw in self.code.splitlines():
            raw = raw.split(" #")[0].strip()
            if raw.startswith("afm-ehd"):
                out.append(shlex.split(raw)[1:])
        return out

    @property
    def runnable(self) -> bool:
        return self.language in ("python", "toml") or bool(self.cli_lines)


def blocks(path: Path) -> list[Block]:
    """Every fenced block of a Markdown file, in document order."""
    path = Path(path)
    lines = path.read_text(encoding="utf-8").splitlines()
    name = str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path)
    out, heading, pending_skip, i = [], "(top)", None, 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("#") and re.match(r"^#{1,6} ", line):
            heading = line.lstrip("#").strip()
            pending_skip = None
        m = _SKIP.search(line)
        if m:
            pending_skip = m.group(1)
        fence = _FENCE.match(line)
        if fence:
            j = i + 1
            while j < len(lines) and not lines[j].startswith("```"):
                j += 1
            if j == len(lines):
                raise ValueError(f"{name}:{i + 1}: code block never closed")
            out.append(Block(name, heading, fence.group(1), "\n".join(lines[i + 1:j]), i + 1, pending_skip))
            pending_skip = None
            i = j
        i += 1
    return out
