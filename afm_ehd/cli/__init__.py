"""Command-line interface (``afm-ehd`` or ``python -m afm_ehd``)."""
