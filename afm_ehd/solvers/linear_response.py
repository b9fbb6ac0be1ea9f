"""Small-amplitude oscillation in the frequency domain: the complex stiffness G*(D, omega).

For ``Z(t) = D + Re(dZ e^{i omega t})`` with ``|dZ| << D`` the problem is
linear about the static state (the wall deformed by the surface forces at
rest, no flow). With ``S = diag(p_sf'(h_s))`` and the deflection operator
``K``, the perturbations obey

    i omega M dh + A(h_s) dp_hd = 0                 (Reynolds, Galerkin form)
    dh = dZ 1 + dw,   dw = K (dp_hd + S dh)          (wall)

so ``dh = T (dZ 1 + K dp_hd)`` with ``T = (I - K S)^-1`` and one complex
linear solve per (gap, frequency) gives ``dp_hd``. The force is
``dF = sum W (dp_hd + S dh)`` plus the closed-form rigid far field beyond
``r_max`` (``-6 pi mu R^2 i omega dZ / h(r_max)``), and

    F = -(G' + i G'') dZ e^{i omega t}

so a rigid wall gives ``G' = 0`` and ``G'' = 6 pi mu R^2 omega / D``;
repulsive surface forces add to ``G'``, attractive ones subtract. With Navier
slip the mobility in ``A`` and the closed-form outer pressure and far field
carry the slip factors of :mod:`afm_ehd.physics.slip` (the static state has
no flow, so slip changes nothing else), and the rigid-wall ``G''`` gains
Vinogradova's factor ``f*(D)``.
"""
from __future__ import annotations

import copy
import math
import time
import typing
import warnings

import numpy as np
import pandas as pd
from scipy import optimize
from scipy.linalg import lapack as _lapack

from ..physics._checks import shown as _shown
from ..physics import _checks
from ..physics import slip as slip_law
from ..physics.surface_forces import validate_surface_forces
from ..scene.scene import LUBRICATION_LIMIT, WOMERSLEY_LIMIT, ModelValidityWarning, check_magnitudes
from ..scene.bodies import PROBES, Fluid, Sphere
from ..scene.slip import Slip, active_slip
from ..scene.walls import WALLS, RigidWall
from ._setup import discretise, reject_unbounded_laws, serial_blas
from .accuracy import controls, limited
from .errors import ConvergenceError, OutsideModelError
from .linear_far_field import far_field_terms
from .linear_viscoelastic import solve_group_viscoelastic
from .static import static_states, surface_pressure_derivative

__all__ = ["linear_response", "linear_response_on", "rigid_loss_stiffness", "characteristic_distance", "master_curves",
           "weak_coupling_storage", "weak_coupling_stiffness", "weak_coupling_distance"]


def _check_components(probe, fluid, wall=None):
    if not isinstance(probe, tuple(PROBES.values())):
        raise TypeError(f"probe must be a Sphere or BluntedCone, got {type(probe).__name__}")
    if not isinstance(fluid, Fluid):
        raise TypeError(f"fluid must be a Fluid, got {type(fluid).__name__}")
    if wall is not None and not isinstance(wall, tuple(WALLS.values())):
        raise TypeError("wall must be a RigidWall, ElasticHalfSpace, ElasticLayer or ElasticBilayer, "
                        f"got {type(wall).__name__}")


def _gap_frequency(gap, frequency):
    return (_checks.finite_array("gap", gap, positive_values=True),
            _checks.finite_array("frequency", frequency, positive_values=True))


def rigid_loss_stiffness(probe, fluid, gap, frequency, slip=None):
    """``G''_rigid = 6 pi mu R^2 omega / D`` [N/m] (Reynolds' damping of a sphere at a rigid wall).

    With ``slip`` (a :class:`~afm_ehd.scene.slip.Slip`) it is multiplied by
    Vinogradova's factor ``f*(D)`` (:func:`afm_ehd.physics.slip.drag_factor`).
    """
    _check_components(probe, fluid)
    slip = _checked_slip(slip)
    gap, frequency = _gap_frequency(gap, frequency)
    g = 6.0 * math.pi * fluid.viscosity * probe.radius**2 * 2.0 * math.pi * np.asarray(frequency) / np.asarray(gap)
    if slip is None:
        return g
    return g * slip_law.drag_factor(np.asarray(gap), *slip.lengths)


def _checked_slip(slip):
    """The active Slip or None (zero lengths: the no-slip path); TypeError for anything else."""
    if slip is not None and not isinstance(slip, Slip):
        raise TypeError(f"slip must be a Slip or None, got {type(slip).__name__} {_checks.shown(slip)}")
    return active_slip(slip)


def weak_coupling_storage(probe, fluid, wall, gap, frequency):
    """First-order (in compliance) storage stiffness G' [N/m], no surface forces.

    From the reciprocal theorem, ``G'_1 = 2 pi omega^2 int C(k) p~_u(k)^2 k dk`` with
    ``p_u = -3 mu R / h^2`` the rigid pressure per unit apex velocity. Closed forms:

    * half-space: ``G' = (27 pi^3 / 2^(7/2)) omega^2 mu^2 R^(7/2) / (E* D^(5/2))``
    * thin compressible layer (Winkler, ``C0 = L / (lambda + 2G)``): ``G' = 6 pi C0 omega^2 mu^2 R^3 / D^3``
    * thin incompressible layer: ``G' = 2.4 pi omega^2 mu^2 R^2 L^3 / (G D^4)``

    For a general layer the Hankel integral is evaluated numerically.
    """
    _check_components(probe, fluid, wall)
    if wall.is_viscoelastic:
        return weak_coupling_stiffness(probe, fluid, wall, gap, frequency).real
    gap, frequency = _gap_frequency(gap, frequency)
    mu, R = fluid.viscosity, probe.radius
    omega = 2.0 * math.pi * np.asarray(frequency, dtype=float)
    D = np.asarray(gap, dtype=float)
    if isinstance(wall, RigidWall):
        return np.zeros(np.broadcast(D, omega).shape)
    if wall.thickness is None:
        return 27.0 * math.pi**3 / 2.0**3.5 * omega**2 * mu**2 * R**3.5 / (wall.plane_strain_modulus * D**2.5)
    from scipy import special

    # int_0^80 C(x/c) x^3 K1(x)^2 dx on one fixed rule for every gap, with one vectorised compliance
    # call (quad took 500 scalar calls per gap): composite Gauss-Legendre in u = ln x, where the
    # integrand (~x^2 at small x, with the x^3 ln x of K1, and e^-2x at large x) is smooth; the
    # layer's own scale enters as a step of C at x ~ c / L, resolved by the panels (one per 0.2 in
    # u). Agrees with adaptive quad at 1e-11 to < 1e-12 (tests/test_linear_response.py).
    u, wu = _LOG_RULE
    x = np.exp(u)
    kernel = wu * x ** 4 * special.k1(x) ** 2
    c = np.sqrt(2.0 * R * D.ravel())
    comp = np.asarray(wall.compliance((x[None, :] / c[:, None]).ravel()), dtype=float).reshape(c.size, x.size)
    vals = (2.0 * math.pi * (6.0 * mu * R**3 / c) ** 2 * (comp @ kernel) / c**4).reshape(D.shape)
    return omega**2 * vals


def weak_coupling_stiffness(probe, fluid, wall, gap, frequency):
    """First-order (in compliance) change of the complex stiffness, ``G*_1 = G'_1 + i G''_1`` [N/m].

    For an elastic wall this is the real :func:`weak_coupling_storage`. A
    viscoelastic wall (correspondence principle) has the compliance of its
    reference modulus ``E_ref`` times ``E_ref / E*(omega)``, and the first-order
    term is linear in the compliance, so ``G*_1 = G'_1(E_ref) E_ref / E*(omega)``:
    the wall's loss (``E'' > 0``) lowers ``G''`` below the rigid value
    ``6 pi mu R^2 omega / D`` by ``G'_1(E_ref) E_ref E'' / |E*|^2``. No surface forces.
    """
    _check_components(probe, fluid, wall)
    if not wall.is_viscoelastic:
        return np.asarray(weak_coupling_storage(probe, fluid, wall, gap, frequency), dtype=complex)
    gap, frequency = _gap_frequency(gap, frequency)
    E_ref = wall.youngs_modulus
    elastic = weak_coupling_storage(probe, fluid, wall.at_modulus(E_ref), gap, frequency)
    return elastic * (E_ref / wall.modulus.complex_modulus(2.0 * math.pi * np.asarray(frequency, dtype=float)))


def _log_rule(lo=1e-9, hi=80.0, panel=0.2, points=12):
    """Composite Gauss-Legendre nodes and weights in u = ln x on [lo, hi]."""
    g, gw = np.polynomial.legendre.leggauss(points)
    edges = np.linspace(math.log(lo), math.log(hi), int(math.ceil(math.log(hi / lo) / panel)) + 1)
    a, b = edges[:-1, None], edges[1:, None]
    return (0.5 * (b - a) * g + 0.5 * (a + b)).ravel(), np.broadcast_to(0.5 * (b - a) * gw, (a.size, points)).ravel()


_LOG_RULE = _log_rule()


def weak_coupling_distance(probe, fluid, wall, frequency) -> float:
    """Gap [m] where the first-order storage :func:`weak_coupling_storage` equals ``G''_rigid``.

    An estimate of the characteristic distance D_c from the weak-coupling
    side (exact D_c: :func:`characteristic_distance`); 0 for a rigid wall.
    Used to size grids: below D_c elasticity spreads the pressure out to
    ``r ~ sqrt(2 R D_c)``.
    """
    _check_components(probe, fluid, wall)
    frequency = _checks.positive("frequency", frequency, "Hz")
    if isinstance(wall, RigidWall):
        return 0.0
    if wall.is_viscoelastic:  # sized by the modulus magnitude at this frequency
        wall = wall.at_frequency(frequency)
    omega = 2.0 * math.pi * frequency
    mu, R = fluid.viscosity, probe.radius
    if wall.thickness is None:
        # (27 pi^3 / 2^3.5) omega^2 mu^2 R^3.5 / (E* D^2.5) = 6 pi mu R^2 omega / D
        return (27.0 * math.pi**2 / (6.0 * 2.0**3.5) * omega * mu * R**1.5 / wall.plane_strain_modulus) ** (2.0 / 3.0)

    def excess(logd):
        d = math.exp(logd)
        return math.log(float(weak_coupling_storage(probe, fluid, wall, d, frequency))
                        / float(rigid_loss_stiffness(probe, fluid, d, frequency)))

    lo, hi = math.log(1e-14), math.log(1.0)
    if excess(lo) <= 0.0:
        return 0.0
    if excess(hi) >= 0.0:
        return 1.0
    return math.exp(optimize.brentq(excess, lo, hi, xtol=1e-3))


def _validated_axis(name, values, unit):
    arr = _checks.finite_array(name, values, positive_values=True)
    if arr.ndim > 1:
        raise ValueError(f"{name} must be a scalar or 1-D array [{unit}], got shape {arr.shape}")
    arr = np.atleast_1d(arr)
    uniq, counts = np.unique(arr, return_counts=True)
    if np.any(counts > 1):
        raise ValueError(f"{name} must not repeat values, got {_shown(float(uniq[counts > 1][0]))} {unit} more than once")
    return arr


def linear_response(probe: Sphere, fluid: Fluid, wall, gaps, frequencies, surface_forces=(), *,
                    preset: str = "default", tolerance: float | None = None, resolution=None,
                    domain: float | None = None, on_snap_in: str = "raise", slip=None) -> pd.DataFrame:
    """Complex stiffness of a small-amplitude oscillation, one row per (gap, frequency).

    Parameters
    ----------
    probe, fluid, wall
        Scene components (see :class:`afm_ehd.Scene`).
    gaps : array_like
        Mean apex heights D [m], > 0.
    frequencies : array_like
        Oscillation frequencies f [Hz], > 0.
    surface_forces : sequence of surface-force laws
        DLVO laws; the wall is first deformed statically by them.
    preset : {"fast", "default", "accurate"}
        Named tolerance: 1e-2, 1e-3, 1e-5.
    tolerance : float, optional
        Relative error asked for on G', G'' (over |G*|), in [1e-6, 0.1];
        overrides ``preset``. Grid and domain follow from it (see
        :func:`afm_ehd.solvers.accuracy.controls`); measured errors and
        costs are in docs/convergence.md.
    resolution : str or mapping, optional
        Expert override: grid preset (``"fast"``, ``"default"``,
        ``"accurate"``, ``"reference"``) or grid options ``order``,
        ``core_panel``, ``growth`` (see :func:`afm_ehd.scene.walls.grid_options`).
    domain : float, optional
        Expert override: outer grid radius as a multiple of the default (0.1-100).
    on_snap_in : {"raise", "drop"}
        What to do at gaps with no stable static equilibrium: raise
        :class:`SnapInError` (carrying the rows computed so far as
        ``partial``) or drop those gaps (listed in ``df.attrs["snap_in_gaps"]``).
    slip : Slip, optional
        Navier slip lengths at the probe and the wall (default None: no slip).
        ``G_loss_rigid`` is then the rigid-wall value with the same slip.

    Returns
    -------
    pandas.DataFrame
        Columns ``gap`` [m], ``frequency`` [Hz], ``G_storage``, ``G_loss``
        [N/m], ``G_loss_rigid`` [N/m], ``deflection_amplitude`` [-] and
        ``deflection_phase`` [rad] (axis deflection per unit oscillation
        amplitude, ``dw(0) / dZ``), ``static_force`` [N] and
        ``static_deflection`` [m] (axis). ``df.attrs`` records the grid
        size and deflection method of each group of gaps (gaps within a
        factor 4 share a grid), set-up and total wall time [s], the gaps
        dropped for snap-in, and the promised ``tolerance`` (nan with
        overrides).
        Convention: ``F = -(G' + i G'') dZ e^{i omega t}``.
    """
    with serial_blas():
        return _linear_response(probe, fluid, wall, gaps, frequencies, surface_forces,
                                controls=controls(preset, tolerance, resolution=resolution, domain=domain),
                                on_snap_in=on_snap_in, slip=slip)


def _linear_response(probe, fluid, wall, gaps, frequencies, surface_forces, *, controls, on_snap_in, slip=None):
    _check_components(probe, fluid, wall)
    slip = _checked_slip(slip)
    if on_snap_in not in ("raise", "drop"):
        raise ValueError(f"on_snap_in must be 'raise' or 'drop', got {_checks.shown(on_snap_in)}")
    gaps = _validated_axis("gaps", gaps, "m")
    freqs = _validated_axis("frequencies", frequencies, "Hz")
    forces = validate_surface_forces(surface_forces)
    check_magnitudes(probe, fluid, wall, float(gaps.min()), float(gaps.max()),
                     2.0 * math.pi * float(freqs.max()) * float(gaps.min()), forces,
                     where="linear_response", speed_label="omega_max * D_min")
    reject_unbounded_laws(forces)
    _warn_validity(probe, fluid, gaps, freqs)
    controls = limited(controls, wall, math.sqrt(2.0 * probe.radius * float(gaps.min())))
    t0 = time.perf_counter()
    # a soft wall spreads the pressure out to where the local gap reaches D_c
    d_c = weak_coupling_distance(probe, fluid, wall, float(freqs.max()))
    if wall.is_viscoelastic:  # |E*| varies with frequency: the softest-coupled frequency sets the reach
        d_c = max(weak_coupling_distance(probe, fluid, wall, float(f)) for f in freqs)
    rows, snap, info = [], [], {"grid_nodes": [], "deflection_method": [], "setup_seconds": 0.0,
                                "tolerance": controls.tolerance}
    prev = None  # (grid, static deflection) of the last solved gap, for continuation
    # one grid per group of gaps within a factor GAP_GROUP_RATIO: keeps every grid
    # matched to its gaps (a single grid over decades of gap costs more than it saves)
    ordered = np.sort(gaps)[::-1]
    groups, start = [], 0
    for i in range(1, ordered.size + 1):
        if i == ordered.size or ordered[start] / ordered[i] > GAP_GROUP_RATIO:
            groups.append(ordered[start:i])
            start = i
    for group in groups:
        ts = time.perf_counter()
        disc = discretise(probe, fluid, wall, float(group.min()), max(float(group.max()), d_c),
                          controls.resolution, controls.domain, slip, surface_forces=forces)
        info["setup_seconds"] += time.perf_counter() - ts
        info["grid_nodes"].append(int(disc.grid.size))
        info["deflection_method"].append(disc.deflection.method)
        prev = _solve_group(disc, probe, fluid, wall, group, freqs, forces, rows, snap, on_snap_in, prev,
                            lambda: _frame(rows, info, t0, snap), slip)
    return _frame(rows, info, t0, snap)


def linear_response_on(discretisation, probe: Sphere, fluid: Fluid, wall, gaps, frequencies, surface_forces=(), *,
                       on_snap_in: str = "raise", frame: bool = True, slip=None, keep: list | None = None):
    """:func:`linear_response` on a discretisation the caller built (and may reuse).

    For loops that re-run the model (fits): no grid sizing, no operator
    build, no validity warnings -- only the static solve and one complex
    linear solve per (gap, frequency) on ``discretisation``. BLAS threading
    is the caller's: wrap a loop of calls in
    :func:`afm_ehd.solvers._setup.serial_blas` once. The caller
    answers for the discretisation matching the scene: its grid must resolve
    ``sqrt(2 R min(gaps))`` and reach the far field of the largest gap and of
    the characteristic distance (what :func:`linear_response` sizes), and
    its deflection operator must be the wall's (an operator built at modulus
    ``E0`` serves any ``E`` at the same ``nu`` and ``L`` as
    ``op.scaled(E0 / E)``: the compliance is exactly proportional to 1/E).

    Parameters
    ----------
    discretisation : afm_ehd.solvers._setup.Discretisation
        Grid, Reynolds matrices (built for ``fluid.viscosity`` and ``slip``) and deflection operator.
    probe, fluid, wall, gaps, frequencies, surface_forces, on_snap_in, slip
        As in :func:`linear_response`; ``probe.radius``, ``fluid.viscosity``
        and the slip lengths must be those of the discretisation.
    frame : bool
        False returns only ``(G_storage, G_loss)`` arrays [N/m] in the
        frame's row order (gap-major, both ascending), skipping the
        DataFrame (~5 ms a call) for tight loops.
    keep : list, optional
        Without surface forces and slip (an elastic wall): receives one
        :class:`GapSystem` per gap -- the LU factors of the gap's complex
        systems and their solution -- for
        :func:`~afm_ehd.solvers.linear_response_tangent.linear_response_tangent_on`'s
        ``systems``, so that the derivatives at the same point need no
        factorisation of their own. The same numbers as without it (LAPACK's
        ``getrf`` + ``getrs``, the two halves of the ``gesv`` numpy's solve calls).

    Returns
    -------
    pandas.DataFrame or (numpy.ndarray, numpy.ndarray)
        As :func:`linear_response` (``attrs["tolerance"]`` is nan: nothing is promised).
    """
    _check_components(probe, fluid, wall)
    if on_snap_in not in ("raise", "drop"):
        raise ValueError(f"on_snap_in must be 'raise' or 'drop', got {on_snap_in!r}")
    if discretisation.radius != probe.radius:
        raise ValueError(f"discretisation was built for radius {discretisation.radius!r} m, probe has {probe.radius!r} m")
    built_for = discretisation.probe
    if (not probe.is_paraboloid) if built_for is None else built_for != probe:
        raise ValueError(f"discretisation was built for the probe {built_for or Sphere(discretisation.radius)!r}, "
                         f"got {probe!r}")
    if discretisation.reynolds.viscosity != fluid.viscosity:
        raise ValueError(f"discretisation was built for viscosity {discretisation.reynolds.viscosity!r} Pa s, "
                         f"fluid has {fluid.viscosity!r} Pa s")
    slip = _checked_slip(slip)
    if discretisation.reynolds.slip != (slip.lengths if slip is not None else None):
        raise ValueError(f"discretisation was built for slip lengths {discretisation.reynolds.slip!r} m, "
                         f"the call asks for {slip!r}")
    gaps = _validated_axis("gaps", gaps, "m")
    freqs = _validated_axis("frequencies", frequencies, "Hz")
    forces = validate_surface_forces(surface_forces)
    t0 = time.perf_counter()
    rows, snap = [], []
    info = {"grid_nodes": [int(discretisation.grid.size)],
            "deflection_method": [discretisation.deflection.method], "setup_seconds": 0.0, "tolerance": math.nan}
    # no serial_blas() here: entering it costs ~10 ms, so loops enter it once around all their calls
    if keep is not None and (forces or slip is not None or wall.is_viscoelastic):
        raise ValueError("keep= is for an elastic wall without surface forces or slip (what the tangent differentiates)")
    _solve_group(discretisation, probe, fluid, wall, np.sort(gaps)[::-1], freqs, forces, rows, snap, on_snap_in,
                 None, lambda: _frame(rows, info, t0, snap), slip, keep)
    if frame or snap:
        return _frame(rows, info, t0, snap)
    arr = np.array([r[:4] for r in rows], dtype=float)
    arr = arr[np.lexsort((arr[:, 1], arr[:, 0]))]
    if not np.all(np.isfinite(arr)):
        return _frame(rows, info, t0, snap)  # raises ConvergenceError naming the gap
    return arr[:, 2], arr[:, 3]


#: Gaps within this ratio share one grid in :func:`linear_response`.
GAP_GROUP_RATIO = 4.0


class GapSystem(typing.NamedTuple):
    """One gap's factorised linear-response systems (``linear_response_on(..., keep=)``), no surface forces.

    ``gap`` [m] the apex gap, ``frequencies`` [Hz] (ascending), ``h`` [m] the
    static gap on the grid, ``A`` the Reynolds stiffness matrix at ``h``,
    ``lu`` the ``(LU, pivots)`` of each frequency's equilibrated free-node
    matrix ``diag(d) (i omega M K + A)_ff diag(d)``, ``d`` the
    equilibration (one row per frequency) and ``dp`` the pressure
    perturbation per unit amplitude, all nodes (one row per frequency).
    """
    gap: float
    frequencies: np.ndarray
    h: np.ndarray
    A: np.ndarray
    lu: tuple
    d: np.ndarray
    dp: np.ndarray


def _factor(a):
    """LAPACK's LU factors ``(lu, pivots)`` of the complex matrix ``a``; LinAlgError if singular (as numpy's solve)."""
    lu, piv, info = _lapack.zgetrf(a)
    if info != 0:
        raise np.linalg.LinAlgError("Singular matrix")
    return lu, piv


def _solve_group(disc, probe, fluid, wall, group, freqs, forces, rows, snap, on_snap_in, prev, partial, slip=None,
                 keep=None):
    if wall.is_viscoelastic:
        return solve_group_viscoelastic(disc, probe, fluid, wall, group, freqs, forces, rows, snap, on_snap_in,
                                        prev, partial, slip)
    g, K, W, R, mu = disc.grid, disc.K, disc.area_weights, probe.radius, fluid.viscosity
    N = g.size
    ones = np.ones(N)
    M = disc.reynolds.mass
    rigid = isinstance(wall, RigidWall)
    omegas = 2.0 * math.pi * freqs
    # without surface forces T = I, so M K is the same for every gap
    MK = M @ K if not rigid else np.zeros((N, N))
    m_ones = M @ ones
    # G''_rigid * D without rigid_loss_stiffness' checks on every gap (the same operations in the same order);
    # with slip the law's factor depends on the gap, so that path calls it
    rigid_times_gap = 6.0 * math.pi * mu * R**2 * 2.0 * math.pi * np.asarray(freqs) if slip is None else None
    prev_w = None
    for D, eq in static_states(disc, K, group, forces, prev, on_snap_in, snap, partial):
        prev_w = eq.deflection
        h = eq.gap
        A = disc.reynolds.stiffness(h)
        if forces and not rigid:
            S = surface_pressure_derivative(forces, h)
            T = np.linalg.inv(np.eye(N) - K * S[None, :])
            TK, T1 = T @ K, T @ ones
            B, m1 = M @ TK, M @ T1
        else:
            S = surface_pressure_derivative(forces, h) if forces else np.zeros(N)
            TK, T1, B, m1 = K, ones, MK, m_ones
        static_force, tail_sf, dp_b, tail_visc = far_field_terms(disc, R, mu, forces, h, omegas, slip)
        Aff, Afb = A[:-1, :-1], A[:-1, -1]
        Bff, Bfb = B[:-1, :-1], B[:-1, -1]
        iw = 1j * omegas[:, None, None]
        lhs = iw * Bff[None] + Aff[None]
        rhs = -(1j * omegas)[:, None] * m1[None, :-1] - (iw[:, :, 0] * Bfb[None] + Afb[None]) * dp_b[:, None]
        # symmetric diagonal equilibration: rows span many decades of r h^3
        d = 1.0 / np.sqrt(np.abs(np.diagonal(lhs, axis1=1, axis2=2)))
        # numpy's batched solve: scipy's (1.17) also estimates each matrix's condition number, 3.5x the time
        # of the solve itself at N = 60 (the fit's grid), half of a G* fit evaluation
        scaled = lhs * d[:, :, None] * d[:, None, :]
        if keep is None:
            sol = np.linalg.solve(scaled, (rhs * d)[..., None])[..., 0]
        else:  # gesv's two halves, keeping the factors for the tangent (bitwise the same solution)
            lu = tuple(_factor(a) for a in scaled)
            sol = np.array([_lapack.zgetrs(f, p, b)[0] for (f, p), b in zip(lu, rhs * d)])
        dp = np.empty((omegas.size, N), dtype=complex)
        dp[:, :-1] = sol * d
        dp[:, -1] = dp_b
        if keep is not None:
            keep.append(GapSystem(float(D), np.asarray(freqs, dtype=float), h, A, lu, d, dp))
        dh = T1[None, :] + dp @ TK.T
        dF = (dp + S[None, :] * dh) @ W + tail_visc + tail_sf
        dw0 = dh[:, 0] - 1.0
        g_rigid = (rigid_times_gap / np.asarray(D) if rigid_times_gap is not None
                   else rigid_loss_stiffness(probe, fluid, D, freqs, slip))
        for j, f in enumerate(freqs):
            rows.append((float(D), float(f), -dF[j].real, -dF[j].imag, float(g_rigid[j]), abs(dw0[j]),
                         float(np.angle(dw0[j])) if dw0[j] != 0 else 0.0, static_force, float(eq.deflection[0])))
    return (g, prev_w) if prev_w is not None else prev


def _warn_validity(probe, fluid, gaps, freqs):
    # stacklevel 4: here, _linear_response, linear_response, the caller's line
    eps = float(np.max(gaps)) / probe.radius
    if eps > LUBRICATION_LIMIT:
        warnings.warn(f"largest gap / radius = {eps:.3g} > {LUBRICATION_LIMIT}: the lubrication (small-gap) "
                      "approximation is doubtful", ModelValidityWarning, stacklevel=4)
    wo = fluid.density * 2.0 * math.pi * float(np.max(freqs)) * float(np.max(gaps)) ** 2 / fluid.viscosity
    if wo > WOMERSLEY_LIMIT:
        warnings.warn(f"Womersley number rho omega D^2 / mu = {wo:.3g} > {WOMERSLEY_LIMIT}: liquid inertia is not "
                      "negligible", ModelValidityWarning, stacklevel=4)




_COLUMNS = ["gap", "frequency", "G_storage", "G_loss", "G_loss_rigid", "deflection_amplitude",
            "deflection_phase", "static_force", "static_deflection"]


def _frame(rows, info, t0, snap):
    df = pd.DataFrame(rows, columns=_COLUMNS).sort_values(["gap", "frequency"], ignore_index=True)
    values = df[_COLUMNS].to_numpy(dtype=float)
    if not np.all(np.isfinite(values)):
        bad = ~np.all(np.isfinite(values), axis=1)
        good = df[~bad].reset_index(drop=True)
        raise ConvergenceError(f"non-finite G* or static state at gap {float(df.gap[bad].iloc[0]):.6g} m: the scene's "
                               "magnitudes exceed double precision", gap=float(df.gap[bad].iloc[0]), partial=good)
    df.attrs.update({
        "solver": "linear_response",
        "grid_nodes": list(info["grid_nodes"]),
        "deflection_method": list(info["deflection_method"]),
        "setup_seconds": float(info["setup_seconds"]),
        "total_seconds": float(time.perf_counter() - t0),
        "points": int(len(df)),
        "snap_in_gaps": [float(x) for x in snap],
        "tolerance": float(info.get("tolerance", float("nan"))),
    })
    return df


def master_curves(df: pd.DataFrame, characteristic=None) -> pd.DataFrame:
    """Add ``G_storage/G_loss_rigid``, ``G_loss/G_loss_rigid`` and, if given, ``gap/D_c`` columns.

    Returns a new DataFrame; ``df`` is not modified.
    """
    if not isinstance(df, pd.DataFrame):
        raise TypeError(f"df must be a pandas DataFrame (from linear_response), got {type(df).__name__}")
    missing = [c for c in ("gap", "G_storage", "G_loss", "G_loss_rigid") if c not in df.columns]
    if missing:
        raise ValueError(f"df lacks the linear_response columns {missing}")
    if characteristic is not None:
        characteristic = _checks.positive("characteristic", characteristic, "m")
    out = df.copy()
    out["storage_ratio"] = out["G_storage"] / out["G_loss_rigid"]
    out["loss_ratio"] = out["G_loss"] / out["G_loss_rigid"]
    if characteristic is not None:
        out["gap_over_Dc"] = out["gap"] / float(characteristic)
    return out


def _scanning(where: str, fn, *args, **kwargs):
    """``fn(*args, **kwargs)`` with its errors and warnings re-worded to start with ``where``."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            out = fn(*args, **kwargs)
        except (ValueError, OutsideModelError) as exc:
            new = copy.copy(exc)
            new.args = (f"{where}: {_without_prefix(str(exc))}",) + exc.args[1:]
            raise new from None
    seen = set()
    for w in caught:
        text = f"{where}: {_without_prefix(str(w.message))}"
        if (w.category, text) not in seen:
            seen.add((w.category, text))
            warnings.warn(text, w.category, stacklevel=3)
    return out


def _without_prefix(text: str) -> str:
    return text[len("linear_response: "):] if text.startswith("linear_response: ") else text


_DEFAULT_BRACKET = (1e-10, 1e-5)  # [m]


def characteristic_distance(probe, fluid, wall, frequency, surface_forces=(), *, bracket=_DEFAULT_BRACKET,
                            resolution: str = "default", rtol: float = 1e-6) -> float:
    """Gap D_c [m] where ``G' = G''`` at ``frequency`` [Hz] (no surface forces by default).

    The bracket [m] (default ``(1e-10, 1e-5)``) is scanned at 33 log-spaced
    gaps and the crossing at the largest gap is refined by Brent's method on
    ``log(G'/G'')``; raises ValueError if ``G' - G''`` does not change sign
    there. Errors and warnings from the scan name the bracket they came from
    (and say when it is the default), since its gaps are not ones the caller
    passed.
    """
    f = _checks.positive("frequency", frequency, "Hz")
    rtol = _checks.positive("rtol", rtol)
    bracket_default = bracket is _DEFAULT_BRACKET  # identity: the caller did not pass one
    if rtol >= 1.0:
        raise ValueError(f"rtol must be < 1, got {_checks.shown(rtol)}")
    if isinstance(bracket, (str, bytes)) or not hasattr(bracket, "__len__"):
        raise TypeError(f"bracket must be a sequence (low, high) of gaps [m], got {_checks.shown(bracket)}")
    if len(bracket) != 2:
        raise ValueError(f"bracket must hold two gaps (low, high) [m], got {_checks.shown(bracket)}")
    if isinstance(wall, RigidWall):
        raise ValueError("a rigid wall has G' = 0 at every gap (no surface forces): there is no characteristic distance")
    lo, hi = (_checks.positive("bracket[0]", bracket[0], "m"), _checks.positive("bracket[1]", bracket[1], "m"))
    if not lo < hi:
        raise ValueError(f"bracket must be increasing, got {_checks.shown(bracket)}")
    scan = np.geomspace(lo, hi, 33)
    # linear_response's messages name the gaps scanned as "min gap" / "max gap": say where they came from
    where = (f"characteristic_distance, scanning gaps over bracket = ({_shown(lo)}, {_shown(hi)}) m"
             + (" (the default; pass bracket=(low, high) to choose)" if bracket_default else ""))
    table = _scanning(where, linear_response, probe, fluid, wall, scan, [f], surface_forces, resolution=resolution)
    excess = np.log(np.abs(table.G_storage.to_numpy()) / table.G_loss.to_numpy())
    change = np.nonzero(np.sign(excess[:-1]) != np.sign(excess[1:]))[0]
    if change.size == 0:
        raise ValueError(f"G' - G'' does not change sign over bracket = ({_shown(lo)}, {_shown(hi)}) m"
                         f"{' (the default)' if bracket_default else ''}; widen it (bracket=(low, high))")
    j = change[-1]  # the crossing at the largest gap: where coupling first becomes strong

    def g(logd):
        row = _scanning(where, linear_response, probe, fluid, wall, [math.exp(logd)], [f], surface_forces,
                        resolution=resolution)
        return math.log(abs(row.G_storage.iloc[0]) / row.G_loss.iloc[0])

    # brentq works on log D: an absolute tolerance rtol there is a relative tolerance rtol on D
    # (its own rtol would be relative to |log D| ~ 16, i.e. ~16x looser than asked)
    return math.exp(optimize.brentq(g, math.log(scan[j]), math.log(scan[j + 1]), xtol=rtol,
                                    rtol=4.0 * np.finfo(float).eps))
