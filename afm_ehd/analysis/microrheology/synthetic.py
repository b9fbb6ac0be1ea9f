r"""Synthetic modulation recordings: the linearised viscoelastic contact, for tests and benchmarks.

The package's elastohydrodynamic forward model (:func:`afm_ehd.simulate`)
describes a sphere *above* a coating; once the probe indents, the contact
is what the recording measures. :func:`synthetic_curve` makes a curve of
that case: an approach onto an elastic Hertz contact (modulus
``static_modulus``) down to the working indentation :math:`\delta_0`, a
pause, one modulation segment per frequency and a retract. During a
modulation the base moves by :math:`r(f)\,A\sin\omega t` while the
recorded height says :math:`A\sin\omega t` (piezo ratio ``piezo``), and the
cantilever balance :math:`k\hat d = k_s^*\hat\delta`,
:math:`\hat\delta = -(r\hat z + \hat d)` with the sample's contact stiffness
:math:`k_s^* = 2a_\mathrm{eff}\beta E^*(\omega)/(1-\nu^2) + i\omega b`
(correspondence principle, :mod:`afm_ehd.analysis.microrheology.contact`) gives the deflection
:math:`\hat d = -k_s^* r\hat z/(k + k_s^*)`. White noise of
``deflection_noise`` [m] (and ``height_noise``) is added. Linear in the
amplitude: the recovery of :math:`E^*(\omega)` by :func:`analyse_curve`
is then exact up to noise, which is what a statistical test needs.
"""
from __future__ import annotations

import math

import numpy as np

from ...measurements import CurveMetadata, ForceCurve
from .contact import Indenter, bottom_effect, contact_radius

__all__ = ["synthetic_curve", "contact_stiffness"]


def contact_stiffness(modulus, indenter: Indenter, indentation: float, poisson_ratio: float, frequency: float,
                      drag: float = 0.0, thickness: float | None = None, bonded: bool = True,
                      bottom_model: str = "layer", beta: float | None = None) -> complex:
    """k_s* [N/m] of the sample at ``frequency`` [Hz] (module notes); ``modulus`` a physics modulus model.
    ``beta``: the bottom-effect factor if already known."""
    w = 2.0 * math.pi * frequency
    a = contact_radius(indenter, indentation)
    if beta is None:
        beta = 1.0 if thickness is None else bottom_effect(indenter, indentation, thickness, poisson_ratio, bonded,
                                                           bottom_model)[0]
    E = complex(np.asarray(modulus.complex_modulus(w)))
    return 2.0 * a * beta * E / (1.0 - poisson_ratio ** 2) + 1j * w * drag


def synthetic_curve(modulus, indenter: Indenter, *, frequencies=(1.0, 3.0, 10.0, 30.0, 100.0, 300.0),
                    amplitude: float = 15e-9, indentation: float = 500e-9, poisson_ratio: float = 0.5,
                    spring_constant: float = 0.1, static_modulus: float | None = None, piezo=None,
                    drag: float = 0.0, thickness: float | None = None, bonded: bool = True,
                    bottom_model: str = "layer", cycles: float = 8.0, samples_per_cycle: int = 64,
                    max_rate: float = 50e3,
                    deflection_noise: float = 0.1e-9, height_noise: float = 0.0, contact_height: float = 1e-6,
                    seed=None, index: int = 0, grid_index=None) -> ForceCurve:
    """A curve with approach, pause, modulation segments (one per frequency) and retract (module notes).

    Parameters
    ----------
    modulus : KelvinVoigt, Zener, Prony or PowerLaw
        The sample's E*(omega) (:mod:`afm_ehd.physics.viscoelasticity`).
    indenter : Indenter
    frequencies : sequence of float
        Modulation frequencies [Hz].
    amplitude : float
        Recorded base-height amplitude A [m].
    indentation : float
        Working indentation delta_0 [m].
    poisson_ratio, spring_constant : float
        nu, k [N/m].
    static_modulus : float, optional
        E [Pa] of the approach's Hertz contact; default |E*| at 1 Hz.
    piezo : callable, optional
        f [Hz] -> complex r(f); default 1.
    drag : float
        b [N s/m] added to the contact stiffness.
    thickness, bonded, bottom_model
        Bottom effect, as in :func:`~.contact.stiffness_to_modulus` (default: the exact bonded layer).
    cycles, samples_per_cycle, max_rate
        Each segment lasts ``cycles`` periods sampled at ``min(samples_per_cycle f, max_rate)``
        (at least 16 per cycle).
    deflection_noise, height_noise : float
        White noise SDs [m].
    contact_height : float
        Base height z_c of first contact [m].
    seed : int or Generator, optional
    """
    rng = np.random.default_rng(seed)
    k = float(spring_constant)
    nu = float(poisson_ratio)
    E0 = float(abs(complex(np.asarray(modulus.complex_modulus(2 * math.pi * 1.0))))) if static_modulus is None \
        else float(static_modulus)
    n = indenter.hertz_exponent
    # static contact F = C delta^n, with dF/d delta = 2 a E/(1-nu^2) at every delta (C from that at delta_0)
    a0 = contact_radius(indenter, indentation)
    C = 2.0 * a0 * E0 / (1.0 - nu ** 2) * indentation / n / indentation ** n
    F0 = C * indentation ** n
    d_m = F0 / k
    z_m = contact_height - indentation - d_m
    segs, t0 = [], 0.0

    def add(code, z, d, midx):
        segs.append((code, z, d, midx))

    # approach: from 1 um above contact down to z_m, Hertz contact (tip position solved by bisection-free inversion)
    za = np.linspace(contact_height + 1e-6, z_m, 2000)
    da = np.zeros_like(za)
    inside = za < contact_height
    # solve k d = C (z_c - z - d)^n for d >= 0 by Newton from the rigid guess
    zz = za[inside]
    dd = np.minimum(contact_height - zz, d_m) * 0.5
    for _ in range(60):
        delta = np.maximum(contact_height - zz - dd, 0.0)
        g = k * dd - C * delta ** n
        dg = k + C * n * delta ** (n - 1)
        dd = dd - g / dg
    da[inside] = dd
    add(0, za, da, -1.0)
    add(1, np.full(200, z_m), np.full(200, d_m), -1.0)
    mods = []
    rate_times = []
    beta = 1.0 if thickness is None else bottom_effect(indenter, indentation, thickness, nu, bonded, bottom_model)[0]
    for i, f in enumerate(frequencies):
        rate = max(min(samples_per_cycle * f, max_rate), 16 * f)
        m = int(round(cycles * rate / f))
        t = np.arange(m) / rate
        r = complex(piezo(f)) if piezo is not None else 1.0
        ks = contact_stiffness(modulus, indenter, indentation, nu, f, drag, thickness, bonded, bottom_model, beta)
        zhat = -1j * amplitude  # A sin(w t) = Re(-i A e^{i w t})
        dhat = -ks * r * zhat / (k + ks)
        ph = np.exp(2j * math.pi * f * t)
        z = z_m + np.real(zhat * ph) + rng.normal(0.0, height_noise, m) if height_noise > 0 else \
            z_m + np.real(zhat * ph)
        d = d_m + np.real(dhat * ph) + rng.normal(0.0, deflection_noise, m)
        start = sum(s[1].size for s in segs)
        mods.append({"index": i, "segment": len(segs), "frequency": float(f), "amplitude": float(amplitude),
                     "start_phase": 0.0, "duration": m / rate, "num_points": m, "start": start, "stop": start + m})
        add(3, z, d, float(i))
        rate_times.append((len(segs) - 1, rate))
    zr = za[::-1]
    add(2, zr, da[::-1], -1.0)
    dt = {j: 1.0 / r for j, r in rate_times}
    times = []
    for j, s in enumerate(segs):
        step = dt.get(j, 1e-4)
        times.append(t0 + step * np.arange(s[1].size))
        t0 += step * s[1].size
    cols = {"segment": np.concatenate([np.full(s[1].size, s[0], dtype=np.int8) for s in segs]),
            "time": np.concatenate(times),
            "base_height": np.concatenate([s[1] for s in segs]),
            "deflection": np.concatenate([s[2] for s in segs])}
    cols["force"] = k * cols["deflection"]
    cols["modulation_index"] = np.concatenate([np.full(s[1].size, s[3]) for s in segs])
    meta = CurveMetadata(spring_constant=k, probe_radius=indenter.radius, index=index, grid_index=grid_index,
                         extra={"modulation": mods, "truth": {"contact_height": contact_height,
                                                              "indentation": indentation, "baseline": 0.0}})
    return ForceCurve(cols, meta)
