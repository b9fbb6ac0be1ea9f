"""The README cannot rot: every Python block runs, section by section, and the CLI output is as shown.

Each ``## `` section's Python blocks run top to bottom in one fresh namespace
(a reader copies a section, not the whole page), in a temporary directory
holding a copy of ``example_data/`` and ``tests/data/`` so the relative paths the README uses
work and nothing is written into the checkout. A block preceded by
``<!-- readme-test: skip REASON -->`` is skipped; the reason is required.
``bash`` blocks whose lines start with ``afm-ehd`` run through
:func:`afm_ehd.cli.main.main` in the same way, and ``toml`` blocks must be
scene files the package reads.
"""
from __future__ import annotations

import re
import shlex
import shutil
from pathlib import Path

import pytest

from afm_ehd.cli.main import main

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"

_FENCE = re.compile(r"^```(\w*)\s*$")
_SKIP = re.compile(r"<!--\s*readme-test:\s*skip\b\s*(.*?)\s*-->")


def _sections(text: str) -> dict[str, list[tuple[str, str, str | None]]]:
    """{heading: [(language, code, skip reason or None), ...]} in document order."""
    sections: dict[str, list] = {}
    heading = "(top)"
    lines = text.splitlines()
    i = 0
    pending_skip = None
    while i < len(lines):
        line = lines[i]
        if line.startswith("## "):
            heading = line[3:].strip()
            pending_skip = None
        m = _SKIP.search(line)
        if m:
            pending_skip = m.group(1) or ""
        fence = _FENCE.match(line)
        if fence:
            lang = fence.group(1)
            j = i + 1
            while not lines[j].startswith("```"):
                j += 1
            sections.setdefault(heading, []).append((lang, "\n".join(lines[i + 1:j]), pending_skip))
            pending_skip = None
            i = j
        i += 1
    return sections


def _cli_lines(code: str) -> list[list[str]]:
    out = []
    for raw in code.splitlines():
        raw = raw.split(" #")[0].strip()
        if raw.startswith("afm-ehd"):
            out.append(shlex.split(raw)[1:])
    return out


SECTIONS = _sections(README.read_text(encoding="utf-8"))
RUNNABLE = {h: blocks for h, blocks in SECTIONS.items()
            if any(lang in ("python", "toml") or (lang == "bash" and _cli_lines(code)) for lang, code, _ in blocks)}


@pytest.fixture
def sandbox(tmp_path, monkeypatch):
    shutil.copytree(ROOT / "example_data", tmp_path / "example_data")
    shutil.copytree(ROOT / "tests" / "data", tmp_path / "tests" / "data")  # the real instrument files a clone has
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_readme_has_runnable_sections():
    # the sections the issue names must be among those tested
    for name in ("Building a scene", "Simulating in time", "Accuracy and cost"):
        assert name in RUNNABLE, sorted(RUNNABLE)
    assert any(h.startswith("Complex modulus") for h in RUNNABLE)
    for blocks in SECTIONS.values():
        for _, _, reason in blocks:
            assert reason is None or reason.strip(), "a readme-test skip needs its reason"


@pytest.mark.parametrize("heading", sorted(RUNNABLE))
def test_readme_section_runs(heading, sandbox, capsys):
    namespace: dict = {"__name__": "__readme__"}
    ran = 0
    for lang, code, skip in RUNNABLE[heading]:
        if skip is not None:
            continue
        if lang == "python":
            exec(compile(code, f"README.md [{heading}]", "exec"), namespace)
            ran += 1
        elif lang == "toml":  # a scene file shown in the README must be one the package reads
            from afm_ehd.io.scene_toml import scene_from_toml

            scene_from_toml(code, f"README.md [{heading}]")
            ran += 1
        elif lang == "bash":
            for argv in _cli_lines(code):
                status = main(argv)
                assert status == 0, f"afm-ehd {shlex.join(argv)} exited {status}:\n{capsys.readouterr()}"
                ran += 1
    assert ran > 0


def test_quick_start_output_is_as_documented(sandbox, capsys):
    """``afm-ehd`` without arguments prints what the README shows (timings and step counts aside)."""
    blocks = SECTIONS["Quick start"]
    shown = next(code for lang, code, _ in blocks if lang == "text")
    assert main([]) == 0
    printed = capsys.readouterr().out

    def stable(text):
        return [ln.rstrip() for ln in text.strip().splitlines()
                if not re.search(r"wall time|^\s*steps\s", ln)]

    assert stable(printed) == stable(shown)
    assert (sandbox / "afm_ehd_default.png").stat().st_size > 10_000
