"""Each statement of the gallery page (docs/gallery/README.md): the paper's number or trend, from the package.

The runs use the ``fast`` preset (relative error 1e-2); every asserted
contrast is several times larger than that. Cases that need one to three
runs are in the default run; the sweeps (tens of runs each) are slow-marked
and use the gallery's own case lists (``make_gallery.ARGS``).
"""
import importlib.util
import math
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
GALLERY_DIR = ROOT / "docs" / "gallery"
_spec = importlib.util.spec_from_file_location("make_gallery", GALLERY_DIR / "make_gallery.py")
gallery = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(gallery)


# -- the page and its figures ---------------------------------------------------------------------------------
def test_every_gallery_figure_is_on_the_page_small_and_regenerated_by_the_script():
    page = (GALLERY_DIR / "README.md").read_text()
    pngs = {p.stem for p in GALLERY_DIR.glob("*.png")}
    assert pngs == set(gallery.GALLERY), "a PNG without its entry in make_gallery.GALLERY, or the reverse"
    for name in gallery.GALLERY:
        assert f"({name}.png)" in page, f"{name}.png is not shown on the page"
        assert (GALLERY_DIR / f"{name}.png").stat().st_size < 150_000, f"{name}.png is over 150 kB"


def test_the_script_makes_each_figure_at_the_preset_the_page_states():
    # the page's table "Presets, commands and times": one row per figure, its preset and its measured time
    page = (GALLERY_DIR / "README.md").read_text()
    section = page.split("\n## Presets, commands and times\n")[1].split("\n## ")[0]
    rows = re.findall(r"^\| `(\w+)` \| (fast|default|accurate) \| ([\d.]+) \| ([\d.]+) \|", section, re.M)
    assert {name: preset for name, preset, _, _ in rows} == gallery.PAGE_PRESET
    assert len(rows) == len(gallery.GALLERY)
    assert "load average" in section and "python docs/gallery/make_gallery.py" in section
    assert gallery.build_parser().parse_args([]).preset == "page"   # without --preset: each figure as stated
    assert gallery.build_parser().parse_args(["--preset", "fast"]).preset == "fast"


def test_the_script_writes_where_it_is_told_at_the_stated_preset(tmp_path, monkeypatch, capsys):
    # a stand-in figure (no runs): --out receives the PNG, the page's folder is left alone, the preset is the
    # page's unless --preset says otherwise, and the time is printed
    from matplotlib.figure import Figure

    def draw(data):
        fig = Figure(figsize=(2, 2))
        fig.subplots().plot([0, 1], [0, data["preset"] == "fast"])
        return fig

    monkeypatch.setitem(gallery.GALLERY, "stand_in", (lambda p: {"preset": p}, draw))
    monkeypatch.setitem(gallery.PAGE_PRESET, "stand_in", "default")
    assert gallery.main(["--only", "stand_in", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "stand_in.png").stat().st_size > 1000 and not (GALLERY_DIR / "stand_in.png").exists()
    out = capsys.readouterr().out
    assert "preset: default" in out and "(preset default," in out and "s CPU" in out
    gallery.main(["--only", "stand_in", "--out", str(tmp_path), "--preset", "fast"])
    assert "preset: fast" in capsys.readouterr().out


# -- figure 'limit' ---------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def limits():
    return gallery.check_one_way_limits()


def test_figures_are_drawn_with_labelled_axes(limits):
    fig = gallery.figures.one_way_limits(limits)
    assert all(ax.get_ylabel() and "[" in ax.get_ylabel() for ax in fig.axes)


def test_thin_layer_compressible_over_normal_is_3_79(limits):
    # the paper's Winkler ratio (1 + 0) / [(1 + 0.45)(1 - 0.9) / (1 - 0.45)] = 3.793; its printed 5.26 / 1.38
    # rounds to 3.81. A 50 nm layer is Winkler only to O((L k)^2), hence 3.786-3.789 here.
    assert limits["thin: compressible / normal"] == pytest.approx(3.79, abs=0.01)


def test_thin_incompressible_layer_barely_deflects(limits):
    assert limits["thin: incompressible / normal"] < 0.01


def test_semi_infinite_ratios_are_2_to_1_6_to_1_5(limits):
    ratios = limits["semi-infinite: compressible : normal : incompressible (incompressible = 1.5)"]
    assert ratios == pytest.approx((2.0, 1.6, 1.5), abs=0.01)
    assert ratios == pytest.approx((1.5 * 9.29 / 6.97, 1.5 * 7.41 / 6.97, 1.5), abs=0.02)  # the printed values


# -- figure 'osc' ------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def representative():
    return gallery.check_representative(preset="fast")


def test_representative_peak_deflection_a_little_below_5_nm_at_mid_cycle(representative):
    assert 4e-9 < representative["peak deflection with DLVO [m]"] < 5e-9
    assert representative["time of peak / period"] == pytest.approx(0.5, abs=0.03)


def test_dlvo_amplifies_force_and_deflection_within_the_papers_bounds(representative):
    assert 1 < representative["force amplification by DLVO"] <= 100
    assert 1 < representative["deflection amplification by DLVO"] <= 10


# -- figures 'app', 'rec' ----------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def approach_recession():
    return gallery.check_approach_recession(preset="fast")


def test_approach_and_recession_deflect_a_little_below_5_nm_at_closest_approach(approach_recession):
    ar = approach_recession
    for kind, when in (("approach", 1.0), ("recession", 0.0)):
        assert 4.3e-9 < ar[f"{kind}: peak deflection [m]"] < 5e-9
        assert ar[f"{kind}: time of peak deflection / duration"] == when


def test_approach_and_recession_deflections_mirror_each_other(approach_recession):
    assert approach_recession["deflection mirror mismatch / peak"] < 0.02


def test_oscillation_peak_deflection_equals_the_approach_one(approach_recession):
    assert approach_recession["oscillation / approach peak deflection"] == pytest.approx(1.0, abs=0.02)


def test_hydrodynamic_pressure_peaks_at_closest_approach_unlike_the_paper(approach_recession):
    # the paper sees a local maximum of p_hd shortly before closest approach; afm_ehd's axis p_hd rises to
    # the end of the approach (and is largest at the start of the recession): the gap keeps closing
    ar = approach_recession
    assert ar["approach: p_hd maximum before closest approach, time / duration"] == 1.0
    assert ar["recession: p_hd interior extremum (|p_hd| at t = 0 / max |p_hd|)"] == 1.0


# -- figures 'V_apprec_hd', 'V_apprec_dlvo' ------------------------------------------------------------------------
def _check_ramps(rs, all_thicknesses):
    # predominantly one-way: Reynolds' law holds in the deformed axis gap h(0) = Z + w(0) to the elastic
    # correction; against the paper's H_O = Z (the sphere's height) the wall's give lowers the force below it
    dev_gap = rs["no DLVO: the same against the axis gap h(0) = Z + w(0) instead of H_O = Z"]
    assert dev_gap < 0.04
    assert dev_gap < rs["no DLVO: max | |F| / (6 pi mu R^2 V / H_O) - 1 |"] < 0.2
    assert rs["no DLVO: approach force > 0, recession force < 0"]
    assert rs["no DLVO: |w| grows with speed"]
    assert rs["no DLVO: largest |w| at omega-hat = 1e-4 Hz [m]"] < 1e-12   # the paper: below 1e-3 nm
    for dl in ("moderate DLVO", "strong DLVO"):
        assert rs[f"{dl}: F > 0 both ways at H_O < 25 nm"]
        # the paper: speed matters only above H_O ~ 70 nm; here (1 mM, Debye length 9.6 nm) above 25-45 nm
        assert 20e-9 < rs[f"{dl}: recession and approach F differ by > 10 % only above H_O [m]"] < 70e-9
        assert 20e-9 < rs[f"{dl}: the speeds' F differ by > 10 % only above H_O [m]"] < 70e-9
        if all_thicknesses:
            assert rs[f"{dl}: peak F thin > thick > semi-infinite"]
            assert rs[f"{dl}: peak w thin < thick < semi-infinite"]
    if all_thicknesses:
        # the largest deviation from the law in H_O = Z: the softest wall, the fastest speed, the closest approach
        assert rs["no DLVO: max | |F| / (6 pi mu R^2 V / H_O) - 1 |"] > 0.1
        where = rs["no DLVO: ... where (kind, layer, omega-hat [Hz], H_O [m], |F| / law)"]
        assert where[1:3] == ("semi-infinite", 0.1)
        assert where[3] == pytest.approx(5e-9)
        assert where[4] < 1.0   # below the law: the wall gives way, the axis gap is wider than Z
        # the paper: below 1e-3 nm on the thin layer; here 2.6e-3 nm at 5 nm, the Winkler value L p / M
        assert rs["no DLVO: largest |w| on the thin layer [m]"] == pytest.approx(
            rs["no DLVO: Winkler estimate of that deflection [m]"], rel=0.05)
    # the elastic correction grows with the speed; at the slowest speed the law holds in H_O = Z too
    per_speed = rs["no DLVO: ... at each omega-hat (slowest first)"]
    assert list(per_speed) == sorted(per_speed)
    assert per_speed[0] < 0.01


def test_ramp_speeds_on_the_thick_layer():
    _check_ramps(gallery.check_ramp_speeds(freqs=(1e-4, 1e-1), thicknesses=("thick",), preset="fast"), False)


@pytest.mark.slow  # 72 runs, ~40 s CPU
def test_ramp_speeds_all_cases():
    _check_ramps(gallery.check_ramp_speeds(**gallery.ARGS["ramp_speeds"], preset="fast"), True)


# -- figure '1e3Hz_D_10nm_h0_1nm' --------------------------------------------------------------------------------
def test_high_frequency_start_up_force_settles_first_pressure_and_deflection_after_about_15_cycles():
    hf = gallery.check_high_frequency(preset="fast")
    assert hf["force settled from cycle"] <= 3                   # the paper: two oscillations
    for q in ("axis pressure", "axis deflection"):
        assert 12 <= hf[f"{q} settled from cycle"] <= 18         # the paper: about 15
    assert 1 <= hf["first settled cycle (detect_transient, force)"] <= 5
    assert hf["G* (time domain, settled) / G* (linear response) - 1"] < 1e-2


# -- figure 'G' ---------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def master():
    return gallery.check_master_curves()


def test_first_order_storage_has_leroy_charlaix_limits():
    # half-space: G'_1 / G''_rigid = (D_c / D)^(3/2); thin compressible layer: mu omega R L / (M D^2)
    R, mu, f, D = 10e-6, 0.1, 1e3, 50e-9
    hs = gallery.cases.ae.ElasticHalfSpace(1e6, 0.45)
    g_rigid = 6 * math.pi * mu * R**2 * 2 * math.pi * f / D
    d_c = gallery.half_space_crossover(R, mu, hs.plane_strain_modulus, f)
    assert gallery.first_order_storage(R, mu, hs, D, f) / g_rigid == pytest.approx((d_c / D) ** 1.5, rel=1e-6)
    L, nu, E = 20e-9, 0.3, 1e6
    M = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
    thin = gallery.cases.ae.ElasticLayer(E, nu, L)
    assert gallery.first_order_storage(R, mu, thin, 1e-6, f) / (g_rigid * D / 1e-6) == pytest.approx(
        mu * 2 * math.pi * f * R * L / (M * 1e-12), rel=2e-2)   # Winkler to O((k L)^2): sqrt(2 R D) = 4.5 um


def test_storage_joins_leroy_charlaix_first_order_where_coupling_is_weak(master):
    assert master["10 Hz: max |G' / G'_1 - 1| where G'_1 < 0.02 G''_rigid"] < 0.01


def test_10_hz_storage_is_negligible_beyond_30_nm(master):
    assert master["10 Hz: G' / G'' at D > 30 nm (largest)"] < 0.05


def test_10_khz_moduli_are_insensitive_to_the_gap_below_25_nm(master):
    assert master["10000 Hz: spread of G'' over D <= 25 nm (max/min)"] < 1.05
    assert master["10000 Hz: spread of G' over D <= 25 nm (max/min)"] < 1.1
    assert master["10000 Hz: spread of G''_rigid over the same gaps"] > 4     # what a rigid wall would give


def test_1_khz_is_gap_sensitive_and_meets_leroy_charlaix_only_at_the_largest_gaps(master):
    assert master["1 kHz: G' / G''_rigid has an interior maximum"]
    assert master["1 kHz: G' max/min over the gaps"] > 5
    assert master["1 kHz: G'' max/min over the gaps"] > 1.3
    assert 0.85 < master["1 kHz: G' / G'_1 at the largest gap"] < 1.0
    assert master["1 kHz: G' / G'_1 at the smallest gap"] < 0.01   # strongly coupled: first order fails


# -- sweeps: figures 'F_L', 'F_nu', 'F_Asfw', 'F_zeta' and the DLVO amplification (slow) ------------------------
@pytest.mark.slow
def test_thickness_sweep():
    ts = gallery.check_thickness_sweep(**gallery.ARGS["thickness_sweep"], preset="fast")
    for key in ("no DLVO: max attractive F grows with L", "no DLVO: max repulsive F falls with L",
                "no DLVO: max attractive F at the largest L, compressible > normal > incompressible",
                "deflection grows with L (every case)",
                "deflection at the largest L: compressible > normal > incompressible (every DLVO case)",
                "DLVO: max repulsive F falls with L",
                "DLVO: max repulsive F, incompressible > normal > compressible at every L"):
        assert ts[key], key
    assert ts["no DLVO: max |F| changes with L by at most (factor)"] < 2        # the paper: within a factor of 2
    assert ts["no DLVO: |mean F| / max |F| (largest)"] < 0.01
    assert ts["DLVO: smallest mean F / max attractive F"] > 3
    assert ts["DLVO: smallest max repulsive F / max attractive F"] > 10
    assert ts["deflection saturates: change over the last decade of L / over the whole range (largest)"] < 0.2


@pytest.mark.slow
def test_poisson_sweep():
    ps = gallery.check_poisson_sweep(**gallery.ARGS["poisson_sweep"], preset="fast")
    for key in ("no DLVO: max attractive F falls with nu (thick, semi-infinite)",
                "no DLVO: max repulsive F grows with nu (thick, semi-infinite)", "every deflection falls with nu",
                "no DLVO: max attractive w > max repulsive w (thick, semi-infinite; every nu)",
                "DLVO: max repulsive F grows with nu"):
        assert ps[key], key
    assert ps["no DLVO, thin: relative change of max |F| over nu"] < 0.01       # negligible contrast
    # equal on a thin layer: the ratio is 1 to round-off (-1.7e-14 was seen), which must not count as "smaller"
    assert ps["no DLVO, thin: max attractive w / max repulsive w - 1 (smallest)"] >= -1e-12
    assert ps["DLVO: smallest mean F / max attractive F"] > 3


@pytest.mark.slow  # 76 runs at fast and 4 at default, ~30 s CPU
def test_the_papers_non_monotonic_features_are_not_found():
    nm = gallery.check_nonmonotonic_features(preset="fast")
    # the contrasts are small (steps down to ~3e-4, ratios 1.0015 .. 1.005), below the preset's error bound on
    # each run, but resolved: the default preset reproduces the smallest of them to a tenth of itself
    for key in ("F_L: smallest nu = 0.5 / 0.45 ratio - 1, at fast and at default preset",
                "F_L: smallest step of F_att or F_rep between neighbouring script-L, at fast and at default preset"):
        coarse, fine = nm[key]
        assert fine > 0 and abs(coarse - fine) < 0.1 * fine, key
    # 'F_L' wiggles: none on 16 thicknesses over the paper's three decades of script-L
    for q in ("F_att", "F_rep"):
        assert nm[f"F_L: interior extrema of {q} over script-L (nu = 0, 0.45, 0.5)"] == (0, 0, 0)
    # the nu = 0.5 and 0.45 max repulsive lines do not cross: nu = 0.5 stays above
    assert nm["F_L: crossings of the nu = 0.5 and 0.45 max repulsive lines"] == 0
    assert nm["F_L: max repulsive F, nu = 0.5 over nu = 0.45 (smallest, largest over script-L)"][0] > 1.0
    # 'F_nu': no local minimum of the semi-infinite max repulsive force near nu = 0.5 (nor any extremum)
    for lab in ("semi-infinite", "thick"):
        for q in ("F_att", "F_rep"):
            assert nm[f"F_nu, {lab}: interior extrema of {q} over nu"] == 0
    lo, hi = nm["F_nu, semi-infinite: max repulsive F at nu = 0.5 over its value at 0.45, 0.49"]
    assert lo > hi > 1.0


@pytest.mark.slow
def test_hamaker_sweep():
    hs = gallery.check_hamaker_sweep(**gallery.ARGS["hamaker_sweep"], preset="fast")
    for key in ("psi = 0: max attractive F grows with A, faster and faster",
                "psi = 0: max attractive > max repulsive F at the largest A",
                "psi = 0: max repulsive F falls with A", "psi = 0: |mean F| < 0.2 max |F|",
                "psi = 0: max attractive F at the largest A, semi-infinite > thick > thin",
                "psi = 25 mV: max repulsive > max attractive F (every A)"):
        assert hs[key], key
    assert hs["psi = 0: max repulsive F falls slightly with A (relative change)"] < 0.3
    assert hs["psi = 100 mV: relative change of max repulsive F over A (largest)"] < 0.05


@pytest.mark.slow
def test_potential_sweep():
    zs = gallery.check_potential_sweep(**gallery.ARGS["potential_sweep"], preset="fast")
    assert zs["max repulsive F grows with psi"]
    assert zs["max repulsive F thin > thick > semi-infinite (every psi, A)"]
    assert zs["max repulsive F nearly independent of A (largest relative difference)"] < 0.1
    # the paper: A = 1e-20 J raises the max attractive force appreciably below ~400 mV; here only by ~2 % at
    # 25 mV (the suction peak is hydrodynamic), less at 2500 mV
    assert 1.0 < zs["... and at 2500 mV"] < zs["A raises the max attractive F only at low psi: ratio at 25 mV"] < 1.1
    # the paper: one to two orders of magnitude (script-R 7 -> 700). tanh saturates: the EDL pressure grows
    # only by tanh^2 = 17.6x from 25 to 2500 mV, and the force less (the wall gives way)
    assert zs["EDL pressure factor tanh^2(e psi/4kT), 2500 mV over 25 mV"] == pytest.approx(17.57, abs=0.01)
    assert 3 < zs["growth of max repulsive F from 25 mV to 2500 mV (smallest factor)"]
    assert zs["growth of max repulsive F from 25 mV to 2500 mV (largest factor)"] < 17.6


@pytest.mark.slow
def test_dlvo_amplification_up_to_two_orders_in_force_one_in_deflection():
    amp = gallery.check_dlvo_amplification(**gallery.ARGS["dlvo_amplification"], preset="fast")
    assert 10 < amp["largest force amplification"] <= 100
    assert 3 < amp["largest deflection amplification, semi-infinite and thick"] <= 20
    assert amp["force amplification grows with the potential"]


# -- figures 'F_vs_t', 'F_vs_H0', 'l_vs_t_freq', 'pall_vs_t', 'G_zplane' (slow) --------------------------------
@pytest.mark.slow  # 17 runs of 8 cycles, ~15 s CPU
def test_quasi_steady_high_frequency_cases():
    qs = gallery.check_quasi_steady(preset="fast")
    # 10 Hz, 1 nm: one-way, sinusoidal, lag pi/2
    assert qs["10 Hz, 1 nm: force lag behind the drive [deg]"] == pytest.approx(90.0, abs=2.0)
    assert qs["10 Hz, 1 nm: max |F_two-way - F_one-way| / max |F|"] < 0.03
    assert qs["10 Hz, 1 nm: force residual from a sinusoid"] < 0.02
    # 1 kHz, 1 nm: sinusoidal with a lag other than pi/2; the deflection's loop far more eccentric
    assert abs(qs["1 kHz, 1 nm: force lag behind the drive [deg]"] - 90.0) > 15.0
    assert qs["1 kHz, 1 nm: force residual from a sinusoid"] < 0.01
    assert (qs["1 kHz, 1 nm: deflection phase from the drive axis [deg]"]
            < qs["1 kHz, 1 nm: force phase from the drive axis [deg]"] / 3)
    # the loops against the paper's H_O = Z are ellipses (no self-crossing), the force falling as the sphere
    # rises, the deflection's far more eccentric; against the axis gap h(0) the 35 nm force loop is a figure-eight
    # and every loop tilts the other way
    for h0 in (1, 35):
        (nF, tF), (nw, tw) = (qs[f"1 kHz, {h0} nm: {q} loop against H_O = Z: self-crossings, tilt"]
                              for q in ("force", "deflection"))
        assert nF == nw == 0
        assert tF < 0 and tw < 0 and abs(tw) > abs(tF) + 0.3
        for q in ("force", "deflection"):
            assert qs[f"1 kHz, {h0} nm: {q} loop against the axis gap h(0): self-crossings, tilt"][1] > 0
    assert qs["1 kHz, 35 nm: force loop against the axis gap h(0): self-crossings, tilt"][0] == 1
    # 1 kHz, 35 nm: the force close to a sinusoid, the deflection less so; G* as at small amplitude
    assert qs["1 kHz, 35 nm: force residual from a sinusoid"] < 0.1
    assert (qs["1 kHz, 35 nm: deflection residual from a sinusoid"]
            > qs["1 kHz, 35 nm: force residual from a sinusoid"])
    assert qs["1 kHz: |G*(h0 = 35 nm) / G*(linear) - 1|"] < 0.02
    # DLVO inconsequential at 1 kHz; at 10 Hz the double layer dominates the 35 nm case
    assert qs["1000 Hz, 1 nm: DLVO changes the force by (max, relative)"] < 0.05
    assert qs["1000 Hz, 35 nm: DLVO changes the force by (max, relative)"] < 0.01
    assert qs["10 Hz, 35 nm, DLVO: max p_EDL / max |p_hd| on the axis"] > 1.0
    # unlike the paper, 10 Hz, 1 nm feels the double layer at 1 mM (static offset and stiffness), and the
    # 35 nm case without DLVO runs (no adhesion): see the gallery page
    assert qs["10 Hz, 1 nm: DLVO changes the force's oscillation by (max, relative)"] > 0.05
    assert qs["10 Hz, 35 nm without DLVO"] == "runs"


# -- figures 'D', 'G_zplane' in the small-amplitude limit (linear response, ~1 s each) ---------------------------
def test_force_against_gap_and_frequency_grows_two_to_three_orders_and_flattens():
    gf = gallery.check_gap_frequency_linear()
    lo, hi = gf["growth of the force from 10 Hz to 100000 Hz over the gaps (smallest, largest factor)"]
    assert 100 < lo < hi < 3000                                      # the paper: two to three orders
    assert gf["force at 10 Hz / at 1 Hz (smallest over the gaps)"] > 5  # the paper: much smaller at 1 Hz
    assert gf["the force flattens with frequency from 10 Hz up"]
    assert gf["100000 Hz: force max/min over the gaps"] < 1.1          # the paper: level at 100 kHz
    assert gf["10 kHz: force max/min over D <= 25 nm"] < 1.05          # ... and below 25 nm at 10 kHz
    assert gf["1 Hz: force max/min over the gaps"] == pytest.approx(gf["rigid wall: force max/min over the gaps"],
                                                                     rel=0.02)


def test_captions_viscosity_contradicts_the_text_of_figure_d():
    # mu = 1 mPa s (the caption) is mu = 0.1 Pa s two decades lower in frequency: 100 kHz is then as
    # gap-sensitive as 1 kHz, and the force grows by more than three orders from 10 Hz
    gf = gallery.check_gap_frequency_linear(fluid=gallery.CAPTION_FLUID)
    assert gf["100000 Hz: force max/min over the gaps"] > 1.5
    assert gf["growth of the force from 10 Hz to 100000 Hz over the gaps (smallest, largest factor)"][1] > 3000


def test_complex_plane_curves_of_g_zplane():
    cp = gallery.check_complex_plane(amplitudes=())
    assert cp["1 Hz: largest G' / G''"] < 0.15                     # near the imaginary axis (the paper: on it)
    assert cp["1 Hz: G' / G'' < 0.01 from D [m]"] < 20e-9
    assert cp["10 Hz: largest G' / G'' at D > 30 nm"] < 0.05
    assert cp["10 Hz: largest G' / G'' at D < 10 nm"] > 0.3         # ... but not below
    assert cp["10 kHz: G* travel over D <= 25 nm / max |G*|"] < 0.06
    assert cp["100000 Hz: G* travel over all gaps / max |G*|"] < 0.1  # the paper: a point
    assert cp["1 Hz: G* travel over all gaps / max |G*|"] > 0.9
    fig = gallery.figures.complex_plane(cp)
    assert all("[" in ax.get_xlabel() and "[" in ax.get_ylabel() for ax in fig.axes)


# -- figures 'F_alpha_highamp', 'G_zplane''s star: 1 kHz, D = 50 nm, h0 up to 35 nm ------------------------------
def _check_amplitudes(am):
    assert am["max repulsive and max attractive F grow with h0"]
    assert am["max repulsive and max attractive w grow with h0"]
    lo, hi = am["max repulsive / max attractive F over h0 (smallest, largest)"]
    assert 1.0 < lo < hi < 1.3                       # the paper: close (here the start-up's asymmetry)
    lo, hi = am["max repulsive / max attractive w over h0 (smallest, largest)"]
    assert 1.0 < lo < hi < 1.4                       # the paper: "deviate significantly"; here no more than F


def test_amplitude_sweep_and_the_complex_plane_star_at_three_amplitudes():
    amps = (1e-9, 10e-9, 35e-9)                      # 3 runs of 8 cycles, ~1.5 s
    _check_amplitudes(gallery.check_amplitude_sweep(amps, preset="fast"))
    cp = gallery.check_complex_plane(freqs=(1e3,), amplitudes=amps, preset="fast")
    # the paper: varying h0 from 1 to 35 nm moves G* little against the 1 kHz curve over D
    assert cp["1 kHz, D = 50 nm: largest |G*(h0) / G*(linear) - 1|"] < 0.02
    assert cp["1 kHz, D = 50 nm: largest |G*(h0) - G*(linear)| over h0 = 1-35 nm / the 1 kHz curve's extent"] < 0.02


@pytest.mark.slow  # 6 runs of 8 cycles, ~3 s
def test_amplitude_sweep_all_amplitudes():
    _check_amplitudes(gallery.check_amplitude_sweep(**gallery.ARGS["amplitude_sweep"], preset="fast"))
    cp = gallery.check_complex_plane(**gallery.ARGS["complex_plane"], preset="fast")
    assert cp["1 kHz, D = 50 nm: largest |G*(h0) / G*(linear) - 1|"] < 0.02


# -- figure 'D' in the time domain (slow) ----------------------------------------------------------------------------
@pytest.mark.slow  # 36 runs of 4 cycles, ~9 s
def test_gap_frequency_sweep_in_the_time_domain():
    gf = gallery.check_gap_frequency_sweep(**gallery.ARGS["gap_frequency_sweep"], preset="fast")
    lo, hi = gf["growth of the force from 10 Hz to 100000 Hz over the gaps (smallest, largest factor)"]
    assert 100 < lo < hi < 3000                        # two to three orders (the start-up adds to the largest)
    assert gf["force at 10 Hz / at 1 Hz (smallest over the gaps)"] > 5
    assert gf["the force flattens with frequency from 10 Hz up"]
    assert gf["100000 Hz: force max/min over the gaps"] < 1.15
    assert gf["10 kHz: force max/min over D <= 25 nm"] < 1.06
    # repulsive and attractive extremes close, closer at low frequency; at 1 Hz they differ only at the
    # smallest gap (5 %, where G' / G'' = 0.1), not "perfectly coinciding"
    assert gf["repulsive and attractive extremes part with frequency"]
    assert gf["1 Hz: largest |max repulsive / max attractive F - 1| over the gaps"] < 0.06
    assert gf["100000 Hz: largest |max repulsive / max attractive F - 1| over the gaps"] < 0.5


# -- figure 'omga_DLVO' (slow) ---------------------------------------------------------------------------------------
@pytest.mark.slow  # 18 runs of 4 cycles, ~7 s
def test_frequency_sweep_with_and_without_dlvo():
    fd = gallery.check_frequency_dlvo_sweep(**gallery.ARGS["frequency_dlvo_sweep"], preset="fast")
    # DLVO small at 1 kHz, negligible at 10 and 100 kHz; the three cases merge with frequency
    assert fd["DLVO's change of the force falls with frequency"]
    assert fd["1000 Hz: DLVO changes the force extremes by (largest, relative)"] < 0.01
    assert fd["10000 Hz: DLVO changes the force extremes by (largest, relative)"] < 1e-3
    assert fd["100000 Hz: DLVO changes the deflection extremes by (largest, relative)"] < 1e-3
    # ... but not close at 1 Hz (the paper has no run without DLVO there): the double layer dominates
    assert fd["1 Hz: DLVO changes the force extremes by (largest, relative)"] > 1
    # where the paper has all three cases, max repulsive ~ max attractive ~ 10 x |mean|
    lo, hi = fd["from 1 kHz up: max repulsive / max attractive F (smallest, largest)"]
    assert 1.0 < lo < hi < 1.5
    lo, hi = fd["from 1 kHz up: |mean F| / max |F| (smallest, largest)"]
    assert 0.05 < lo < hi < 0.2
    # the deflection: mean and max repulsive grow with frequency, max attractive falls sharply above 1 kHz
    assert fd["mean and max repulsive w grow with frequency (every case)"]
    assert fd["max attractive w falls from 1 kHz to the top frequency by (smallest factor)"] > 50
    # unlike the paper, no run without DLVO leaves the model below 1 kHz
    assert fd["runs outside the model"] == "none"
