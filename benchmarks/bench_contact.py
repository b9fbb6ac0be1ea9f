"""Benchmark of the static contact solver: one 50-point force-indentation curve per case.

Run:  python benchmarks/bench_contact.py [--markdown] [--repeat N]

Each row is one call of :func:`afm_ehd.contact_curve` with 50 indentations
(or 50 contact radii for the adhesive rows, which need no root search),
timed as the best of ``--repeat`` runs (wall clock and this process's CPU
time, which a loaded machine inflates less). "error" is the largest relative
deviation from the case's closed form where one exists (Hertz; Maugis 1992
at lambda = 1; JKR), "solves" the linear solves at trial (a, c), "modes" the
largest edge basis used. The target (issue 25) is the exact-layer row:
under 0.5 s.
"""
from __future__ import annotations

import math
import os
import sys
import time
import warnings

import numpy as np
from scipy import integrate, optimize

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _table import machine_line, print_table, table_arguments  # noqa: E402

import afm_ehd as ae  # noqa: E402

R, E = 5e-6, 10e3


def maugis(lam, A):
    def first(m):
        s = math.sqrt(m * m - 1.0)
        t = math.atan(s)
        return lam * A * A / 2 * (s + (m * m - 2) * t) + 4 * lam * lam * A / 3 * (s * t - m + 1) - 1

    m = optimize.brentq(first, 1 + 1e-15, 1e8, xtol=1e-15)
    s = math.sqrt(m * m - 1.0)
    t = math.atan(s)
    return A**3 - lam * A * A * (s + m * m * t), A * A - 4 / 3 * lam * A * s


def cases():
    probe = ae.Sphere(R)
    d = np.linspace(5e-9, 300e-9, 50)

    def hertz_error(c, estar):
        return float(np.max(np.abs(c.force / (4 / 3 * estar * math.sqrt(R) * c.indentation**1.5) - 1)))

    hs = ae.ElasticHalfSpace(E, 0.5)
    yield "half-space (Hertz)", lambda: ae.contact_curve(probe, hs, d), lambda c: hertz_error(c, E / 0.75)
    for nu in (0.45, 0.5):
        layer = ae.ElasticLayer(E, nu, 1e-6)
        yield f"exact layer L = 1 um, nu = {nu:g} (a/L <= 1.2)", lambda w=layer: ae.contact_curve(probe, w, d), None
    thin = ae.ElasticLayer(E, 0.3, 0.1e-6)
    yield "thin layer L = 0.1 um, nu = 0.3 (a/L <= 5.5)", lambda: ae.contact_curve(probe, thin, d * 0.3), None
    bi = ae.ElasticBilayer(E, 0.5, 0.5e-6, 10 * E, 0.45, 2e-6)
    yield "bilayer 0.5 um on 2 um (10x stiffer)", lambda: ae.contact_curve(probe, bi, d), None
    estar = E / 0.75
    K, W = 4 * estar / 3, 1e-4
    ua = (math.pi * W * R * R / K) ** (1 / 3)
    A = np.linspace(0.2, 3.0, 50)
    lam = 1.0
    law = ae.MaugisDugdale(W, W / (lam / 2 * (math.pi * W * K * K / R) ** (1 / 3)))

    def md_error(c):
        ref = np.array([maugis(lam, x) for x in A])
        uF, ud = math.pi * W * R, (math.pi**2 * W * W * R / K**2) ** (1 / 3)
        return float(max(np.max(np.abs(c.force / uF - ref[:, 0])), np.max(np.abs(c.indentation / ud - ref[:, 1]))))

    yield "Maugis-Dugdale lambda = 1, half-space (50 radii + pull-off)", \
        lambda: ae.contact_curve(probe, hs, contact_radii=A * ua, adhesion=law), md_error

    def jkr_error(c):
        a = c.contact_radius
        F = K * a**3 / R - np.sqrt(6 * math.pi * W * K * a**3)
        return float(np.max(np.abs(c.force - F)) / (math.pi * W * R))

    yield "JKR, half-space (50 radii + pull-off)", \
        lambda: ae.contact_curve(probe, hs, contact_radii=A * ua, adhesion=ae.JKRAdhesion(W)), jkr_error
    cone = ae.BluntedCone(1e-6, math.radians(70), 60e-6)
    r_t, cot = cone.transition_radius, 1 / math.tan(cone.half_angle)

    def sneddon_error(c):
        # Sneddon's integrals over x = sin(theta) for the cap (slope r / sqrt(R_t^2 - r^2)) and the cone (cot alpha)
        th = np.linspace(0, math.pi / 2, 20001)
        out = 0.0
        for a, F, d in zip(c.contact_radius, c.force, c.indentation):
            r = a * np.sin(th)
            fp = np.where(r < r_t, r / np.sqrt(np.maximum(1e-6**2 - r * r, 1e-300)), cot)
            d_ref = integrate.trapezoid(a * fp, th)
            F_ref = 2 * estar * a * integrate.trapezoid(np.sin(th) ** 2 * a * fp, th)
            out = max(out, abs(d / d_ref - 1), abs(F / F_ref - 1))
        return out

    yield "blunted cone R_t = 1 um, 70 deg, half-space (a/r_t <= 5)", \
        lambda: ae.contact_curve(cone, hs, d * 3), sneddon_error
    layer = ae.ElasticLayer(E, 0.5, 1e-6)
    yield "Maugis-Dugdale lambda = 1, layer L = 1 um (50 indentations)", \
        lambda: ae.contact_curve(probe, layer, np.linspace(-20e-9, 300e-9, 50), adhesion=law), None


def main():
    args = table_arguments(__doc__.splitlines()[0], repeat=3)
    print(machine_line())
    head = ["case", "wall [s]", "cpu [s]", "solves", "modes", "residual", "error"]
    rows = []
    for label, run, error in cases():
        best, cpu, curve = math.inf, math.inf, None
        for _ in range(args.repeat):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                t0, c0 = time.perf_counter(), time.process_time()
                curve = run()
                best = min(best, time.perf_counter() - t0)
                cpu = min(cpu, time.process_time() - c0)
        err = "-" if error is None else f"{error(curve):.1e}"
        rows.append([label, f"{best:.3f}", f"{cpu:.3f}", str(curve.stats.solves), str(curve.stats.modes),
                     f"{curve.stats.residual:.1e}", err])
    print_table(head, rows, args.markdown)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"load at the end: {load:.1f}")


if __name__ == "__main__":
    main()
