"""afm-ehd microrheology on a synthetic JPK microrheology map (written in the JPK layout) and bad input."""
import math
import re

import numpy as np
import pandas as pd
import pytest

from afm_ehd.analysis.microrheology import Indenter, synthetic_curve
from afm_ehd.cli.main import main
from afm_ehd.physics.viscoelasticity import PowerLaw

from jpk_synth import K, curve_segments, write_jpk

TRUTH = PowerLaw(2e3, 0.15, 1.0)


@pytest.fixture(scope="module")
def jpk_map(tmp_path_factory):
    ind = Indenter("paraboloid", radius=5e-6)
    curves = [synthetic_curve(TRUTH, ind, indentation=200e-9, spring_constant=K, seed=i,
                              frequencies=(1.0, 10.0, 100.0), deflection_noise=0.05e-9) for i in range(4)]
    path = tmp_path_factory.mktemp("jpk") / "map.jpk-force-map"
    write_jpk(str(path), [curve_segments(c) for c in curves], layout="map", grid=(2, 2))
    return path


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_cli_table_master_fit_and_plot(jpk_map, tmp_path, capsys):
    out = tmp_path / "table.csv"
    code = main(["microrheology", str(jpk_map), "--radius", "5e-6", "--poisson-ratio", "0.5", "-o", str(out), "--plot",
                 "--quantity", "E", "--fit", "power_law"])
    text = capsys.readouterr().out
    assert code == 0, text
    table = pd.read_csv(out)
    assert len(table) == 12 and set(table["frequency"]) == {1.0, 10.0, 100.0}
    Et = TRUTH.complex_modulus(2 * math.pi * table["frequency"].to_numpy())
    # the working indentation from the approach's contact point (noise-free approach: to 1e-4)
    np.testing.assert_allclose(table["indentation"], 200e-9, rtol=1e-4)
    z = np.concatenate([(table["E_storage"] - Et.real) / table["E_storage_se"],
                        (table["E_loss"] - Et.imag) / table["E_loss_se"]])
    assert np.all(np.abs(z) < 4.5) and np.mean(np.abs(z) <= 2) >= 0.75, z
    assert (tmp_path / "table.png").exists() and (tmp_path / "table_master.csv").exists()
    m = re.search(r"power_law \(E\): E0 = (\S+) \+- (\S+), alpha = (\S+) \+- (\S+)", text)
    assert m, text
    E0, E0_se, alpha, alpha_se = map(float, m.groups())
    assert abs(E0 - 2e3) < 4 * E0_se and abs(alpha - 0.15) < 4 * alpha_se


def test_cli_bad_input(jpk_map, tmp_path, capsys):
    assert main(["microrheology", str(jpk_map), "--shape", "pyramid"]) == 2
    assert "half_angle" in capsys.readouterr().err
    assert main(["microrheology", str(jpk_map), "--radius", "5e-6", "--poisson-ratio", "0.7"]) == 2
    assert main(["microrheology", str(jpk_map), "--radius", "5e-6", "--fit", "maxwell"]) == 2
    assert main(["microrheology", str(tmp_path / "none.jpk-force"), "--radius", "5e-6"]) == 2
    assert main(["microrheology", str(jpk_map), "--radius", "5e-6", "--viscosity", "1e-3"]) == 2
