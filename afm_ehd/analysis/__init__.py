"""Analysis tools: complex stiffness G* from drive/force recordings; force curves to static force laws."""

from afm_ehd.analysis.modulus import (
    DEFAULT_COLUMNS,
    MIN_SAMPLES_PER_CYCLE,
    ComplexModulus,
    FrequencyEstimate,
    HarmonicFit,
    TransientAnalysis,
    complex_modulus,
    demodulate,
    detect_transient,
    estimate_frequency,
    fit_harmonics,
    modulus_table,
    plot_ellipse,
    plot_modulus,
)
from afm_ehd.analysis import forcecurves

__all__ = [
    "forcecurves",
    "DEFAULT_COLUMNS",
    "MIN_SAMPLES_PER_CYCLE",
    "ComplexModulus",
    "FrequencyEstimate",
    "HarmonicFit",
    "TransientAnalysis",
    "complex_modulus",
    "demodulate",
    "detect_transient",
    "estimate_frequency",
    "fit_harmonics",
    "modulus_table",
    "plot_ellipse",
    "plot_modulus",
]
