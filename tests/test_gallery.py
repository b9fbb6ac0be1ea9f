"""Each statement of the gallery page (docs/gallery/README.md): the paper's number or trend, from the package."""
import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("make_gallery", ROOT / "docs" / "gallery" / "make_gallery.py")
gallery = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(gallery)


@pytest.fixture(scope="module")
def limits():
    return gallery.check_one_way_limits()


def test_thin_layer_compressible_over_normal_is_3_79(limits):
    # the paper's Winkler ratio (1 + 0) / [(1 + 0.45)(1 - 0.9) / (1 - 0.45)] = 3.793; its printed 5.26 / 1.38
    # rounds to 3.81. A 50 nm layer is Winkler only to O((L k)^2), hence 3.786-3.789 here.
    assert limits["thin: compressible / normal"] == pytest.approx(3.79, abs=0.01)


def test_thin_incompressible_layer_barely_deflects(limits):
    assert limits["thin: incompressible / normal"] < 0.01


def test_semi_infinite_ratios_are_2_to_1_6_to_1_5(limits):
    ratios = limits["semi-infinite: compressible : normal : incompressible (incompressible = 1.5)"]
    assert ratios == pytest.approx((2.0, 1.6, 1.5), abs=0.01)
    assert ratios == pytest.approx((1.5 * 9.29 / 6.97, 1.5 * 7.41 / 6.97, 1.5), abs=0.02)  # the printed values


@pytest.fixture(scope="module")
def representative():
    return gallery.check_representative(preset="fast")


def test_representative_peak_deflection_a_little_below_5_nm_at_mid_cycle(representative):
    assert 4e-9 < representative["peak deflection with DLVO [m]"] < 5e-9
    assert representative["time of peak / period"] == pytest.approx(0.5, abs=0.03)


def test_dlvo_amplifies_force_and_deflection_within_the_papers_bounds(representative):
    assert 1 < representative["force amplification by DLVO"] <= 100
    assert 1 < representative["deflection amplification by DLVO"] <= 10


def test_high_frequency_transient_settles_onto_the_linear_response():
    hf = gallery.check_high_frequency(preset="fast")
    assert 1 <= hf["first settled cycle"] <= 5
    assert hf["G* (time domain, settled) / G* (linear response) - 1"] < 1e-2
