"""E, contact point and adhesion from one curve or many: thin wrappers over :func:`afm_ehd.analysis.fitting.fit`."""
from __future__ import annotations

import math

import numpy as np

from ...measurements import ForceCurve
from .data import indentation_data

__all__ = ["fit_indentation", "fit_indentation_table", "force_indentation", "MODEL_ALIASES", "approach_speed"]

#: names accepted for ``model`` besides the law names of :data:`afm_ehd.physics.indentation.INDENTATION_LAWS`
MODEL_ALIASES = {"hertz_para": "hertz", "paraboloid": "hertz", "sphere": "sneddon_sphere", "sneddon": "sneddon_sphere",
                 "pyramid4": "pyramid", "layer": "exact_layer",
                 "plr": "power_law_rheology", "ting": "power_law_rheology"}


def approach_speed(curve) -> float:
    """The approach's speed [m/s]: the metadata's, else the slope of base height against the time column; NaN."""
    v = getattr(getattr(curve, "metadata", None), "approach_speed", None)
    if v:
        return float(abs(v))
    if isinstance(curve, ForceCurve) and "time" in curve.columns:
        sl = curve.segment_slices().get("approach")
        if sl is not None:
            t, z = curve["time"][sl], curve["base_height"][sl]
            if t.size > 2 and np.ptp(t) > 0:
                return float(abs(np.polyfit(t, z, 1)[0]))
    return math.nan


def _model(model, radius, half_angle, thickness, bonded, fit_range, contact_method, curve, speed=None):
    # imported here: the fitting layer imports this package's data and contact modules, never the reverse at
    # import time (tests/test_structure.py)
    from ..fitting.indentation import IndentationModel

    law = MODEL_ALIASES.get(model, model)
    if radius is None and law not in ("cone", "pyramid"):
        radius = curve.metadata.probe_radius if isinstance(curve, ForceCurve) else None
        if radius is None:
            raise ValueError(f"the {law!r} model needs radius= [m] (the curve's metadata holds no probe_radius)")
    if law == "power_law_rheology" and speed is None:
        speed = approach_speed(curve)
        if not math.isfinite(speed):
            raise ValueError("the 'power_law_rheology' model needs speed= [m/s], the indentation rate (the curve "
                             "has no approach_speed in its metadata and no time column)")
    return IndentationModel(law, radius=radius, half_angle=half_angle, thickness=thickness, bonded=bonded,
                            fit_range=fit_range, contact_method=contact_method, speed=speed)


def fit_indentation(curve: ForceCurve, model: str = "hertz", *, radius=None, nu: float = 0.5, fit_range=None,
                    segment: str = "approach", vary_nu: bool = False, half_angle=None, thickness=None,
                    bonded: bool = True, contact_method: str = "piecewise", values=None, identifiability=True,
                    data=None, speed=None, **fit_kws):
    """Fit a closed-form indentation law to one segment of a measured curve.

    Parameters
    ----------
    curve : ForceCurve
        As read (``afm_ehd.io.read_curves``): force (or deflection) and base
        height; the spring constant must be known.
    model : str
        ``hertz`` (paraboloid; aliases ``hertz_para``, ``paraboloid``),
        ``sneddon_sphere``, ``cone``, ``pyramid``, ``jkr``, ``dmt``,
        ``dimitriadis`` (see :mod:`afm_ehd.physics.indentation`), ``exact_layer``
        (bonded layer of any thickness: :mod:`afm_ehd.solvers.layer_indentation`),
        ``power_law_rheology`` (viscoelastic: E0 at 1 s and the ``fluidity`` beta).
    radius : float, optional
        Tip radius [m]; default the curve's ``metadata.probe_radius``.
        Outside 1e-8..0.1 m it is refused (a radius in micrometres).
    nu : float
        Poisson ratio, fixed unless ``vary_nu`` (E and nu are then rarely
        separable: only E / (1 - nu^2) enters a half-space law).
    fit_range : (float, float), optional
        Indentation window [m] about the estimated contact point, max > 0.
    segment : {"approach", "retract"}
    half_angle, thickness, bonded
        Geometry of the cone/pyramid and of the Dimitriadis layer.
    contact_method : str
        Starting contact-point estimator (``piecewise``, ``deviation``, ``gradient``).
    values : dict, optional
        Starting values or specs by parameter name (``E``, ``contact_point``,
        ``baseline``, ``W``), as for :func:`~afm_ehd.analysis.fitting.guess_parameters`.
    speed : float, optional
        Indentation rate [m/s] of ``power_law_rheology``; default the
        approach speed (metadata, else the time column). For a cantilever
        much softer than the contact the tip moves slower than the base: pass
        the measured rate.
    data : IndentationData, optional
        Fit these samples instead of the curve's ``segment`` (e.g. a window
        of it, ``indentation_data(curve).window(mask)``); the curve still
        gives the probe radius.
    **fit_kws
        Passed to :func:`~afm_ehd.analysis.fitting.fit`.

    Returns
    -------
    FitResult
        ``values["E"]``, ``values["contact_point"]`` (a tip position [m]),
        ``values["baseline"]`` [N] (and ``W`` [J/m^2] for jkr/dmt) with
        their standard errors in ``stderr``.

    Raises
    ------
    NoContactError
        The segment never reaches contact.
    ValueError
        A bad option (naming it and its value).
    """
    from ..fitting import fit, guess_parameters

    if data is None:
        data = indentation_data(curve, segment)
    m = _model(model, radius, half_angle, thickness, bonded, fit_range, contact_method, curve, speed)
    if m.law == "power_law_rheology" and data.segment != "approach":
        raise ValueError(f"segment = {segment!r}: the power_law_rheology law is the loading (approach) solution; "
                         "unloading needs the contact history")
    vary = ["E", "contact_point", "baseline"] + [p for p in ("W", "fluidity") if p in m.parameter_names()] + (
        ["nu"] if vary_nu else [])
    spec = dict(values or {})
    spec.setdefault("nu", {"value": nu, "vary": bool(vary_nu)})
    # trial values outside a law's range (a contact point past the sphere's equator, E -> 0, W beyond 10 J/m^2)
    # steer the minimiser back; the best fit itself must evaluate (fit raises FitModelError otherwise)
    fit_kws.setdefault("on_model_error", "penalise")
    from ..fitting import Dataset

    ds = Dataset(data, m)
    params = guess_parameters(ds, vary=tuple(vary), values=spec)
    return fit(ds, params, identifiability=identifiability, **fit_kws)


def force_indentation(curve: ForceCurve, contact_point: float, *, baseline: float = 0.0,
                      segment: str = "approach") -> tuple[np.ndarray, np.ndarray]:
    """``(indentation [m], force - baseline [N])`` of one segment for a contact point (tip position [m])."""
    cp = float(contact_point)
    if not math.isfinite(cp):
        raise ValueError(f"contact_point must be a finite tip position [m], got {contact_point!r}")
    data = indentation_data(curve, segment)
    return data.indentation(cp), data.force - float(baseline)


def fit_indentation_table(curves, model: str = "hertz", *, checks: bool = False, **options):
    """Fit every curve; one row per curve, errors recorded per curve instead of raised.

    ``checks=True`` adds the columns of :func:`~afm_ehd.analysis.indentation.indentation_checks`
    (``retract_ratio``, ``depth_ratio``, ``contact_shift``, ``drag``, ``drag_ratio``, ``speed``,
    ``flags``; three more fits per curve).

    Returns
    -------
    pandas.DataFrame
        Columns ``curve`` (``ix``, ``iy`` for curves of a force map), ``E``, ``E_se``, ``contact_point``,
        ``contact_point_se``, ``baseline``, ``baseline_se`` (``W``, ``W_se``),
        ``redchi``, ``nfev``, ``seconds``, ``error`` (empty when it worked),
        and ``pull_off_force``, ``adhesion_work`` when the curve has a retract.
    """
    import warnings

    import pandas as pd

    from .adhesion import adhesion

    rows = []
    for curve in curves:
        row = {"curve": getattr(curve, "name", repr(curve)), "error": ""}
        grid = getattr(getattr(curve, "metadata", None), "grid_index", None)
        if grid is not None:  # force maps: the cell of the curve
            row["ix"], row["iy"] = grid
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                res = fit_indentation(curve, model, **options)
            for name, se in res.stderr.items():
                row[name] = res.values[name]
                row[name + "_se"] = se
            row.update(redchi=res.redchi, nfev=res.nfev, seconds=res.seconds)
            if checks:
                from .checks import indentation_checks

                chk = indentation_checks(curve, model, **{k: v for k, v in options.items()
                                                          if k not in ("fit_range", "segment")})
                row.update({k: v for k, v in chk.to_dict().items() if k in (
                    "max_indentation", "E_retract", "E_shallow", "retract_ratio", "depth_ratio", "contact_shift",
                    "drag", "drag_ratio", "speed", "flags")})
        except Exception as exc:  # one bad curve never ends a batch: the error is the row's result
            row["error"] = f"{type(exc).__name__}: {exc}"
        if isinstance(curve, ForceCurve) and "retract" in curve.segment_slices():
            try:
                ad = adhesion(curve)
                row.update(pull_off_force=ad.pull_off_force, adhesion_work=ad.work)
            except Exception as exc:
                row.setdefault("adhesion_error", f"{type(exc).__name__}: {exc}")
        rows.append(row)
    return pd.DataFrame(rows)
