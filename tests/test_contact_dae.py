"""Through contact as one DAE (simulate_contact_dae): Hertz once the film has drained, the film force of simulate
before contact, the regime per sample, the gap floor's convergence, surface forces into contact (issue 25)."""
import math
import warnings

import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.solvers.contact_dae import REGIMES, RegularisedContact, simulate_contact_dae

R, E, NU, MU = 5e-6, 100e3, 0.5, 1e-3
ESTAR = E / (1 - NU**2)


def _scene(times, heights, wall=None, k=None, forces=()):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ae.ModelValidityWarning)
        return ae.Scene(ae.Sphere(R), ae.Fluid(MU), wall or ae.ElasticHalfSpace(E, NU),
                        ae.MeasuredMotion(times, heights), surface_forces=forces,
                        cantilever=None if k is None else ae.Cantilever(k))


def _hertz(delta):
    return 4.0 / 3.0 * ESTAR * math.sqrt(R) * np.maximum(delta, 0.0) ** 1.5


def _slow_indentation(gap_floor=1e-10, preset="fast", samples=40):
    """Apex 50 nm above the wall -> 100 nm into it at 10 nm/s (15 s), then held for 15 s."""
    t = np.array([0.0, 5.0, 10.0, 15.0, 30.0])
    z = np.array([50e-9, 0.0, -50e-9, -100e-9, -100e-9])
    return simulate_contact_dae(_scene(t, z), preset=preset, gap_floor=gap_floor, samples=samples)


@pytest.fixture(scope="module")
def slow_run():
    return _slow_indentation()


def test_slow_approach_on_a_half_space_follows_hertz_once_the_film_has_drained(slow_run):
    """Beyond 30 nm of indentation the total force (film plus contact) is Hertz's to 1e-2 and the static solver's
    curve to the same; at the end of the hold (film drained) to 3e-3, the gap floor's own shift ~1.5 h_c / delta."""
    run = slow_run
    deep = run.indentation > 30e-9
    assert deep.sum() > 15
    assert np.max(np.abs(run.force[deep] / _hertz(run.indentation[deep]) - 1)) < 1e-2
    static = ae.contact_curve(ae.Sphere(R), ae.ElasticHalfSpace(E, NU), run.indentation[deep])
    assert np.max(np.abs(run.force[deep] / static.force - 1)) < 1e-2
    # the contact radius (where the gap crosses 2 h_c, linear between nodes) to about a node spacing: 1.6e-8 m on
    # the fast grid, 4e-2 of the radius at 30 nm (2e-2 measured there, 1e-3 at 100 nm)
    assert np.max(np.abs(run.contact_radius[deep] - static.contact_radius)) < 1.6e-8
    end = run.force[-1] / _hertz(run.indentation[-1]) - 1
    assert 0 < end < 3e-3
    # the film has drained: its part of the load at the end of the hold is below 1e-3 of it
    assert abs(run.drag_force[-1]) < 1e-3 * run.force[-1]


def test_slow_indentation_of_a_layer_follows_the_static_solver():
    """The same indentation of a 1 um layer (nu = 0.45, a/L up to 0.7): the exact layer's contact_curve to 1e-2
    beyond 30 nm (9.2e-3 measured) and 3e-3 at the end of the hold (2.5e-3)."""
    layer = ae.ElasticLayer(E, 0.45, 1e-6)
    t = np.array([0.0, 5.0, 10.0, 15.0, 30.0])
    z = np.array([50e-9, 0.0, -50e-9, -100e-9, -100e-9])
    run = simulate_contact_dae(_scene(t, z, wall=layer), preset="fast", samples=40)
    deep = run.indentation > 30e-9
    static = ae.contact_curve(ae.Sphere(R), layer, run.indentation[deep])
    assert np.max(np.abs(run.force[deep] / static.force - 1)) < 1e-2
    assert 0 < run.force[-1] / static.force[-1] - 1 < 3e-3
    assert np.max(np.abs(run.contact_radius[deep] - static.contact_radius)) < 1.6e-8


def test_regime_per_sample_and_events(slow_run):
    """One regime per sample, hydrodynamic until the contact event and contact after it."""
    run = slow_run
    assert len(run.regime) == run.time.size and set(run.regime) <= set(REGIMES)
    assert [e.kind for e in run.events] == ["contact"]
    t_c = run.events[0].time
    before = run.time < t_c
    assert all(g == "hydrodynamic" for g, b in zip(run.regime, before) if b)
    assert all(g == "contact" for g, b in zip(run.regime, before) if not b)
    assert np.all(run.contact_radius[before] == 0) and np.all(run.contact_radius[~before] > 0)
    # the contact starts where the apex reaches the wall, within a few gap floors (the film is ~h_c thick)
    assert abs(run.events[0].apex_height) < 5e-9
    assert run.stats["formulation"] == "dae" and np.all(np.isfinite(run.force))
    assert set(run.stats["force_components"]) == {"hydrodynamic", "contact"}


def test_before_contact_the_force_is_simulates_film_force():
    """Approach at 1 um/s on a 100 kPa half-space from 100 nm to 50 nm past the wall: while the apex is more than
    10 nm above it, the force is simulate()'s (default tolerance 1e-3) on the same path stopped at 5 nm, to 2e-3 of
    the largest force (both runs at default; measured 2e-7)."""
    V = 1e-6
    t_end = 150e-9 / V
    t = np.linspace(0.0, t_end, 7)
    z = 100e-9 - V * t
    run = simulate_contact_dae(_scene(t, z), samples=60)
    tf = run.time[run.apex_height > 5e-9]  # the same path, sampled at the same times, stopped at 5 nm
    ref = ae.simulate(_scene(tf, 100e-9 - V * tf), samples=None)
    far = run.apex_height > 10e-9
    assert far.sum() > 20 and np.array_equal(ref.time[: far.sum()], run.time[far])
    F_ref = ref.force[: far.sum()]
    assert np.max(np.abs(run.force[far] - F_ref)) < 2e-3 * np.max(np.abs(F_ref))
    assert all(g == "hydrodynamic" for g in np.array(run.regime)[far])
    # at this speed the film is trapped: the apex ends 50 nm below the undeformed wall and the wall, pushed away by
    # the film's pressure, has not touched it (an elastohydrodynamic film, as simulate would find too)
    assert run.apex_height[-1] < -49e-9 and set(run.regime) == {"hydrodynamic"} and not run.events
    assert run.stats["min_gap"][-1] > 2 * run.stats["gap_floor"]


@pytest.mark.slow
def test_the_gap_floor_converges_to_hertz():
    """The force at the end of the hold approaches Hertz linearly as h_c -> 0 (0.4, 0.2, 0.1 nm): its error halves
    with h_c (ratio 1.7-2.3) and stays below 1.5 h_c / delta * 2."""
    errs = []
    for hc in (4e-10, 2e-10, 1e-10):
        run = _slow_indentation(gap_floor=hc, samples=12)
        errs.append(run.force[-1] / _hertz(run.indentation[-1]) - 1)
        assert 0 < errs[-1] < 3.0 * hc / 100e-9
    assert 1.7 < errs[0] / errs[1] < 2.3 and 1.7 < errs[1] / errs[2] < 2.3


def _dlvo_scene(hamaker, potential):
    V = 1e-6
    T = 300e-9 / V
    t = np.array([0, T / 3, 1.1 * T / 3, T, 1.1 * T])
    z = np.array([100e-9, -100e-9, -100e-9, 200e-9, 200e-9])
    forces = [ae.VanDerWaals(hamaker), ae.DoubleLayer(potential, concentration=0.1)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.ElasticHalfSpace(1e7, NU), ae.MeasuredMotion(t, z),
                        surface_forces=forces)


def test_van_der_waals_and_double_layer_into_contact_and_out():
    """vdW (cut off at a 0.5 nm floor: W ~ A / 12 pi h_c^2 = 1e-4 J/m^2, Tabor-like parameter ~1) and a double
    layer on a 10 MPa half-space: the run goes into contact, indents, separates and completes, every value finite.
    The events are "contact" / "separation": at twice the floor (the contact's edge) the double layer outweighs van
    der Waals (2.1e5 against -5.3e4 Pa), so the laws' net pressure there repels."""
    run = simulate_contact_dae(_dlvo_scene(1e-21, 0.02), preset="fast", samples=60, gap_floor=5e-10)
    assert run.stats["message"] == "completed"
    assert [e.kind for e in run.events] == ["contact", "separation"]
    assert np.all(np.isfinite(run.force)) and np.all(np.isfinite(run.contact_radius))
    assert {"hydrodynamic", "contact"} <= set(run.regime)
    comps = run.stats["force_components"]
    assert set(comps) == {"hydrodynamic", "van_der_waals", "double_layer", "contact"}
    # the surface forces act inside the run: van der Waals pulls throughout the contact
    inside = np.array([g != "hydrodynamic" for g in run.regime])
    assert np.all(comps["van_der_waals"][inside] < 0)
    total = sum(comps.values())
    assert np.allclose(total, run.force, rtol=1e-12, atol=1e-25)


@pytest.mark.slow
def test_a_neck_too_sharp_for_the_grid_ends_with_snap_in_error_and_its_partial_run():
    """vdW cut off at 0.1 nm on the same wall (Tabor-like parameter ~1e2): the neck's edge is narrower than the
    grid resolves, the step collapses at snap-in, and the run ends with SnapInError carrying the run so far."""
    with pytest.raises(ae.SnapInError) as info:
        simulate_contact_dae(_dlvo_scene(1e-21, 0.02), preset="fast", samples=60, gap_floor=1e-10, max_steps=20000)
    part = info.value.partial
    assert part.time.size >= 5 and np.all(np.isfinite(part.force))
    assert set(part.regime) <= set(REGIMES)


def test_simulate_contact_selects_the_dae():
    t = np.array([0.0, 1.0, 2.0, 3.0])
    z = np.array([50e-9, 20e-9, -10e-9, -10e-9])
    scene = _scene(t, z)
    run = ae.simulate_contact(scene, formulation="dae", preset="fast", samples=10, gap_floor=2e-10)
    assert run.stats["formulation"] == "dae" and run.stats["gap_floor"] == 2e-10
    with pytest.raises(ValueError, match="adhesion"):
        ae.simulate_contact(scene, formulation="dae", adhesion=ae.JKRAdhesion(1e-4))
    with pytest.raises(ValueError, match="formulation"):
        ae.simulate_contact(scene, formulation="dea")
    with pytest.raises(ValueError, match="gap_floor"):
        ae.simulate_contact(scene, gap_floor=1e-10)


def test_bad_input_is_refused_by_name():
    t = np.array([0.0, 1.0, 2.0, 3.0])
    scene = _scene(t, np.array([50e-9, 20e-9, -10e-9, -10e-9]))
    with pytest.raises(ValueError, match="gap_floor"):
        simulate_contact_dae(scene, gap_floor=0.0)
    with pytest.raises(ValueError, match="gap_floor"):
        simulate_contact_dae(scene, gap_floor=5e-9)  # not small against the 50 nm start
    with pytest.raises(ValueError, match="preset"):
        simulate_contact_dae(scene, preset="quick")
    with pytest.raises(ValueError, match="on_snap_in"):
        simulate_contact_dae(scene, on_snap_in="never")
    with pytest.raises(TypeError, match="deformable"):
        simulate_contact_dae(ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.RigidWall(),
                                      ae.MeasuredMotion(t, np.array([50e-9, 40e-9, 30e-9, 30e-9]))))


def test_on_snap_in_stop_ends_at_the_first_contact():
    t = np.array([0.0, 1.0, 2.0, 3.0])
    scene = _scene(t, np.array([50e-9, 20e-9, -10e-9, -10e-9]))
    with pytest.raises(ae.SnapInError, match="on_snap_in='stop'") as info:
        simulate_contact_dae(scene, preset="fast", samples=10, on_snap_in="stop")
    part = info.value.partial
    assert set(part.regime) == {"hydrodynamic"} and [e.kind for e in part.events] == ["contact"]


def test_the_regularised_law_and_its_derivative():
    law = RegularisedContact(1e-10, 1e5)
    h = np.array([1e-10, 2e-10, 1e-9])
    assert law.pressure(h) == pytest.approx([1e5, 1e5 / 512, 1e5 * 1e-9])
    eps = 1e-6
    num = (law.pressure(h * (1 + eps)) - law.pressure(h * (1 - eps))) / (2 * eps * h)
    assert np.allclose(law.dpressure_dgap(h), num, rtol=1e-8)
    # Derjaguin: 2 pi R int_gap^inf p dh
    from scipy import integrate

    val = integrate.quad(lambda x: float(law.pressure(x)), 2e-10, 1e-7, epsabs=0, epsrel=1e-12)[0]
    assert law.derjaguin_force(2e-10, R) == pytest.approx(2 * math.pi * R * val, rel=1e-9)
    with pytest.raises(ValueError):
        RegularisedContact(0.0, 1e5)


def test_a_viscoelastic_contact_relaxes_as_lee_and_radok_say():
    """Zener half-space (E_r = 100 kPa, E_g = 300 kPa, tau = 2 s) indented to 100 nm in 5 s from first touch and
    held: the force is Lee and Radok's hereditary Hertz force int E(t - s) dPhi/ds ds (the contact grows) to 1e-2
    beyond 30 nm (5.3e-3 measured), and ends on the rubbery Hertz force to 3e-3 (2.4e-3: the floor's shift)."""
    Er, Eg, tau = 100e3, 300e3, 2.0
    wall = ae.ViscoelasticHalfSpace(ae.Zener(rubbery_modulus=Er, glassy_modulus=Eg, relaxation_time=tau), NU)
    t = np.array([0.0, 2.5, 5.0, 7.5, 10.0, 20.0, 30.0])
    z = np.array([50e-9, 25e-9, 0.0, -50e-9, -100e-9, -100e-9, -100e-9])
    scene = _scene(t, z, wall=wall)
    run = simulate_contact_dae(scene, preset="fast", samples=30)
    # the hereditary force by quadrature on a fine grid of the prescribed indentation
    s = np.linspace(0.0, 30.0, 30001)
    phi = _hertz(-np.asarray(scene.motion.apex_height(s), dtype=float)) / ESTAR  # force per unit E* [N/Pa]
    dphi = np.diff(phi)
    s_mid = 0.5 * (s[1:] + s[:-1])
    deep = run.indentation > 30e-9
    for tn, F in zip(run.time[deep], run.force[deep]):
        past = s_mid < tn
        E_t = Er + (Eg - Er) * np.exp(-(tn - s_mid[past]) / tau)
        ref = float(np.sum(E_t * dphi[past])) / (1 - NU**2)
        assert abs(F / ref - 1) < 1e-2
    assert 0 < run.force[-1] / (_hertz(run.indentation[-1]) * Er / E) - 1 < 3e-3
    assert run.regime[-1] == "contact"


def test_a_cantilever_snaps_in_and_pulls_off_through_van_der_waals():
    """Sphere on a 0.5 N/m cantilever, base 100 nm above a 10 MPa half-space -> 200 nm past it -> 400 nm above, van
    der Waals (A = 1e-21 J) cut off at a 0.5 nm floor: the jump to contact is a snap-in the run goes through (the
    film damps it), then the contact, a pull-off on retract and free flight; the spring balance k (Z - Z_base) = F
    holds at every sample."""
    k = 0.5
    motion_t = np.array([0, 0.3, 0.4, 1.0, 1.1])
    motion_z = np.array([100e-9, -200e-9, -200e-9, 400e-9, 400e-9])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.ElasticHalfSpace(1e7, NU), ae.MeasuredMotion(motion_t, motion_z),
                         surface_forces=[ae.VanDerWaals(1e-21)], cantilever=ae.Cantilever(k))
    run = simulate_contact_dae(scene, preset="fast", samples=100, gap_floor=5e-10)
    assert [e.kind for e in run.events] == ["snap-in", "pull-off"]
    assert run.regime[0] == "hydrodynamic" and run.regime[-1] == "hydrodynamic" and "contact" in run.regime
    # adhesion: the static force is tensile at both jumps (the neck holds the sphere; -3.2e-10 N at pull-off, of
    # the order of the 2 pi R W = 7.9e-10 N the law's W = 2.5e-5 J/m^2 gives)
    assert all(e.static_force < 0 for e in run.events)
    # (the pull-off event is found where the gap has opened, after the jump: the pull-off force a cantilever records
    # is its most tensile force, 1.27 x 2 pi R W at this speed, the film's suction 0.45 of it)
    tension = run.stats["largest_tension"]
    assert tension["force"] < run.events[1].static_force and tension["drag_force"] < 0
    assert np.all(np.isfinite(run.force))
    scale = np.abs(run.force).max()
    assert np.max(np.abs(k * (run.apex_height - run.base_height) - run.force)) < 1e-6 * scale
    # in contact the sphere indents the wall: the apex is below the undeformed wall at the dwell
    dwell = (run.time > 0.3) & (run.time < 0.4)
    assert np.all(run.apex_height[dwell] < 0) and np.all(run.contact_radius[dwell] > 0)


# -- adhesion: the law pair's work of adhesion, the DMT limit, the cantilever's jump --------------------------------

def _vdw_scene(E, k=0.1, speed=1e-8, depth=5e-9, floor=5e-10):
    """A sphere on a cantilever (k [N/m]) whose base runs from 100 floors above a half-space to ``depth`` past it,
    dwells and retracts 20 nm beyond the start, at ``speed`` [m/s]; van der Waals A = 1e-21 J."""
    top = 100 * floor + 1e-9
    T1 = (top + depth) / speed
    T2 = (top + depth + 20e-9) / speed
    t = np.array([0.0, T1, 1.05 * T1, 1.05 * T1 + T2])
    z = np.array([top, -depth, -depth, top + 20e-9])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.ElasticHalfSpace(E, NU), ae.MeasuredMotion(t, z),
                        surface_forces=[ae.VanDerWaals(1e-21)], cantilever=ae.Cantilever(k))


def test_the_law_pairs_work_of_adhesion_is_the_closed_form():
    """vdW plus the floor's repulsion: q = -A / 6 pi h^3 + P (h_c / h)^9, P = E* + A / 6 pi h_c^3, so
    z0 = h_c (6 pi h_c^3 P / A)^(1/6), W = (3/4) A / (12 pi z0^2) (the repulsion takes a quarter of vdW's work), and
    the Tabor parameter (R W^2 / E*^2 z0^3)^(1/3); and W against a quadrature of q from z0 out."""
    from scipy import integrate

    from afm_ehd.solvers.contact_dae import contact_law
    from afm_ehd.solvers.contact_dae_adhesion import law_adhesion

    A, hc = 1e-21, 5e-10
    for E in (1e6, 1e7, 1e9):
        scene = _vdw_scene(E)
        estar = E / (1 - NU**2)
        P = estar + A / (6 * math.pi * hc**3)
        assert contact_law(scene, hc).reference == pytest.approx(P, rel=1e-14)
        z0 = hc * (6 * math.pi * hc**3 * P / A) ** (1 / 6)
        W = 0.75 * A / (12 * math.pi * z0**2)
        got = law_adhesion(scene, hc)
        assert got.equilibrium_gap == pytest.approx(z0, rel=1e-10)
        assert got.work == pytest.approx(W, rel=1e-10)
        assert got.tabor == pytest.approx((R * W**2 / (estar**2 * z0**3)) ** (1 / 3), rel=1e-10)
        assert got.dmt_pull_off == pytest.approx(2 * math.pi * R * W, rel=1e-12)

        def q(h):
            return -A / (6 * math.pi * h**3) + P * (hc / h) ** 9

        quad = -integrate.quad(q, z0, 1e-6, epsabs=0, epsrel=1e-12, limit=200)[0] + A / (12 * math.pi * 1e-12)
        assert got.work == pytest.approx(quad, rel=1e-8)
    # no attraction: no work of adhesion
    assert law_adhesion(_scene(np.arange(4.0), np.array([50e-9, 40e-9, 30e-9, 30e-9])), 1e-10).work == 0.0


def test_the_static_pull_off_of_the_law_pair_goes_from_dmt_towards_maugis():
    """The static force-distance curve of the DAE's laws on its grid (no film): its most tensile force is DMT's
    2 pi R W for a stiff wall (mu = 2.3e-3: 5e-4 below it measured; mu = 2.6e-2: 3.2e-3) and falls below it as
    mu grows, towards the Maugis-Dugdale pull-off of the same W at lambda = 1.16 mu (mu = 0.29: 1.873 pi R W against
    Maugis' 1.794, the two laws' shapes differ; within 6e-2 of it and below 2 pi R W)."""
    from afm_ehd.solvers.contact_dae_adhesion import law_adhesion, static_force_curve

    Z = np.linspace(-3e-9, 5e-9, 121)
    for E, tol in ((1e9, 1e-3), (1e8, 5e-3)):
        scene = _vdw_scene(E)
        adh = law_adhesion(scene, 5e-10)
        curve = static_force_curve(scene, Z, preset="fast", gap_floor=5e-10)
        assert curve.complete
        assert abs(curve.force.min() / -adh.dmt_pull_off - 1) < tol
    scene = _vdw_scene(1e7)
    adh = law_adhesion(scene, 5e-10)
    curve = static_force_curve(scene, Z, preset="fast", gap_floor=5e-10)
    md = ae.MaugisDugdale(work=adh.work, range=0.97 * adh.equilibrium_gap)
    maugis = [p.force for p in ae.contact_curve(ae.Sphere(R), ae.ElasticHalfSpace(1e7, NU),
                                                contact_radii=np.geomspace(1e-9, 2e-6, 80), adhesion=md).pull_off
              if p.control == "load"][0]
    pull = curve.force.min()
    assert 0 < -pull < 0.99 * adh.dmt_pull_off
    assert abs(pull / maugis - 1) < 6e-2


@pytest.fixture(scope="module")
def dmt_run():
    return simulate_contact_dae(_vdw_scene(1e8), preset="fast", samples=300, gap_floor=5e-10)


def test_a_slow_pull_off_on_a_stiff_wall_is_dmts_and_the_static_curves(dmt_run):
    """A 100 MPa half-space (mu = 2.6e-2) on a 0.1 N/m cantilever at 10 nm/s: the film's share of the force at the
    largest tension is below 1e-2 (criterion: the Reynolds drag 6 pi eta R^2 V / z0 at the base speed, 3.6e-12 N,
    against 2 pi R W = 3.7e-10 N; at the largest tension the sphere already moves faster than the base: 0.7e-2), and
    the pull-off force (the most tensile force, at any step) is DMT's 2 pi R W to 1e-2 (3.8e-3 measured), its static
    part the static curve's minimum to 5e-3 (1e-5); along the retract, while the contact holds, the
    static part of the force follows the static curve at the same apex height; the cantilever jumps off where the
    curve's stiffness dF/dZ reaches k: the apex then leaves faster than the base. The regime is "adhesive neck"
    (in contact, static force tensile) between "contact" and the pull-off."""
    from afm_ehd.solvers.contact_dae_adhesion import law_adhesion, static_force_curve

    run, k = dmt_run, 0.1
    scene = _vdw_scene(1e8)
    adh = law_adhesion(scene, 5e-10)
    V = 1e-8
    assert 6 * math.pi * MU * R**2 * V / adh.equilibrium_gap < 1e-2 * adh.dmt_pull_off
    tension = run.stats["largest_tension"]
    assert abs(tension["drag_force"]) < 1e-2 * abs(tension["force"])
    assert abs(tension["force"] / -adh.dmt_pull_off - 1) < 1e-2
    curve = static_force_curve(scene, np.linspace(-5e-9, 10e-9, 301), preset="fast", gap_floor=5e-10)
    assert abs((tension["force"] - tension["drag_force"]) / curve.force.min() - 1) < 5e-3
    Zj, Fj = curve.cantilever_jump(k)
    assert Fj < 0 and Zj > curve.apex_height[np.argmin(curve.force)]
    # the retract through the neck, before the jump: on the static curve to 2e-2 of 2 pi R W (1.45e-2 measured, the
    # fast preset's 1e-2 tolerance)
    retract = (run.time > run.events[0].time) & (np.gradient(run.base_height, run.time) > 0)
    held = retract & (run.apex_height < Zj) & np.array([g == "adhesive neck" for g in run.regime])
    assert held.sum() > 10
    static = run.force[held] - run.drag_force[held]
    assert np.max(np.abs(static - np.interp(run.apex_height[held], curve.apex_height, curve.force))) \
        < 2e-2 * adh.dmt_pull_off
    # the regimes and their order: the snap-in lands on a neck held by tension (the cantilever pulls back), the
    # load turns compressive, and on retract tensile again until the pull-off
    regimes = [g for i, g in enumerate(run.regime) if i == 0 or g != run.regime[i - 1]]
    assert regimes == ["hydrodynamic", "adhesive neck", "contact", "adhesive neck", "hydrodynamic"]
    neck = np.array([g == "adhesive neck" for g in run.regime])
    assert np.all(run.force[neck] - run.drag_force[neck] < 0) and np.all(run.contact_radius[neck] > 0)
    assert [e.kind for e in run.events] == ["snap-in", "pull-off"]


def test_the_static_curve_refuses_bad_input_by_name():
    from afm_ehd.solvers.contact_dae_adhesion import StaticForceCurve, static_force_curve

    scene = _vdw_scene(1e8)
    with pytest.raises(ValueError, match="apex_heights"):
        static_force_curve(scene, [1e-9, float("nan")], gap_floor=5e-10)
    with pytest.raises(ValueError, match="gap_floor"):
        static_force_curve(scene, [1e-9], gap_floor=-1.0)
    curve = StaticForceCurve(np.array([0.0, 1e-9, 2e-9]), np.array([-1e-10, -2e-10, -1e-10]),
                             np.array([-0.1, 0.05, 0.2]), np.zeros(3), True)
    with pytest.raises(ValueError, match="spring_constant"):
        curve.cantilever_jump(0.0)
    # the jump: dF/dZ crosses k = 0.1 a third of the way from the 2nd to the 3rd point
    assert curve.cantilever_jump(0.1) == pytest.approx((1e-9 + 1e-9 / 3, -2e-10 + 1e-10 / 3), rel=1e-12)
    assert curve.cantilever_jump(1.0) is None
