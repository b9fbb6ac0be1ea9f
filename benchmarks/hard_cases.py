"""Hard cases at the edges of the model, each with its outcome.

Run:  python benchmarks/hard_cases.py [--all] [--markdown]

Every case must end in one of two ways (issue 6):

* ``converged``: a finite result whose change under a refined tolerance is
  below the tolerance asked (tolerance 1e-3 against 1e-5, which also refines
  the grid and the domain; simulate: change of force and axis deflection over
  their peak; linear_response: change of G* over |G*|);
* a documented exception (:class:`afm_ehd.OutsideModelError` subclasses)
  whose message names the reason and the figure, carrying time, gap and the
  partial result.

``tests/test_hard_cases.py`` runs these definitions (the slow ones only with
``-m slow``); this script prints the outcome table.
"""
from __future__ import annotations

import argparse
import math
import time
import warnings
from dataclasses import dataclass, field

import numpy as np

import afm_ehd as ae

R, D, MU = 10e-6, 10e-9, 0.1
SQRT_RD = math.sqrt(R * D)


@dataclass(frozen=True)
class Case:
    """One hard case: ``solver`` is "simulate" or "linear_response"."""

    name: str
    solver: str
    make: object  # () -> dict of solver arguments
    slow: bool = False
    expect: tuple = ("converged",)  # outcomes accepted: "converged" and/or exception class names
    note: str = ""


@dataclass
class Outcome:
    case: str
    status: str  # "converged" or the exception class name
    change: float = math.nan  # self-convergence change (converged) or nan
    tolerance: float = math.nan
    detail: str = ""
    wall: float = 0.0
    extra: dict = field(default_factory=dict)


def _layer(E=1e6, nu=0.45, ratio=None):
    return ae.ElasticLayer(E, nu, ratio * SQRT_RD) if ratio is not None else ae.ElasticHalfSpace(E, nu)


def _lr(wall, forces=(), gap=D, freq=1e3, radius=R, mu=MU, slip=None):
    out = dict(probe=ae.Sphere(radius), fluid=ae.Fluid(mu), wall=wall, gaps=[gap], frequencies=[freq],
               surface_forces=forces)
    if slip is not None:
        out["slip"] = slip
    return out


def _sim(wall, motion, forces=(), radius=R, mu=MU, slip=None, cantilever=None):
    return dict(scene=ae.Scene(ae.Sphere(radius), ae.Fluid(mu), wall, motion, forces, cantilever=cantilever,
                               slip=slip))


def cases() -> list[Case]:
    out = []
    # Poisson ratios on the thinnest layer, where the compliance formula cancels
    for nu in (0.5, 0.4999, 0.0, -0.5):
        out.append(Case(f"LR nu={nu:g}, L=1e-3 sqrt(RD)", "linear_response", lambda nu=nu: _lr(_layer(nu=nu, ratio=1e-3))))
    for ratio in (1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0, 1e3):
        out.append(Case(f"LR L={ratio:g} sqrt(RD), nu=0.45", "linear_response",
                        lambda r=ratio: _lr(_layer(ratio=r))))
    out.append(Case("LR half-space", "linear_response", lambda: _lr(_layer())))
    for f in (1e-4, 1e5):
        out.append(Case(f"LR f={f:g} Hz", "linear_response", lambda f=f: _lr(_layer(ratio=1.0), freq=f),
                        slow=f > 1.0))
    for E in (1e3, 1e12):
        out.append(Case(f"LR E={E:g} Pa", "linear_response", lambda E=E: _lr(_layer(E=E, ratio=1.0)),
                        slow=E < 1e6))
    for lam in (1e-9, 10e-9, 100e-9):
        out.append(Case(f"LR strong DLVO A=1e-19 J, 0.5 V, Debye {lam * 1e9:g} nm", "linear_response",
                        lambda lam=lam: _lr(_layer(E=17.5e6, ratio=1.0),
                                            (ae.VanDerWaals(1e-19), ae.DoubleLayer(0.5, debye_length=lam)), gap=20e-9),
                        expect=("converged", "SnapInError")))
    out.append(Case("LR paper strong DLVO (1e-20 J, 2500 mV, 1 mM)", "linear_response",
                    lambda: _lr(ae.ElasticLayer(17.5e6, 0.45, 5e-6),
                                (ae.VanDerWaals(1e-20), ae.DoubleLayer(2.5, concentration=1e-3)), gap=50e-9,
                                freq=1.0, radius=1e-3, mu=1e-3)))
    out.append(Case("LR vdW 1e-19 J on E=1 kPa: no static equilibrium", "linear_response",
                    lambda: _lr(_layer(E=1e3, ratio=1.0), (ae.VanDerWaals(1e-19),), gap=5e-9),
                    expect=("SnapInError",)))
    # soft viscoelastic coatings at 1e5 Hz (issue 16): the modulus at the frequency, not the static one, sets
    # the coupling; the Zener's loss peak sits at the frequency, the power law is a cell-like 1 kPa at 1 Hz
    w5 = 2.0 * math.pi * 1e5
    out.append(Case("LR soft viscoelastic Zener 1 kPa..1 MPa half-space, f=1e5 Hz", "linear_response",
                    lambda: _lr(ae.ViscoelasticHalfSpace(ae.Zener(1e3, 1e6, 1.0 / w5), 0.5), freq=1e5)))
    out.append(Case("LR soft viscoelastic power law 1 kPa at 1 Hz, alpha 0.2, L=sqrt(RD), f=1e5 Hz",
                    "linear_response",
                    lambda: _lr(ae.ViscoelasticLayer(ae.PowerLaw(1e3, 0.2, 1.0 / (2.0 * math.pi)), 0.5, SQRT_RD),
                                freq=1e5), slow=True))  # 40 s: the 15 kPa layer's wide grid, as "LR E=1000 Pa"
    # time domain
    osc = ae.Oscillation
    out.append(Case("sim soft viscoelastic Zener 10 kPa..1 MPa, L=sqrt(RD), f=1e5 Hz, h0=0.5 D", "simulate",
                    lambda: _sim(ae.ViscoelasticLayer(ae.Zener(1e4, 1e6, 1.0 / w5), 0.45, SQRT_RD),
                                 osc(D, 0.5 * D, 1e5)), slow=True))
    out.append(Case("sim nu=0.5, L=1e-3 sqrt(RD)", "simulate",
                    lambda: _sim(_layer(E=1e5, nu=0.5, ratio=1e-3), osc(D, 0.5 * D, 300.0))))
    out.append(Case("sim nu=-0.5 half-space", "simulate", lambda: _sim(_layer(nu=-0.5), osc(D, 0.5 * D, 300.0))))
    # slow-marked time-domain cases: the default test run keeps one case of each kind (the layer and
    # half-space oscillations, the rigid limit, strong DLVO in linear response, snap-in on a soft wall)
    out.append(Case("sim L=1e3 sqrt(RD)", "simulate", lambda: _sim(_layer(ratio=1e3), osc(D, 0.5 * D, 300.0)),
                    slow=True))
    out.append(Case("sim E=1e12 Pa (rigid limit)", "simulate", lambda: _sim(_layer(E=1e12, ratio=1.0),
                                                                             osc(D, 0.5 * D, 300.0))))
    out.append(Case("sim E=1 kPa, h0=0.5 D, 300 Hz", "simulate", lambda: _sim(_layer(E=1e3), osc(D, 0.5 * D, 300.0)),
                    expect=("converged", "GapClosedError")))
    out.append(Case("sim f=1e-4 Hz, h0=0.95 D", "simulate", lambda: _sim(_layer(ratio=1.0), osc(D, 0.95 * D, 1e-4))))
    # the two longest time-domain cases (16 s and 8 s of the default test run) run with -m slow; their
    # kinds stay covered by the f = 1e-4 Hz case and the linear-response strong-DLVO case
    out.append(Case("sim f=1e5 Hz, h0=0.95 D", "simulate", lambda: _sim(_layer(ratio=1.0), osc(D, 0.95 * D, 1e5)),
                    slow=True))
    out.append(Case("sim paper strong DLVO (1e-20 J, 2500 mV)", "simulate",
                    lambda: _sim(ae.ElasticLayer(17.5e6, 0.45, 5e-6), osc(50e-9, 45e-9, 1.0),
                                 (ae.VanDerWaals(1e-20), ae.DoubleLayer(2.5, concentration=1e-3)), radius=1e-3,
                                 mu=1e-3), slow=True))
    out.append(Case("sim A=1e-19 J, 0.5 V, Debye 1 nm", "simulate",
                    lambda: _sim(_layer(E=17.5e6, ratio=1.0), osc(20e-9, 10e-9, 100.0),
                                 (ae.VanDerWaals(1e-19), ae.DoubleLayer(0.5, debye_length=1e-9))),
                    expect=("converged", "SnapInError"), slow=True))
    out.append(Case("sim vdW snap-in on a soft wall (1e-19 J, E = 10 kPa)", "simulate",
                    lambda: _sim(_layer(E=1e4, ratio=1.0), ae.Approach(40e-9, 2e-9, 1e-7),
                                 (ae.VanDerWaals(1e-19),)),
                    expect=("SnapInError", "GapClosedError")))
    out.append(Case("sim paper 'adhesive' case: 10 Hz, h0 = 35 nm, no DLVO", "simulate",
                    lambda: _sim(ae.ElasticLayer(1e6, 0.45, 1e-6), osc(50e-9, 35e-9, 10.0), mu=1e-3),
                    expect=("converged", "GapClosedError", "SnapInError"),
                    note="R = 10 um, D = 50 nm, L = 1 um, E = 1 MPa, mu = 1 mPa s (paper, fig. 8 caption)"))
    # Navier slip 100 x the gap (issue 16): the mobility is then ~600 times the no-slip one near the axis
    # and the pressure spreads out to r ~ sqrt(12 R b); equal slip and slip on one surface
    out.append(Case("LR slip b=100 D on both surfaces, L=1 sqrt(RD)", "linear_response",
                    lambda: _lr(_layer(ratio=1.0), slip=ae.Slip(100 * D, 100 * D))))
    out.append(Case("LR slip b=100 D on the wall only, half-space", "linear_response",
                    lambda: _lr(_layer(), slip=ae.Slip(0.0, 100 * D))))
    out.append(Case("sim slip b=100 D, rigid wall on a cantilever, approach to 0.1 D", "simulate",
                    lambda: _sim(ae.RigidWall(), ae.Approach(10 * D, 0.1 * D, 1e-6), slip=ae.Slip(100 * D, 100 * D),
                                 cantilever=ae.Cantilever(10.0))))
    out.append(Case("sim slip b=100 D on both surfaces, L=1 sqrt(RD), h0=0.5 D, 300 Hz", "simulate",
                    lambda: _sim(_layer(ratio=1.0), osc(D, 0.5 * D, 300.0), slip=ae.Slip(100 * D, 100 * D)),
                    slow=True))

    # oscillatory solvation (sigma = 0.4 nm) from 3 to 1.25 molecular diameters, sphere on a cantilever: the
    # static force law is multi-valued; a stiff spring follows its branch, a soft one jumps at the fold
    solvation = (ae.Solvation(3e7, 0.4e-9, 0.4e-9),)
    # (the converged one needs ~30 s for its 1e-5 reference run: slow; tests/test_short_range_solvers.py checks
    # the same branch against an independent ODE in the default run)
    for k, expect, slow in ((200.0, ("converged",), True), (20.0, ("SnapInError",), False)):
        out.append(Case(f"sim solvation oscillations at 1-3 sigma, k = {k:g} N/m", "simulate",
                        lambda k=k: _sim(ae.RigidWall(), ae.Approach(1.2e-9, 0.5e-9, 1e-9), solvation, radius=1e-6,
                                         mu=1e-3, cantilever=ae.Cantilever(k)),
                        expect=expect, slow=slow, note="R = 1 um, P0 = 30 MPa, sigma = lambda = 0.4 nm, rigid wall"))
    out.append(Case("sim solvation oscillations at 1.5-4 sigma on a stiff wall (E = 10 GPa), prescribed apex",
                    "simulate", lambda: _sim(_layer(E=1e10, nu=0.3), ae.Approach(1.6e-9, 0.6e-9, 1e-9), solvation,
                                             radius=1e-6, mu=1e-3),
                    expect=("converged", "SnapInError"), slow=True,
                    note="the wall deflects by ~0.01 nm, which changes the force by ~10 % against the rigid wall's"))
    return out


def _finite_result(res) -> bool:
    return all(np.all(np.isfinite(a)) for a in (res.force, res.deflection, res.gap, res.apex_height))


def run(case: Case) -> Outcome:
    """Run ``case``; never raises for the documented exceptions (they become the status)."""
    t0 = time.perf_counter()
    kw = case.make()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ae.ModelValidityWarning)
            warnings.simplefilter("ignore", ae.AccuracyWarning)
            if case.solver == "simulate":
                coarse = ae.simulate(tolerance=1e-3, samples=100, **kw)
                fine = ae.simulate(tolerance=1e-5, samples=100, **kw)
                if not (_finite_result(coarse) and _finite_result(fine)):
                    return Outcome(case.name, "non-finite", wall=time.perf_counter() - t0)
                change = max(np.abs(coarse.force - fine.force).max() / np.abs(fine.force).max(),
                             np.abs(coarse.deflection - fine.deflection).max() / max(np.abs(fine.deflection).max(),
                                                                                     1e-300))
                extra = {"F_max": float(np.abs(fine.force).max()), "w_max": float(np.abs(fine.deflection).max()),
                         "regime": fine.stats.regime, "steps": fine.stats.steps}
                return Outcome(case.name, "converged", float(change), 1e-3, wall=time.perf_counter() - t0,
                               extra=extra)
            coarse = ae.linear_response(tolerance=1e-3, **kw)
            fine = ae.linear_response(tolerance=1e-5, **kw)
            g1 = coarse.G_storage.to_numpy() + 1j * coarse.G_loss.to_numpy()
            g2 = fine.G_storage.to_numpy() + 1j * fine.G_loss.to_numpy()
            if not (np.all(np.isfinite(g1)) and np.all(np.isfinite(g2))):
                return Outcome(case.name, "non-finite", wall=time.perf_counter() - t0)
            change = float(np.max(np.abs(g1 - g2) / np.abs(g2)))
            return Outcome(case.name, "converged", change, 1e-3, wall=time.perf_counter() - t0,
                           extra={"G": complex(g2[0])})
    except ae.OutsideModelError as exc:
        extra = {"time": getattr(exc, "time", None), "gap": getattr(exc, "gap", None),
                 "partial": getattr(exc, "partial", None)}
        return Outcome(case.name, type(exc).__name__, detail=str(exc), wall=time.perf_counter() - t0, extra=extra)


def passed(case: Case, out: Outcome) -> bool:
    if out.status not in case.expect:
        return False
    if out.status == "converged":
        return out.change < out.tolerance
    return True


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--all", action="store_true", help="include the slow cases")
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args(argv)
    rows = []
    for case in cases():
        if case.slow and not args.all:
            continue
        out = run(case)
        if out.status == "converged":
            what = f"converged: change {out.change:.1e} < {out.tolerance:g}"
        else:
            what = f"{out.status}: {out.detail}"
        rows.append((case.name, what, f"{out.wall:.1f}", "ok" if passed(case, out) else "FAIL"))
        print(" | ".join(rows[-1]) if args.markdown else f"{rows[-1][3]:4s} {case.name:55s} {what} ({out.wall:.1f} s)",
              flush=True)


if __name__ == "__main__":
    main()
