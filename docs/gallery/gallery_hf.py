"""The paper's high-frequency cases (R = 10 um, 1 um layer, E = 1 MPa, mu = 0.1 Pa s), run with afm_ehd.

The start-up transient, G' and G'' against the gap with Leroy & Charlaix's
first-order theory, and the quasi-steady cases; conventions and the
``check_*`` contract as in ``gallery_cases.py``.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import integrate, special

import afm_ehd as ae
from gallery_cases import DLVO, TWO_PI, _quiet_simulate


# -- start-up transient (figure '1e3Hz_D_10nm_h0_1nm') ------------------------------------------------------------
def _settled_cycle(y, n, tol):
    """First cycle (1-based) from which each cycle's mean and peak-to-peak stay within tol x the last cycle's
    peak-to-peak of the last cycle's values."""
    cyc = np.asarray(y)[1:].reshape(-1, n)
    amp, mean = np.ptp(cyc, axis=1), cyc.mean(axis=1)
    off = np.maximum(np.abs(mean - mean[-1]), np.abs(amp - amp[-1])) / amp[-1]
    bad = np.nonzero(off > tol)[0]
    return int(bad[-1] + 2) if bad.size else 1


def check_high_frequency(preset: str = "fast", cycles: int = 20, tol: float = 0.05) -> dict:
    """Figure '1e3Hz_D_10nm_h0_1nm': from rest, the force settles within ~2 cycles, p(0) and w(0) in ~15.

    R = 10 um, D = 10 nm, h0 = 1 nm, 1 kHz, 1 um layer, E = 1 MPa, nu = 0.45,
    mu = 0.1 Pa s. A quantity has settled from the cycle on which its cycle
    mean and peak-to-peak stay within ``tol`` of the last cycle's
    peak-to-peak from the last cycle's values.
    """
    from afm_ehd.analysis import complex_modulus

    n = 64
    scene = ae.Scene(ae.Sphere(10e-6), ae.Fluid(0.1), ae.ElasticLayer(1e6, 0.45, 1e-6),
                     ae.Oscillation(10e-9, 1e-9, 1e3, cycles=cycles))
    result = _quiet_simulate(scene, preset, samples=n)
    fit = complex_modulus(result, discard_transient=True)
    lin = ae.linear_response(scene.probe, scene.fluid, scene.wall, [10e-9], [1e3]).iloc[0]
    g_lin = complex(lin.G_storage, lin.G_loss)
    return {"force settled from cycle": _settled_cycle(result.force, n, tol),
            "axis pressure settled from cycle": _settled_cycle(result.pressure, n, tol),
            "axis deflection settled from cycle": _settled_cycle(result.deflection, n, tol),
            "first settled cycle (detect_transient, force)": fit.first_settled_cycle,
            "G* (time domain, settled) / G* (linear response) - 1": abs(fit.G - g_lin) / abs(g_lin),
            "_results": (result, fit)}


# -- figure 'G': G', G'' against D, and Leroy & Charlaix's first-order theory -------------------------------------
HF_PROBE, HF_FLUID, HF_WALL = ae.Sphere(10e-6), ae.Fluid(0.1), ae.ElasticLayer(1e6, 0.45, 1e-6)


def first_order_storage(radius, viscosity, wall, gap, frequency):
    """Leroy & Charlaix's weak-coupling storage term G'_1 [N/m] for any wall, by the reciprocal theorem.

    To first order in the compliance the rigid lubrication pressure
    ``p0 = -3 mu R z' / h^2`` deflects the wall by ``w = C p0``, whose rate
    squeezes the film once more; the reciprocal theorem (test field
    ``phi = -3 mu R / h^2``) gives ``F1 = z'' <phi, C phi>``, i.e.
    ``G'_1 = omega^2 2 pi int C(k) phi~(k)^2 k dk`` with
    ``phi~(k) = -6 mu R^3 k K1(k c) / c``, ``c = sqrt(2 R D)``. For a
    half-space this is ``G'_1 / G''_rigid = (9 pi^2 / (16 sqrt 2)) (mu omega / E*) (R / D)^(3/2)``
    (Leroy & Charlaix's ``(D_c / D)^(3/2)``), for a thin compressible layer
    ``mu omega R L / (M D^2)``, ``M`` the oedometric modulus. Computed here by
    quadrature, independently of the package's solvers (only ``wall.compliance``,
    the C(k) of docs/model.md, is shared).
    """
    omega = TWO_PI * frequency
    mu, R = viscosity, radius
    c = math.sqrt(2.0 * R * gap)

    def integrand(x):  # x = k c
        k = x / c
        return float(wall.compliance(np.array([k]))[0]) * (6 * mu * R**3 * k * special.k1(x) / c) ** 2 * k / c

    val, _ = integrate.quad(integrand, 0.0, 60.0, limit=400, epsabs=0.0, epsrel=1e-10)
    return omega**2 * TWO_PI * val


def half_space_crossover(radius, viscosity, E_star, frequency):
    """Leroy & Charlaix's D_c [m] of a half-space: where the first-order G' equals G''_rigid."""
    return radius * (9 * math.pi**2 / (16 * math.sqrt(2)) * viscosity * TWO_PI * frequency / E_star) ** (2 / 3)


def check_master_curves(freqs=(10.0, 1e3, 1e4), gaps=None, resolution: str = "default") -> dict:
    """Figure 'G': G', G'' against D for 10 Hz, 1 kHz, 10 kHz (R = 10 um, 1 um layer, E = 1 MPa, mu = 0.1 Pa s).

    Compared with the rigid damping ``G''_rigid = 6 pi mu R^2 omega / D`` and
    with Leroy & Charlaix's first-order storage :func:`first_order_storage`
    for the same layer, which the full (linear-response) result must approach
    where the coupling is weak (large D, low frequency).
    """
    gaps = np.geomspace(5e-9, 120e-9, 13) if gaps is None else np.asarray(gaps, dtype=float)
    df = ae.linear_response(HF_PROBE, HF_FLUID, HF_WALL, gaps, list(freqs), resolution=resolution)
    out = {"_table": df}
    for f, g in df.groupby("frequency"):
        d = g.gap.to_numpy()
        g1 = np.array([first_order_storage(10e-6, 0.1, HF_WALL, x, f) for x in d])
        out[f, "first_order"] = g1
        weak = g1 / g.G_loss_rigid.to_numpy() < 0.02
        if weak.any():
            out[f"{f:g} Hz: max |G' / G'_1 - 1| where G'_1 < 0.02 G''_rigid"] = float(
                np.max(np.abs(g.G_storage.to_numpy()[weak] / g1[weak] - 1.0)))
    g10 = df[df.frequency == freqs[0]]
    far = g10.gap > 30e-9
    out[f"{freqs[0]:g} Hz: G' / G'' at D > 30 nm (largest)"] = float((g10.G_storage / g10.G_loss)[far].max())
    ghi = df[df.frequency == freqs[-1]]
    near = ghi.gap <= 25e-9
    out[f"{freqs[-1]:g} Hz: spread of G'' over D <= 25 nm (max/min)"] = float(ghi.G_loss[near].max()
                                                                               / ghi.G_loss[near].min())
    out[f"{freqs[-1]:g} Hz: spread of G' over D <= 25 nm (max/min)"] = float(ghi.G_storage[near].max()
                                                                              / ghi.G_storage[near].min())
    out[f"{freqs[-1]:g} Hz: spread of G''_rigid over the same gaps"] = float(ghi.G_loss_rigid[near].max()
                                                                            / ghi.G_loss_rigid[near].min())
    if 1e3 in freqs:
        g3 = df[df.frequency == 1e3]
        out["1 kHz: G' / G''_rigid has an interior maximum"] = bool(
            0 < int(np.argmax(g3.G_storage / g3.G_loss_rigid)) < len(g3) - 1)
        out["1 kHz: G' max/min over the gaps"] = float(g3.G_storage.max() / g3.G_storage.min())
        out["1 kHz: G'' max/min over the gaps"] = float(g3.G_loss.max() / g3.G_loss.min())
        out["1 kHz: G' / G'_1 at the largest gap"] = float(g3.G_storage.iloc[-1] / out[1e3, "first_order"][-1])
        out["1 kHz: G' / G'_1 at the smallest gap"] = float(g3.G_storage.iloc[0] / out[1e3, "first_order"][0])
    return out


# -- figures 'F_vs_t', 'F_vs_H0', 'l_vs_t_freq', 'pall_vs_t', 'G_zplane': quasi-steady high-frequency cases -------
def _last_cycle_fit(t, y, f):
    """Least-squares ``a + b cos(wt) + c sin(wt)`` over the last whole cycle: (phase lead over cos [rad],
    amplitude, rms residual / amplitude)."""
    t, y = np.asarray(t), np.asarray(y)
    keep = t >= t[-1] - 1.0 / f * (1 + 1e-9)
    w = TWO_PI * f * t[keep]
    A = np.column_stack([np.ones(w.size), np.cos(w), np.sin(w)])
    coef, *_ = np.linalg.lstsq(A, y[keep], rcond=None)
    amp = math.hypot(coef[1], coef[2])
    resid = y[keep] - A @ coef
    # y ~ amp cos(wt + phi): b = amp cos phi, c = -amp sin phi
    return math.atan2(-coef[2], coef[1]), amp, float(np.sqrt(np.mean(resid**2)) / amp)


def loop_self_crossings(x, y) -> int:
    """How often the closed polygon through the points (x, y) crosses itself: 0 for an ellipse, 1 for a
    figure-eight. Both axes are scaled to unit range first; only proper crossings of non-adjacent edges count."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    p = np.column_stack([(x - x.min()) / np.ptp(x), (y - y.min()) / np.ptp(y)])
    a, b = p, np.roll(p, -1, axis=0)  # edges a[i] -> b[i], closing the loop
    n = len(p)

    def orient(o, q, r):
        return np.sign((q[..., 0] - o[..., 0]) * (r[..., 1] - o[..., 1]) - (q[..., 1] - o[..., 1]) * (r[..., 0] - o[..., 0]))

    count = 0
    for i in range(n):
        j = np.arange(i + 2, n if i else n - 1)  # non-adjacent edges after i (edge n-1 touches edge 0)
        if j.size == 0:
            continue
        d1, d2 = orient(a[i], b[i], a[j]), orient(a[i], b[i], b[j])
        d3, d4 = orient(a[j], b[j], a[i][None, :]), orient(a[j], b[j], b[i][None, :])
        count += int(np.sum((d1 * d2 < 0) & (d3 * d4 < 0)))
    return count


def check_quasi_steady(preset: str = "fast", cycles: int = 8) -> dict:
    """Figures 'F_vs_t' .. 'pall_vs_t': R = 10 um, D = 50 nm, 1 um layer, E = 1 MPa, mu = 0.1 Pa s.

    Four cases (10 Hz / 1 kHz, h0 = 1 nm / 35 nm), each with and without the
    moderate DLVO forces, analysed over the last of ``cycles`` cycles; the
    10 Hz, 1 nm case also with the coupling forced one-way.
    """
    def scene(f, h0, forces):
        return ae.Scene(HF_PROBE, HF_FLUID, HF_WALL, ae.Oscillation(50e-9, h0, f, cycles=cycles), forces)

    runs, failures = {}, {}
    for f in (10.0, 1e3):
        for h0 in (1e-9, 35e-9):
            for dl in ("no DLVO", "moderate DLVO"):
                try:
                    runs[f, h0, dl] = _quiet_simulate(scene(f, h0, DLVO[dl]), preset, samples=64)
                except ae.OutsideModelError as exc:  # the paper: "adhesive behaviour, outside the framework"
                    failures[f, h0, dl] = type(exc).__name__
    one_way = _quiet_simulate(scene(10.0, 1e-9, ()), preset, samples=64, coupling="one-way")
    out = {}

    def lag(r, y):  # phase of y behind the drive h0 cos(wt) [deg], in (0, 360)
        return (-math.degrees(_last_cycle_fit(r.time, y, r.scene.motion.frequency)[0])) % 360.0

    r = runs[10.0, 1e-9, "no DLVO"]
    out["10 Hz, 1 nm: force lag behind the drive [deg]"] = lag(r, r.force)
    out["10 Hz, 1 nm: max |F_two-way - F_one-way| / max |F|"] = float(
        np.max(np.abs(r.force - one_way.force)) / np.max(np.abs(r.force)))
    out["10 Hz, 1 nm: force residual from a sinusoid"] = _last_cycle_fit(r.time, r.force, 10.0)[2]
    r = runs[1e3, 1e-9, "no DLVO"]
    out["1 kHz, 1 nm: force lag behind the drive [deg]"] = lag(r, r.force)
    out["1 kHz, 1 nm: deflection lag behind the drive [deg]"] = lag(r, r.deflection)
    # the loops against H_O: a phase near 0 or 180 deg is a thin ellipse; the distance from the drive's axis
    axis = lambda a: min(a % 180.0, 180.0 - a % 180.0)  # noqa: E731
    out["1 kHz, 1 nm: force phase from the drive axis [deg]"] = axis(
        out["1 kHz, 1 nm: force lag behind the drive [deg]"])
    out["1 kHz, 1 nm: deflection phase from the drive axis [deg]"] = axis(
        out["1 kHz, 1 nm: deflection lag behind the drive [deg]"])
    # the loops of figure 'F_vs_H0' against the paper's H_O (the sphere's height Z, the drive) and, for
    # comparison, against the deformed axis gap h(0) = Z + w(0); the last cycle without its repeated end point.
    # Self-crossings: 0 for an ellipse, 1 for a figure-eight; tilt: the correlation of F (or w) with the abscissa
    for h0 in (1e-9, 35e-9):
        rr = runs[1e3, h0, "no DLVO"]
        keep = np.nonzero(rr.time >= rr.time[-1] - 1.0 / 1e3 * (1 + 1e-9))[0][:-1]
        for q, y in (("force", rr.force), ("deflection", rr.deflection)):
            for xname, x in (("H_O = Z", rr.apex_height), ("the axis gap h(0)", rr.gap)):
                out[f"1 kHz, {h0 * 1e9:g} nm: {q} loop against {xname}: self-crossings, tilt"] = (
                    loop_self_crossings(x[keep], y[keep]), float(np.corrcoef(x[keep], y[keep])[0, 1]))
        out[f"1 kHz, {h0 * 1e9:g} nm: peak-to-peak of h(0) / of Z"] = float(np.ptp(rr.gap[keep])
                                                                             / np.ptp(rr.apex_height[keep]))
    out["1 kHz, 1 nm: force residual from a sinusoid"] = _last_cycle_fit(r.time, r.force, 1e3)[2]
    out["1 kHz, 1 nm: deflection residual from a sinusoid"] = _last_cycle_fit(r.time, r.deflection, 1e3)[2]
    r = runs[1e3, 35e-9, "no DLVO"]
    out["1 kHz, 35 nm: force residual from a sinusoid"] = _last_cycle_fit(r.time, r.force, 1e3)[2]
    out["1 kHz, 35 nm: deflection residual from a sinusoid"] = _last_cycle_fit(r.time, r.deflection, 1e3)[2]
    # G_zplane: G* of the 35 nm oscillation against the small-amplitude linear response at D = 50 nm
    _, amp, _ = _last_cycle_fit(r.time, r.force, 1e3)
    phi = _last_cycle_fit(r.time, r.force, 1e3)[0]
    g35 = -amp * complex(math.cos(phi), math.sin(phi)) / 35e-9
    lin = ae.linear_response(HF_PROBE, HF_FLUID, HF_WALL, [50e-9], [1e3]).iloc[0]
    g_lin = complex(lin.G_storage, lin.G_loss)
    out["1 kHz: |G*(h0 = 35 nm) / G*(linear) - 1|"] = abs(g35 / g_lin - 1.0)
    for f in (10.0, 1e3):
        for h0 in (1e-9, 35e-9):
            if (f, h0, "no DLVO") in runs and (f, h0, "moderate DLVO") in runs:
                a, b = runs[f, h0, "no DLVO"].force, runs[f, h0, "moderate DLVO"].force
                out[f"{f:g} Hz, {h0 * 1e9:g} nm: DLVO changes the force by (max, relative)"] = float(
                    np.max(np.abs(a - b)) / np.max(np.abs(a)))
                keep = runs[f, h0, "no DLVO"].time >= runs[f, h0, "no DLVO"].time[-1] - 1.0 / f * (1 + 1e-9)
                a, b = a[keep] - a[keep].mean(), b[keep] - b[keep].mean()
                out[f"{f:g} Hz, {h0 * 1e9:g} nm: DLVO changes the force's oscillation by (max, relative)"] = float(
                    np.max(np.abs(a - b)) / np.max(np.abs(a)))
    if (10.0, 35e-9, "moderate DLVO") in runs:
        r = runs[10.0, 35e-9, "moderate DLVO"]
        pc = r.pressure_components
        out["10 Hz, 35 nm, DLVO: max p_EDL / max |p_hd| on the axis"] = float(
            np.max(pc["double_layer"]) / np.max(np.abs(pc["hydrodynamic"])))
    out["10 Hz, 35 nm without DLVO"] = failures.get((10.0, 35e-9, "no DLVO"), "runs")
    if (10.0, 35e-9, "no DLVO") in runs:
        out["10 Hz, 35 nm without DLVO: smallest axis gap [m]"] = float(np.min(runs[10.0, 35e-9, "no DLVO"].gap))
    out["_runs"], out["_failures"], out["_one_way"] = runs, failures, one_way
    return out
