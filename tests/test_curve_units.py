"""Units checked on the force-curve path as Scene checks them: UnitWarning for heights in nm given as m, time stamps
in ms, calibration in nm/V, and for forcelaw options such as --radius 2.5 (meant in um)."""
import warnings
from pathlib import Path

import numpy as np
import pytest

from afm_ehd import UnitWarning
from afm_ehd.measurements import CurveMetadata, ForceCurve

DATA = Path(__file__).resolve().parent / "data"


def _columns(scale_z=1.0, scale_t=1.0, n=50):
    z = np.concatenate([np.linspace(2e-6, 1e-6, n), np.linspace(1e-6, 2e-6, n)]) * scale_z
    t = np.arange(2 * n) * 2e-3 * scale_t          # 1e-6 m in 0.098 s: 1.02e-5 m/s
    return {"segment": np.repeat([0, 2], n), "base_height": z, "deflection": np.zeros(2 * n), "time": t}


def _warnings(make):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        make()
    return [str(w.message) for w in caught if issubclass(w.category, UnitWarning)]


def test_si_curve_gives_no_warning():
    assert _warnings(lambda: ForceCurve(_columns(), {"approach_speed": 1e-5, "retract_speed": 1e-5,
                                                     "spring_constant": 0.1, "sensitivity": 5e-8})) == []


def test_heights_in_nm_warn_naming_the_column():
    msgs = _warnings(lambda: ForceCurve(_columns(scale_z=1e9)))
    assert any("base_height range = 1000 m" in m and "1000 nm = 1e-06 m" in m for m in msgs), msgs


def test_time_in_ms_is_caught_by_the_nominal_speed():
    msgs = _warnings(lambda: ForceCurve(_columns(scale_t=1e3), {"approach_speed": 1e-5}))
    assert len(msgs) == 1 and "time stamps in ms" in msgs[0] and "0.00102 x" in msgs[0], msgs
    assert "np.float64" not in msgs[0]


def test_calibration_typed_in_other_units_warns():
    msgs = _warnings(lambda: CurveMetadata(spring_constant=0.1, sensitivity=50.0))
    assert len(msgs) == 1 and "sensitivity = 50 m/V" in msgs[0] and "50 nm/V = 5e-08 m/V" in msgs[0]


def test_real_files_give_no_unit_warning():
    pytest.importorskip("afmformats")
    from afm_ehd.io import read_curves

    for path in sorted(DATA.glob("fmt-jpk-*")) + [DATA / "fmt-igor-fd_SiN_FD_plot.ibw"]:
        assert _warnings(lambda: read_curves(path)) == [], path


def test_cli_forcelaw_radius_in_um_and_offset_in_nm_warn(tmp_path, capsys):
    pytest.importorskip("afmformats")
    from afm_ehd.cli.main import main

    argv = ["forcelaw", str(DATA / "fmt-jpk-fd_spot3-0192.jpk-force"), "--contact", "free", "--radius", "2.5",
            "--gap-offset", "1", "-o", str(tmp_path / "l.h5"), "-q"]
    assert main(argv) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2, err
    assert "--radius = 2.5 m is implausibly large" in err[0] and "2.5 um = 2.5e-06 m" in err[0]
    assert "--gap-offset = 1 m is implausibly large" in err[1] and "1 nm = 1e-09 m" in err[1]


def test_cli_fit_radius_in_um_warns_before_anything_is_fitted(tmp_path, capsys):
    from afm_ehd.cli.main import main
    from afm_ehd.io import write_force_laws
    from afm_ehd.measurements import StaticForceLaw

    law = StaticForceLaw(np.array([1e-9, 2e-9, 3e-9]), np.array([1e-10, 5e-11, 2e-11]), np.full(3, 1e-12), "approach",
                         2.5e-6, 0.0, 0.0, "free", 0, "c")
    write_force_laws([law], tmp_path / "laws.h5")
    assert main(["fit", str(tmp_path / "laws.h5"), "--model", "dlvo", "--radius", "2.5"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "afm-ehd fit: --radius = 2.5 m is implausibly large" in err[0] and "2.5 um = 2.5e-06 m" in err[0], err
    assert "differs from the force law's own radius" in err[-1]


# issue 30, item 10: the slips that still passed -- time stamps in ms where the file gives no nominal speed (the
# removed drag, proportional to dD/dt, came out 1000x small), a force law over 1..399 m from separations in nm

def _real_curve():
    pytest.importorskip("afmformats")
    from afm_ehd.io import read_curves

    found = read_curves(DATA / "fmt-jpk-fd_spot3-0192.jpk-force")
    return found.curves[0] if hasattr(found, "curves") else found[0]


def test_time_in_ms_is_caught_by_the_files_sampling_rate_without_nominal_speeds():
    import dataclasses

    c = _real_curve()
    cols = {k: c[k] for k in c.raw}
    meta = dataclasses.replace(c.metadata, approach_speed=None, retract_speed=None)
    msgs = _warnings(lambda: ForceCurve({**cols, "time": cols["time"] * 1e3}, meta))
    assert len(msgs) == 1 and "sampled at 2 Hz by its time column" in msgs[0] and "'rate approach' is 2000 Hz" \
        in msgs[0] and "ms" in msgs[0], msgs
    assert _warnings(lambda: ForceCurve(cols, meta)) == []


def test_time_in_ms_without_any_metadata_is_caught_by_the_sampling_interval():
    msgs = _warnings(lambda: ForceCurve(_columns(scale_t=1e3)))
    assert len(msgs) == 1 and "time step (median interval of time) = 2 s" in msgs[0] and "2 ms = 0.002 s" in msgs[0]


def _ramps(dt, n, z0=2e-6, z1=1e-6):
    z = np.concatenate([np.linspace(z0, z1, n), np.linspace(z1, z0, n)])
    return {"segment": np.repeat([0, 2], n), "base_height": z, "deflection": np.zeros(2 * n), "time": np.arange(2 * n) * dt}


def test_time_in_ms_of_a_curve_sampled_faster_than_2_khz_is_caught_by_its_ramps():
    # issue 30's note: at 10 kHz ms stamps read as a 0.1 s interval, which an instrument can have, so nothing was said;
    # the ramps read 5e-9 m/s for 200 s, which no AFM ramp is
    cols = _ramps(1e-4, 2000)                      # 1e-6 m in 0.2 s: 5e-6 m/s, sampled at 10 kHz
    msgs = _warnings(lambda: ForceCurve({**cols, "time": cols["time"] * 1e3}))
    assert len(msgs) == 1 and "the approach moves 5.003e-09 m/s for 199.9 s" in msgs[0] and "time stamps in ms?" \
        in msgs[0] and "in ms it is 5.003e-06 m/s for 0.1999 s, sampled at 1e+04 Hz" in msgs[0], msgs
    assert _warnings(lambda: ForceCurve(cols)) == []
    # a slow ramp that is short, or a long one that is fast enough, is SI all the same: no word
    assert _warnings(lambda: ForceCurve(_ramps(0.01, 2000, 1e-6, 0.9e-6))) == []    # 5e-9 m/s for 20 s
    assert _warnings(lambda: ForceCurve(_ramps(0.1, 2000, 10e-6, 5e-6))) == []      # 2.5e-8 m/s for 200 s
    # a nominal speed is the better witness where there is one: it names the slip, once
    meta = {"approach_speed": 5e-6, "retract_speed": 5e-6}
    msgs = _warnings(lambda: ForceCurve({**cols, "time": cols["time"] * 1e3}, meta))
    assert len(msgs) == 2 and all("nominal" in m for m in msgs), msgs


def _shipped_curves():
    from afm_ehd.io import read_curves

    root = Path(__file__).resolve().parents[1]
    files = sorted((root / "example_data" / "force_curves").glob("curve_*")) + [root / "example_data" /
                                                                                 "synthetic_dlvo_curve.h5"]
    try:
        import afmformats  # noqa: F401
        files += [DATA / n for n in ("fmt-jpk-fd_spot3-0192.jpk-force", "fmt-jpk-sr_cell1-0008.jpk-force",
                                     "fmt-jpk-cc_pr14-polymergel-2021.06.30.jpk-force",
                                     "fmt-jpk-fd_2020.02.07-16.29.05.036.jpk-qi-data",
                                     "pyfm-nanoscope-fd_20200904_Egel4-Z1.0_00025.spm")]
    except ImportError:
        pass
    for f in files:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            found = read_curves(f)
        yield from list(found.curves if hasattr(found, "curves") else found)[:3]


def test_shipped_curves_raise_no_unit_alarm_even_without_nominal_speeds_and_rates():
    import dataclasses

    n = caught = 0
    for c in _shipped_curves():
        cols = {k: c[k] for k in c.raw}
        bare = dataclasses.replace(c.metadata, approach_speed=None, retract_speed=None,
                                   extra={k: v for k, v in c.metadata.extra_dict.items() if not k.startswith("rate ")})
        assert _warnings(lambda: ForceCurve(cols, bare)) == [], c.name
        caught += len(_warnings(lambda: ForceCurve({**cols, "time": cols["time"] * 1e3}, bare))) == 1
        n += 1
    # in ms: the jpk and nanoscope ramps of 0.5-3 s and the 2 um/s example (before: only the two jpk files sampled at
    # under 2 kHz); the others' ramps of 0.03-0.09 s or 20-50 um/s read in ms as plausible SI ones
    assert n == 4 or (n, caught) == (11, 5), (n, caught)


def test_force_column_in_nN_warns():
    cols = _columns()
    cols = {**{k: v for k, v in cols.items() if k != "deflection"}, "force": np.linspace(0, 3, cols["time"].size)}
    msgs = _warnings(lambda: ForceCurve(cols))
    assert len(msgs) == 1 and "force range = 3 N" in msgs[0] and "3 nN = 3e-09 N" in msgs[0], msgs


def test_force_law_over_metres_warns_api_and_cli(tmp_path, capsys):
    from afm_ehd.cli.main import main
    from afm_ehd.io import write_force_laws
    from afm_ehd.measurements import StaticForceLaw

    D = np.linspace(1.0, 399.0, 40)                 # nm typed as m: the law "over 1-399 m"
    make = lambda: StaticForceLaw(D, 1e-9 * np.exp(-D / 10), np.full(40, 1e-12), "approach", 2.5e-6, curve="c")
    msgs = _warnings(make)
    assert len(msgs) == 1 and "StaticForceLaw c: largest |separation| = 399 m" in msgs[0] \
        and "399 nm = 3.99e-07 m" in msgs[0], msgs
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        write_force_laws([make()], tmp_path / "laws.h5")
    main(["fit", str(tmp_path / "laws.h5"), "--model", "dlvo", "--radius", "2.5e-6"])
    err = capsys.readouterr().err
    assert "UnitWarning" in err and "largest |separation| = 399 m" in err, err


def test_real_force_laws_give_no_unit_warning():
    c = _real_curve()
    from afm_ehd.analysis.forcecurves import DragModel, preprocess, remove_drag, static_law

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        curve = preprocess(c, contact="free")
    laws = []
    msgs = _warnings(lambda: laws.extend(static_law(remove_drag(curve, DragModel(1e-3, radius=2.5e-6)), seg)
                                         for seg in ("approach", "retract")))
    assert msgs == [] and all(len(law) > 100 for law in laws), (msgs, [len(law) for law in laws])
