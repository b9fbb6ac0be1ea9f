"""Every example data file has a committed generator and a truth record, and the generators reproduce the files.

Each generator runs in a subprocess on a copy of example_data/ (and the test
suite's independent force-curve model it may import) with its outputs deleted
first, so a generator that writes nothing cannot pass and the repository is
never written to. Generators with random noise must give the committed bytes
(or numbers, for CSV) exactly; a simulated file without noise must agree to
the tolerance it was simulated at, since the solvers may legitimately change
below it.
"""
import filecmp
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "example_data"

#: generator (relative to example_data/) -> the files it writes (relative to example_data/)
GENERATORS = {
    "make_synthetic_dlvo_curve.py": ["synthetic_dlvo_curve.h5"],
    "make_gstar_table.py": ["gstar_table.csv"],
    "make_small_oscillation.py": ["small_oscillation.csv"],
    "scenes/make_scenes.py": sorted(p.relative_to(DATA).as_posix() for p in (DATA / "scenes").glob("*.toml")),
    "recordings/make_recordings.py": ["recordings/truth.json"]
    + sorted(p.relative_to(DATA).as_posix() for p in (DATA / "recordings").glob("*.csv")),
    "force_curves/make_force_curves.py": ["force_curves/truth.json", "force_curves/curve_2um_per_s.h5",
                                          "force_curves/curve_5um_per_s.h5", "force_curves/curve_20um_per_s.csv"],
}
#: hand-written inputs, not data: documented in example_data/README.md, nothing to regenerate
HAND_WRITTEN = {"README.md", "gstar_params.toml", "curve_params.toml"}


def test_every_data_file_has_a_committed_generator():
    files = {p.relative_to(DATA).as_posix() for p in DATA.rglob("*") if p.is_file() and p.suffix != ".py"
             and "__pycache__" not in p.parts}
    made = {f for outs in GENERATORS.values() for f in outs}
    assert files - HAND_WRITTEN == made
    for script in GENERATORS:
        assert (DATA / script).is_file(), script


def test_every_generator_and_its_truth_is_documented():
    readme = (DATA / "README.md").read_text()
    for script in GENERATORS:
        assert Path(script).name in readme, f"example_data/README.md does not name {script}"
    # the noisy sets record their seed: in a truth.json or in the README
    assert json.loads((DATA / "recordings" / "truth.json").read_text())["seed"]
    assert all(c["seed"] is not None for c in json.loads((DATA / "force_curves" / "truth.json").read_text())["curves"])
    assert "seed 12" in readme and "default_rng(0)" in readme


def _regenerate(script, tmp_path):
    """Run ``script`` on a copy of example_data/ whose outputs were deleted; return the copy's folder."""
    work = tmp_path / "project"
    shutil.copytree(DATA, work / "example_data", ignore=shutil.ignore_patterns("__pycache__"))
    (work / "tests").mkdir()
    shutil.copy(ROOT / "tests" / "reference_curves.py", work / "tests")
    for f in GENERATORS[script]:
        (work / "example_data" / f).unlink()
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    done = subprocess.run([sys.executable, str(work / "example_data" / script)], cwd=work, env=env,
                          capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-2000:]
    return work / "example_data"


def _assert_same(new, old):
    if old.suffix == ".csv":  # the same numbers, whatever the float formatting
        a, b = (pd.read_csv(p, comment="#") for p in (new, old))
        pd.testing.assert_frame_equal(a, b, check_exact=True)
        # the layout line (after a checksum line, which depends on the last bits of the numbers)
        first = [next(x for x in p.read_text().splitlines() if not x.startswith("# afm_ehd sha256:")) for p in (new, old)]
        assert first[0] == first[1]
    elif old.suffix == ".h5":
        # every attribute and every non-float dataset equal, float datasets to 1e-6 of their range: the
        # generators integrate stiff ODEs with scipy, and the last bits of a step (BLAS threads inherited from
        # the test process, CPU code paths) grow near hard contact; CI's fresh venv, same numpy and scipy,
        # differed by 2.4e-8 of the range there (1 fm of deflection, 5e4 times below the recorded noise)
        a, b = _h5_content(new), _h5_content(old)
        assert a.keys() == b.keys(), f"{old.name}: other datasets than its regeneration"
        for key, (x, y) in ((k, (a[k], b[k])) for k in b):
            if isinstance(y, np.ndarray) and y.dtype.kind == "f":
                assert x.shape == y.shape and x.dtype == y.dtype, f"{old.name}: {key} changed shape or type"
                assert np.max(np.abs(x - y), initial=0.0) <= 1e-6 * np.max(np.abs(y), initial=0.0), \
                    f"{old.name}: {key} differs from its regeneration"
            else:
                assert _same(x, y), f"{old.name}: {key} differs from its regeneration"
    else:
        assert filecmp.cmp(new, old, shallow=False), f"{old.name} differs from its regeneration"


def _h5_content(path):
    import h5py

    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            out[name + "@attrs"] = sorted((k, repr(v)) for k, v in obj.attrs.items())
            if isinstance(obj, h5py.Dataset):
                out[name] = obj[()]
        # not the digest: a SHA-256 of the float data, which are compared to 1e-6 of their range
        out["/@attrs"] = sorted((k, repr(v)) for k, v in f.attrs.items() if k != "digest")
        f.visititems(visit)
    return out


def _same(x, y) -> bool:
    if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
        return np.array_equal(np.asarray(x), np.asarray(y))
    return x == y


@pytest.mark.parametrize("script", ["make_synthetic_dlvo_curve.py", "make_gstar_table.py", "scenes/make_scenes.py"])
def test_small_generator_reproduces_its_files(script, tmp_path):
    out = _regenerate(script, tmp_path)
    for f in GENERATORS[script]:
        _assert_same(out / f, DATA / f)


@pytest.mark.slow  # 20 s to 2 min each on the shared 2-core machine
@pytest.mark.parametrize("script", ["recordings/make_recordings.py", "force_curves/make_force_curves.py"])
def test_larger_generator_reproduces_its_files(script, tmp_path):
    out = _regenerate(script, tmp_path)
    for f in GENERATORS[script]:
        _assert_same(out / f, DATA / f)


@pytest.mark.slow  # a 10-cycle two-way simulation, ~6 s CPU
def test_small_oscillation_is_reproduced_to_its_simulation_tolerance(tmp_path):
    # simulated at preset "default" (relative error 1e-3 on the force), no noise: solver changes below
    # that tolerance are legitimate, so the check is the tolerance, not the bytes
    out = _regenerate("make_small_oscillation.py", tmp_path)
    a, b = (pd.read_csv(p) for p in (out / "small_oscillation.csv", DATA / "small_oscillation.csv"))
    assert list(a.columns) == list(b.columns) and len(a) == len(b)
    np.testing.assert_array_equal(a.time, b.time)
    np.testing.assert_array_equal(a.apex_height, b.apex_height)
    assert np.max(np.abs(a.force - b.force)) < 1e-3 * np.max(np.abs(b.force))
