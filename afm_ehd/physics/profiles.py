"""Probe surface profiles: height of an axisymmetric rigid probe above its apex.

Each profile ``f(r)`` [m] is the height of the probe's surface above its
lowest point at radial distance ``r`` [m] from the axis, so the undeformed
gap over a flat wall is ``h(r) = D + f(r)``. All are pure functions of
arrays; the caller keeps ``r`` inside the profile's domain.

* paraboloid (the lubrication model's sphere): ``f = r^2 / (2 R)``
* exact sphere: ``f = R - sqrt(R^2 - r^2)``, ``0 <= r <= R``, written as
  ``r^2 / (R + sqrt(R^2 - r^2))`` to keep every digit where ``r << R``
* blunted cone: a spherical cap of radius ``R_t`` joined tangentially at
  ``r_t = R_t cos(alpha)`` to a cone of half angle ``alpha`` (measured from
  the axis), ``f = f_cap(r)`` for ``r <= r_t`` and
  ``f_cap(r_t) + (r - r_t) cot(alpha)`` beyond

The first derivative (``*_slope``) is continuous for all three; the blunted
cone's curvature jumps from ``~1/R_t`` to 0 at ``r_t``.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["paraboloid_height", "paraboloid_slope", "sphere_height", "sphere_slope", "cone_transition",
           "blunted_cone_height", "blunted_cone_slope", "sphere_cap_radius_at_height",
           "blunted_cone_radius_at_height"]


def paraboloid_height(r, radius):
    """``r^2 / (2 R)`` [m]."""
    r = np.asarray(r, dtype=float)
    return r**2 / (2.0 * radius)


def paraboloid_slope(r, radius):
    """``r / R``."""
    return np.asarray(r, dtype=float) / radius


def sphere_height(r, radius):
    """``R - sqrt(R^2 - r^2)`` [m] for ``0 <= r <= R`` (no cancellation at small ``r``)."""
    r = np.asarray(r, dtype=float)
    return r**2 / (radius + np.sqrt((radius - r) * (radius + r)))


def sphere_slope(r, radius):
    """``r / sqrt(R^2 - r^2)`` for ``0 <= r < R``."""
    r = np.asarray(r, dtype=float)
    return r / np.sqrt((radius - r) * (radius + r))


def sphere_cap_radius_at_height(height, radius):
    """Radius [m] where the exact sphere's height is ``height`` (``0 <= height <= R``): ``sqrt(f (2R - f))``."""
    return math.sqrt(height * (2.0 * radius - height))


def cone_transition(tip_radius, half_angle):
    """``(r_t, f_t)``: radius [m] and height [m] where the cap meets the cone of half angle ``alpha`` [rad]."""
    return tip_radius * math.cos(half_angle), tip_radius * (1.0 - math.sin(half_angle))


def blunted_cone_height(r, tip_radius, half_angle):
    """Height [m] of a spherical cap (radius ``R_t``) joined tangentially to a cone of half angle ``alpha``."""
    r = np.asarray(r, dtype=float)
    r_t, f_t = cone_transition(tip_radius, half_angle)
    cap = sphere_height(np.minimum(r, r_t), tip_radius)
    return np.where(r <= r_t, cap, f_t + (r - r_t) / math.tan(half_angle))


def blunted_cone_slope(r, tip_radius, half_angle):
    """``df/dr`` of :func:`blunted_cone_height`: the cap's slope, then ``cot(alpha)``."""
    r = np.asarray(r, dtype=float)
    r_t, _ = cone_transition(tip_radius, half_angle)
    return np.where(r <= r_t, sphere_slope(np.minimum(r, r_t), tip_radius), 1.0 / math.tan(half_angle))


def blunted_cone_radius_at_height(height, tip_radius, half_angle):
    """Radius [m] where :func:`blunted_cone_height` equals ``height`` [m] (>= 0)."""
    r_t, f_t = cone_transition(tip_radius, half_angle)
    if height <= f_t:
        return sphere_cap_radius_at_height(height, tip_radius)
    return r_t + (height - f_t) * math.tan(half_angle)
