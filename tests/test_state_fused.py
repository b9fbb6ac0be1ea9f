"""The state's one-piece residual and Jacobian (System._fused_residual/_fused_jacobian) against its blocks.

The elastic-wall block sets (pressure, deflection, apex) write their rows in one function for speed; the
blocks' own ``residual``/``jacobian`` methods stay the definition (viscoelastic walls use them). Both must
give the same rows to round-off, at random states of every block set the fused path serves.
"""
import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.solvers.problem import Problem
from afm_ehd.solvers.state import System

R = 10e-6


def _scene(kind):
    forces = (ae.VanDerWaals(1e-20), ae.DoubleLayer(0.05, debye_length=5e-9))
    motion = ae.Approach(100e-9, 20e-9, 1e-6)
    if kind == "layer":
        return ae.Scene(ae.Sphere(R), ae.Fluid(1e-3), ae.ElasticLayer(1e6, 0.45, 1e-6), motion, forces)
    if kind == "layer-slip":
        return ae.Scene(ae.Sphere(R), ae.Fluid(1e-3), ae.ElasticLayer(1e6, 0.45, 1e-6), motion, forces,
                        slip=ae.Slip(5e-9, 2e-9))
    if kind == "cantilever":
        return ae.Scene(ae.Sphere(R), ae.Fluid(1e-3), ae.ElasticHalfSpace(1e6, 0.45), motion, forces,
                        cantilever=ae.Cantilever(0.5))
    if kind == "rigid-cantilever":
        return ae.Scene(ae.Sphere(R), ae.Fluid(1e-3), ae.RigidWall(), motion, forces, cantilever=ae.Cantilever(0.5))
    raise ValueError(kind)


def _state(system, rng):
    pb = system.pb
    x = np.zeros(system.size)
    xdot = np.zeros(system.size)
    sl = system.slices
    x[sl["pressure"]] = pb.p_scale * rng.uniform(0.1, 1.0, pb.N - 1)
    xdot[sl["pressure"]] = pb.p_scale * rng.standard_normal(pb.N - 1)
    if "deflection" in sl:
        x[sl["deflection"]] = -0.2 * pb.min_gap * rng.uniform(0.0, 1.0, pb.N)
        xdot[sl["deflection"]] = 1e-6 * rng.standard_normal(pb.N)
    if "apex" in sl:
        x[sl["apex"]] = 2.0 * pb.min_gap
        xdot[sl["apex"]] = -1e-6
    return x, xdot


@pytest.mark.parametrize("kind", ["layer", "layer-slip", "cantilever", "rigid-cantilever"])
def test_fused_rows_equal_the_blocks_rows(kind):
    pb = Problem(_scene(kind), "fast")
    system = System(pb)
    assert system._fused
    rng = np.random.default_rng(7)
    for _ in range(3):
        x, xdot = _state(system, rng)
        t, a0 = 0.5 * pb.motion.duration, 1.0 / (1e-3 * pb.motion.time_scale)
        fused = system.residual(system.evaluate(t, x, xdot))
        blocks = np.concatenate([b.residual(system.evaluate(t, x, xdot)) for b in system.blocks])
        for b in system.blocks:  # each block's rows against its own size (rows differ by decades)
            ref = blocks[b.slice]
            assert np.abs(fused[b.slice] - ref).max() <= 1e-13 * np.abs(ref).max(), b.name
        J = system.jacobian(system.evaluate(t, x, xdot), a0)
        system._fused = False
        try:
            J_blocks = system.jacobian(system.evaluate(t, x, xdot), a0)
        finally:
            system._fused = True
        Js, Jb = J * system.scale[None, :], J_blocks * system.scale[None, :]
        assert (np.abs(Js - Jb).max(axis=1) <= 1e-13 * np.abs(Jb).max(axis=1)).all()
