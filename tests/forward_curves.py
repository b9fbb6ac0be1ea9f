"""Synthetic curves from the package's own forward model (for tests and notebooks; not part of the package).

``whole_curve``: one recorded force curve through contact, approach and retract, stitched from the two
forward models that cover its parts (``afm_ehd.simulate`` out of contact, ``simulate_contact`` near and in it).
"""
import warnings

import numpy as np

R, MU = 10e-6, 1e-3


def whole_curve(E_drag, E_contact, *, noise=1e-11, F0=3e-10, XC=4e-6, top=2e-6, seam=10e-9, depth=300e-9,
                dz=2.5e-9, seed=7):
    """ONE recorded curve from the forward model: approach from 2 um, 300 nm of indentation, retract; force offset F0.

    Above ``seam`` (10 nm) the elastohydrodynamic run (:func:`afm_ehd.simulate` on the tip's trajectory, a half-space
    of ``E_drag``; approach and retract each a run: the retract starts from rest, as no quasi-steady film exists
    there), below it :func:`afm_ehd.solvers.simulate_contact` (contact on a half-space of ``E_contact``, with the
    film's drag near and in contact, 20-50 nN at this speed): neither runs the whole curve (``simulate`` ends at
    contact, ``simulate_contact``'s film is the rigid-wall one). Tip speed 5 um/s, a sample every 2.5 nm, white
    force noise; the wall's surface at tip position ``XC``; a stiff cantilever (5 N/m) turns tip into base heights.
    """
    import afm_ehd as ae
    from afm_ehd.measurements import ForceCurve
    from afm_ehd.solvers import simulate_contact

    V, k = 5e-6, 5.0
    za = seam + dz * np.arange(int(round((top - seam) / dz)), -1, -1)
    ta = (za[0] - za) / V
    m = int(round((seam + depth) / dz))
    zc = np.concatenate([seam - dz * np.arange(1, m + 1), -depth + dz * np.arange(1, m)])
    tc = ta[-1] + dz / V * np.arange(1, zc.size + 1)
    zr = za[::-1]
    tr = tc[-1] + dz / V + (zr - zr[0]) / V

    def scene(E, t, z):
        return ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.ElasticHalfSpace(E, 0.45), ae.MeasuredMotion(t, z))

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # lubrication validity at 2 um, the retract's start from rest
        fa = ae.simulate(scene(E_drag, ta, za), preset="fast").force
        fc = simulate_contact(scene(E_contact, tc, zc), preset="fast").force
        fr = ae.simulate(scene(E_drag, tr, zr), preset="fast").force
    t = np.concatenate([ta, tc, tr])
    F = np.concatenate([fa, fc, fr]) + F0 + noise * np.random.default_rng(seed).standard_normal(t.size)
    x = XC + np.concatenate([za, zc, zr])
    seg = np.concatenate([np.zeros(za.size + m, np.int8), np.full(zc.size - m + zr.size, 2, np.int8)])
    return ForceCurve({"time": t, "base_height": x - F / k, "force": F, "segment": seg},
                      {"spring_constant": k, "source_file": "one-curve"})
