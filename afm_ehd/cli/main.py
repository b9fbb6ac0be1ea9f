"""``afm-ehd``: run the main job on built-in defaults.

Without arguments it builds the paper's representative scene, prints its
description and the wall deflection under the rigid-wall Reynolds pressure
at closest approach and peak speed (one-way coupling).
"""
from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from .. import __version__
from ..defaults import representative_scene


def _demo(args) -> int:
    scene = representative_scene()
    print(scene.describe())
    m, R = scene.motion, scene.probe.radius
    ell = scene.lubrication_radius
    p_axis = scene.viscous_pressure_scale()
    r = np.array([0.0, 0.5, 1.0, 2.0, 5.0, 10.0]) * ell
    t0 = time.perf_counter()
    w = scene.wall.deflection(lambda s: p_axis / (1.0 + s**2 / ell**2) ** 2, r, length_scale=ell)
    dt = time.perf_counter() - t0
    print()
    print(f"wall deflection under the rigid Reynolds pressure 3 mu R V / (D_min + r^2/2R)^2, "
          f"D_min = {m.min_gap:.3g} m, V = {m.max_speed:.3g} m/s:")
    print(f"  {'r [m]':>10}  {'r/sqrt(2RD)':>11}  {'p [Pa]':>10}  {'w [m]':>11}  {'w/D_min':>8}")
    for ri, wi in zip(r, w):
        p = p_axis / (1.0 + ri**2 / ell**2) ** 2
        print(f"  {ri:10.3e}  {ri / ell:11.2f}  {p:10.4g}  {wi:11.4e}  {wi / m.min_gap:8.4f}")
    print(f"(computed in {dt * 1e3:.0f} ms)")
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="afm-ehd", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"afm_ehd {__version__}")
    args = parser.parse_args(argv)
    return _demo(args)


if __name__ == "__main__":
    sys.exit(main())
