"""Force curves to static force laws, checked against an independent ODE model (tests/reference_curves.py)."""
import dataclasses
import math
import warnings

import numpy as np
import pytest

import afm_ehd
from afm_ehd.analysis.forcecurves import (ContactPointError, DragModel, HysteresisWarning,
                                          UnconstrainedParameterWarning, compare_segments, derjaguin_energy,
                                          fit_dlvo, preprocess, remove_drag, rigid_drag, static_law,
                                          velocity_series)
from reference_curves import Truth, noisy_curve

TRUTH = Truth()


def processed(seed, truth=TRUTH, **drag):
    c, z_true = noisy_curve(truth, seed)
    p = preprocess(c)
    # the generator's no-slip planes lie 1 nm (its hard core) below the contact zero
    q = remove_drag(p, DragModel(truth.viscosity, gap_offset=truth.core, **drag))
    # the measured zero sits at the hard core; the true gap is D + shift
    shift = q.last_step("zero_separation").parameters["contact"] - z_true
    return q, shift


def test_rigid_drag_matches_forward_model_on_an_approach():
    R, mu, V = 10e-6, 1e-3, 1e-6
    res = afm_ehd.simulate(afm_ehd.Scene(afm_ehd.Sphere(R), afm_ehd.Fluid(mu), afm_ehd.RigidWall(),
                                         motion=afm_ehd.Approach(200e-9, 20e-9, V)), tolerance=1e-4)
    df = res.to_dataframe()
    F = rigid_drag(df["gap"].to_numpy(), -V, mu, R)
    np.testing.assert_allclose(F, df["force"].to_numpy(), rtol=1e-3)


def test_baseline_and_contact_recovered():
    c, z_true = noisy_curve(TRUTH, 3)
    p = preprocess(c)
    z = p.last_step("zero_separation").parameters
    assert z["zero"] == "constant_compliance" and abs(z["slope"] + 1) < 0.01
    # hard core at 1 nm: the compliance line meets zero deflection there
    assert abs(z["contact"] - z_true - TRUTH.core) < 3 * z["contact_se"] + 0.1e-9
    speeds = p.last_step("estimate_speed").parameters
    assert speeds["approach"] == pytest.approx(TRUTH.speed, rel=1e-9)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_static_force_within_two_se_at_90_percent(seed):
    q, shift = processed(seed)
    for seg in ("approach", "retract"):
        law = static_law(q, seg)
        r = (law.force - TRUTH.static_force(law.separation + shift)) / law.force_se
        assert np.mean(np.abs(r) < 2) >= 0.90, seg
        assert law.excluded > 0  # contact samples are counted, not silently dropped


def test_drag_removal_matters_and_leaves_no_hysteresis():
    truth = dataclasses.replace(TRUTH, viscosity=10e-3)
    q, shift = processed(4, truth)
    a, r = static_law(q, "approach"), static_law(q, "retract")
    with warnings.catch_warnings():
        warnings.simplefilter("error", HysteresisWarning)
        h = compare_segments(a, r, 2e-9)
    assert not h.significant
    # without drag removal the same data show strong (hydrodynamic) hysteresis
    raw = [dataclasses.replace(l, force=l.force + q["force_hydrodynamic"][q.segment_slices()[l.segment]][
        q.segment(l.segment)["drag_valid"] > 0.5]) for l in (a, r)]
    with pytest.warns(HysteresisWarning, match="not hydrodynamic"):
        assert compare_segments(*raw, 2e-9).significant


def test_derjaguin_energy():
    q, _ = processed(0)
    law = static_law(q)
    w, w_se = derjaguin_energy(law)
    np.testing.assert_allclose(w * 2 * math.pi * TRUTH.radius, law.force, rtol=1e-14)


def test_dlvo_fit_recovers_parameters_small():
    """Seeded small version of benchmarks/force_curve_trials.py (100 trials there)."""
    hits, n = 0, 0
    for seed in range(5):
        q, shift = processed(seed)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UnconstrainedParameterWarning)
            fit = fit_dlvo(static_law(q), separation_range=(2e-9, 200e-9))
        true = {"A": TRUTH.hamaker, "psi": TRUTH.potential, "debye_length": TRUTH.debye_length, "offset": shift}
        for k, v in true.items():
            hits += abs(fit.values[k] - v) < 2 * fit.stderr[k]
            n += 1
        assert fit.values["concentration"] == pytest.approx(0.000926, rel=0.1)
    assert hits / n >= 0.85


@pytest.mark.slow
def test_dlvo_fit_recovers_parameters_fuller():
    counts = dict.fromkeys(("A", "psi", "debye_length", "offset"), 0)
    N = 30
    for seed in range(N):
        q, shift = processed(seed)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UnconstrainedParameterWarning)
            fit = fit_dlvo(static_law(q), separation_range=(2e-9, 200e-9))
        true = {"A": TRUTH.hamaker, "psi": TRUTH.potential, "debye_length": TRUTH.debye_length, "offset": shift}
        for k in counts:
            counts[k] += abs(fit.values[k] - true[k]) < 2 * fit.stderr[k]
    assert all(v >= 0.85 * N for v in counts.values()), counts


def test_hamaker_unconstrained_far_from_contact_warns():
    q, _ = processed(0)
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always", UnconstrainedParameterWarning)
        fit = fit_dlvo(static_law(q), separation_range=(40e-9, 200e-9))
    named = {w.message.parameter for w in rec if issubclass(w.category, UnconstrainedParameterWarning)}
    assert "A" in named and any(m.startswith("A:") for m in fit.warnings)


def test_free_zero_requires_fitted_offset():
    c, _ = noisy_curve(TRUTH, 0)
    q = remove_drag(preprocess(c, contact="free"), DragModel(TRUTH.viscosity))
    with pytest.raises(ValueError, match="offset"):
        fit_dlvo(static_law(q), fix=("offset",))


def test_soft_coating_no_contact_point_named():
    c, _ = noisy_curve(TRUTH, 0)
    # a soft coating: the deflection rises with half the base travel, never with all of it
    d = np.array(c["deflection_voltage"])
    z = c["base_height"]
    zc = 3.7e-6
    d = d + np.where(z < zc, -0.5 * (z - zc), 0.0) / TRUTH.sensitivity
    soft = afm_ehd.measurements.ForceCurve({"time": c["time"], "base_height": z, "deflection_voltage": d,
                                            "segment": c["segment"]}, c.metadata)
    with pytest.raises(ContactPointError, match="no sharp contact point") as exc:
        preprocess(soft)
    assert exc.value.field == "contact" and exc.value.slope is not None


def test_velocity_series_intercept_and_viscosity():
    curves, shift = [], None
    for V in (2e-6, 5e-6, 10e-6):
        truth = dataclasses.replace(TRUTH, speed=V, viscosity=5e-3, rate=50e3 * V / 5e-6)
        c, z_true = noisy_curve(truth, 1)
        p = preprocess(c)
        curves.append(p)
        shift = shift if shift is not None else p.last_step("zero_separation").parameters["contact"] - z_true
    vs = velocity_series(curves, 2e-9, separation_range=(3e-9, 100e-9))
    assert abs(vs.viscosity - 5e-3) < 3 * vs.viscosity_se
    assert abs(vs.slip_length) < 3 * vs.slip_length_se + 0.5e-9
    r = (vs.static.force - TRUTH.static_force(vs.static.separation + shift)) / vs.static.force_se
    assert np.mean(np.abs(r) < 2) >= 0.9


# (was marked slow at 9 min; 2-5 s since the soft drag runs on a smooth trajectory model)
def test_soft_wall_drag_tends_to_rigid_for_a_stiff_wall():
    # nearly noise-free, so the two velocity estimates (smoothed derivative vs the model's interpolant) agree
    c, _ = noisy_curve(TRUTH, 0, white=1e-13, coloured=0.0)
    p = preprocess(c)
    common = {"gap_offset": TRUTH.core, "min_separation": 2e-9}
    rigid = remove_drag(p, DragModel(TRUTH.viscosity, **common))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", afm_ehd.ModelValidityWarning)  # the far part of the ramp has D/R ~ 0.16
        soft = remove_drag(p, DragModel(TRUTH.viscosity, wall=afm_ehd.ElasticHalfSpace(1e12, 0.3), tolerance=1e-3,
                                        **common))
    # on the approach away from the jump to contact, where both velocity estimates follow the trajectory
    # (after the pull-off the tip relaxes faster than either smoother resolves)
    ok = (soft["drag_valid"] > 0.5) & (p["separation"] > 10e-9) & (p["segment"] == 0)
    scale = np.max(np.abs(rigid["force_hydrodynamic"][ok]))
    np.testing.assert_allclose(soft["force_hydrodynamic"][ok], rigid["force_hydrodynamic"][ok], atol=1e-2 * scale)
    # a soft wall lowers the drag near contact
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", afm_ehd.ModelValidityWarning)
        soft2 = remove_drag(p, DragModel(TRUTH.viscosity, wall=afm_ehd.ElasticHalfSpace(1e5, 0.5), tolerance=1e-3,
                                         **common))
    near = ok & (p["separation"] < 5e-9) & (p["segment"] == 0)
    assert np.all(np.abs(soft2["force_hydrodynamic"][near]) < np.abs(rigid["force_hydrodynamic"][near]))


def test_dlvo_fit_options():
    q, shift = processed(1)
    law = static_law(q)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnconstrainedParameterWarning)
        # Debye length fixed from the salt concentration: not varied, no SE
        fixed = fit_dlvo(law, concentration=0.000926, separation_range=(2e-9, 200e-9))
        assert "debye_length" not in fixed.stderr and not fixed.params["debye_length"].vary
        assert fixed.values["debye_length"] == pytest.approx(9.96e-9, rel=0.01)
        # asymmetric: with the probe's potential given, the wall's follows from the tanh product
        asym = fit_dlvo(law, probe_potential=0.08, separation_range=(2e-9, 200e-9))
    import math as m
    kT4 = 4 * 1.380649e-23 * 298.15 / 1.602176634e-19
    prod = m.tanh(asym.values["psi_wall"] / kT4) * m.tanh(0.08 / kT4)
    assert prod == pytest.approx(m.tanh(TRUTH.potential / kT4) ** 2, rel=0.1)
    assert asym.values["psi_probe"] == 0.08 and not asym.params["psi_probe"].vary
    assert set(fixed.table().index) >= {"A", "psi", "debye_length", "offset", "concentration"}
    # fixing by the physics name or the fit name is the same fit
    a = fit_dlvo(law, fix=("hamaker",), separation_range=(2e-9, 200e-9), warn=False)
    b = fit_dlvo(law, fix=("A",), separation_range=(2e-9, 200e-9), warn=False)
    assert a.values == b.values and not a.params["A"].vary
    with pytest.raises(ValueError, match="fix holds 'radius'"):
        fit_dlvo(law, fix=("radius",))


def test_force_map_container():
    from afm_ehd.measurements import ForceMap

    curves = []
    for i in range(6):
        c, _ = noisy_curve(TRUTH, i)
        curves.append(c.with_metadata(grid_index=(i % 3, i // 3), position=(i * 1e-6, 0.0), index=i))
    fmap = ForceMap(curves, (3, 2))
    done = fmap[:2].apply(preprocess)
    assert len(done) == 2 and all("separation" in c for c in done)
    grid = fmap.grid(np.arange(6.0))
    assert grid.shape == (2, 3) and grid[1, 2] == 5.0
    assert list(fmap.positions()["grid_x"]) == [0, 1, 2, 0, 1, 2]
    with pytest.raises(ValueError, match="outside the map shape"):
        ForceMap(curves, (2, 2))


def test_samples_beside_contact_and_jumps_are_left_out_or_honest():
    # the smoothed dD/dt of a sample whose filter window reaches the snap-in, the pull-off or contact
    # averages across that kink: before such samples were left out, 25 % of those within 10 samples of
    # a left-out one lay outside 2 SE of the true static force (89 % just before the snap-in)
    inside, total, edge = 0, 0, 0
    for seed in range(4):
        q, shift = processed(seed)
        valid = q["drag_valid"] > 0.5
        D, F, se = q["separation"], q["force_static"], q["force_static_se"]
        edge += q.last_step("remove_drag").parameters["filter_edge_samples"]
        for sl in q.segment_slices().values():
            out = np.flatnonzero(~valid[sl])
            if out.size == 0:
                continue
            near = np.flatnonzero(valid[sl])
            near = near[np.min(np.abs(near[:, None] - out[None, :]), axis=1) <= 10] + sl.start
            r = (F[near] - TRUTH.static_force(D[near] + shift)) / se[near]
            inside += int(np.sum(np.abs(r) < 2))
            total += near.size
    assert edge > 0 and total >= 40
    assert inside / total >= 0.9
