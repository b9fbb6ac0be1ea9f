"""The :meth:`Scene.describe` entries of a scene that works in contact (its reference apex below the wall).

A motion such as :class:`~afm_ehd.scene.motion.IndentationModulation` holds
the apex at ``-depth`` below the undeformed wall: the out-of-contact groups
(``epsilon = D/R``, ``alpha = h0/D``, the viscous pressure ``3 mu R V /
D_min^2`` and the one-way coupling estimates) would be formed from a negative
gap and mean nothing there. What matters in contact is how deep the probe
is against its radius (Hertz, small strain), how small the modulation is
against the working depth (linear response about it), how thick a layer is
against the contact radius, and, on a viscoelastic wall, where the
modulation's frequency sits against the material's relaxation times.
"""
from __future__ import annotations

import math

from ..physics import profiles


def contact_depth(scene) -> float:
    """Working indentation [m] of the unloaded apex, ``-(reference height + cantilever offset)``; > 0 in contact."""
    offset = scene.cantilever.offset if scene.cantilever is not None else 0.0
    return -(scene.motion.reference_gap + offset)


def _relaxation_times(modulus, frequency: float) -> tuple:
    """The modulus's relaxation (and retardation) times [s], () for one without discrete times (a power law)."""
    rel = modulus.relaxation((frequency / 10.0, frequency * 10.0))  # the band only matters to a fitted series
    if rel.band is not None:  # a fitted series: its times are the fit's grid, not the material's
        return ()
    times = tuple(rel.relaxation_times)
    if rel.viscosity > 0 and rel.equilibrium_modulus > 0:  # Kelvin-Voigt's retardation time eta / E
        times += (rel.viscosity / rel.equilibrium_modulus,)
    return times


def contact_description(scene, frequency: float) -> tuple:
    """``(groups, scales, effects, notes)`` of a scene whose unloaded apex works at ``contact_depth(scene) > 0``.

    ``frequency`` [Hz] is the motion's (its modulation's for an indentation
    modulation). The contact scales are Hertz's for the half-space of the
    top material at that frequency: contact radius ``a = sqrt(R delta)``,
    force ``4 E sqrt(R) delta^1.5 / 3 (1 - nu^2)`` and contact stiffness
    ``2 a E / (1 - nu^2)``.
    """
    m, R, wall = scene.motion, scene.probe.radius, scene.wall
    delta, amp = contact_depth(scene), m.half_range
    unloaded = " (the base's: the spring holds the apex above it)" if scene.cantilever is not None else ""
    a = math.sqrt(R * delta)
    groups = {
        "delta/R": (delta / R, "working indentation" + unloaded + " over radius (Hertz, small strain: needs << 1)"),
        "A/delta": (amp / delta, "modulation amplitude (half travel) over working indentation "
                                 "(linear response about it needs << 1)"),
        "Z_start/R": (scene.rest_max_gap / R, "highest apex over radius (lubrication of the approach needs << 1)"),
    }
    if wall.thickness is not None:
        groups["delta/L"] = (delta / wall.thickness, "indentation over layer thickness (linear elasticity needs << 1)")
        groups["L/a"] = (wall.thickness / a, "layer thickness over contact radius (thin << 1 << semi-infinite)")
    groups["Womersley"] = (scene.fluid.density * delta * delta / (scene.fluid.viscosity * m.time_scale),
                           "rho omega delta^2 / mu (liquid inertia, needs << 1)")
    if scene.probe.is_paraboloid:
        groups["paraboloid gap error"] = (float(profiles.paraboloid_height(a, R) / profiles.sphere_height(min(a, R), R))
                                          - 1.0, "h_paraboloid / h_exact_sphere - 1 at the contact radius")
    at_f = wall.at_frequency(frequency) if wall.is_viscoelastic else wall
    e_star = float(at_f.plane_strain_modulus)
    where = f" at |E*| of {frequency:.4g} Hz" if wall.is_viscoelastic else ""
    scales = {
        "delta": (delta, "m", "working indentation" + unloaded),
        "A": (amp, "m", "modulation amplitude / half travel"),
        "a = sqrt(R delta)": (a, "m", "Hertz contact radius"),
        "V_max": (m.max_speed, "m/s", "peak speed of the motion"),
        "E/(1-nu^2)": (e_star, "Pa", "plane-strain modulus of the top material" + where),
        "F_Hertz": (4.0 * e_star * math.sqrt(R) * delta**1.5 / 3.0, "N", "Hertz force at delta" + where),
        "k_contact": (2.0 * a * e_star, "N/m", "Hertz contact stiffness 2 a E/(1-nu^2)" + where),
    }
    effects = ["contact (simulate_contact): the apex indents the wall; the film drag outside the contact"]
    if wall.is_viscoelastic:
        E = complex(wall.modulus.complex_modulus(2.0 * math.pi * frequency))
        groups["tan delta"] = (E.imag / E.real, "loss tangent E''/E' at the motion's frequency")
        scales["|E*(omega)|"] = (abs(E), "Pa", f"modulus magnitude at the motion's frequency {frequency:.4g} Hz")
        times = _relaxation_times(wall.modulus, frequency)
        omega = 2.0 * math.pi * frequency
        if len(times) == 1:
            groups["omega tau"] = (omega * times[0], "motion's angular frequency x the material's relaxation time")
        elif times:
            groups["omega tau_min"] = (omega * min(times), "motion's angular frequency x shortest relaxation time")
            groups["omega tau_max"] = (omega * max(times), "motion's angular frequency x longest relaxation time")
        effects.append("viscoelastic contact: Lee and Radok's hereditary force on the modulus's Prony form "
                       "(fitted about the motion's frequency for a power law)")
    else:
        effects.append("elastic contact, quasi-static: a table of the wall's contact states over the contact radius")
    notes = ["the reference apex height is below the undeformed wall (an indentation): the out-of-contact groups "
             "(D/R, h0/D, the viscous pressure and the one-way coupling estimates) do not apply"]
    return groups, scales, effects, notes
