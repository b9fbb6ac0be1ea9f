"""Force-map batches (force_law, dlvo_fit kinds): the same numbers as the direct calls, placed on the right grid
cell, broken curves recorded without stopping the batch, resumable, bitwise equal on a 2-worker LocalCluster."""
import warnings

import h5py
import numpy as np
import pytest

from afm_ehd.analysis.forcecurves import (ContactPointError, DragModel, StaticForceLaw, fit_dlvo, preprocess,
                                          remove_drag, static_law)
from afm_ehd.batch import BatchStore, LawFit, force_map_tasks, map_grid, plot_map, run_batch
from afm_ehd.io import write_curves
from afm_ehd.io.checksums import seal_hdf5, seal_userblock
from afm_ehd.measurements import ForceCurve, ForceMap
from reference_curves import Truth, noisy_curve

TRUTH = Truth()
DRAG = {"viscosity": TRUTH.viscosity, "gap_offset": TRUTH.core}
FIT = {"separation_range": (2e-9, 200e-9)}


def synthetic_map(nx, ny):
    curves = []
    for i in range(nx * ny):
        c, _ = noisy_curve(TRUTH, seed=100 + i)
        curves.append(c.with_metadata(grid_index=(i % nx, i // nx), position=((i % nx) * 1e-6, (i // nx) * 1e-6),
                                      index=i))
    return ForceMap(curves, (nx, ny))


def no_contact(curve):
    """The curve without its hard-contact part (base height > 150 nm above contact): no constant compliance."""
    keep = curve["base_height"] > 3.7e-6 + 150e-9
    cols = {k: curve[k][keep] for k in curve.raw}
    return ForceCurve(cols, curve.metadata.to_dict() | {"source_file": "cut"})


@pytest.fixture(scope="module")
def fmap():
    return synthetic_map(3, 3)


def direct(curve):
    law = static_law(remove_drag(preprocess(curve), DragModel(**DRAG)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return law, fit_dlvo(law, **FIT)


def test_dlvo_map_serial_matches_direct_calls_on_the_grid(fmap, tmp_path):
    tasks = force_map_tasks(fmap, "dlvo_fit", drag=DRAG, fit=FIT)
    assert len(tasks) == 9 and len({t.key for t in tasks}) == 9
    summary = run_batch(tasks, tmp_path / "map.h5", parallel=False, progress=False)
    assert (summary.ok, summary.failed) == (9, 0)
    with BatchStore.open(tmp_path / "map.h5") as st:
        table = st.table()
        loaded = {t.key: st.load(t.key) for t in tasks}
    grid = map_grid(table, "psi")
    se = map_grid(tmp_path / "map.h5", "psi_se")
    assert grid.shape == (3, 3) and not np.ma.is_masked(grid)
    for t, c in zip(tasks, fmap):
        law, fit = direct(c)
        got = loaded[t.key]
        assert isinstance(got, LawFit) and isinstance(got.law, StaticForceLaw)
        np.testing.assert_array_equal(got.law.force, law.force)
        np.testing.assert_array_equal(got.law.systematic, law.systematic)
        # the store keeps the fit's summary bit for bit
        assert got.fit == fit.summary().__class__.from_record(fit.summary().to_record())
        assert got.fit.values == fit.values and got.fit.stderr["psi"] == fit.stderr["psi"]
        assert got.fit.correlations == fit.correlations and got.fit.warnings == fit.warnings
        assert got.fit.stderr["concentration"] == fit.params["concentration"].stderr > 0
        ix, iy = c.metadata.grid_index
        assert grid[iy, ix] == fit.values["psi"] and se[iy, ix] == fit.stderr["psi"]
    # and the fits find the generator's truth: potential within 3 SE on every curve
    assert np.all(np.abs(grid - TRUTH.potential) < 3 * se)
    assert set(table.columns) >= {"grid_x", "grid_y", "x", "y", "A", "A_se", "debye_length", "redchi",
                                  "contact", "noise_sigma"}


def test_broken_curves_are_recorded_and_the_batch_goes_on(fmap, tmp_path):
    good = list(fmap[:2])
    cut = no_contact(fmap[2]).with_metadata(grid_index=(2, 0))
    with pytest.raises(ContactPointError):
        preprocess(cut)
    # a file with a NaN: unreadable, one failed task for the whole file, read (and failing) on the worker
    (tmp_path / "curves").mkdir()
    write_curves(ForceMap(good[:1]), tmp_path / "curves" / "nan.h5")
    with h5py.File(tmp_path / "curves" / "nan.h5", "a") as f:
        f["columns/deflection_voltage/data"][100] = np.nan
        seal_hdf5(f)                                    # as if written so: a file that passes its checksums
    seal_userblock(tmp_path / "curves" / "nan.h5")
    write_curves(ForceMap(good[1:]), tmp_path / "curves" / "ok.h5")
    (tmp_path / "curves" / "notes.md").write_text("not a curve file")
    tasks = (force_map_tasks(ForceMap(good + [cut], (3, 1)), "dlvo_fit", drag=DRAG, fit=FIT)
             + force_map_tasks(tmp_path / "curves", "force_law", drag=DRAG)     # a folder: its two curve files
             # a fit that fails: no point in the fitted range
             + force_map_tasks([good[0]], "dlvo_fit", drag=DRAG, fit={"separation_range": (1e-6, 2e-6)}))
    summary = run_batch(tasks, tmp_path / "b.h5", parallel=False, progress=False)
    assert (summary.ok, summary.failed) == (3, 3)
    errors = {label: (etype, msg) for key, label, etype, msg in summary.failures}
    assert errors[cut.name][0] == "ContactPointError"
    assert errors["nan.h5"][0] == "CurveDataError" and "non-finite" in errors["nan.h5"][1]
    assert errors[good[0].name][0] == "ValueError" and "only 0 points" in errors[good[0].name][1]
    with BatchStore.open(tmp_path / "b.h5") as st:
        # the file's curve gives the same law as the in-memory one
        np.testing.assert_array_equal(st.load(tasks[4].key).force, st.load(tasks[1].key).law.force)
        table = st.table()
    grid = map_grid(table[table.kind == "dlvo_fit"].iloc[:3], "A")
    assert grid.shape == (1, 3) and grid.mask.tolist() == [[False, False, True]]
    import matplotlib
    matplotlib.use("Agg")
    ax = plot_map(table[table.kind == "dlvo_fit"].iloc[:3], "A", scale=1e-21, unit="zJ")
    assert ax.get_legend().get_texts()[0].get_text() == "failed (1)"


def test_force_law_resumes_and_options_are_checked(fmap, tmp_path):
    tasks = force_map_tasks(fmap, "force_law", drag=DragModel(TRUTH.viscosity, gap_offset=TRUTH.core),
                            preprocess={"degree": 1, "fraction": 0.3})
    # implicit and explicit defaults are one key; the DragModel and its mapping too
    assert [t.key for t in tasks] == [t.key for t in force_map_tasks(fmap, "force_law", drag=DRAG)]
    run_batch(tasks[:4], tmp_path / "r.h5", parallel=False, progress=False)
    again = run_batch(tasks, tmp_path / "r.h5", parallel=False, progress=False)
    assert (again.skipped, again.ok) == (4, 5)
    with BatchStore.open(tmp_path / "r.h5") as st:
        law = st.load(tasks[7].key)
    ref = static_law(remove_drag(preprocess(fmap[7]), DragModel(**DRAG)))
    np.testing.assert_array_equal(law.separation, ref.separation)
    np.testing.assert_array_equal(law.force_se, ref.force_se)
    with pytest.raises(ValueError, match="viscosity"):
        force_map_tasks(fmap, drag={"gap_offset": 1e-9})
    with pytest.raises(ValueError, match="column 'name' is not numeric"):
        map_grid(tmp_path / "r.h5", "name")
    with pytest.raises(ValueError, match="unknown preprocess option.*'degre'.*slope_tolerance"):
        force_map_tasks(fmap, drag=DRAG, preprocess={"degre": 1})
    with pytest.raises(ValueError, match="kind must be one of"):
        force_map_tasks(fmap, "fit", drag=DRAG)
    with pytest.raises(ValueError, match="fit options are for kind='dlvo_fit'"):
        force_map_tasks(fmap, "force_law", drag=DRAG, fit=FIT)
    with pytest.raises(ValueError, match="viscosity must be finite"):
        force_map_tasks(fmap, drag={"viscosity": -1.0})
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match="no force-curve files"):
        force_map_tasks(tmp_path / "empty", drag=DRAG)
    with pytest.raises(FileNotFoundError, match="no such force-curve file"):
        force_map_tasks([tmp_path / "missing.h5"], drag=DRAG)
    with pytest.raises(ValueError, match="no column 'psi'"):
        map_grid(tmp_path / "r.h5", "psi")


@pytest.mark.slow  # a LocalCluster start (10-20 s): .ci/run runs it in its slow step
def test_local_cluster_force_map_is_bitwise_serial(fmap, tmp_path):
    pytest.importorskip("distributed")
    from test_batch import assert_same_stores

    tasks = force_map_tasks(fmap[:4], "dlvo_fit", drag=DRAG, fit=FIT)
    par = run_batch(tasks, tmp_path / "par.h5", n_workers=2, progress=False)
    ser = run_batch(tasks, tmp_path / "ser.h5", parallel=False, progress=False)
    assert (par.mode, par.workers, par.ok, ser.ok) == ("dask", 2, 4, 4)
    assert_same_stores(tmp_path / "par.h5", tmp_path / "ser.h5")


def test_peak_rss_is_the_process_own_not_inherited_from_its_parent():
    """Linux keeps ru_maxrss across exec: a worker spawned by a client holding a big map reported the client's peak."""
    import subprocess
    import sys

    from afm_ehd.batch.runner import _peak_rss

    if not sys.platform.startswith("linux"):
        pytest.skip("VmHWM is Linux's")
    big = np.ones(300 * 2**20 // 8)  # 300 MB here
    parent = _peak_rss()
    code = "from afm_ehd.batch.runner import _peak_rss; print(_peak_rss())"
    child = float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout)
    assert parent > 300 * 2**20 and child < parent - 200 * 2**20
    del big


def test_folder_of_numbered_nanoscope_captures_gives_a_task_per_capture(tmp_path):
    # NanoScope numbers its captures .000, .001, .002...: a folder of them is a map's worth of curves
    import shutil
    from pathlib import Path

    spm = Path(__file__).parent / "data" / "pyfm-nanoscope-fd_20200904_Egel4-Z1.0_00025.spm"
    for n in ("cap.000", "cap.001", "cap.012"):
        shutil.copy(spm, tmp_path / n)
    (tmp_path / "notes.md").write_text("not a curve")
    tasks = force_map_tasks(str(tmp_path), "force_law", drag={"viscosity": 1e-3})
    assert sorted(Path(t.params["file"]).name for t in tasks) == ["cap.000", "cap.001", "cap.012"]


def test_indentation_map_batch_matches_direct_fits_and_checks_its_options(tmp_path):
    from afm_ehd.analysis.fitting import FitSummary
    from afm_ehd.analysis.indentation import fit_indentation
    from afm_ehd.batch import indentation_tasks
    from test_indentation_analysis import R, synthetic

    curves = [synthetic(seed=s, n_far=300, n_contact=300).with_metadata(grid_index=(s, 0), index=s) for s in range(2)]
    curves.append(no_contact_indentation(curves[0]))  # never reaches contact: a failed task, the batch goes on
    tasks = indentation_tasks(ForceMap(curves, (3, 1)), "hertz", radius=R, nu=0.5)
    assert [t.kind for t in tasks] == ["indentation_fit"] * 3
    # implicit and explicit defaults give one key
    assert indentation_tasks(curves[:1], "hertz", radius=R)[0].key == indentation_tasks(
        curves[:1], "hertz", radius=R, nu=0.5, segment="approach")[0].key
    s = run_batch(tasks, tmp_path / "ind.store", parallel=False, progress=False)
    assert (s.ok, s.failed) == (2, 1)
    with BatchStore.open(tmp_path / "ind.store") as st:
        table = st.table().set_index("grid_x")
        for i in range(2):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                direct_fit = fit_indentation(curves[i], "hertz", radius=R, nu=0.5)
            loaded = st.load(tasks[i].key)
            assert isinstance(loaded, FitSummary)
            assert loaded.values == direct_fit.values and loaded.stderr == direct_fit.summary().stderr
            assert table.loc[i, "E"] == direct_fit.values["E"] and table.loc[i, "E_se"] == direct_fit.stderr["E"]
        assert table.loc[2, "error_type"] == "NoContactError"
    with pytest.raises(ValueError, match="model must be one of"):
        indentation_tasks(curves, "hertzz", radius=R)
    with pytest.raises(ValueError, match="unknown option"):
        indentation_tasks(curves, "hertz", radiuss=R)


def no_contact_indentation(curve):
    """The far part of an indentation curve only: its approach never touches the sample."""
    keep = np.zeros(len(curve["force"]), bool)
    keep[:200] = True
    keep[-200:] = True
    cols = {k: curve[k][keep] for k in curve.raw}
    return ForceCurve(cols, curve.metadata.to_dict() | {"source_file": "far", "grid_index": (2, 0), "index": 2})
