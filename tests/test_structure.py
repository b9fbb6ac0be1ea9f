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


def _module_imports(path: str) -> set:
    """Absolute dotted names of the afm_ehd modules one file imports at module level or inside functions."""
    rel = os.path.relpath(path, os.path.dirname(PKG))[:-3].split(os.sep)
    package = rel[:-1]
    out = set()
    with open(path, encoding="utf-8") as fh:
        tree = ast.parse(fh.read())
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            base = package[: len(package) - node.level + 1] if node.level else []
            mod = ".".join(base + ([node.module] if node.module else []))
            out.add(mod)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return {m for m in out if m.startswith("afm_ehd")}


def test_indentation_modules_the_fitting_layer_imports_do_not_import_it_back():
    # analysis.fitting.indentation uses the indentation package's data and contact-point estimators (for its
    # guesses); those must not reach analysis.fitting, or the two packages would import each other
    fitting_model = os.path.join(PKG, "analysis", "fitting", "indentation.py")
    used = {m for m in _module_imports(fitting_model) if m.startswith("afm_ehd.analysis.indentation")}
    assert used == {"afm_ehd.analysis.indentation.contact", "afm_ehd.analysis.indentation.data"}
    seen, todo = set(), list(used)
    while todo:
        mod = todo.pop()
        if mod in seen:
            continue
        seen.add(mod)
        path = os.path.join(os.path.dirname(PKG), *mod.split(".")) + ".py"
        if not os.path.exists(path):
            continue
        deps = _module_imports(path)
        assert not any(d.startswith("afm_ehd.analysis.fitting") for d in deps), (mod, deps)
        todo.extend(d for d in deps if d.startswith("afm_ehd.analysis.indentation"))
    # and the package imports the fitting layer only inside functions (fit.py), never at module level
    folder = os.path.join(PKG, "analysis", "indentation")
    for name in os.listdir(folder):
        if name.endswith(".py"):
            with open(os.path.join(folder, name), encoding="utf-8") as fh:
                top = ast.parse(fh.read()).body
            for node in top:
                if isinstance(node, ast.ImportFrom):
                    assert "fitting" not in (node.module or ""), (name, node.module)


def test_io_and_measurements_do_not_import_analysis():
    # the static force law is measured data (measurements/), so io reads and writes it without analysis
    assert "analysis" not in imported_subpackages("io")
    assert "analysis" not in imported_subpackages("measurements")
    from afm_ehd.analysis.forcecurves import StaticForceLaw

    assert StaticForceLaw is ae.measurements.StaticForceLaw
