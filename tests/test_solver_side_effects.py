"""Issue 17 items 9 and 10: no lasting side effects, fast snap-in verdicts."""
import threading
import time

import numpy as np
import pytest
from threadpoolctl import threadpool_info, threadpool_limits

import afm_ehd as ae
from afm_ehd.solvers._setup import serial_blas


def blas_threads():
    return [p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"]


def test_interleaved_thread_limits_restore_the_process_setting():
    if not blas_threads():
        pytest.skip("no BLAS library visible to threadpoolctl")
    with threadpool_limits(limits=2, user_api="blas"):
        before = blas_threads()
        a, b = serial_blas(), serial_blas()
        # A enters, B enters, A leaves, B leaves: the order that left BLAS at 1 thread
        a.__enter__()
        b.__enter__()
        assert set(blas_threads()) == {1}
        a.__exit__(None, None, None)
        assert set(blas_threads()) == {1}  # B still runs
        b.__exit__(None, None, None)
        assert blas_threads() == before


def test_two_overlapping_simulations_leave_blas_as_they_found_it():
    if not blas_threads():
        pytest.skip("no BLAS library visible to threadpoolctl")
    scene = ae.Scene(ae.Sphere(1e-5), ae.Fluid(1e-3), ae.RigidWall(), ae.Oscillation(20e-9, 10e-9, 100.0, cycles=3))
    with threadpool_limits(limits=2, user_api="blas"):
        before = blas_threads()
        results, errors = [], []

        def run(delay):
            try:
                time.sleep(delay)
                results.append(ae.simulate(scene, samples=100))
            except Exception as exc:  # pragma: no cover - reported below
                errors.append(exc)

        threads = [threading.Thread(target=run, args=(d,)) for d in (0.0, 0.02)]
        for th in threads:
            th.start()
        for th in threads:
            th.join()
        assert not errors and len(results) == 2
        assert blas_threads() == before
        np.testing.assert_array_equal(results[0].force, results[1].force)


def test_snap_in_at_the_start_is_declared_before_the_runs_grid_is_built(monkeypatch):
    # a 100 Pa gel layer with van der Waals snaps in at t = 0: the run's grid (out to the sphere's radius) took
    # ~45 s to build (for 1 Pa) before the static test declared it; the verdict needs only the motion's own range
    from afm_ehd.solvers import time_domain

    def no_problem(*args, **kwargs):
        raise AssertionError("the run's discretisation was built before the static snap-in test")

    monkeypatch.setattr(time_domain, "Problem", no_problem)
    s = ae.Scene(ae.Sphere(1e-3), ae.Fluid(1e-3), ae.ElasticLayer(100.0, 0.45, 5e-6), ae.Oscillation(50e-9, 45e-9, 1.0),
                 (ae.VanDerWaals(1e-20),))
    with pytest.raises(ae.SnapInError) as info:
        ae.simulate(s)
    assert info.value.time == 0.0 and info.value.gap == pytest.approx(95e-9)
