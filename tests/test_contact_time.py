"""Runs through contact in time (simulate_contact): against the static contact solver, JKR's pull-off and the
rigid-gap Reynolds drag (issue 25)."""
import itertools
import math
import warnings

import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd import simulate_contact

R, E, MU, W = 5e-6, 100e3, 1e-3, 1e-4
ESTAR = E / 0.75


def _scene(wall, times, heights, k=None):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ae.ModelValidityWarning)
        return ae.Scene(ae.Sphere(R), ae.Fluid(MU), wall, ae.MeasuredMotion(times, heights),
                        cantilever=None if k is None else ae.Cantilever(k))


def _cycle(slow=1.0):
    """Base: 100 nm above the wall -> 200 nm past it (0.3 s), dwell 0.1 s, retract to 400 nm above (0.6 s)."""
    return np.array([0, 0.3, 0.4, 1.0, 1.1]) * slow, np.array([100e-9, -200e-9, -200e-9, 400e-9, 400e-9])


def test_slow_approach_with_a_cantilever_follows_the_static_force_indentation_curve():
    """Non-adhesive layer, base speed 10 pm/s: every contact sample's (indentation, force) beyond 20 nm is on
    contact_curve to 1e-4 (the film drag), and its static part everywhere to the table's interpolation error."""
    layer = ae.ElasticLayer(E, 0.45, 1e-6)
    t, z = np.linspace(0.0, 3e4, 4), np.linspace(100e-9, -200e-9, 4)
    run = simulate_contact(_scene(layer, t, z, k=0.05), samples=60)
    inside = np.array([g == "contact" for g in run.regime])
    assert inside.sum() > 20 and run.regime[0] == "hydrodynamic" and [e.kind for e in run.events] == ["contact"]
    static = ae.contact_curve(ae.Sphere(R), layer, run.indentation[inside])
    deep = run.indentation[inside] > 20e-9
    assert np.max(np.abs(run.force[inside][deep] / static.force[deep] - 1)) < 1e-4
    assert np.max(np.abs(run.static_force[inside] / static.force - 1)) < 1e-5
    assert np.max(np.abs(run.contact_radius[inside] / static.contact_radius - 1)) < 1e-5
    # the spring balance holds at every sample
    k = 0.05
    assert np.allclose(run.force, k * (run.apex_height - run.base_height), rtol=0, atol=1e-15)


def test_jkr_pull_off_with_a_cantilever():
    """JKR on a half-space, slow cycle: the most tensile force is JKR's load-controlled pull-off -1.5 pi R W (the
    cantilever passes the force minimum before its own fold), and the contact breaks at the displacement-controlled
    end, delta = a^2 / R - sqrt(2 pi W a / E*) at a^(3/2) = (R / 4) sqrt(2 pi W / E*)."""
    hs = ae.ElasticHalfSpace(E, 0.5)
    run = simulate_contact(_scene(hs, *_cycle(1000.0), k=0.01), adhesion=ae.JKRAdhesion(W), samples=2000)
    assert [e.kind for e in run.events] == ["snap-in", "pull-off"]
    assert set(run.regime) == {"hydrodynamic", "contact", "adhesive neck"}
    assert run.force.min() / (-1.5 * math.pi * R * W) == pytest.approx(1.0, abs=2e-4)
    a_d = ((R / 4) * math.sqrt(2 * math.pi * W / ESTAR)) ** (2 / 3)
    delta_d = a_d**2 / R - math.sqrt(2 * math.pi * W * a_d / ESTAR)
    assert run.events[1].apex_height == pytest.approx(-delta_d, rel=1e-6)
    # at the displacement-controlled end JKR's force is -(5/6) pi R W
    assert run.events[1].static_force == pytest.approx(-5 / 6 * math.pi * R * W, rel=1e-6)
    # after the pull-off the sphere is free: no static force, regime hydrodynamic
    after = run.time > run.events[1].time
    assert np.all(run.contact_radius[after] == 0) and np.all(run.static_force[after] == 0)
    _check_regimes(run, ["hydrodynamic", "adhesive neck", "contact", "adhesive neck", "hydrodynamic"])


def _check_regimes(run, sequence):
    """Each sample's regime is its contact state (radius > 0; tensile static force: the neck), the regimes come in
    the expected order, and the first contact / free samples bracket the events."""
    reg = np.array(run.regime)
    inside = run.contact_radius > 0
    assert np.array_equal(reg != "hydrodynamic", inside)
    assert np.array_equal(reg == "adhesive neck", inside & (run.static_force < 0))
    assert [k for k, _ in itertools.groupby(run.regime)] == sequence
    touch, leave = run.events[0].time, run.events[-1].time
    assert np.all(~inside[run.time < touch]) and np.all(inside[(run.time > touch) & (run.time < leave)])
    assert np.all(~inside[run.time > leave])


def test_regimes_without_adhesion():
    run = simulate_contact(_scene(ae.ElasticLayer(E, 0.45, 1e-6), *_cycle(), k=0.01), samples=200)
    assert [e.kind for e in run.events] == ["contact", "separation"]
    _check_regimes(run, ["hydrodynamic", "contact", "hydrodynamic"])
    assert run.static_force[run.contact_radius > 0].min() >= 0


def test_snap_in_is_a_jump_the_run_goes_through_or_stops_at():
    hs = ae.ElasticHalfSpace(E, 0.5)
    scene = _scene(hs, *_cycle(), k=0.01)
    run = simulate_contact(scene, adhesion=ae.JKRAdhesion(W), samples=400)
    snap = run.events[0]
    # the force jumps to the adhesive branch at touch: JKR at delta = 0, a0^3 = 2 pi W R^2 / E*,
    # F(a0) = 4 E* a0^3 / 3R - sqrt(8 pi W E* a0^3) = -(4/3) pi R W
    a0 = (2 * math.pi * W * R * R / ESTAR) ** (1 / 3)
    f0 = 4 * ESTAR * a0**3 / (3 * R) - math.sqrt(8 * math.pi * W * ESTAR * a0**3)
    assert f0 == pytest.approx(-4 / 3 * math.pi * R * W, rel=1e-12)
    assert snap.kind == "snap-in" and snap.apex_height == pytest.approx(0.0, abs=1e-15)
    assert snap.static_force == pytest.approx(f0, rel=1e-6)
    # within one sample after the touch the apex has jumped below the wall, pulled by the contact
    i = int(np.searchsorted(run.time, snap.time))
    assert run.apex_height[i + 1] < -0.1 * a0**2 / R
    with pytest.raises(ae.SnapInError, match=r"snap-in at t = .*on_snap_in='stop'") as info:
        simulate_contact(scene, adhesion=ae.JKRAdhesion(W), samples=400, on_snap_in="stop")
    part = info.value.partial
    assert part.time[-1] < snap.time and set(part.regime) == {"hydrodynamic"}
    assert info.value.time == pytest.approx(snap.time, rel=1e-9)


@pytest.mark.slow
def test_prescribed_apex_through_contact_has_the_static_force_plus_the_rigid_film_drag():
    """Without a cantilever the apex follows the motion: out of contact the force is the rigid-gap Reynolds drag
    -6 pi mu R^2 Z' / Z, in contact the static contact force (plus the film's drag)."""
    layer = ae.ElasticLayer(E, 0.45, 1e-6)
    t, z = np.array([0.0, 1.0, 1.2, 2.2]), np.array([200e-9, -150e-9, -150e-9, 300e-9])
    scene = _scene(layer, t, z)
    run = simulate_contact(scene, adhesion=ae.JKRAdhesion(W), samples=200)
    out = np.array([g == "hydrodynamic" for g in run.regime]) & (run.apex_height > 1e-9)
    zdot = scene.motion.apex_velocity(run.time[out])
    assert np.allclose(run.force[out], -6 * math.pi * MU * R * R * zdot / run.apex_height[out], rtol=1e-12, atol=0)
    inside = np.nonzero([g != "hydrodynamic" for g in run.regime])[0][::4]
    static = ae.contact_curve(ae.Sphere(R), layer, contact_radii=run.contact_radius[inside],
                              adhesion=ae.JKRAdhesion(W))
    assert np.max(np.abs(run.indentation[inside] - static.indentation)) < 1e-6 * 150e-9
    assert np.max(np.abs(run.static_force[inside] - static.force)) < 1e-5 * np.abs(static.force).max()
    assert run.base_height is None and [e.kind for e in run.events] == ["snap-in", "pull-off"]


def test_bad_input_names_the_value():
    hs = ae.ElasticHalfSpace(E, 0.5)
    scene = _scene(hs, *_cycle(), k=0.01)
    with pytest.raises(ValueError, match=r"film_cutoff must be > 0 m, got 0\.0"):
        simulate_contact(scene, film_cutoff=0.0)
    with pytest.raises(ValueError, match=r"on_snap_in must be 'jump'.*got 'maybe'"):
        simulate_contact(scene, on_snap_in="maybe")
    with pytest.raises(ValueError, match=r"preset must be one of"):
        simulate_contact(scene, preset="best")
    with pytest.raises(TypeError, match="elastic wall"):
        simulate_contact(_scene(ae.RigidWall(), [0, 1, 2, 3], [3e-8, 2e-8, 1e-8, 2e-8], k=0.01))
    with pytest.raises(ValueError, match="adhesion on a viscoelastic wall"):
        simulate_contact(_scene(ae.ViscoelasticHalfSpace(ae.KelvinVoigt(E, 1.0), 0.5), *_cycle(), k=0.01),
                         adhesion=ae.JKRAdhesion(W))
    with pytest.raises(ValueError, match="surface forces .van_der_waals. on elastic walls only, got "
                                         "ViscoelasticHalfSpace"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sc = ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.ViscoelasticHalfSpace(ae.KelvinVoigt(E, 1.0), 0.5),
                          ae.Approach(60e-9, 10e-9, 1e-6), [ae.VanDerWaals(1e-20)])
        simulate_contact(sc)
    with pytest.raises(TypeError, match="adhesion must be None, MaugisDugdale or JKRAdhesion"):
        simulate_contact(scene, adhesion=ae.VanDerWaals(1e-20))
    thin = _scene(ae.ElasticLayer(E, 0.45, 0.2e-6), [0, 1, 2, 3], [100e-9, -300e-9, -300e-9, 100e-9])
    with pytest.raises(ValueError, match=r"deeper than the contact table \(1\.9e-07 m indentation\) \(the table stops at "
                                         r"0\.95 of the layer thickness 2e-07 m"):
        simulate_contact(thin, samples=20, preset="fast")


class _RigidGap:
    """A stand-in contact state with the rigid gap Z + r^2 / 2R outside a disc of radius a."""

    class _Problem:
        @staticmethod
        def _limit():
            return math.inf

    def __init__(self, a, Z):
        self.contact_radius = self.cohesive_radius = a
        self.apex_height = Z
        self._problem = self._Problem()

    def profile(self, r):
        return None, None, self.apex_height + r * r / (2 * R)


@pytest.mark.parametrize("a", [0.0, 0.3e-6])
def test_film_drag_integral_against_its_closed_form_on_a_rigid_gap(a):
    """With dh/dZ = 1 and h = Z + r^2/2R outside r = a:
    C / 6 pi mu = R [2R (1/H - Z/(2 H^2)) - a^2 / (2 H^2)], H = Z + a^2 / 2R (-> R^2 / Z at a = 0)."""
    from afm_ehd.solvers.contact_time import _drag_in_contact

    Z = 20e-9
    C = _drag_in_contact(MU, R, _RigidGap(a, Z), _RigidGap(a, Z + 1e-12), 1e-12)
    H = Z + a * a / (2 * R)
    assert C / (6 * math.pi * MU) == pytest.approx(R * (2 * R * (1 / H - Z / (2 * H * H)) - a * a / (2 * H * H)),
                                                   rel=1e-6)


# -- viscoelastic walls: the contact creeps ------------------------------------------------------------------------

ZENER = ae.Zener(50e3, 200e3, 0.5)


@pytest.mark.slow
def test_ramp_and_hold_on_a_zener_half_space_is_lee_radoks_hereditary_hertz_force():
    """Prescribed apex: F(t) = int E(t - s) dPhi/ds ds with Phi = (4/3) sqrt(R) delta^(3/2) / (1 - nu^2) and
    E(t) = E_r + (E_g - E_r) exp(-t / tau), by direct quadrature, while the contact grows or holds."""
    from scipy import integrate as si

    wall = ae.ViscoelasticHalfSpace(ZENER, 0.5)
    scene = _scene(wall, [0.0, 0.5, 3.5, 4.0, 4.5], [100e-9, -200e-9, -200e-9, 300e-9, 300e-9])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ae.AccuracyWarning)  # the retract (a shrinking contact)
        run = simulate_contact(scene, samples=45)
    m = scene.motion
    t_c = run.events[0].time
    assert run.events[0].kind == "contact" and run.stats["lee_radok_exact"] is False

    def dphi(s):
        d = max(-float(m.apex_height(s)), 0.0)
        return 2 * math.sqrt(R) / 0.75 * math.sqrt(d) * -float(m.apex_velocity(s))

    def relax(t):
        return ZENER.rubbery_modulus + (ZENER.glassy_modulus - ZENER.rubbery_modulus) * math.exp(-t / 0.5)

    growing = (run.time > t_c) & (run.time <= 3.5)
    ref = np.array([si.quad(lambda s: relax(t - s) * dphi(s), t_c, min(t, 0.5), epsabs=0, epsrel=1e-11,
                            limit=200)[0] for t in run.time[growing]])
    assert np.max(np.abs(run.static_force[growing] - ref)) < 1e-5 * ref.max()
    # holding: the force relaxes towards the rubbery Hertz force at 200 nm
    hertz_r = 4 / 3 * ZENER.rubbery_modulus / 0.75 * math.sqrt(R) * (200e-9) ** 1.5
    assert run.static_force[growing][-1] > hertz_r and run.static_force[growing][-1] < 1.01 * hertz_r


def test_creep_under_a_cantilever_ends_on_the_relaxed_static_curve():
    """Base held 200 nm past the wall for 120 relaxation times: the apex creeps in (with the retardation time
    tau E_g / E_r = 2 s or longer under the spring), and the final state is on contact_curve at the rubbery
    modulus."""
    wall = ae.ViscoelasticLayer(ZENER, 0.45, 1e-6)
    scene = _scene(wall, [0.0, 0.3, 60.3, 60.4], [100e-9, -200e-9, -200e-9, -200e-9], k=0.05)
    run = simulate_contact(scene, samples=200)
    assert [e.kind for e in run.events] == ["contact"] and run.stats["lee_radok_exact"] is True
    hold = run.time >= 0.3
    z = run.apex_height[hold]
    assert z[-1] < z[0] - 5e-9  # it creeps in
    relaxed = ae.contact_curve(ae.Sphere(R), wall.at_modulus(ZENER.rubbery_modulus), [run.indentation[-1]])
    assert run.static_force[-1] / relaxed.force[0] == pytest.approx(1.0, abs=1e-5)


@pytest.mark.slow
def test_maugis_dugdale_cycle_reaches_the_static_load_controlled_pull_off():
    """Maugis-Dugdale law (lambda ~ 3) on a half-space, slow cycle with a soft cantilever: the tension acts
    before touch (the snap-in comes earlier than JKR's), and the most tensile force is the static branch's
    load-controlled end from contact_curve."""
    hs = ae.ElasticHalfSpace(E, 0.5)
    law = ae.MaugisDugdale(W, 5e-9)
    run = simulate_contact(_scene(hs, *_cycle(1000.0), k=0.01), adhesion=law, samples=2000)
    jkr = simulate_contact(_scene(hs, *_cycle(1000.0), k=0.01), adhesion=ae.JKRAdhesion(W), samples=400)
    assert [e.kind for e in run.events] == ["snap-in", "pull-off"] and run.events[0].time < jkr.events[0].time
    ref = ae.contact_curve(ae.Sphere(R), hs, contact_radii=[1e-6], adhesion=law)
    load_end = next(p for p in ref.pull_off if p.control == "load")
    assert run.force.min() / load_end.force == pytest.approx(1.0, abs=3e-4)


# -- surface forces out of contact -------------------------------------------------------------------------------

def _vdw_approach(wall, k=0.01, A=1e-20):
    """Base from 60 nm above the wall to 20 nm past it in 1e4 s (8 pm/s: the drag is ~1e-9 of the forces)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sc = ae.Scene(ae.Sphere(R), ae.Fluid(MU), wall, ae.MeasuredMotion(np.linspace(0, 1e4, 4),
                                                                          np.linspace(60e-9, -20e-9, 4)),
                      surface_forces=[ae.VanDerWaals(A)], cantilever=ae.Cantilever(k))
    return sc, simulate_contact(sc, adhesion=ae.JKRAdhesion(1e-3), samples=400)


def _static_force(wall, laws, Z):
    """The static solver at each apex height Z, on its own grid (accurate, 3x the run's outer radius): the force of
    the deformed wall."""
    from afm_ehd.solvers._setup import discretise, serial_blas
    from afm_ehd.solvers.static import static_equilibrium, surface_pressure

    with serial_blas():
        d = discretise(ae.Sphere(R), ae.Fluid(MU), wall, float(Z.min()), float(Z.max()), "accurate", 0.3,
                       surface_forces=laws)
        out, w = [], None
        for z in Z[::-1]:
            eq = static_equilibrium(d.K, d.base_gap(float(z)), laws, initial=w)
            w = eq.deflection
            out.append(float(d.area_weights @ surface_pressure(laws, eq.gap))
                       + sum(f.derjaguin_force(eq.gap[-1], R) for f in laws))
    return np.array(out[::-1])


def test_van_der_waals_snaps_the_cantilever_in_where_its_stiffness_exceeds_k():
    """A stiff wall (1 GPa): out of contact the static force is the Derjaguin force -A R / 6 Z^2 (the deformation
    changes it by < 2e-5), the cantilever becomes unstable where dF/dZ = k, Z_s = (A R / 3k)^(1/3), i.e. at the base
    height 1.5 Z_s (the sphere then jumps, drag-limited, onto the wall), and nothing of this without the law."""
    A, k = 1e-20, 0.01
    wall = ae.ElasticHalfSpace(1e9, 0.5)
    scene, run = _vdw_approach(wall, k, A)
    out = np.array([g == "hydrodynamic" for g in run.regime])
    Z = run.apex_height[out]
    assert np.max(np.abs(run.static_force[out] / (-A * R / (6 * Z**2)) - 1)) < 2e-5
    snap = run.events[0]
    assert snap.kind == "snap-in" and snap.apex_height < 1e-9  # on the wall (its fold is at 0.7 nm)
    z_s = (A * R / (3 * k)) ** (1 / 3)
    base_at_snap = float(scene.motion.apex_height(snap.time))
    assert base_at_snap / (1.5 * z_s) == pytest.approx(1.0, abs=2e-3)
    # the load on the cantilever before the jump is the static force (slow: the film's drag, -6 pi mu R^2 Z' / Z,
    # is below 1e-4 of it away from the instability; the first sample is the unloaded start)
    calm = (run.base_height[out] > 1.8 * z_s) & (run.time[out] > 0)
    assert calm.sum() > 100
    assert np.max(np.abs(run.force[out] / run.static_force[out] - 1)[calm]) < 1e-4


@pytest.mark.slow
def test_soft_wall_before_contact_is_the_static_solvers_deformed_wall_and_snaps_at_its_fold():
    """A 100 kPa half-space under van der Waals deforms towards the probe: the run's static force out of contact is
    the static solver's (on its own, finer grid) at the same apex heights to 1e-4, 8 % above Derjaguin's near the
    fold, and the run touches where the static branch ends (the wall snaps onto the probe: the static solver finds
    no stable state 1e-4 below that height and one 1e-4 above it)."""
    from afm_ehd.solvers.errors import SnapInError
    from afm_ehd.solvers._setup import discretise, serial_blas
    from afm_ehd.solvers.static import static_equilibrium

    A, k = 1e-20, 0.01
    wall = ae.ElasticHalfSpace(E, 0.5)
    laws = [ae.VanDerWaals(A)]
    scene, run = _vdw_approach(wall, k, A)
    out = np.array([g == "hydrodynamic" for g in run.regime])
    Z = run.apex_height[out]
    fold = run.stats["outside_fold"]
    far = np.nonzero(Z > 1.05 * fold)[0][1::5]  # (every fifth sample, after the unloaded start)
    ref = _static_force(wall, laws, Z[far])
    assert np.max(np.abs(run.static_force[out][far] / ref - 1)) < 1e-4
    # the load on the cantilever is the static force (slow run)
    assert np.allclose(run.force[out][far], ref, rtol=1e-4, atol=0)
    derj = -A * R / (6 * Z**2)
    assert np.max(run.static_force[out] / derj) > 1.05  # the deformation matters here
    assert run.events[0].kind == "snap-in" and run.events[0].apex_height == pytest.approx(fold, rel=1e-9)
    with serial_blas():
        d = discretise(ae.Sphere(R), ae.Fluid(MU), wall, 0.5 * fold, 2 * fold, "accurate", 0.3, surface_forces=laws)
        w = None
        for z in np.geomspace(3 * fold, 1.0001 * fold, 12):
            w = static_equilibrium(d.K, d.base_gap(z), laws, initial=w).deflection
        with pytest.raises(SnapInError):
            static_equilibrium(d.K, d.base_gap(0.9999 * fold), laws, initial=w)


def _ting_sls(t, v, t_m, E_r, E_1, tau, c):
    """Closed form for a triangular indentation delta = v t (t < t_m), v (2 t_m - t) after, of a sphere on a standard
    linear solid half-space, E(t) = E_r + E_1 exp(-t / tau), c = 4 sqrt(R) / (3 (1 - nu^2)):

    loading (Lee-Radok), F = c v^1.5 [E_r t^1.5 + 1.5 E_1 I(t)], I(t) = int_0^t exp(-(t - s)/tau) s^(1/2) ds
    = tau^1.5 (sqrt(x) - D(sqrt(x))), x = t / tau, D Dawson's integral (int_0^x e^u u^(1/2) du = e^x (sqrt(x) -
    D(sqrt(x))));
    unloading (Ting), t1 from int_{t1}^t E(t - s) d delta = 0, i.e.
    E_r (2 t_m - t1 - t) + E_1 tau (2 exp(-(t - t_m)/tau) - exp(-(t - t1)/tau) - 1) = 0, and
    F = c v^1.5 [E_r t1^1.5 + 1.5 E_1 exp(-(t - t1)/tau) I(t1)]; the contact radius is sqrt(R v t1).
    Returns (F, t1); (0, 0) once no t1 is left (the contact is lost)."""
    from scipy import optimize as so
    from scipy.special import dawsn

    def I(s):
        x = s / tau
        return tau**1.5 * (math.sqrt(x) - dawsn(math.sqrt(x)))

    if t <= t_m:
        return c * v**1.5 * (E_r * t**1.5 + 1.5 * E_1 * I(t)), t
    g = lambda t1: E_r * (2 * t_m - t1 - t) + E_1 * tau * (2 * math.exp(-(t - t_m) / tau)  # noqa: E731
                                                           - math.exp(-(t - t1) / tau) - 1)
    if g(0.0) <= 0:
        return 0.0, 0.0
    t1 = so.brentq(g, 0.0, t_m, xtol=1e-15, rtol=1e-15)
    return c * v**1.5 * (E_r * t1**1.5 + 1.5 * E_1 * math.exp(-(t - t1) / tau) * I(t1)), t1


def test_triangular_indentation_of_a_zener_half_space_follows_tings_closed_form():
    """Prescribed apex, indentation up at v for 0.5 s (tau = 0.5 s) and down at v: the force on loading is
    Lee-Radok's, on unloading Ting's (the contact radius follows the maximum of the past loading: a(t) = a(t1)),
    both in closed form (_ting_sls); the contact ends where no t1 is left. (Lee-Radok carried on through the retract,
    the approximation this replaces, is 0.45 of Ting's force 0.25 s into the retract.) Measured: force 2e-6 of the
    peak, contact radius 8e-6 of its largest."""
    wall = ae.ViscoelasticHalfSpace(ZENER, 0.5)
    v, t0, t_m = 400e-9 / 1.0, 0.25, 0.5  # contact at t0 (the apex passes the wall), turn t_m after it
    eps = 1e-6
    t = np.r_[np.linspace(0.0, t0 + t_m - eps, 40), t0 + t_m, np.linspace(t0 + t_m + eps, t0 + 2.2 * t_m, 44)]
    z = np.where(t < t0 + t_m, -v * (t - t0), -v * (2 * t_m - (t - t0)))
    scene = _scene(wall, t, z)
    run = simulate_contact(scene, samples=200)
    assert [e.kind for e in run.events] == ["contact", "separation"] and run.stats["ting"] is True
    c = 4 * math.sqrt(R) / (3 * 0.75)
    E_r, E_1, tau = ZENER.rubbery_modulus, ZENER.glassy_modulus - ZENER.rubbery_modulus, 0.5
    inside = np.array([g != "hydrodynamic" for g in run.regime])
    ref = np.array([_ting_sls(tk - t0, v, t_m, E_r, E_1, tau, c) for tk in run.time[inside]])
    peak = ref[:, 0].max()
    assert np.max(np.abs(run.static_force[inside] - ref[:, 0])) < 1e-5 * peak
    assert np.max(np.abs(run.contact_radius[inside] - np.sqrt(R * v * ref[:, 1]))) < 5e-5 * math.sqrt(R * v * t_m)
    unloading = run.time[inside] > t0 + t_m
    assert unloading.sum() > 30 and np.all(run.static_force[inside] >= 0)
    # the separation where int_0^t E(t - s) d delta = 0
    from scipy import optimize as so

    t_sep = so.brentq(lambda s: E_r * (2 * t_m - s) + E_1 * tau * (2 * math.exp(-(s - t_m) / tau)
                                                                  - math.exp(-s / tau) - 1), t_m + 1e-9, 2 * t_m)
    assert run.events[1].time - t0 == pytest.approx(t_sep, rel=1e-6)
