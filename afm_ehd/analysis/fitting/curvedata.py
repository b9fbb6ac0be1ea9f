"""Force-curve data a model can be fitted to: the measured trajectory and the signal on it."""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from ...measurements import CurveDataError, ForceCurve
from ...scene.measured import MIN_SAMPLES
from .errors import ImplausibleUnitsWarning

__all__ = ["CurveData", "PLAUSIBLE_HEIGHT"]

#: Heights outside this range [m] are implausible for colloidal-probe AFM / SFA in SI units.
PLAUSIBLE_HEIGHT = (1e-11, 1e-3)


def _array(name, value, n=None):
    try:
        arr = np.atleast_1d(np.asarray(value, dtype=float)).ravel().copy()
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be an array of real numbers") from None
    if n is not None and arr.size != n:
        raise ValueError(f"{name} has {arr.size} values, time has {n}")
    bad = ~np.isfinite(arr)
    if np.any(bad):
        i = int(np.nonzero(bad)[0][0])
        raise ValueError(f"{name} holds a non-finite value ({arr[i]!r}) at sample {i}; drop or fill such samples "
                         "before fitting")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class CurveData:
    """An approach/retract force curve as the force-curve model sees it, in SI units.

    Parameters
    ----------
    time : array_like
        Sample times [s], strictly increasing.
    height : array_like
        Recorded height [m], > 0: with a cantilever the **base height above
        the estimated contact** (``base_height - Z_contact``: the height of the
        unloaded apex), without one the apex height above the wall. The
        model's true height is ``height + offset``.
    signal : array_like
        With a cantilever the measured **deflection** d [m] (positive
        repulsive, ``F = k d``); without one the force F [N].
    error : array_like or float
        Standard error of each signal value [m or N], > 0.
    spring_constant : float, optional
        Nominal (calibrated) k [N/m]: the curve has a cantilever. None: no cantilever.
    spring_constant_rel_se : float
        Relative standard error of the calibration (default 0.1): the fit
        bounds k to three of them about the nominal value.
    segment : array_like of int, optional
        0 approach, 1 dwell, 2 retract (for plots).
    pieces : sequence of (start, stop), optional
        Runs of consecutive samples simulated each on its own (e.g. the
        approach and the retract above a minimum separation); default one
        run over all samples. Each needs >= 4 samples.
    name : str
        For messages and plots.

    Raises
    ------
    ValueError
        NaN or infinite entries (naming the column and sample), times not
        increasing, non-positive heights or errors, bad pieces.

    Warns
    -----
    ImplausibleUnitsWarning
        Heights outside 1e-11..1e-3 m (nm given as m?).
    """

    time: np.ndarray
    height: np.ndarray
    signal: np.ndarray
    error: np.ndarray
    spring_constant: float | None = None
    spring_constant_rel_se: float = 0.1
    segment: np.ndarray | None = None
    pieces: tuple | None = None
    name: str = "curve"

    def __post_init__(self):
        t = _array("time", self.time)
        n = t.size
        if n < MIN_SAMPLES:
            raise ValueError(f"a force curve needs at least {MIN_SAMPLES} samples, got {n}")
        if np.any(np.diff(t) <= 0):
            i = int(np.nonzero(np.diff(t) <= 0)[0][0])
            raise ValueError(f"time must increase strictly [s]; sample {i + 1} ({t[i + 1]!r}) follows {t[i]!r}")
        h = _array("height", self.height, n)
        sig = _array("signal", self.signal, n)
        err = _array("error", np.broadcast_to(np.asarray(self.error, dtype=float), (n,)) if np.ndim(self.error) == 0
                     else self.error, n)
        if np.any(err <= 0):
            i = int(np.nonzero(err <= 0)[0][0])
            raise ValueError(f"error must be > 0, got {err[i]!r} at sample {i}")
        if np.any(h <= 0):
            i = int(np.nonzero(h <= 0)[0][0])
            raise ValueError(f"height must be > 0 m (recorded height above the estimated contact), got {h[i]!r} at "
                             f"sample {i}: samples in contact are outside the model; leave them out "
                             "(CurveData.from_force_curve(..., min_separation=...))")
        for name, arr in (("time", t), ("height", h), ("signal", sig), ("error", err)):
            object.__setattr__(self, name, arr)
        k = self.spring_constant
        if k is not None:
            if not (isinstance(k, (int, float)) and math.isfinite(k) and k > 0):
                raise ValueError(f"spring_constant must be a finite number > 0 N/m (or None: no cantilever), got {k!r}")
            object.__setattr__(self, "spring_constant", float(k))
        rel = self.spring_constant_rel_se
        if not (isinstance(rel, (int, float)) and math.isfinite(rel) and 0 < rel < 1 / 3):
            raise ValueError(f"spring_constant_rel_se must be in (0, 1/3) (relative calibration error), got {rel!r}")
        if self.segment is not None:
            seg = np.asarray(self.segment, dtype=int).ravel()
            if seg.size != n:
                raise ValueError(f"segment has {seg.size} values, time has {n}")
            seg.setflags(write=False)
            object.__setattr__(self, "segment", seg)
        pieces = ((0, n),) if self.pieces is None else tuple((int(a), int(b)) for a, b in self.pieces)
        last = 0
        for a, b in pieces:
            if not (last <= a and b - a >= MIN_SAMPLES and b <= n):
                raise ValueError(f"pieces must be ordered, non-overlapping (start, stop) runs of >= {MIN_SAMPLES} "
                                 f"samples within 0..{n}, got {pieces!r}")
            last = b
        object.__setattr__(self, "pieces", pieces)
        lo, hi = PLAUSIBLE_HEIGHT
        if h.min() < lo or h.max() > hi:
            warnings.warn(ImplausibleUnitsWarning(
                f"heights range over {h.min():.3g}..{h.max():.3g}, outside the plausible {lo:g}..{hi:g} m for a "
                "force curve: are they in nm rather than m? (every quantity is SI)"), stacklevel=3)

    # -- views ----------------------------------------------------------------------------
    @property
    def size(self) -> int:
        return int(self.time.size)

    @property
    def gap(self) -> np.ndarray:
        """The recorded heights [m] (what the offset shifts)."""
        return self.height

    @property
    def has_cantilever(self) -> bool:
        return self.spring_constant is not None

    @property
    def used(self) -> np.ndarray:
        """Indices of the samples inside the pieces."""
        return np.concatenate([np.arange(a, b) for a, b in self.pieces])

    # -- from a measured curve -------------------------------------------------------------
    @classmethod
    def from_force_curve(cls, curve: ForceCurve, *, contact=None, error=None, min_separation: float | None = None,
                         max_separation: float | None = None, segments=("approach", "dwell", "retract"),
                         every: int | None = None, spring_constant_rel_se: float = 0.1,
                         cantilever: bool = True) -> "CurveData":
        """The trajectory and deflection of a measured :class:`~afm_ehd.measurements.ForceCurve`.

        Parameters
        ----------
        curve : ForceCurve
            Needs ``time``, ``base_height``, a deflection signal and the
            spring constant in its metadata. The baseline-corrected
            deflection is used when :func:`~afm_ehd.analysis.forcecurves.subtract_baseline`
            was applied.
        contact : float, optional
            Base height of contact Z_contact [m]. Default: the one found by
            :func:`~afm_ehd.analysis.forcecurves.zero_separation` (its step
            record); the fit's offset absorbs its error.
        error : float or array, optional
            Deflection standard error [m]. Default: the baseline noise
            recorded by ``subtract_baseline``.
        min_separation : float, optional
            Leave out samples with separation ``base_height - Z_contact +
            d`` below this [m] (contact, jumps); approach and retract above it
            are simulated as separate runs.
        max_separation : float, optional
            Leave out samples with separation above this [m] (the far part,
            where only the drag acts: cheaper runs).
        segments : sequence of str
            Segments to keep (default all).
        every : int, optional
            Keep every n-th sample. Default: the noise's correlation length
            (rounded), so the kept samples are nearly independent and the
            fit's standard errors are honest.
        spring_constant_rel_se : float
            Relative calibration error of k (see :class:`CurveData`).
        cantilever : bool
            True (default): base height and deflection, for a model with a
            cantilever. False: the measured tip trajectory (the separation
            ``base_height - Z_contact + d``) as a prescribed apex height and
            the force ``k d`` as the signal (error ``k`` times the deflection
            error), for a model without one -- much cheaper on a rigid wall,
            where the model is then quasi-static. The deflection noise then
            enters the height too; at a given height its effect on the force
            is ``|k - dF/dD| sigma``, so fits of stiff surface forces on soft
            cantilevers understate their errors this way.
        """
        from ..forcecurves.preprocess import baseline_noise, to_deflection

        if not isinstance(curve, ForceCurve):
            raise TypeError(f"curve must be a ForceCurve, got {type(curve).__name__}")
        if "time" not in curve:
            raise CurveDataError(curve.name, "time", "needed to run the model on the measured trajectory")
        curve = to_deflection(curve)
        k = curve.require("spring_constant", "for the cantilever of the force-curve model")
        d = curve["deflection_corrected"] if "deflection_corrected" in curve else curve["deflection"]
        if contact is None:
            try:
                contact = curve.last_step("zero_separation").parameters["contact"]
            except CurveDataError:
                raise CurveDataError(curve.name, "zero_separation", "no contact base height: run zero_separation "
                                     "(preprocess) or give contact=<Z_contact in m>") from None
        contact = float(contact)
        noise = None
        if error is None or every is None:
            try:
                noise = baseline_noise(curve)
            except CurveDataError:
                if error is None:
                    raise CurveDataError(curve.name, "subtract_baseline", "no noise estimate: run subtract_baseline "
                                         "(preprocess) or give error=<deflection SE in m>") from None
        if error is None:
            error = noise.sigma
        if every is None:
            every = max(1, int(round(noise.correlation_length))) if noise is not None else 1
        if not (isinstance(every, (int, np.integer)) and every >= 1):
            raise ValueError(f"every must be an integer >= 1, got {every!r}")
        t, z = np.asarray(curve["time"]), np.asarray(curve["base_height"])
        height = z - contact
        keep = np.ones(len(curve), dtype=bool)
        if min_separation is not None:
            keep &= (height + d) >= float(min_separation)
        if max_separation is not None:
            keep &= (height + d) <= float(max_separation)
        unknown = [sg for sg in segments if sg not in ("approach", "dwell", "retract")]
        if unknown or isinstance(segments, str):
            raise ValueError(f"segments must be a sequence of 'approach', 'dwell', 'retract', got {segments!r}")
        codes = np.asarray(curve["segment"])
        keep &= np.isin(codes, [("approach", "dwell", "retract").index(sg) for sg in segments])
        keep &= height > 0 if cantilever else (height + d) > 0
        idx = np.nonzero(keep)[0]
        # runs of consecutive kept samples, each thinned on its own
        breaks = np.nonzero(np.diff(idx) > 1)[0] + 1
        runs = [r[::every] for r in np.split(idx, breaks) if r.size]
        runs = [r for r in runs if r.size >= MIN_SAMPLES]
        if not runs:
            raise CurveDataError(curve.name, "separation", f"no run of >= {MIN_SAMPLES} samples above "
                                 f"min_separation = {min_separation!r} m")
        sel = np.concatenate(runs)
        sizes = np.cumsum([0] + [r.size for r in runs])
        pieces = tuple((int(a), int(b)) for a, b in zip(sizes[:-1], sizes[1:]))
        err = np.broadcast_to(np.asarray(error, dtype=float), (len(curve),)) if np.ndim(error) == 0 else \
            np.asarray(error, dtype=float)
        if err.size != len(curve):
            raise ValueError(f"error has {err.size} values, the curve {len(curve)} samples")
        if not cantilever:
            return cls(t[sel], (height + d)[sel], k * np.asarray(d)[sel], k * err[sel], segment=codes[sel],
                       pieces=pieces, name=curve.name)
        return cls(t[sel], height[sel], np.asarray(d)[sel], err[sel], spring_constant=k,
                   spring_constant_rel_se=spring_constant_rel_se, segment=codes[sel],
                   pieces=pieces, name=curve.name)
