"""Newton Jacobians of the time-domain state against central finite differences (shared by the solver tests)."""
import numpy as np


def jacobian_error(system, t, x, a0, xdot0, step=1e-6) -> float:
    """Largest row-relative difference between ``system``'s Jacobian and central differences of its residual.

    The state ``x`` is perturbed by ``step`` times each unknown's scale, with the BDF relation
    ``xdot = a0 x + xdot0``; rows and columns are compared in scaled units, each row against its
    own largest finite-difference entry.
    """
    J = system.jacobian(system.evaluate(t, x, a0 * x + xdot0), a0)
    fd = np.empty_like(J)
    for j in range(x.size):
        e = step * system.scale[j]
        xp, xm = x.copy(), x.copy()
        xp[j] += e
        xm[j] -= e
        fd[:, j] = (system.residual(system.evaluate(t, xp, a0 * xp + xdot0))
                    - system.residual(system.evaluate(t, xm, a0 * xm + xdot0))) / (2 * e)
    Js, fds = J * system.scale[None, :], fd * system.scale[None, :]
    return float((np.abs(Js - fds).max(axis=1) / np.abs(fds).max(axis=1)).max())
