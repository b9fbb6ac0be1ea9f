"""Every file afm_ehd writes carries a checksum that reading checks: changed bytes raise, never read back altered."""
import json

import numpy as np
import pytest

from afm_ehd.io import read_force_laws, write_force_laws
from afm_ehd.io.checksums import ChecksumError, check_json, check_text, seal_json, seal_text
from afm_ehd.io.curves_hdf5 import read_curves_hdf5, write_curves_hdf5
from afm_ehd.measurements import ForceCurve, ForceMap
from afm_ehd.measurements.force_law import StaticForceLaw


def curves(n=2, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        m = 300
        t = np.arange(m) * 1e-4
        out.append(ForceCurve({"time": t, "base_height": 0.85e-6 + 1e-9 * np.abs(np.arange(m) - m // 2 + 0.5),
                               "deflection_voltage": 0.3 + 0.01 * rng.standard_normal(m),
                               "segment": np.repeat([0, 2], m // 2)},
                              {"spring_constant": 0.1, "sensitivity": 5e-8, "probe_radius": 5e-6,
                               "source_file": f"s{i}"}))
    return ForceMap(out)


def laws(seed=0):
    rng = np.random.default_rng(seed)
    n = 120
    return [StaticForceLaw(np.sort(rng.random(n)) * 1e-7, rng.standard_normal(n) * 1e-9, np.full(n, 1e-11),
                           "approach", 5e-6, 3.0, 1e-10, "given", 2, "curve 0", np.full(n, 5e-12),
                           rng.standard_normal((n, 2)) * 1e-12)]


def same_curves(a, b):
    return len(a) == len(b) and all(x.info() == y.info() and all(np.array_equal(x[k], y[k], equal_nan=True)
                                                              for k in x.columns) for x, y in zip(a, b))


def same_laws(a, b):
    return len(a) == len(b) and all(
        all((getattr(x, k) is None and getattr(y, k) is None) or np.array_equal(getattr(x, k), getattr(y, k))
            for k in ("separation", "force", "force_se", "random_se", "systematic"))
        and (x.segment, x.radius, x.curve, x.excluded) == (y.segment, y.radius, y.curve, y.excluded)
        for x, y in zip(a, b))


@pytest.mark.parametrize("kind", ["curves", "laws"])
def test_changed_bytes_are_refused_never_read_back_altered(tmp_path, kind):
    """The issue: 14 of 60 damaged curve files and 17 of 20 force-law files read back altered data without error.
    Here: 40 copies, 1-5 random bytes changed in each, every read either raises ChecksumError or gives back
    exactly what was written."""
    src = tmp_path / "src.h5"
    if kind == "curves":
        original = curves()
        write_curves_hdf5(original, src)
        read, same = read_curves_hdf5, same_curves
    else:
        original = laws()
        write_force_laws(original, src)
        read, same = read_force_laws, same_laws
    assert same(read(src), original)
    data = src.read_bytes()
    rng = np.random.default_rng(1)
    outcomes = {"refused": 0, "unchanged": 0}
    for trial in range(40):
        bad = bytearray(data)
        for o in rng.choice(len(data), int(rng.integers(1, 6)), replace=False):
            bad[o] ^= int(rng.integers(1, 256))
        path = tmp_path / f"bad{trial}.h5"
        path.write_bytes(bytes(bad))
        try:
            got = read(path)
        except ChecksumError as exc:
            assert str(path) in str(exc) and "damaged" in str(exc)
            outcomes["refused"] += 1
            continue
        assert same(got, original), trial                       # bytes HDF5 never reads back (free space...)
        outcomes["unchanged"] += 1
    print(kind, outcomes)
    assert outcomes["refused"] >= 25


def test_a_consistent_edit_of_a_value_is_refused(tmp_path):
    import h5py

    write_curves_hdf5(curves(), tmp_path / "c.h5")
    with h5py.File(tmp_path / "c.h5", "a") as f:                 # fletcher32 rewritten by HDF5: only the digest sees it
        f["columns/deflection_voltage/data"][5] = 0.0
    with pytest.raises(ChecksumError, match="c.h5 is damaged: its content does not match its SHA-256"):
        read_curves_hdf5(tmp_path / "c.h5")
    write_force_laws(laws(), tmp_path / "l.h5")
    with h5py.File(tmp_path / "l.h5", "a") as f:
        f["laws/0"].attrs["radius"] = 6e-6
    with pytest.raises(ChecksumError, match="l.h5 is damaged"):
        read_force_laws(tmp_path / "l.h5")


def test_text_and_json_checksums(tmp_path):
    body = "a,b\n1,2\n"
    text = seal_text(body)
    assert text.startswith("# afm_ehd sha256: ") and check_text(text, "t.csv") == body
    assert check_text(body, "t.csv") == body                     # made elsewhere: read as it is
    with pytest.raises(ChecksumError, match="t.csv is damaged"):
        check_text(text.replace("1,2", "1,3"), "t.csv")
    with pytest.raises(ChecksumError):
        check_text(text[:-3], "t.csv")                          # truncated
    obj = seal_json({"x": 0.1, "n": [1, float("nan")], "s": "ü"})
    back = json.loads(json.dumps(obj))
    assert check_json(back, "f.json")["x"] == 0.1
    back["x"] = 0.2
    with pytest.raises(ChecksumError, match="f.json is damaged"):
        check_json(back, "f.json")


def test_tables_and_reports_keep_their_checksum_beside_them(tmp_path):
    import pandas as pd

    from afm_ehd.cli._common import write_csv
    from afm_ehd.io.checksums import read_table

    df = pd.DataFrame({"gap": [1e-8, 2e-8], "G_storage": [0.328, 0.5]})
    path = tmp_path / "t.csv"
    write_csv(df, path, overwrite=False)
    assert pd.read_csv(path).equals(df)                          # a plain CSV for other programs
    side = (tmp_path / "t.csv.sha256").read_text().split()
    assert side[1] == "t.csv" and len(side[0]) == 64             # sha256sum's format
    assert read_table(path).equals(df)
    path.write_text(path.read_text().replace("0.328", "0.329"))
    with pytest.raises(ChecksumError, match="t.csv is damaged: .* t.csv.sha256 .*delete that file"):
        read_table(path)
    (tmp_path / "t.csv.sha256").unlink()
    assert read_table(path)["G_storage"][0] == 0.329             # no checksum: read as it is


def test_saved_fits_are_checked(tmp_path):
    import lmfit

    from afm_ehd.analysis.fitting import load_fit

    p = lmfit.Parameters()
    p.add("E", value=2e6)
    (tmp_path / "f.json").write_text(json.dumps(seal_json({"params": p.dumps(), "chisqr": 1.5})))
    assert load_fit(tmp_path / "f.json")["params"]["E"].value == 2e6
    (tmp_path / "f.json").write_text((tmp_path / "f.json").read_text().replace("1.5", "1.6"))
    with pytest.raises(ChecksumError, match="f.json is damaged"):
        load_fit(tmp_path / "f.json")
    raw = bytearray((tmp_path / "f.json").read_bytes())
    raw[5] = 0xC6                                                # no longer UTF-8 or JSON
    (tmp_path / "f.json").write_bytes(bytes(raw))
    with pytest.raises(ChecksumError, match="f.json is damaged: it is not valid JSON"):
        load_fit(tmp_path / "f.json")


def test_curve_csv_files_are_checked(tmp_path):
    from afm_ehd.io.curves_csv import is_curves_csv, read_curves_csv, write_curves_csv

    write_curves_csv(curves(), tmp_path / "c.csv")
    assert is_curves_csv(tmp_path / "c.csv") and same_curves(read_curves_csv(tmp_path / "c.csv"), curves())
    text = (tmp_path / "c.csv").read_text()
    assert text.startswith("# afm_ehd sha256: ")
    lines = text.splitlines(keepends=True)
    (tmp_path / "d.csv").write_text("".join(lines[:-1]))       # truncated
    with pytest.raises(ChecksumError, match="d.csv is damaged"):
        read_curves_csv(tmp_path / "d.csv")
    raw = bytearray((tmp_path / "c.csv").read_bytes())
    raw[len(raw) // 2] = 0xFF                                    # not UTF-8 any more: damage, not a decoding error
    (tmp_path / "f.csv").write_bytes(bytes(raw))
    with pytest.raises(ChecksumError, match="f.csv is damaged: its content does not match"):
        read_curves_csv(tmp_path / "f.csv")
    (tmp_path / "e.csv").write_text("".join(lines[1:]))        # an earlier afm_ehd's file: no checksum line
    assert same_curves(read_curves_csv(tmp_path / "e.csv"), curves())


@pytest.mark.parametrize("content", [b"", b"curve,segment\n0,approach\n"])
def test_an_empty_or_foreign_h5_is_named_not_hdf5_not_a_raw_h5py_error(tmp_path, content):
    """Issue 30's second pass: an empty curves or laws .h5 gave h5py's raw OSError 'file signature not found'."""
    from afm_ehd.io import read_force_laws
    from afm_ehd.io.curves_hdf5 import read_curves_hdf5

    path = tmp_path / "x.h5"
    path.write_bytes(content)
    for read, what in ((read_curves_hdf5, "force-curve"), (read_force_laws, "force-law")):
        with pytest.raises(ValueError, match=rf"x\.h5 is not an HDF5 file \({len(content)} bytes.*{what}"):
            read(path)
