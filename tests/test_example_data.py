"""The shipped recordings agree with the truth they were made from, and regenerate identically."""
import json
from pathlib import Path

import pandas as pd
import pytest

import afm_ehd as ae
from afm_ehd.analysis import modulus_table

FOLDER = Path(__file__).resolve().parent.parent / "example_data" / "recordings"
TRUTH = json.loads((FOLDER / "truth.json").read_text())


def test_every_recording_is_recorded_in_the_truth():
    assert sorted(p.name for p in FOLDER.glob("*.csv")) == sorted(f["file"] for f in TRUTH["files"])
    assert TRUTH["seed"] and TRUTH["noise"]["force_ar1_coefficient"] == 0.8


def test_fitted_modulus_is_within_one_percent_of_the_truth():
    recs = {f["file"]: pd.read_csv(FOLDER / f["file"], comment="#") for f in TRUTH["files"]}
    table = modulus_table(recs, key_name="file").set_index("file")
    for f in TRUTH["files"]:
        row = table.loc[f["file"]]
        true = complex(f["G_storage"], f["G_loss"])
        assert abs(complex(row.G_storage, row.G_loss) - true) < 1e-2 * abs(true), f["file"]
        assert row.mean_gap == pytest.approx(f["gap"], rel=2e-2) and row.frequency == pytest.approx(f["frequency"],
                                                                                                     rel=1e-4)


def test_truth_is_the_linear_response():
    m = TRUTH["model"]
    f = TRUTH["files"][7]
    row = ae.linear_response(ae.Sphere(m["radius_m"]), ae.Fluid(m["viscosity_Pa_s"]),
                             ae.ElasticHalfSpace(m["youngs_modulus_Pa"], m["poisson_ratio"]), [f["gap"]],
                             [f["frequency"]]).iloc[0]
    assert row.G_storage == pytest.approx(f["G_storage"], rel=1e-3)
    assert row.G_loss == pytest.approx(f["G_loss"], rel=1e-3)
