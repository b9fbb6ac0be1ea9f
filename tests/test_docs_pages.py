"""The README and the guides cannot rot: every code block of every page runs, and the shown output is true.

Each page's blocks run top to bottom in one fresh namespace (see
:mod:`markdown_blocks`), in a temporary directory holding copies of
``example_data/`` and ``tests/data/``, so the relative paths the pages use
work as from the clone's root and nothing is written into the checkout.
Some pages' results are also checked against the truth of the shipped data.
"""
from __future__ import annotations

import re
import shlex
import shutil
import warnings

import pytest

from afm_ehd.cli.main import main
from afm_ehd.errors import AfmEhdWarning, UnconstrainedParameterWarning
from markdown_blocks import ROOT, blocks

PAGES = ["README.md"] + sorted(str(p.relative_to(ROOT)) for p in (ROOT / "docs").rglob("*.md")
                               if "_build" not in p.parts)
BLOCKS = {page: blocks(ROOT / page) for page in PAGES}
RUNNABLE = sorted(page for page, bs in BLOCKS.items() if any(b.runnable and b.skip is None for b in bs))
#: pages whose examples must run without any warning at all (the package's or a library's)
NO_WARNINGS = {"docs/fitting_guide.md"}
#: the package's warnings a page's examples issue knowingly: (category, regex of the message), each must occur;
#: any other warning of the package is an error, as in the rest of the test run
EXPECTED_WARNINGS = {
    # the DLVO example fits potential and offset, which trade off in the double-layer term (correlation 0.998);
    # docs/force_laws.md shows and explains the same warning on the same curve
    "README.md": [(UnconstrainedParameterWarning, r"^psi/offset: correlation 0\.99")],
}


@pytest.fixture
def sandbox(tmp_path, monkeypatch):
    shutil.copytree(ROOT / "example_data", tmp_path / "example_data")
    shutil.copytree(ROOT / "tests" / "data", tmp_path / "tests" / "data")  # the real instrument files a clone has
    monkeypatch.chdir(tmp_path)
    return tmp_path


def run_page(page: str, capsys) -> list[dict]:
    """Run a page's blocks in one namespace; the namespace after each Python block, in order."""
    namespace: dict = {"__name__": "__docs__"}
    after, ran = [], 0
    for b in BLOCKS[page]:
        if b.skip is not None or not b.runnable:
            continue
        where = f"{page}:{b.line} [{b.heading}]"
        if b.language == "python":
            exec(compile(b.code, where, "exec"), namespace)
            after.append(dict(namespace))
        elif b.language == "toml":  # a scene file shown on a page must be one the package reads
            from afm_ehd.io.scene_toml import scene_from_toml

            scene_from_toml(b.code, where)
        else:
            for argv in b.cli_lines:
                status = main(argv)
                assert status == 0, f"{where}: afm-ehd {shlex.join(argv)} exited {status}:\n{capsys.readouterr()}"
        ran += 1
    assert ran > 0
    return after


def test_pages_are_found_and_skips_have_reasons():
    assert "README.md" in RUNNABLE and "docs/forward_model.md" in RUNNABLE
    headings = {b.heading for b in BLOCKS["docs/forward_model.md"] if b.runnable}
    for name in ("Building a scene", "Simulating in time", "Accuracy and cost", "Complex modulus of small oscillations"):
        assert name in headings, sorted(headings)
    for page, bs in BLOCKS.items():
        for b in bs:
            assert b.skip is None or b.skip.strip(), f"{page}:{b.line}: a docs-test skip needs its reason"


def test_readme_stays_a_front_page():
    # guides, design notes and benchmark logs live in docs/, the README links to them
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 250
    for link in re.findall(r"\]\((docs/[^)#\s]+)", text):
        assert (ROOT / link).exists(), link


def test_relative_links_of_the_pages_exist():
    for page in PAGES:
        base = (ROOT / page).parent
        text = (ROOT / page).read_text(encoding="utf-8")
        text = re.sub(r"```.*?```", "", text, flags=re.S)
        for target in re.findall(r"\]\(([^)\s]+)\)", text):
            if re.match(r"^(https?:|mailto:|#)", target):
                continue
            assert (base / target.split("#")[0]).exists(), f"{page}: broken link {target}"


@pytest.mark.parametrize("page", RUNNABLE)
def test_page_runs(page, sandbox, capsys):
    import matplotlib.pyplot as plt

    new_before = set(p.name for p in sandbox.iterdir())
    expected = EXPECTED_WARNINGS.get(page, [])
    with warnings.catch_warnings(record=True) as caught:  # the run's filters, and:
        if page in NO_WARNINGS:
            warnings.simplefilter("error")
        warnings.simplefilter("error", AfmEhdWarning)
        for category, pattern in expected:
            warnings.filterwarnings("always", pattern, category)
        after = run_page(page, capsys)
    plt.close("all")
    for category, pattern in expected:
        assert any(issubclass(w.category, category) and re.search(pattern, str(w.message)) for w in caught), \
            f"{page}: the expected {category.__name__} matching {pattern!r} was not issued: update EXPECTED_WARNINGS"
    for w in caught:  # other libraries' warnings go on to the run's summary (the CLI prints the package's own)
        if not issubclass(w.category, AfmEhdWarning):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    CHECKS.get(page, lambda *a: None)(after, sandbox, new_before)


def test_quick_start_output_is_as_documented(sandbox, capsys):
    """``afm-ehd`` without arguments prints what the README shows (timings and step counts aside)."""
    shown = next(b.code for b in BLOCKS["README.md"] if b.language == "text")
    assert main([]) == 0
    printed = capsys.readouterr().out

    def stable(text):
        return [ln.rstrip() for ln in text.strip().splitlines() if not re.search(r"wall time|^\s*steps\s", ln)]

    assert stable(printed) == stable(shown)
    assert (sandbox / "afm_ehd_default.png").stat().st_size > 10_000


# -- checks of what some pages compute, against the truth of the shipped data ---------------------------

def _check_fitting_guide(after, sandbox, _):
    assert len(after) == 3
    res = after[0]["result"]  # the shipped table: E = 0.5 MPa, nu = 0.4, offset 1.5 nm
    for name, truth in (("E", 0.5e6), ("nu", 0.4), ("offset", 1.5e-9)):
        assert abs(res.values[name] - truth) < 3 * res.stderr[name], name
    assert (sandbox / "fit.png").exists()
    res2 = after[1]["result"]
    assert abs(res2.values["E"] - 1e6) < 3 * res2.stderr["E"]
    assert abs(res2.values["offset_spot2"] + 1e-9) < 3 * res2.stderr["offset_spot2"]
    res3 = after[2]["result"]  # the shipped curve: A = 1e-20 J, psi = 40 mV, Debye length 10 nm
    for name, truth in (("A", 1e-20), ("psi", 0.04), ("debye_length", 10e-9)):
        assert abs(res3.values[name] - truth) < 3 * res3.stderr[name], name
    assert res3.identifiability.rank == 4
    assert (sandbox / "curve_fit.png").exists()


def _check_force_laws(after, sandbox, _):
    env = after[0]  # the DLVO section; the short-range one reuses the name `fit`
    assert env["fit"].values["debye_length"] > 0 and not env["hysteresis"].significant


def _check_reliability(after, sandbox, before):
    # the run saved as it went, and wrote nothing else
    assert {p.name for p in sandbox.iterdir()} - before == {"run.h5"}


def _check_readme(after, sandbox, _):
    fit = after[1]["fit"]
    assert abs(fit.G_storage - 2) < 4 * fit.G_storage_se and abs(fit.G_loss - 1) < 4 * fit.G_loss_se
    dlvo = after[2]["result"]
    assert abs(dlvo.values["debye_length"] - 10e-9) < 3 * dlvo.stderr["debye_length"]
    res = after[3]["res"]  # nanite 4.2.3's hertz_para on the same curve: 14.74 kPa (docs/indentation.md)
    assert abs(res.values["E"] - 14742) < 3 * res.stderr["E"]


CHECKS = {"docs/fitting_guide.md": _check_fitting_guide, "docs/force_laws.md": _check_force_laws,
          "docs/reliability.md": _check_reliability, "README.md": _check_readme}
