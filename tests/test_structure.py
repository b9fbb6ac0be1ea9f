"""Dependencies point one way (issue 17, "Structure"): results know nothing of files, io reads and writes them."""
import ast
import inspect
import os

import afm_ehd as ae
from package_sources import syntax_tree

PKG = os.path.dirname(ae.__file__)


def imported_subpackages(subpackage: str) -> set:
    """Subpackages of afm_ehd that any module of ``subpackage`` imports (at any depth in the code)."""
    out = set()
    folder = os.path.join(PKG, subpackage)
    for name in os.listdir(folder):
        if not name.endswith(".py"):
            continue
        tree = syntax_tree(os.path.join(folder, name))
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


def test_solvers_write_no_files():
    # a run streams its output to a sink (afm_ehd.results.ResultSink); afm_ehd.simulate (root package) builds the
    # io sink for output=path, so the solvers import nothing of io, even inside functions
    assert not any("io" in _imported_packages(os.path.join(PKG, "solvers", n))
                   for n in os.listdir(os.path.join(PKG, "solvers")) if n.endswith(".py"))
    from afm_ehd.solvers import time_domain

    assert "output" not in inspect.signature(time_domain.simulate).parameters
    assert list(inspect.signature(ae.simulate).parameters) == [
        "scene", "preset", "tolerance", "rtol", "resolution", "domain", "samples", "profile_times", "coupling",
        "initial", "progress", "output", "overwrite", "max_steps"]


def test_physics_imports_nothing_of_ours():
    # nothing but the bottom layer (validation-free utilities: error roots, progress bars)
    assert imported_subpackages("physics") <= {"_core"}


#: the packages from the bottom up; a module may import only from its own package and those below it
LAYERS = ["_core", "_version", "physics", "numerics", "scene", "results", "measurements", "io", "solvers",
          "analysis", "batch", "cli"]


def _imported_packages(path: str) -> set:
    """The afm_ehd packages (first component below afm_ehd) one file imports, anywhere in its code."""
    parts = os.path.relpath(os.path.dirname(path), os.path.dirname(PKG)).split(os.sep)
    out = set()
    tree = syntax_tree(path)
    for node in ast.walk(tree):
        targets = []
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = parts[:len(parts) - node.level + 1]
                full = base + (node.module.split(".") if node.module else [])
                targets = [full + [a.name] for a in node.names] if not node.module else [full]
            elif node.module and node.module.split(".")[0] == "afm_ehd":
                targets = [node.module.split(".")]
        elif isinstance(node, ast.Import):
            targets = [a.name.split(".") for a in node.names if a.name.split(".")[0] == "afm_ehd"]
        for t in targets:
            out.add(t[1] if len(t) > 1 else "afm_ehd")
    return out


def test_every_import_points_down_the_layers():
    # the root package (afm_ehd/__init__, defaults, errors) sits on top: nothing below may import it
    # (`from .. import __version__` in io made an afm_ehd <-> io cycle)
    upward = []
    for folder, _, files in os.walk(PKG):
        rel = os.path.relpath(folder, PKG).split(os.sep)
        if rel == ["."]:
            continue
        own = LAYERS.index(rel[0]) if rel[0] in LAYERS else None
        assert own is not None, f"package {rel[0]} has no place in LAYERS"
        for name in files:
            if not name.endswith(".py"):
                continue
            for target in _imported_packages(os.path.join(folder, name)):
                level = LAYERS.index(target) if target in LAYERS else len(LAYERS)
                if level > own:
                    upward.append(f"{rel[0]}/{name} imports {target}")
    assert not upward, upward


def test_io_and_measurements_do_not_import_analysis():
    # the static force law is measured data (measurements/), so io reads and writes it without analysis
    assert "analysis" not in imported_subpackages("io")
    assert "analysis" not in imported_subpackages("measurements")
    from afm_ehd.analysis.forcecurves import StaticForceLaw

    assert StaticForceLaw is ae.measurements.StaticForceLaw


def _module_imports(path: str) -> set:
    """Absolute dotted names of the afm_ehd modules one file imports at module level or inside functions."""
    rel = os.path.relpath(path, os.path.dirname(PKG))[:-3].split(os.sep)
    package = rel[:-1]
    out = set()
    tree = syntax_tree(path)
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
            top = syntax_tree(os.path.join(folder, name)).body
            for node in top:
                if isinstance(node, ast.ImportFrom):
                    assert "fitting" not in (node.module or ""), (name, node.module)


def _package_classes(base):
    """Every class derived from ``base`` defined in a module of afm_ehd (cli and batch included)."""
    import importlib
    import inspect
    import pkgutil

    found = {}
    for info in pkgutil.walk_packages(ae.__path__, "afm_ehd."):
        if info.name.endswith("__main__"):
            continue
        try:
            mod = importlib.import_module(info.name)
        except ImportError:  # an optional dependency's module (dask, afmformats) that is not installed
            continue
        for name, obj in vars(mod).items():
            if inspect.isclass(obj) and issubclass(obj, base) and obj.__module__ == mod.__name__:
                found[f"{mod.__name__}.{name}"] = obj
    return found


def test_one_exception_tree():
    # every exception and warning of the package under one of two roots, all listed in afm_ehd.errors
    import afm_ehd.errors as errors

    classes = _package_classes(BaseException)
    assert len(classes) >= 30
    for where, cls in classes.items():
        if issubclass(cls, Warning):
            assert issubclass(cls, errors.AfmEhdWarning), where
        else:
            assert issubclass(cls, errors.AfmEhdError), where
    public = {cls for where, cls in classes.items() if not cls.__name__.startswith("_")
              and ".cli." not in where}
    listed = {getattr(errors, n) for n in errors.__all__}
    assert public <= listed, sorted(c.__name__ for c in public - listed)


def test_batch_opens_no_hdf5_file_itself():
    # issue 30's note: the format-1 store reader opened HDF5 with h5py.File; every HDF5 file afm_ehd reads goes through
    # io's opener (afm_ehd.io.checksums.open_hdf5: user-block checksum first, errors naming the file)
    folder = os.path.join(PKG, "batch")
    found = []
    for name in sorted(os.listdir(folder)):
        if name.endswith(".py"):
            with open(os.path.join(folder, name), encoding="utf-8") as fh:
                found += [f"{name}:{i}" for i, line in enumerate(fh, 1) if "h5py.File(" in line]
    assert found == [], found
