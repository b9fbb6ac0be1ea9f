"""Independent synthetic force curves for testing the force-curve analysis (not part of the package).

Model, written from scratch (nothing imported from afm_ehd except the
ForceCurve container the output is packed into):

* rigid sphere (radius R) on a massless cantilever (spring k) whose base
  follows a prescribed ramp Z(t): approach, then retract;
* force balance ``k d = F_hd + F_s(D) + F_core(D)`` with the gap
  ``D = Z - Z_c + d``, rigid Reynolds drag ``F_hd = -6 pi mu R^2 (dD/dt) / D``
  (with a Navier slip length ``slip`` on one or both surfaces: times
  Vinogradova's closed-form factor, written out here, see :func:`slip_factor`);
* closed-form DLVO: ``F_s = -A R / (6 D^2) + 2 pi R lambda P0 exp(-D / lambda)``,
  ``P0 = 64 c0 kT tanh^2(e psi / 4 kT)``, ``c0 = eps kT / (2 e^2 lambda^2)``;
* a stiff hard core (``k_core`` [N/m]) at ``D < D_core`` that makes the
  constant-compliance region;
* solved as the stiff ODE ``dd/dt = (F_s + F_core - k d) D / (6 pi mu R^2) - dZ/dt``
  with scipy's Radau at rtol 1e-10;
* then measured: white plus AR(1) (coloured) deflection noise, a baseline
  tilt common to both segments (virtual deflection), an offset and a
  cantilever-body drag offset of opposite sign on approach and retract, and
  the deflection recorded in volts.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.integrate import solve_ivp

KB = 1.380649e-23
E = 1.602176634e-19
EPS0 = 8.8541878128e-12


@dataclass(frozen=True)
class Truth:
    radius: float = 2.5e-6
    spring_constant: float = 0.1
    viscosity: float = 1e-3
    speed: float = 5e-6
    hamaker: float = 1e-20
    potential: float = 0.04
    debye_length: float = 10e-9
    temperature: float = 298.15
    permittivity: float = 78.5
    core: float = 1e-9          # hard-core separation D_core [m]
    core_stiffness: float = 1e3  # [N/m]
    far: float = 400e-9         # base travel above contact [m]
    push: float = 40e-9         # base travel below contact [m]
    rate: float = 50e3          # sampling rate [Hz]
    sensitivity: float = 50e-9  # [m/V]
    slip: float = 0.0           # Navier slip length b [m] (0: no slip, the drag path is then the plain one)
    slip_surfaces: int = 2      # 2: b on probe and wall; 1: on one of them

    def static_force(self, D):
        """Closed-form DLVO force [N] at true gap D [m]."""
        D = np.asarray(D, dtype=float)
        kT = KB * self.temperature
        c0 = self.permittivity * EPS0 * kT / (2 * E ** 2 * self.debye_length ** 2)
        p0 = 64 * c0 * kT * math.tanh(E * self.potential / (4 * kT)) ** 2
        return (-self.hamaker * self.radius / (6 * D ** 2)
                + 2 * math.pi * self.radius * self.debye_length * p0 * np.exp(-D / self.debye_length))


def slip_factor(D, b, surfaces):
    """Vinogradova's drag factor f*: (D/3b)[(1 + D/6b) ln(1 + 6b/D) - 1] (two surfaces) or
    (1/4){1 + (3D/2b)[(1 + D/4b) ln(1 + 4b/D) - 1]} (one surface). For b ~ D (no small-b series)."""
    if surfaces == 2:
        return (D / (3 * b)) * ((1 + D / (6 * b)) * math.log1p(6 * b / D) - 1)
    return 0.25 * (1 + (3 * D / (2 * b)) * ((1 + D / (4 * b)) * math.log1p(4 * b / D) - 1))


@lru_cache(maxsize=8)
def clean_curve(truth: Truth):
    """Noise-free (t, Z, d, segment) of approach + retract; Z_c = 0."""
    R, k, mu = truth.radius, truth.spring_constant, truth.viscosity
    c = 6 * math.pi * mu * R ** 2
    kT = KB * truth.temperature
    c0 = truth.permittivity * EPS0 * kT / (2 * E ** 2 * truth.debye_length ** 2)
    fe = 2 * math.pi * R * truth.debye_length * 64 * c0 * kT * math.tanh(E * truth.potential / (4 * kT)) ** 2
    lam, A = truth.debye_length, truth.hamaker

    def total(D):
        f = -A * R / (6 * D ** 2) + fe * math.exp(-D / lam)
        df = A * R / (3 * D ** 3) - fe / lam * math.exp(-D / lam)
        if D < truth.core:
            f += truth.core_stiffness * (truth.core - D)
            df -= truth.core_stiffness
        return f, df

    T = (truth.far + truth.push) / truth.speed
    n = int(round(T * truth.rate))
    ts = np.arange(n) / truth.rate
    out_t, out_z, out_d, out_s = [], [], [], []
    d = None
    for seg, sign, z0 in ((0, -1.0, truth.far), (2, 1.0, -truth.push)):
        zdot = sign * truth.speed

        def rhs(t, y):
            D = z0 + zdot * t + y[0]
            f, _ = total(D)
            if truth.slip > 0:
                return [(f - k * y[0]) * D / (c * slip_factor(D, truth.slip, truth.slip_surfaces)) - zdot]
            return [(f - k * y[0]) * D / c - zdot]

        def jac(t, y):
            D = z0 + zdot * t + y[0]
            f, df = total(D)
            return [[((df - k) * D + (f - k * y[0])) / c]]

        if d is None:
            D0 = z0
            drag0 = c * truth.speed / D0 * (slip_factor(D0, truth.slip, truth.slip_surfaces) if truth.slip > 0 else 1)
            d = (total(D0)[0] + drag0) / k
        sol = solve_ivp(rhs, (0.0, ts[-1]), [d], method="Radau", jac=jac if truth.slip == 0 else None, t_eval=ts,
                        rtol=1e-10, atol=1e-16, max_step=10.0 / truth.rate)
        assert sol.success, sol.message
        out_t.append(ts + (0.0 if seg == 0 else n / truth.rate))
        out_z.append(z0 + zdot * ts)
        out_d.append(sol.y[0])
        out_s.append(np.full(n, seg))
        d = sol.y[0][-1]
    return tuple(np.concatenate(a) for a in (out_t, out_z, out_d, out_s))


def ar1(rng, n, sigma, rho):
    """Stationary AR(1) noise with standard deviation sigma and lag-1 correlation rho."""
    e = rng.normal(0.0, sigma * math.sqrt(1 - rho ** 2), n)
    x = np.empty(n)
    x[0] = rng.normal(0.0, sigma)
    for i in range(1, n):
        x[i] = rho * x[i - 1] + e[i]
    return x


def noisy_curve(truth: Truth = Truth(), seed: int = 0, white: float = 0.05e-9, coloured: float = 0.05e-9,
                rho: float = 0.9, tilt: float = 0.02, offset: float = 5e-9, body_drag: float = 0.3e-9,
                z_offset: float = 3.7e-6):
    """A measured-looking ForceCurve and the true contact base height.

    Returns
    -------
    curve : afm_ehd.measurements.ForceCurve
        Raw ``time``, ``base_height``, ``deflection_voltage``, ``segment``.
    z_contact : float
        The base height at which the undeflected tip touches the hard core [m].
    """
    from afm_ehd.measurements import ForceCurve

    t, z, d, seg = clean_curve(truth)
    rng = np.random.default_rng(seed)
    noise = rng.normal(0.0, white, t.size) + ar1(rng, t.size, coloured, rho)
    base = offset + tilt * (z - truth.far) + np.where(seg == 0, body_drag, -body_drag)
    meas = d + base + noise
    curve = ForceCurve({"time": t, "base_height": z + z_offset, "deflection_voltage": meas / truth.sensitivity,
                        "segment": seg},
                       {"spring_constant": truth.spring_constant, "sensitivity": truth.sensitivity,
                        "probe_radius": truth.radius, "medium": "1 mM NaCl (synthetic)",
                        "temperature": truth.temperature, "source_file": f"synthetic-{seed}"})
    return curve, z_offset
