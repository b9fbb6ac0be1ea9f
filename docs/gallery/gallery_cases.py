"""The paper's results cases, run with afm_ehd, reduced to the numbers the gallery page compares.

Every ``check_*`` function returns a dict: keys without a leading underscore
are the numbers printed by ``make_gallery.py`` and asserted by
``tests/test_gallery.py``; ``_``-keys carry the runs the figures are drawn
from (``gallery_figures.py``). Parameters are the paper's figure captions
(Karan, Chakraborty & Chakraborty); the salt concentration, which the paper
never states, is 1 mM throughout (see docs/model.md).

Sign conventions are afm_ehd's: force positive repulsive, deflection positive
when the wall is pushed away from the sphere. "Maximum repulsive" is the
largest positive value over the run (0 if none), "maximum attractive" the
magnitude of the most negative one, "mean" the mean over one whole cycle.
"""
from __future__ import annotations

import functools
import math
import warnings

import numpy as np

import afm_ehd as ae

TWO_PI = 2.0 * math.pi

# -- the paper's parameter sets ------------------------------------------------------------------------------------
R_LOW, D_LOW, H0_LOW = 1e-3, 50e-9, 45e-9          # low-frequency cases: R = 1 mm, D = 50 nm, h0 = 45 nm [m]
WATER = ae.Fluid(1e-3)                              # mu = 1 mPa s
E_SOFT = 17.5e6                                     # [Pa]
THICKNESS = {"semi-infinite": 0.5e-3, "thick": 5e-6, "thin": 50e-9}   # [m]
LENGTH_SCALE = math.sqrt(R_LOW * D_LOW)             # sqrt(R D): the paper's script-L = L / sqrt(R D)


def moderate_dlvo():
    """The paper's 'moderate DLVO': A = 1e-21 J, psi = 100 mV (script-H = 0.07, script-R = 28)."""
    return (ae.VanDerWaals(1e-21), ae.DoubleLayer(0.1, concentration=1e-3))


def strong_dlvo():
    """The paper's 'strong DLVO': A = 1e-20 J, psi = 2500 mV (script-H = 0.7, script-R = 700)."""
    return (ae.VanDerWaals(1e-20), ae.DoubleLayer(2.5, concentration=1e-3))


DLVO = {"no DLVO": (), "moderate DLVO": moderate_dlvo(), "strong DLVO": strong_dlvo()}


def dlvo(hamaker=0.0, potential=0.0):
    """Surface forces of a Hamaker constant [J] and a surface potential [V] (either may be 0: left out)."""
    return ((ae.VanDerWaals(hamaker),) if hamaker else ()) + \
        ((ae.DoubleLayer(potential, concentration=1e-3),) if potential else ())


def paper_oscillation(wall, forces=(), omega=TWO_PI):
    """The low-frequency oscillation of the paper: D = 50 nm, h0 = 45 nm, one cycle from rest."""
    return ae.Scene(ae.Sphere(R_LOW), WATER, wall, ae.Oscillation.from_paper(D_LOW, H0_LOW, omega), forces)


def paper_ramp(kind, wall, forces, freq_hat):
    """Approach (D + h0 -> D - h0) or recession (reverse) at the paper's speed V = 2 pi freq_hat h0."""
    speed = TWO_PI * freq_hat * H0_LOW
    motion = (ae.Approach(D_LOW + H0_LOW, D_LOW - H0_LOW, speed) if kind == "approach"
              else ae.Recession(D_LOW - H0_LOW, D_LOW + H0_LOW, speed))
    return ae.Scene(ae.Sphere(R_LOW), WATER, wall, motion, forces)


def _quiet_simulate(scene, preset, **kw):
    with warnings.catch_warnings():
        # the paper's strong cases are outside lubrication's comfort zone on purpose (validity warnings)
        warnings.simplefilter("ignore", ae.ModelValidityWarning)
        return ae.simulate(scene, preset=preset, **kw)


def extremes(result) -> dict:
    """Maximum repulsive, maximum attractive (magnitude) and mean force [N] and axis deflection [m] of a run."""
    f, w = np.asarray(result.force), np.asarray(result.deflection)
    # an oscillation's samples include both ends of the cycle: the mean is over the cycle, not the samples
    fm, wm = (f[:-1], w[:-1]) if result.scene.motion.period is not None else (f, w)
    return {"F_rep": max(float(f.max()), 0.0), "F_att": max(-float(f.min()), 0.0), "F_mean": float(fm.mean()),
            "w_rep": max(float(w.max()), 0.0), "w_att": max(-float(w.min()), 0.0), "w_mean": float(wm.mean())}


def oscillation_extremes(thickness, nu, forces, preset="fast", E=E_SOFT):
    """:func:`extremes` of one low-frequency oscillation cycle over a layer (cached: the sweeps share runs)."""
    return _oscillation_extremes(float(f"{thickness:.10g}"), float(nu), forces, preset, E)


@functools.lru_cache(maxsize=None)
def _oscillation_extremes(thickness, nu, forces, preset, E):
    return extremes(_quiet_simulate(paper_oscillation(ae.ElasticLayer(E, nu, thickness), forces), preset,
                                    samples=200))


# -- figure 'limit': one-way limits --------------------------------------------------------------------------------
def check_one_way_limits(run: bool = False, preset: str = "fast") -> dict:
    """Figure 'limit': axis deflection of thin (50 nm) and semi-infinite (0.5 mm) layers, nu = 0, 0.45, 0.5.

    E = 17.5 GPa keeps the coupling one-way. With ``run`` the peak deflection
    of a one-cycle simulation is used, else the one-way estimate at closest
    approach (``Scene.one_way_axis_deflection``); both give the same ratios.
    """
    out = {}
    for label, L in (("thin", 50e-9), ("semi-infinite", 0.5e-3)):
        for nu in (0.0, 0.45, 0.5):
            scene = paper_oscillation(ae.ElasticLayer(17.5e9, nu, L), strong_dlvo())
            if run:
                out[label, nu] = float(np.max(np.abs(_quiet_simulate(scene, preset, samples=100).deflection)))
            else:
                out[label, nu] = abs(sum(scene.one_way_axis_deflection().values()))
    return {
        "thin: compressible / normal": out["thin", 0.0] / out["thin", 0.45],
        "thin: incompressible / normal": out["thin", 0.5] / out["thin", 0.45],
        "semi-infinite: compressible : normal : incompressible (incompressible = 1.5)":
            tuple(1.5 * out["semi-infinite", nu] / out["semi-infinite", 0.5] for nu in (0.0, 0.45, 0.5)),
        "_values": out,
    }


# -- figure 'osc' and the DLVO amplification ---------------------------------------------------------------------
def check_representative(preset: str = "fast") -> dict:
    """Figure 'osc': peak axis deflection and when it occurs, with and without DLVO (the amplification)."""
    layer = ae.ElasticLayer(E_SOFT, 0.45, THICKNESS["thick"])
    dlvo_run = _quiet_simulate(paper_oscillation(layer, dlvo(1e-20, 0.1)), preset)
    bare = _quiet_simulate(paper_oscillation(layer, ()), preset)
    k = int(np.argmax(np.abs(dlvo_run.deflection)))
    return {"peak deflection with DLVO [m]": float(abs(dlvo_run.deflection[k])),
            "time of peak / period": float(dlvo_run.time[k] / 1.0),
            "force amplification by DLVO": float(np.max(np.abs(dlvo_run.force)) / np.max(np.abs(bare.force))),
            "deflection amplification by DLVO": float(np.max(np.abs(dlvo_run.deflection))
                                                      / np.max(np.abs(bare.deflection))),
            "_results": (dlvo_run, bare)}


def check_dlvo_amplification(potentials=(0.025, 0.1, 0.5, 2.5), preset: str = "fast") -> dict:
    """Abstract: DLVO magnifies the force by up to two orders of magnitude and the deflection by up to one.

    Peak |F| and peak |w(0)| of the low-frequency oscillation with A = 1e-20 J
    and each surface potential [V], over those without surface forces, for
    the three thicknesses (nu = 0.45).
    """
    table = {}
    for label, L in THICKNESS.items():
        bare = oscillation_extremes(L, 0.45, (), preset)
        for psi in potentials:
            e = oscillation_extremes(L, 0.45, dlvo(1e-20, psi), preset)
            table[label, psi] = (max(e["F_rep"], e["F_att"]) / max(bare["F_rep"], bare["F_att"]),
                                 max(e["w_rep"], e["w_att"]) / max(bare["w_rep"], bare["w_att"]))
    return {"largest force amplification": max(v[0] for v in table.values()),
            "largest deflection amplification": max(v[1] for v in table.values()),
            "largest deflection amplification, semi-infinite and thick":
                max(v[1] for (lab, _), v in table.items() if lab != "thin"),
            "force amplification grows with the potential": all(
                table[lab, a][0] < table[lab, b][0] for lab in THICKNESS for a, b in zip(potentials, potentials[1:])),
            "_table": table, "_potentials": potentials}


# -- figures 'app' and 'rec': representative approach and recession ----------------------------------------------
def check_approach_recession(preset: str = "fast") -> dict:
    """Figures 'app', 'rec': 5 um layer, omega-hat = 1e-2 Hz, moderate DLVO; the deflection nears D - h0."""
    layer = ae.ElasticLayer(E_SOFT, 0.45, THICKNESS["thick"])
    app = _quiet_simulate(paper_ramp("approach", layer, moderate_dlvo(), 1e-2), preset, samples=400)
    rec = _quiet_simulate(paper_ramp("recession", layer, moderate_dlvo(), 1e-2), preset, samples=400)
    osc = _quiet_simulate(paper_oscillation(layer, dlvo(1e-20, 0.1)), preset)
    w_app, w_rec = np.asarray(app.deflection), np.asarray(rec.deflection)
    p_app = np.asarray(app.pressure_components["hydrodynamic"])
    p_rec = np.asarray(rec.pressure_components["hydrodynamic"])
    k = int(np.argmax(p_app))
    return {
        "approach: peak deflection [m]": float(w_app.max()),
        "approach: time of peak deflection / duration": float(app.time[int(np.argmax(w_app))] / app.time[-1]),
        "recession: peak deflection [m]": float(w_rec.max()),
        "recession: time of peak deflection / duration": float(rec.time[int(np.argmax(w_rec))] / rec.time[-1]),
        # mirror images about mid-time: w_app(t) against w_rec(T - t), relative to the peak
        "deflection mirror mismatch / peak": float(np.max(np.abs(w_app - w_rec[::-1])) / w_app.max()),
        "approach: p_hd maximum before closest approach, time / duration": float(app.time[k] / app.time[-1]),
        "approach: p_hd at closest approach / its maximum": float(p_app[-1] / p_app[k]),
        "recession: p_hd interior extremum (|p_hd| at t = 0 / max |p_hd|)": float(abs(p_rec[0])
                                                                                  / np.abs(p_rec).max()),
        "oscillation / approach peak deflection": float(np.max(np.abs(osc.deflection)) / w_app.max()),
        "_results": (app, rec),
    }


# -- figures 'V_apprec_hd', 'V_apprec_dlvo': approach and recession speeds -----------------------------------------
@functools.lru_cache(maxsize=None)
def _ramp(kind, thickness_label, forces_label, freq_hat, preset):
    wall = ae.ElasticLayer(E_SOFT, 0.45, THICKNESS[thickness_label])
    r = _quiet_simulate(paper_ramp(kind, wall, DLVO[forces_label], freq_hat), preset, samples=120)
    # the paper's H_O is "the separation of sphere from origin": the apex height Z above the undeformed
    # interface, i.e. the prescribed drive (not the deformed axis gap h(0) = Z + w(0), kept for comparison)
    return np.asarray(r.apex_height), np.asarray(r.force), np.asarray(r.deflection), np.asarray(r.gap)


def check_ramp_speeds(freqs=(1e-4, 1e-3, 1e-2, 1e-1), thicknesses=tuple(THICKNESS), preset: str = "fast") -> dict:
    """Figures 'V_apprec_hd' and 'V_apprec_dlvo': |F| and |w(0)| against H_O, the sphere's height Z.

    ``H_O`` is the paper's "separation of sphere from origin", the apex
    height ``Z`` above the undeformed interface (``Result.apex_height``, the
    prescribed drive), not the deformed axis gap ``h(0) = Z + w(0)``; the
    Reynolds check is also given against ``h(0)`` for comparison.

    The paper's speeds V = 2 pi omega-hat h0, omega-hat = 1e-4 .. 1e-1 Hz; its
    three thicknesses; no, moderate and strong DLVO; approach and recession.
    """
    runs = {(kind, lab, dl, f): _ramp(kind, lab, dl, f, preset) for kind in ("approach", "recession")
            for lab in thicknesses for dl in DLVO for f in freqs}
    mu, R = WATER.viscosity, R_LOW
    out = {}
    # no DLVO: |F| = 6 pi mu R^2 V / H_O (the paper's law in dimensional form, MODEL.md erratum 8), after the
    # first 3 of 120 samples: the fastest recession from the half-space has no quasi-steady start and starts from rest
    dev, dev_gap, where, per_speed = 0.0, 0.0, None, dict.fromkeys(freqs, 0.0)
    for (kind, lab, dl, f), (z, F, w, h) in runs.items():
        if dl == "no DLVO":
            v = TWO_PI * f * H0_LOW
            ratio = np.abs(F[3:]) / (6 * math.pi * mu * R**2 * v / z[3:])
            d = np.abs(ratio - 1.0)
            per_speed[f] = max(per_speed[f], float(d.max()))
            if d.max() > dev:
                dev, where = float(d.max()), (kind, lab, f, float(z[3:][int(np.argmax(d))]),
                                              float(ratio[int(np.argmax(d))]))
            dev_gap = max(dev_gap, float(np.max(np.abs(np.abs(F[3:]) / (6 * math.pi * mu * R**2 * v / h[3:]) - 1.0))))
    out["no DLVO: max | |F| / (6 pi mu R^2 V / H_O) - 1 |"] = dev
    out["no DLVO: ... where (kind, layer, omega-hat [Hz], H_O [m], |F| / law)"] = where
    out["no DLVO: ... at each omega-hat (slowest first)"] = tuple(per_speed[f] for f in freqs)
    out["no DLVO: the same against the axis gap h(0) = Z + w(0) instead of H_O = Z"] = dev_gap
    out["no DLVO: approach force > 0, recession force < 0"] = all(
        (F > 0).all() if kind == "approach" else (F < 0).all()
        for (kind, _, dl, _), (_, F, _, _) in runs.items() if dl == "no DLVO")
    thin = [np.abs(w).max() for (kind, lab, dl, f), (_, _, w, _) in runs.items() if dl == "no DLVO" and lab == "thin"]
    if thin:
        out["no DLVO: largest |w| on the thin layer [m]"] = float(max(thin))
        # Winkler estimate at the fastest speed and the smallest gap: w = L p (1 + nu)(1 - 2 nu) / (E (1 - nu))
        p = 3 * mu * R * TWO_PI * max(freqs) * H0_LOW / (D_LOW - H0_LOW) ** 2
        out["no DLVO: Winkler estimate of that deflection [m]"] = (THICKNESS["thin"] * p * 1.45 * 0.1
                                                                   / (E_SOFT * 0.55))
    out["no DLVO: largest |w| at omega-hat = 1e-4 Hz [m]"] = float(max(
        np.abs(w).max() for (kind, lab, dl, f), (_, _, w, _) in runs.items() if dl == "no DLVO" and f == min(freqs)))
    out["no DLVO: |w| grows with speed"] = all(
        np.abs(runs["approach", lab, "no DLVO", a][2]).max() < np.abs(runs["approach", lab, "no DLVO", b][2]).max()
        for lab in thicknesses for a, b in zip(freqs, freqs[1:]))
    # DLVO: the same sign and magnitude both ways and at every speed, except at large gaps: the smallest sphere
    # height H_O = Z at which recession and approach (or the fastest and the slowest speed) differ by more than 10 %
    for dl in ("moderate DLVO", "strong DLVO"):
        both, speed = [], []
        for lab in thicknesses:
            hs, Fs = runs["approach", lab, dl, min(freqs)][:2]
            for f in freqs:
                ha, Fa = runs["approach", lab, dl, f][:2]
                hr, Fr = runs["recession", lab, dl, f][:2]
                both.append(ha[np.abs(np.interp(ha, hr, Fr) / Fa - 1.0) > 0.1].min(initial=np.inf))
                speed.append(ha[np.abs(np.interp(ha, hs[::-1], Fs[::-1]) / Fa - 1.0) > 0.1].min(initial=np.inf))
        out[f"{dl}: recession and approach F differ by > 10 % only above H_O [m]"] = float(min(both))
        out[f"{dl}: the speeds' F differ by > 10 % only above H_O [m]"] = float(min(speed))
        out[f"{dl}: F > 0 both ways at H_O < 25 nm"] = all(
            (runs[k, lab, dl, f][1][runs[k, lab, dl, f][0] < 25e-9] > 0).all() for k in ("approach", "recession")
            for lab in thicknesses for f in freqs)
        if set(thicknesses) == set(THICKNESS):
            f = max(freqs)
            peakF = {lab: runs["approach", lab, dl, f][1].max() for lab in thicknesses}
            peakw = {lab: runs["approach", lab, dl, f][2].max() for lab in thicknesses}
            out[f"{dl}: peak F thin > thick > semi-infinite"] = bool(
                peakF["thin"] > peakF["thick"] > peakF["semi-infinite"])
            out[f"{dl}: peak w thin < thick < semi-infinite"] = bool(
                peakw["thin"] < peakw["thick"] < peakw["semi-infinite"])
    out["_runs"] = runs
    out["_freqs"] = freqs
    return out


# -- parameter sweeps: figures 'F_L', 'F_nu', 'F_Asfw', 'F_zeta' ---------------------------------------------------
def sweep(values, make, preset="fast"):
    """``{value: extremes}`` of the low-frequency oscillation, ``make(value) -> (thickness, nu, forces)``."""
    return {v: oscillation_extremes(*make(v), preset) for v in values}


def _monotone(seq, increasing=True, slack=0.0):
    seq = list(seq)
    return all((b >= a * (1 - slack)) if increasing else (b <= a * (1 + slack)) for a, b in zip(seq, seq[1:]))


def check_thickness_sweep(scaled=(0.07, 0.7, 7.0, 70.0), nus=(0.0, 0.45, 0.5), preset="fast",
                          dlvo_cases=tuple(DLVO)) -> dict:
    """Figure 'F_L': extremes over one cycle against script-L = L / sqrt(R D), no / moderate / strong DLVO."""
    data = {(dl, nu): sweep(scaled, lambda s, nu=nu, dl=dl: (s * LENGTH_SCALE, nu, DLVO[dl]), preset)
            for dl in dlvo_cases for nu in nus}
    hd = {nu: data["no DLVO", nu] for nu in nus}
    with_dlvo = [dl for dl in dlvo_cases if dl != "no DLVO"]
    s0, s1 = scaled[0], scaled[-1]
    out = {
        "no DLVO: max attractive F grows with L": all(_monotone(v[s]["F_att"] for s in scaled) for v in hd.values()),
        "no DLVO: max repulsive F falls with L": all(_monotone((v[s]["F_rep"] for s in scaled), False)
                                                      for v in hd.values()),
        "no DLVO: max |F| changes with L by at most (factor)": max(
            max(v[s1]["F_att"] / v[s0]["F_att"], v[s0]["F_rep"] / v[s1]["F_rep"]) for v in hd.values()),
        "no DLVO: |mean F| / max |F| (largest)": max(abs(v[s]["F_mean"]) / v[s]["F_att"] for v in hd.values()
                                                      for s in scaled),
        "no DLVO: max attractive F at the largest L, compressible > normal > incompressible":
            bool(hd[nus[0]][s1]["F_att"] > hd[0.45][s1]["F_att"] > hd[nus[-1]][s1]["F_att"]),
        "deflection grows with L (every case)": all(_monotone(v[s]["w_att"] + v[s]["w_rep"] for s in scaled)
                                                    for v in data.values()),
        "deflection at the largest L: compressible > normal > incompressible (every DLVO case)": all(
            data[dl, nus[0]][s1]["w_att"] + data[dl, nus[0]][s1]["w_rep"]
            > data[dl, 0.45][s1]["w_att"] + data[dl, 0.45][s1]["w_rep"]
            > data[dl, nus[-1]][s1]["w_att"] + data[dl, nus[-1]][s1]["w_rep"] for dl in dlvo_cases),
        "DLVO: max repulsive F falls with L": all(_monotone((data[dl, nu][s]["F_rep"] for s in scaled), False)
                                                  for dl in with_dlvo for nu in nus),
        "DLVO: max repulsive F, incompressible > normal > compressible at every L": all(
            data[dl, nus[-1]][s]["F_rep"] > data[dl, 0.45][s]["F_rep"] > data[dl, nus[0]][s]["F_rep"]
            for dl in with_dlvo for s in scaled),
        "DLVO: smallest mean F / max attractive F": min(
            data[dl, nu][s]["F_mean"] / data[dl, nu][s]["F_att"]
            for dl in with_dlvo for nu in nus for s in scaled),
        "DLVO: smallest max repulsive F / max attractive F": min(
            data[dl, nu][s]["F_rep"] / data[dl, nu][s]["F_att"]
            for dl in with_dlvo for nu in nus for s in scaled),
    }
    # saturation: the deflection's change over the last decade of L, over its change over the whole range
    tenth = next(s for s in scaled if s >= s1 / 10.0 * (1 - 1e-9))
    wsum = lambda e: e["w_att"] + e["w_rep"]  # noqa: E731
    out["deflection saturates: change over the last decade of L / over the whole range (largest)"] = max(
        (wsum(v[s1]) - wsum(v[tenth])) / (wsum(v[s1]) - wsum(v[s0])) for v in data.values())
    out["_data"], out["_scaled"], out["_nus"] = data, scaled, nus
    return out


def check_poisson_sweep(nus=(0.0, 0.25, 0.45, 0.5), thicknesses=tuple(THICKNESS), preset="fast",
                        dlvo_cases=tuple(DLVO)) -> dict:
    """Figure 'F_nu': extremes over one cycle against nu for the three thicknesses, no / moderate / strong DLVO."""
    data = {(dl, lab): sweep(nus, lambda nu, lab=lab, dl=dl: (THICKNESS[lab], nu, DLVO[dl]), preset)
            for dl in dlvo_cases for lab in thicknesses}
    dl_cases = [dl for dl in dlvo_cases if dl != "no DLVO"]
    thick = [lab for lab in thicknesses if lab != "thin"]
    out = {
        "no DLVO: max attractive F falls with nu (thick, semi-infinite)": all(
            _monotone((data["no DLVO", lab][nu]["F_att"] for nu in nus), False) for lab in thick),
        "no DLVO: max repulsive F grows with nu (thick, semi-infinite)": all(
            _monotone(data["no DLVO", lab][nu]["F_rep"] for nu in nus) for lab in thick),
        "every deflection falls with nu": all(
            _monotone((data[k][nu][q] for nu in nus), False) for k in data for q in ("w_att", "w_rep")
            if not (k[0] != "no DLVO" and q == "w_att")),  # DLVO cases barely pull: their w_att is ~0
        "no DLVO: max attractive w > max repulsive w (thick, semi-infinite; every nu)": all(
            data["no DLVO", lab][nu]["w_att"] > data["no DLVO", lab][nu]["w_rep"] for lab in thick for nu in nus),
        # a thin layer responds almost linearly (one-way): its two peaks are equal to 0.4 %, at nu = 0.5 exactly
        "no DLVO, thin: max attractive w / max repulsive w - 1 (smallest)": min(
            data["no DLVO", lab][nu]["w_att"] / data["no DLVO", lab][nu]["w_rep"] - 1.0 for lab in thicknesses
            if lab == "thin" for nu in nus) if "thin" in thicknesses else float("nan"),
        "DLVO: smallest mean F / max attractive F": min(
            data[dl, lab][nu]["F_mean"] / data[dl, lab][nu]["F_att"] for dl in dl_cases for lab in thicknesses
            for nu in nus),
        "DLVO: max repulsive F grows with nu": all(
            _monotone(data[dl, lab][nu]["F_rep"] for nu in nus) for dl in dl_cases for lab in thicknesses),
    }
    if "thin" in thicknesses:
        v = data["no DLVO", "thin"]
        out["no DLVO, thin: relative change of max |F| over nu"] = max(
            abs(v[nus[-1]][q] / v[nus[0]][q] - 1.0) for q in ("F_att", "F_rep"))
    out["_data"], out["_nus"] = data, nus
    return out


def check_hamaker_sweep(hamakers=(0.0, 1e-22, 1e-21, 3e-21, 1e-20), potentials=(0.0, 0.025, 0.1),
                        thicknesses=tuple(THICKNESS), preset="fast") -> dict:
    """Figure 'F_Asfw': extremes against A (script-H = 0 .. 0.7) for psi = 0, 25 mV, 100 mV."""
    data = {(psi, lab): sweep(hamakers, lambda a, lab=lab, psi=psi: (THICKNESS[lab], 0.45, dlvo(a, psi)), preset)
            for psi in potentials for lab in thicknesses}
    a1 = hamakers[-1]
    out = {
        "psi = 0: max attractive F grows with A, faster and faster": all(
            _monotone(data[0.0, lab][a]["F_att"] for a in hamakers)
            and data[0.0, lab][hamakers[-1]]["F_att"] - data[0.0, lab][hamakers[-2]]["F_att"]
            > data[0.0, lab][hamakers[1]]["F_att"] - data[0.0, lab][hamakers[0]]["F_att"] for lab in thicknesses),
        "psi = 0: max attractive > max repulsive F at the largest A": all(
            data[0.0, lab][a1]["F_att"] > data[0.0, lab][a1]["F_rep"] for lab in thicknesses),
        "psi = 0: max repulsive F falls slightly with A (relative change)": max(
            abs(data[0.0, lab][a1]["F_rep"] / data[0.0, lab][hamakers[0]]["F_rep"] - 1.0) for lab in thicknesses),
        "psi = 0: max repulsive F falls with A": all(
            _monotone((data[0.0, lab][a]["F_rep"] for a in hamakers), False) for lab in thicknesses),
        "psi = 0: |mean F| < 0.2 max |F|": all(
            abs(v[a]["F_mean"]) < 0.2 * max(v[a]["F_att"], v[a]["F_rep"]) for (psi, _), v in data.items()
            if psi == 0.0 for a in hamakers),
    }
    if set(thicknesses) == set(THICKNESS):
        out["psi = 0: max attractive F at the largest A, semi-infinite > thick > thin"] = bool(
            data[0.0, "semi-infinite"][a1]["F_att"] > data[0.0, "thick"][a1]["F_att"] > data[0.0, "thin"][a1]["F_att"])
    if 0.025 in potentials:
        out["psi = 25 mV: max repulsive > max attractive F (every A)"] = all(
            data[0.025, lab][a]["F_rep"] > data[0.025, lab][a]["F_att"] for lab in thicknesses for a in hamakers)
    if 0.1 in potentials:
        out["psi = 100 mV: relative change of max repulsive F over A (largest)"] = max(
            abs(data[0.1, lab][a1]["F_rep"] / data[0.1, lab][hamakers[0]]["F_rep"] - 1.0) for lab in thicknesses)
    out["_data"], out["_hamakers"], out["_potentials"] = data, hamakers, potentials
    return out


def check_potential_sweep(potentials=(0.025, 0.1, 0.4, 1.0, 2.5), hamakers=(0.0, 1e-20),
                          thicknesses=tuple(THICKNESS), preset="fast") -> dict:
    """Figure 'F_zeta': extremes against psi (script-R = 7 .. 700) for A = 0 and 1e-20 J."""
    data = {(a, lab): sweep(potentials, lambda psi, lab=lab, a=a: (THICKNESS[lab], 0.45, dlvo(a, psi)), preset)
            for a in hamakers for lab in thicknesses}
    p0, p1 = potentials[0], potentials[-1]
    out = {
        "max repulsive F grows with psi": all(_monotone(v[p]["F_rep"] for p in potentials) for v in data.values()),
        "growth of max repulsive F from 25 mV to 2500 mV (smallest factor)": min(
            v[p1]["F_rep"] / v[p0]["F_rep"] for v in data.values()),
        "growth of max repulsive F from 25 mV to 2500 mV (largest factor)": max(
            v[p1]["F_rep"] / v[p0]["F_rep"] for v in data.values()),
        "max repulsive F nearly independent of A (largest relative difference)": max(
            abs(data[hamakers[-1], lab][p]["F_rep"] / data[hamakers[0], lab][p]["F_rep"] - 1.0)
            for lab in thicknesses for p in potentials),
        "A raises the max attractive F only at low psi: ratio at 25 mV": min(
            data[hamakers[-1], lab][p0]["F_att"] / data[hamakers[0], lab][p0]["F_att"] for lab in thicknesses),
        "... and at 2500 mV": max(
            data[hamakers[-1], lab][p1]["F_att"] / data[hamakers[0], lab][p1]["F_att"] for lab in thicknesses),
        # tanh(e psi / 4 kT) saturates: script-R = 700 at 2500 mV is 100 x script-R at 25 mV in the paper
        "EDL pressure factor tanh^2(e psi/4kT), 2500 mV over 25 mV": float(
            (math.tanh(p1 / (4 * 0.025693)) / math.tanh(p0 / (4 * 0.025693))) ** 2),
    }
    if set(thicknesses) == set(THICKNESS):
        out["max repulsive F thin > thick > semi-infinite (every psi, A)"] = all(
            data[a, "thin"][p]["F_rep"] > data[a, "thick"][p]["F_rep"] > data[a, "semi-infinite"][p]["F_rep"]
            for a in hamakers for p in potentials)
    out["_data"], out["_potentials"], out["_hamakers"] = data, potentials, hamakers
    return out


# -- the paper's non-monotonic features of figures 'F_L' and 'F_nu' (no DLVO) ----------------------------------------
def _interior_extrema(values):
    """Indices of the interior local extrema of a sequence (where its successive differences change sign)."""
    d = np.diff(np.asarray(values, dtype=float))
    return [i + 1 for i in range(len(d) - 1) if d[i] * d[i + 1] < 0]


def _smallest_step(values):
    """Smallest |relative change| between successive values: how far from flat (and from noise) a trend is."""
    v = np.asarray(values, dtype=float)
    return float(np.min(np.abs(np.diff(v)) / np.abs(v[:-1])))


def check_nonmonotonic_features(scaled=tuple(np.geomspace(0.07, 70.0, 16)),
                                nus=(0.0, 0.1, 0.2, 0.3, 0.4, 0.42, 0.44, 0.45, 0.46, 0.47, 0.48, 0.49, 0.495, 0.5),
                                preset="fast") -> dict:
    """The peculiarities the paper reports without DLVO, on finer grids than its figures: what afm_ehd finds.

    Figure 'F_L': the lines "exhibit wiggles, and even deviate from monotonic
    variation" (max attractive force, semi-infinite end; max repulsive force,
    thick), and the max repulsive lines of nu = 0.5 and 0.45 cross. Figure
    'F_nu': the max repulsive force of the semi-infinite layer has a local
    minimum close to nu = 0.5. ``scaled``: script-L values (nu = 0, 0.45, 0.5);
    ``nus``: Poisson ratios on the semi-infinite and thick layers.
    """
    tnus = (0.0, 0.45, 0.5)
    ts = {nu: sweep(scaled, lambda s, nu=nu: (s * LENGTH_SCALE, nu, ()), preset) for nu in tnus}
    ps = {lab: sweep(nus, lambda nu, lab=lab: (THICKNESS[lab], nu, ()), preset) for lab in ("semi-infinite", "thick")}
    out = {}
    for q in ("F_att", "F_rep"):
        out[f"F_L: interior extrema of {q} over script-L (nu = 0, 0.45, 0.5)"] = tuple(
            len(_interior_extrema([ts[nu][s][q] for s in scaled])) for nu in tnus)
        out[f"F_L: smallest relative step of {q} between neighbouring script-L"] = min(
            _smallest_step([ts[nu][s][q] for s in scaled]) for nu in tnus)
    ratio = [ts[0.5][s]["F_rep"] / ts[0.45][s]["F_rep"] for s in scaled]
    out["F_L: max repulsive F, nu = 0.5 over nu = 0.45 (smallest, largest over script-L)"] = (
        float(min(ratio)), float(max(ratio)))
    out["F_L: crossings of the nu = 0.5 and 0.45 max repulsive lines"] = int(
        np.sum(np.diff(np.sign(np.asarray(ratio) - 1.0)) != 0))
    for lab in ps:
        for q in ("F_att", "F_rep"):
            out[f"F_nu, {lab}: interior extrema of {q} over nu"] = len(_interior_extrema([ps[lab][nu][q]
                                                                                          for nu in nus]))
    v = [ps["semi-infinite"][nu]["F_rep"] for nu in nus]
    out["F_nu, semi-infinite: max repulsive F at nu = 0.5 over its value at 0.45, 0.49"] = (
        float(v[-1] / v[nus.index(0.45)]), float(v[-1] / v[nus.index(0.49)]))
    out["F_nu, semi-infinite: smallest relative step of max repulsive F between neighbouring nu"] = _smallest_step(v)
    # the contrasts above (1e-4 .. 5e-3) are far below the preset's error bound (1e-2 fast, 1e-3 default), but that
    # bound is on each run's absolute accuracy; the discretisation error is nearly the same for neighbouring cases.
    # Shown, not assumed: the smallest nu = 0.5 / 0.45 ratio and the smallest script-L step, recomputed at a finer
    # preset, change by far less than their distance from 1
    finer = {"fast": "default", "default": "accurate"}.get(preset)
    if finer:
        i = int(np.argmin(ratio))
        r_fine = (oscillation_extremes(scaled[i] * LENGTH_SCALE, 0.5, (), finer)["F_rep"]
                  / oscillation_extremes(scaled[i] * LENGTH_SCALE, 0.45, (), finer)["F_rep"])
        out[f"F_L: smallest nu = 0.5 / 0.45 ratio - 1, at {preset} and at {finer} preset"] = (ratio[i] - 1.0,
                                                                                            r_fine - 1.0)
        steps = [(abs(ts[nu][b][q] / ts[nu][a][q] - 1.0), q, nu, a, b) for q in ("F_att", "F_rep") for nu in tnus
                 for a, b in zip(scaled, scaled[1:])]
        step, q, nu, a, b = min(steps)
        fine = [oscillation_extremes(x * LENGTH_SCALE, nu, (), finer)[q] for x in (a, b)]
        out[f"F_L: smallest step of F_att or F_rep between neighbouring script-L, at {preset} and at {finer} preset"] = (
            step, abs(fine[1] / fine[0] - 1.0))
    out["_thickness"], out["_poisson"], out["_scaled"], out["_nus"] = ts, ps, scaled, nus
    return out
