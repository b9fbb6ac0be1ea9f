"""The bottom layer: small utilities every package of afm_ehd may use and that use nothing of afm_ehd."""
