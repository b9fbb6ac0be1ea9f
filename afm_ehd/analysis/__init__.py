"""Analysis tools: complex stiffness G* from drive/force recordings."""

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

__all__ = [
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
