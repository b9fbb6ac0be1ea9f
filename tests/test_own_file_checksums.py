"""Every file afm_ehd writes carries a checksum that reading checks: changed bytes raise, never read back altered."""
import json

import numpy as np
import pytest

from afm_ehd.io import read_force_laws, write_force_laws
from afm_ehd.io.checksums import ChecksumError, check_json, check_text, seal_json, seal_text, seal_userblock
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
    with pytest.raises(ChecksumError, match="c.h5 is damaged: its content does not match the SHA-256 in its first 512"):
        read_curves_hdf5(tmp_path / "c.h5")                     # the user block's whole-file SHA-256 sees it first
    seal_userblock(tmp_path / "c.h5")                            # a user block written again over the edit: the
    with pytest.raises(ChecksumError, match="c.h5 is damaged: its content does not match its SHA-256"):  # digest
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


# -- the user block's whole-file SHA-256, checked before HDF5 parses anything (issue 30's hang) ----------------------

def _outcome_in_child(fn, path, limit=20.0):
    """The name of what ``fn(path)`` raised ("returned" if nothing), run in a forked child: a hang inside HDF5's C
    code ignores signals, so a regression must not hang the test run (``"hang"`` past ``limit`` s)."""
    import multiprocessing as mp

    def child(conn):
        try:
            fn(path)
            conn.send("returned")
        except BaseException as exc:  # noqa: BLE001 -- reported to the parent
            conn.send(type(exc).__name__)

    ctx = mp.get_context("fork")
    recv, send = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=child, args=(send,))
    proc.start()
    proc.join(limit)
    if proc.is_alive():
        proc.kill()
        proc.join()
        return "hang"
    return recv.recv() if recv.poll() else f"exit {proc.exitcode}"


def _zeroed(src, dst, offset, n=64):
    b = bytearray(open(src, "rb").read())
    b[offset:offset + n] = bytes(n)
    dst.write_bytes(bytes(b))
    return dst


def test_the_adversarial_pass_hang_is_a_checksum_error(tmp_path):
    """The pass's one hang: 64 zeroed bytes at byte 2058 of this 24 kB law file (as written before the user block;
    the same HDF5 bytes now sit 512 further on) made HDF5 loop forever reading the root attributes, the digest
    among them. Now the user block's SHA-256 refuses the file before HDF5 opens it: ChecksumError, fast."""
    from afm_ehd.io import is_force_laws_hdf5

    good = tmp_path / "laws.h5"
    write_force_laws(laws(), good)
    for offset in (2058, 2058 + 512):
        bad = _zeroed(good, tmp_path / f"bad{offset}.h5", offset)
        assert _outcome_in_child(read_force_laws, bad) == "ChecksumError", offset
        assert _outcome_in_child(is_force_laws_hdf5, bad) == "ChecksumError", offset


def test_user_block_record_and_exact_round_trip(tmp_path):
    import hashlib

    import h5py

    from afm_ehd.io.checksums import USERBLOCK, USERBLOCK_PREFIX, check_userblock

    for kind, write, read, data, same in (("laws", write_force_laws, read_force_laws, laws(), same_laws),
                                          ("curves", write_curves_hdf5, read_curves_hdf5, curves(), same_curves)):
        p = tmp_path / f"{kind}.h5"
        write(data, p)
        raw = p.read_bytes()
        line = USERBLOCK_PREFIX + hashlib.sha256(raw[USERBLOCK:]).hexdigest().encode() + b"\n"
        assert raw[:USERBLOCK] == line + bytes(USERBLOCK - len(line)), kind
        assert raw[USERBLOCK:USERBLOCK + 8] == b"\x89HDF\r\n\x1a\n", kind
        assert check_userblock(p) is True
        with h5py.File(p, "r") as f:  # any HDF5 reader still reads it: the superblock follows the user block
            assert f.userblock_size == USERBLOCK
        assert same(read(p), data), kind
        assert p.read_bytes() == raw, f"{kind}: reading changed the file"
        assert not [q for q in tmp_path.iterdir() if "partial" in q.name or q.suffix == ".tmp"], kind


@pytest.mark.parametrize("kind", ["curves", "laws"])
@pytest.mark.parametrize("damage", ["record zeroed", "digest changed", "appended", "truncated", "body changed"])
def test_damage_anywhere_is_refused_before_hdf5_opens(tmp_path, kind, damage, monkeypatch):
    """Every damage to a sealed file is refused by the user block's SHA-256 before h5py is called at all."""
    import h5py

    from afm_ehd.io import read_curves

    p = tmp_path / "f.h5"
    (write_force_laws if kind == "laws" else write_curves_hdf5)(laws() if kind == "laws" else curves(), p)
    b = bytearray(p.read_bytes())
    if damage == "record zeroed":
        b[0:64] = bytes(64)
    elif damage == "digest changed":
        b[20] ^= 1
    elif damage == "appended":
        b += b"\0" * 10
    elif damage == "truncated":
        b = b[:len(b) - 100]
    else:  # 64 bytes inverted (zeroing could hit bytes already zero)
        b[3000:3064] = bytes(x ^ 0xFF for x in b[3000:3064])
    p.write_bytes(bytes(b))

    def refuse(*args, **kwargs):
        raise AssertionError("h5py.File was called on a damaged sealed file")

    monkeypatch.setattr(h5py, "File", refuse)
    with pytest.raises(ChecksumError, match="f.h5"):
        (read_force_laws if kind == "laws" else read_curves_hdf5)(p)
    with pytest.raises(ValueError, match="ChecksumError"):  # format detection: the file's CurveDataError
        read_curves(p)


def test_files_without_the_record_still_read(tmp_path):
    """Files of earlier versions (HDF5's signature at byte 0, no user block): the shipped examples among them."""
    import glob
    import os

    import h5py

    from afm_ehd.io import read_curves
    from afm_ehd.io.checksums import check_userblock

    root = os.path.join(os.path.dirname(__file__), "..", "example_data")
    shipped = sorted(glob.glob(os.path.join(root, "*.h5")) + glob.glob(os.path.join(root, "force_curves", "*.h5")))
    assert len(shipped) >= 3
    for path in shipped:
        assert open(path, "rb").read(8) == b"\x89HDF\r\n\x1a\n", path
        assert check_userblock(path) is False
        assert len(read_curves_hdf5(path)) >= 1 and len(read_curves(path)) >= 1
    # a law file as written before: the same content without a user block, its digest attribute still checked
    old = tmp_path / "old.h5"
    new = tmp_path / "new.h5"
    write_force_laws(laws(), new)
    with h5py.File(new, "r") as src, h5py.File(old, "w", libver=("v108", "v108")) as dst:
        for k, v in src.attrs.items():
            dst.attrs[k] = v
        src.copy(src["laws"], dst)
    assert check_userblock(old) is False
    assert same_laws(read_force_laws(old), laws())


def test_cli_fit_refuses_the_damaged_law_file_in_one_line(tmp_path, capsys):
    """``afm-ehd fit`` asks the file's kind first (it opened it with h5py): the user block is checked there too."""
    from afm_ehd.cli.main import main

    good = tmp_path / "laws.h5"
    write_force_laws(laws(), good)
    bad = _zeroed(good, tmp_path / "bad.h5", 2058 + 512)
    assert _outcome_in_child(lambda p: main(["fit", str(p)]), bad) == "returned"   # no hang: then in this process
    assert main(["fit", str(bad)]) != 0
    err = capsys.readouterr().err
    assert "bad.h5 is damaged" in err and len(err.strip().splitlines()) == 1
