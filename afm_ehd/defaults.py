"""Built-in default scenes (defined in :mod:`afm_ehd.scene.defaults`; kept here under their old name)."""
from .scene.defaults import high_frequency_scene, representative_scene

__all__ = ["representative_scene", "high_frequency_scene"]
