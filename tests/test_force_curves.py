"""Force curves as data: container rules, own file layouts, instrument files via afmformats."""
import contextlib
import os

import numpy as np
import pytest

from afm_ehd.io import read_curves, write_curves
from afm_ehd.measurements import CurveDataError, ForceCurve, ForceMap, UnknownFormatError
from afm_ehd.physics.units import UnitWarning

DATA = os.path.join(os.path.dirname(__file__), "data")
REAL = {  # file -> reader options (AFM Workshop and NT-MDT files carry no calibration)
    "fmt-jpk-fd_spot3-0192.jpk-force": {},
    "fmt-jpk-fd_2020.02.07-16.29.05.036.jpk-qi-data": {},
    "fmt-igor-fd_SiN_FD_plot.ibw": {},
    "fmt-afm-workshop-fd_single_2018-08-01_13.06.09.csv": {"spring_constant": 0.05, "sensitivity": 50e-9},
    "fmt-ntmdt-txt-fd_2015_01_17_gel4-0,1_mQ_adh_6B_Curve_DFL_Height_51.txt": {"spring_constant": 0.05,
                                                                                "sensitivity": 50e-9},
}


def simple(n=200, **meta):
    z = np.concatenate([np.linspace(1e-6, 0, n), np.linspace(0, 1e-6, n)])
    return ForceCurve({"time": np.arange(2 * n) * 1e-3, "base_height": z, "deflection": np.maximum(0, 1e-7 - z),
                       "segment": ["approach"] * n + ["retract"] * n}, meta or None)


def test_raw_columns_are_read_only_and_steps_recorded():
    c = simple(spring_constant=0.1)
    with pytest.raises(ValueError):
        c["deflection"][0] = 1.0
    d = c.with_columns("double", {"factor": 2}, doubled=2 * c["deflection"])
    assert d.history[-1].name == "double" and d.history[-1].parameters == {"factor": 2}
    assert "doubled" not in c and c.history == ()
    with pytest.raises(CurveDataError, match="raw column"):
        d.with_columns("bad", {}, deflection=c["deflection"])


@pytest.mark.parametrize("mutate, field", [
    (lambda cols: cols.update(deflection=np.where(np.arange(400) == 7, np.nan, cols["deflection"])), "deflection"),
    (lambda cols: cols.pop("base_height"), "base_height"),
    (lambda cols: cols.update(base_height=np.concatenate([np.linspace(1e-6, 0, 100), np.linspace(0, 1e-6, 100),
                                                          np.linspace(1e-6, 0, 200)])), "base_height"),
    (lambda cols: cols.update(segment=["retract"] * 200 + ["approach"] * 200), "segment"),
    (lambda cols: cols.update(time=np.zeros(400)), "time"),
])
def test_bad_curves_name_curve_and_field(mutate, field):
    c = simple()
    cols = {k: np.array(c[k]) for k in c.columns}
    cols["segment"] = c["segment"]
    mutate(cols)
    with pytest.raises(CurveDataError) as exc:
        ForceCurve(cols, {"source_file": "x.jpk-force", "index": 3})
    assert exc.value.field == field and exc.value.curve == "x.jpk-force[3]"
    assert "x.jpk-force[3]" in str(exc.value)


def test_missing_calibration_named():
    from afm_ehd.analysis.forcecurves import to_deflection

    c = simple()
    volts = ForceCurve({"base_height": c["base_height"], "deflection_voltage": c["deflection"] * 1e7,
                        "segment": c["segment"]})
    with pytest.raises(CurveDataError, match="sensitivity") as exc:
        to_deflection(volts)
    assert exc.value.field == "sensitivity"
    force = ForceCurve({"base_height": c["base_height"], "force": c["deflection"], "segment": c["segment"]})
    with pytest.raises(CurveDataError) as exc:
        to_deflection(force)
    assert exc.value.field == "spring_constant"


@pytest.mark.parametrize("suffix", [".h5", ".csv"])
def test_own_layouts_round_trip_exactly(tmp_path, suffix):
    from afm_ehd.analysis.forcecurves import preprocess

    rng = np.random.default_rng(1)
    curves = []
    for i in range(3):
        c = simple(150 + i, spring_constant=0.1 + i, probe_radius=5e-6, source_file="s.bin", index=i,
                   extra={"note": "x", "n": i})
        c = c.with_columns("noise", {}, deflection_noisy=c["deflection"] + rng.normal(0, 1e-11, len(c)) * np.pi)
        curves.append(c)
    curves.append(preprocess(ForceCurve({"base_height": curves[0]["base_height"], "force": curves[0]["deflection"]
                                         * 0.1 + rng.normal(0, 1e-12, len(curves[0])),
                                         "segment": curves[0]["segment"]}, {"spring_constant": 0.1}),
                             contact="free"))
    path = tmp_path / f"curves{suffix}"
    write_curves(ForceMap(curves), path)
    with pytest.raises(FileExistsError):
        write_curves(curves, path)
    back = read_curves(path)
    assert len(back) == 4
    for a, b in zip(curves, back):
        assert a.info() == b.info() and a.raw == b.raw
        for k in a.columns:
            assert np.array_equal(a[k], b[k]) and a[k].dtype == b[k].dtype


def test_unknown_file_type(tmp_path):
    p = tmp_path / "curve.xyz"
    p.write_text("1,2\n")
    with pytest.raises(UnknownFormatError, match="xyz"):
        read_curves(p)
    with pytest.raises(UnknownFormatError):
        read_curves(p, format="nope")


def test_result_file_is_not_taken_for_curves(tmp_path):
    import afm_ehd as ae

    res = ae.simulate(ae.Scene(ae.Sphere(10e-6), ae.Fluid(1e-3), ae.RigidWall(),
                               motion=ae.Approach(100e-9, 50e-9, 1e-6)), preset="fast")
    path = tmp_path / "run.h5"
    ae.write_result(res, path)
    with pytest.raises(UnknownFormatError, match="read_result"):
        read_curves(path)


def test_core_works_without_afmformats(monkeypatch):
    import builtins

    from afm_ehd.measurements import OptionalDependencyError

    real_import = builtins.__import__

    def fake(name, *a, **k):
        if name.startswith("afmformats"):
            raise ImportError("no afmformats")
        return real_import(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", fake)
    with pytest.raises(OptionalDependencyError, match=r"afm_ehd\[formats\]") as exc:
        read_curves(os.path.join(DATA, "fmt-jpk-fd_spot3-0192.jpk-force"))
    assert isinstance(exc.value, ImportError)


@pytest.mark.parametrize("name", sorted(REAL))
def test_real_files_match_afmformats_load_preprocess_plot(name):
    afmformats = pytest.importorskip("afmformats")
    import matplotlib.pyplot as plt

    from afm_ehd.analysis.forcecurves import ContactPointError, plot_force_separation, preprocess

    path = os.path.join(DATA, name)
    opts = REAL[name]
    override = {"spring constant": opts["spring_constant"], "sensitivity": opts["sensitivity"]} if opts else {}
    ref = afmformats.load_data(path, meta_override=override, modality="force-distance")
    # NT-MDT's DFL column is a photodiode current (~40 nA), so the made-up sensitivity in m/V gives forces of
    # ~1e-17 N: the package says so (the arrays must still be afmformats' own)
    tiny = pytest.warns(UnitWarning, match="force range") if "ntmdt" in name else contextlib.nullcontext()
    with tiny:
        fmap = read_curves(path, **opts)
    assert len(fmap) == len(ref)
    for c, r in zip(fmap, ref):
        h = "height (measured)" if "height (measured)" in r.columns else "height (piezo)"
        np.testing.assert_allclose(c["base_height"], r[h], rtol=1e-12, atol=0)
        np.testing.assert_allclose(c["force"], r["force"], rtol=1e-12, atol=0)
        if "time" in r.columns:
            np.testing.assert_allclose(c["time"], r["time"], rtol=1e-12, atol=0)
        assert c.metadata.spring_constant == pytest.approx(r.metadata["spring constant"], rel=1e-12)
        # these are indentation curves on soft samples: no hard contact, so the package refuses to guess
        with pytest.raises(ContactPointError):
            preprocess(c)
        p = preprocess(c, contact="free")
        assert np.all(np.isfinite(p["separation"])) and np.all(np.isfinite(p["force_corrected"]))
        assert p["separation"][p.segment_slices()["approach"]].min() == pytest.approx(0.0, abs=1e-15)
        ax = plot_force_separation(p)
        plt.close(ax.figure)


DWELL = {  # real creep-compliance and stress-relaxation recordings: file -> samples per (approach, dwell, retract)
    "fmt-jpk-cc_pr14-polymergel-2021.06.30.jpk-force": ("creep-compliance", (3000, 3000, 3000)),
    "fmt-jpk-sr_cell1-0008.jpk-force": ("stress-relaxation", (256 + 2048, 7680, 1951)),
}


@pytest.mark.parametrize("name", sorted(DWELL))
def test_files_with_a_dwell_map_their_segments_and_keep_every_sample(name):
    afmformats = pytest.importorskip("afmformats")
    from afm_ehd.analysis.forcecurves import preprocess

    modality, counts = DWELL[name]
    path = os.path.join(DATA, name)
    ref, = afmformats.load_data(path)
    assert ref.modality == modality
    # afmformats itself skips these curves when asked for force-distance data; the reader must not
    assert afmformats.load_data(path, modality="force-distance") == []
    c, = read_curves(path)
    np.testing.assert_array_equal(c["base_height"], ref["height (measured)"])
    np.testing.assert_array_equal(c["force"], ref["force"])
    np.testing.assert_array_equal(c["time"], ref["time"])
    sl = c.segment_slices()
    assert tuple(sl) == ("approach", "dwell", "retract")
    assert tuple(s.stop - s.start for s in sl.values()) == counts
    assert modality in c.metadata.extra_dict["segments"]
    z = c["base_height"]
    # the dwell holds the base within a micrometre while the ramps travel > 10 um
    assert np.ptp(z[sl["dwell"]]) < 1e-6 < 10e-6 < np.ptp(z[sl["approach"]])
    p = preprocess(c, contact="free")
    assert np.all(np.isfinite(p["separation"])) and len(p["separation"]) == sum(counts)


def test_tip_velocity_takes_each_modulation_at_its_own_sampling_rate():
    """A microrheology curve samples each modulation at its own rate (30 kHz at 300 Hz, 200 Hz at 1 Hz on the
    real JPK map): the drag's dD/dt is taken piece by piece, and equals the sinusoids' derivative."""
    from afm_ehd.analysis.forcecurves.drag import tip_velocity

    n_a, n_r = 200, 200
    t_a = np.arange(n_a) * 1e-3
    pieces, mods, t0 = [], [], t_a[-1] + 1e-3
    truth = []
    for k, (f, rate, cycles) in enumerate(((300.0, 30e3, 20), (1.0, 200.0, 5))):
        tm = t0 + np.arange(int(rate * cycles / f)) / rate
        pieces.append(tm)
        mods.append(np.full(tm.size, k))
        truth.append((f, tm))
        t0 = tm[-1] + 1.0 / rate
    t_m = np.concatenate(pieces)
    t_r = t0 + np.arange(n_r) * 1e-3
    t = np.concatenate([t_a, t_m, t_r])
    D = np.concatenate([200e-9 - 100e-9 * t_a / t_a[-1],
                        np.concatenate([100e-9 + 5e-9 * np.sin(2 * np.pi * f * (tm - tm[0])) for f, tm in truth]),
                        100e-9 + 100e-9 * (t_r - t_r[0]) / (t_r[-1] - t_r[0])])
    segment = np.r_[np.zeros(n_a), np.full(t_m.size, 3), np.full(n_r, 2)].astype(int)
    index = np.r_[np.full(n_a, -1), np.concatenate(mods), np.full(n_r, -1)]
    curve = ForceCurve({"segment": segment, "base_height": D, "deflection": np.zeros_like(D), "time": t,
                        "separation": D, "modulation_index": index})
    v, _ = tip_velocity(curve)
    start = n_a
    for f, tm in truth:
        sl = slice(start, start + tm.size)
        exact = 2 * np.pi * f * 5e-9 * np.cos(2 * np.pi * f * (tm - tm[0]))
        inner = slice(10, -10)  # the filter's ends
        # the 15-point quadratic Savitzky-Golay derivative attenuates a sinusoid of 100 samples per cycle by
        # 2.2 % (200 per cycle: 0.55 %); a wrong sampling step would be off by the ratio of the rates (150x)
        assert np.max(np.abs(v[sl][inner] - exact[inner])) < 0.03 * np.max(np.abs(exact))
        start += tm.size
