"""Dependencies point one way (issue 17, "Structure"): results know nothing of files, io reads and writes them."""
import ast
import os

import afm_ehd as ae

PKG = os.path.dirname(ae.__file__)


def imported_subpackages(subpackage: str) -> set:
    """Subpackages of afm_ehd that any module of ``subpackage`` imports (at any depth in the code)."""
    out = set()
    folder = os.path.join(PKG, subpackage)
    for name in os.listdir(folder):
        if not name.endswith(".py"):
            continue
        with open(os.path.join(folder, name), encoding="utf-8") as fh:
            tree = ast.parse(fh.read())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                if node.level == 2 and node.module:  # from ..x import y
                    out.add(node.module.split(".")[0])
                elif node.level == 2:  # from .. import x
                    out.update(a.name for a in node.names)
                elif node.level == 0 and node.module and node.module.startswith("afm_ehd."):
                    out.add(node.module.split(".")[1])
            elif isinstance(node, ast.Import):
                out.update(a.name.split(".")[1] for a in node.names if a.name.startswith("afm_ehd."))
    return out


def test_results_do_not_import_io_and_io_imports_results():
    assert "io" not in imported_subpackages("results")
    assert "results" in imported_subpackages("io")
    assert not hasattr(ae.Result, "to_hdf5")  # writing is ae.write_result(result, path)
    assert ae.write_result is ae.io.write_result


def test_physics_imports_nothing_of_ours():
    assert imported_subpackages("physics") == set()


def test_io_and_measurements_do_not_import_analysis():
    # the static force law is measured data (measurements/), so io reads and writes it without analysis
    assert "analysis" not in imported_subpackages("io")
    assert "analysis" not in imported_subpackages("measurements")
    from afm_ehd.analysis.forcecurves import StaticForceLaw

    assert StaticForceLaw is ae.measurements.StaticForceLaw
