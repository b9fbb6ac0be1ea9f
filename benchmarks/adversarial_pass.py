"""Adversarial pass: bad input over every surface, each outcome classified (issue 30's closing item).

Run:  python benchmarks/adversarial_pass.py [--seed 0] [--limit 20] [--scale 1]

Surfaces: readers fed damaged instrument files and damaged files afm_ehd
wrote; force curves, force laws and DLVO fits with slipped units; TOML
scene files (slipped units, wrong types, typos, truncation, flipped bytes);
the command line (bad options, missing files, an output pointed at its
input); ``complex_modulus`` (flipped sign, swapped channels, clipping, NaN,
time in ms, short records); the batch store (changed bytes, cuts); the
result writer (changed bytes). Each attempt runs in a forked process under a
time limit of ``--limit`` s (killed past it: a hang) and ends in one class:

- clear error: an exception raised by afm_ehd itself (its innermost frame
  is in the package) or one of its own classes;
- warned: an afm_ehd warning names the problem (the result may carry the
  slip, but the user was told);
- fine: the result is the one the intact input gives (the damage hit
  unused bytes, or the variation is legal);
- silent wrong: a result that differs from the truth, without a word;
- raw error: an exception from a library or Python, unexplained;
- hang: the time limit was reached;
- data lost: records or an input file that should have survived did not.

Inputs that carry no checksum (Igor .ibw, Nanoscope .spm, text formats,
hand-written TOML) cannot tell a changed number from a measured one: a
silent wrong result there is counted in the column ``no checksum`` and
listed, not in ``silent wrong``.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import math
import os
import platform
import shutil
import signal
import sys
import tempfile
import time
import traceback
import warnings
from collections import Counter, defaultdict

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
DATA = os.path.join(ROOT, "tests", "data")
sys.path.insert(0, os.path.join(ROOT, "tests"))
sys.path.insert(0, HERE)

CLASSES = ["clear error", "warned", "fine", "silent wrong", "no checksum", "raw error", "hang", "data lost"]
PACKAGE = os.path.join(ROOT, "afm_ehd")


class Wrong(Exception):
    """Raised by an oracle: the result differs from the truth (args: what differs)."""


class Lost(Exception):
    """Raised by an oracle: data that should have survived did not."""


def _ours(exc) -> bool:
    from afm_ehd._core.errors import AfmEhdError

    if isinstance(exc, (AfmEhdError, Refused)):
        return True
    tb = exc.__traceback__
    last = None
    while tb is not None:
        last = tb.tb_frame.f_code.co_filename
        tb = tb.tb_next
    return bool(last) and os.path.abspath(last).startswith(PACKAGE) and type(exc) in (
        ValueError, TypeError, KeyError, FileNotFoundError, FileExistsError, IsADirectoryError, NotADirectoryError,
        PermissionError, OSError, ImportError, RuntimeError) and bool(str(exc))


class Pass:
    def __init__(self, limit):
        self.limit = limit
        self.counts = defaultdict(Counter)
        self.defects = []
        self.log = []

    def attempt(self, surface, label, fn, *, checksum=True):
        """Run fn() in a forked child under the time limit (a hang inside C code -- HDF5, zlib -- ignores signals).

        fn returns normally when its result is right (its own oracle), raises Wrong / Lost otherwise.
        """
        import json
        import select

        r, w = os.pipe()
        pid = os.fork()
        if pid == 0:  # the child: classify, report, leave without cleanup (no atexit, no temporary-dir removal)
            os.close(r)
            try:
                out, detail = self._classify(fn, checksum)
            except BaseException as exc:  # noqa: BLE001
                out, detail = "raw error", f"{type(exc).__name__} in the pass itself: {exc}"
            os.write(w, json.dumps([out, detail]).encode())
            os._exit(0)
        os.close(w)
        ready, _, _ = select.select([r], [], [], self.limit)
        if ready:
            chunks = []
            while True:
                b = os.read(r, 65536)
                if not b:
                    break
                chunks.append(b)
            os.waitpid(pid, 0)
            try:
                out, detail = json.loads(b"".join(chunks).decode())
            except ValueError:
                out, detail = "raw error", "the attempt ended its process"
        else:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            out, detail = "hang", f"> {self.limit:g} s"
        os.close(r)
        self.counts[surface][out] += 1
        self.log.append((surface, out, label, detail))
        if out in ("silent wrong", "no checksum", "raw error", "hang", "data lost"):
            self.defects.append((surface, out, label, detail))

    @staticmethod
    def _classify(fn, checksum):
        from afm_ehd._core.errors import AfmEhdWarning

        out, detail = None, ""
        try:
            with warnings.catch_warnings(record=True) as caught, contextlib.redirect_stdout(io.StringIO()), \
                    contextlib.redirect_stderr(io.StringIO()) as err:
                warnings.simplefilter("always")

                def warned():
                    return any(issubclass(w.category, AfmEhdWarning) for w in caught) or "Warning:" in err.getvalue()
                try:
                    fn()
                    out = "warned" if warned() else "fine"
                except Refused:
                    if "Traceback" in err.getvalue():
                        raise RuntimeError("traceback printed: " + err.getvalue()[-200:]) from None
                    raise
                except Wrong as exc:
                    out, detail = ("warned" if warned() else ("silent wrong" if checksum else "no checksum")), str(exc)
                except Lost as exc:
                    out, detail = "data lost", str(exc)
        except BaseException as exc:  # noqa: BLE001 - classified
            out = "clear error" if _ours(exc) else "raw error"
            detail = f"{type(exc).__name__}: {str(exc)[:160]}"
            if out == "raw error":
                detail += " @ " + traceback.extract_tb(exc.__traceback__)[-1].filename.split("site-packages/")[-1]
        return out, detail


# -- surfaces -----------------------------------------------------------------------------------------------------

def damage(data: bytes, rng, kind: str) -> bytes:
    b = bytearray(data)
    if kind == "flip":
        for o in rng.choice(len(b), int(rng.integers(1, 6)), replace=False):
            b[o] ^= int(rng.integers(1, 256))
    elif kind == "truncate":
        b = b[:int(rng.integers(0, len(b)))]
    elif kind == "zero":
        o = int(rng.integers(0, max(1, len(b) - 64)))
        b[o:o + 64] = bytes(min(64, len(b) - o))
    elif kind == "append":
        b += bytes(rng.integers(0, 256, 200, dtype=np.uint8))
    elif kind == "empty":
        b = bytearray()
    return bytes(b)


def _signature(found):
    curves = found.curves if hasattr(found, "curves") else (found if isinstance(found, list) else [found])
    return [(tuple(c.columns), [np.asarray(c[k]).tobytes() for k in c.columns]) for c in curves]


def readers(p, tmp, rng, n):
    """Instrument files in tests/data, damaged; and every kind of file afm_ehd writes."""
    from afm_ehd.io import read_curves

    no_checksum = (".ibw", ".spm", ".txt", ".csv")
    files = ["fmt-jpk-fd_spot3-0192.jpk-force", "fmt-jpk-sr_cell1-0008.jpk-force",
             "fmt-jpk-cc_pr14-polymergel-2021.06.30.jpk-force", "fmt-igor-fd_SiN_FD_plot.ibw",
             "pyfm-nanoscope-fd_20200904_Egel4-Z1.0_00025.spm"]
    kinds = ["flip", "flip", "flip", "truncate", "zero", "append", "empty"]
    for name in files:
        src = os.path.join(DATA, name)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            truth = _signature(read_curves(src))
        data = open(src, "rb").read()
        for i in range(n):
            kind = kinds[i % len(kinds)]
            bad = os.path.join(tmp, f"bad{i}_" + name)
            with open(bad, "wb") as fh:
                fh.write(damage(data, rng, kind))

            def run(bad=bad):
                if _signature(read_curves(bad)) != truth:
                    raise Wrong("curves read back altered")
            p.attempt("readers: instrument files", f"{name} ({kind})", run,
                      checksum=not name.endswith(no_checksum))
            os.remove(bad)
    from bench_damage import file_kinds

    for name, (path, read, same) in file_kinds(tmp).items():
        original = read(path)
        data = open(path, "rb").read()
        for i in range(n):
            kind = kinds[i % len(kinds)]
            bad = os.path.join(tmp, "own_bad" + os.path.splitext(path)[1])
            with open(bad, "wb") as fh:
                fh.write(damage(data, rng, kind))
            if os.path.exists(path + ".sha256"):
                shutil.copy(path + ".sha256", bad + ".sha256")

            def run(bad=bad):
                if not same(read(bad), original):
                    raise Wrong("read back altered")
            p.attempt("readers: afm_ehd's own files", f"{name} ({kind})", run)


def unit_slips(p, rng, n):
    """Force curves, force laws and fits with heights, times, forces, calibration in other units."""
    import dataclasses

    from afm_ehd.analysis.forcecurves import fit_dlvo
    from afm_ehd.io import read_curves
    from afm_ehd.measurements import ForceCurve, StaticForceLaw

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        c = read_curves(os.path.join(DATA, "fmt-jpk-fd_spot3-0192.jpk-force")).curves[0]
    cols = {k: np.asarray(c[k]) for k in c.raw}
    bare = dataclasses.replace(c.metadata, approach_speed=None, retract_speed=None, extra=())
    column_slips = [("base_height", 1e9, "nm"), ("base_height", 1e6, "um"), ("base_height_command", 1, "none"),
                    ("time", 1e3, "ms"), ("force", 1e9, "nN"), ("force", 1e12, "pN")]
    # (a spring constant in mN/m is not among them: 100 "N/m" is a legal SFA spring)
    meta_slips = [("probe_radius", 1e6, "um"), ("approach_speed", 1e6, "um/s"),
                  ("sensitivity", 1e9, "nm/V"), ("temperature", 1.0, "degC")]
    for i in range(n):
        col, factor, unit = column_slips[i % len(column_slips)]
        meta = c.metadata if i % 2 else bare

        def run(col=col, factor=factor, meta=meta):
            ForceCurve({**cols, col: cols[col] * factor}, meta)
            if factor != 1:
                raise Wrong(f"{col} x {factor:g} accepted")
        p.attempt("force curves: unit slips", f"{col} in {unit} ({'with' if i % 2 else 'no'} metadata)", run)
    for i in range(n):
        name, factor, unit = meta_slips[i % len(meta_slips)]
        value = {"spring_constant": 0.1, "probe_radius": 2.5e-6, "approach_speed": 5e-6, "sensitivity": 5e-8,
                 "temperature": 25.0}[name] * factor * (1 + 0.1 * rng.random())

        def run(name=name, value=value):
            dataclasses.replace(c.metadata, **{name: value})
            raise Wrong(f"{name} = {value:g} accepted")
        p.attempt("force curves: unit slips", f"metadata {name} in {unit}", run)
    D = np.linspace(1e-9, 200e-9, 60)
    F = 1e-9 * np.exp(-D / 10e-9)
    for i in range(n):
        sd, sf = [(1e9, 1), (1e6, 1), (1, 1e9), (1, 1e12), (1e9, 1e9), (1, -1)][i % 6]
        noise = 1 + 1e-3 * rng.standard_normal(60)

        def run(sd=sd, sf=sf, noise=noise):
            law = StaticForceLaw(D * sd, F * sf * noise, np.full(60, 1e-12 * abs(sf)), "approach", 2.5e-6, curve="c")
            if sf == -1:   # an attractive law is legal: the fit must say it does not fit a repulsive double layer
                r = fit_dlvo(law, hamaker=1e-20, potential=0.05, debye_length=10e-9)
                if r.result.success and r.redchi < 10:
                    raise Wrong("a sign-flipped law fitted as repulsive")
                return
            raise Wrong(f"law with separation x {sd:g}, force x {sf:g} accepted")
        p.attempt("force laws and fits: unit and sign slips", f"separation x {sd:g}, force x {sf:g}", run)


def toml_scenes(p, tmp, rng, n):
    from afm_ehd.io.scene_toml import read_scene, scene_to_toml
    from afm_ehd.physics.units import PLAUSIBLE

    KINDS = {"mean_gap": "gap"}

    src = os.path.join(ROOT, "example_data", "scenes", "representative.toml")
    text = open(src).read()
    truth = scene_to_toml(read_scene(src))
    lines = text.splitlines()
    numeric = [i for i, l in enumerate(lines) if "=" in l and not l.lstrip().startswith("#")
               and l.split("=")[1].split("#")[0].strip().replace(".", "", 1).replace("e-", "").replace("e", "")
               .isdigit()]
    legal_negative = {"hamaker"}
    dimensionless = {"relative_permittivity", "poisson_ratio", "cycles", "version"}   # no unit to slip
    numeric = [i for i in numeric if lines[i].split("=")[0].strip() not in dimensionless]
    mutations = ["x1e9", "x1e-9", "x1e3", "x1e6", "string", "negative", "nan", "inf", "typo", "delete", "truncate",
                 "flip", "duplicate"]
    path = os.path.join(tmp, "scene.toml")
    for i in range(n):
        kind = mutations[i % len(mutations)]
        li = numeric[int(rng.integers(len(numeric)))]
        key, rest = lines[li].split("=", 1)
        value = rest.split("#")[0].strip()
        new = list(lines)
        checksum = True
        expect_change = True
        if kind.startswith("x"):
            scaled = float(value) * float(kind[1:])
            new[li] = f"{key}= {scaled!r}"
            lo, hi = PLAUSIBLE[KINDS.get(key.strip(), key.strip())][:2]
            expect_change = not lo <= abs(scaled) <= hi     # inside the plausible range: a legal experiment
            kind += "" if expect_change else " (legal)"
        elif kind == "string":
            new[li] = f'{key}= "{value} nm"'
        elif kind == "negative":
            new[li] = f"{key}= -{value}"
            expect_change = key.strip() not in legal_negative
        elif kind in ("nan", "inf"):
            new[li] = f"{key}= {kind}"
        elif kind == "typo":
            new[li] = f"{key.strip()}s = {value}"
        elif kind == "delete":
            del new[li]
            expect_change = False      # a default is legal: judged by its warning-free equality below
        elif kind == "duplicate":
            new.insert(li, lines[li])
        body = "\n".join(new) + "\n"
        if kind == "truncate":
            body = text[:int(rng.integers(0, len(text)))]
            expect_change, checksum = False, False
        elif kind == "flip":
            body = damage(text.encode(), rng, "flip").decode("latin-1")
            expect_change, checksum = False, False
        with open(path, "w", encoding="latin-1") as fh:
            fh.write(body)

        def run(kind=kind, expect_change=expect_change, key=key.strip()):
            got = scene_to_toml(read_scene(path))
            if kind.endswith("(legal)"):
                return
            if expect_change:
                raise Wrong(f"{key} {kind} accepted")
            if kind != "delete" and got != truth:
                raise Wrong(f"{kind}: a different scene")
        p.attempt("TOML scene files", f"{key.strip()} {kind}", run, checksum=checksum)


def cli(p, tmp, rng, n):
    from afm_ehd.cli.main import main

    rec = os.path.join(tmp, "rec.csv")
    shutil.copy(os.path.join(ROOT, "example_data", "recordings", "gap00010nm_f000100Hz.csv"), rec)
    jpk = os.path.join(tmp, "c.jpk-force")
    shutil.copy(os.path.join(DATA, "fmt-jpk-fd_spot3-0192.jpk-force"), jpk)
    originals = {f: open(f, "rb").read() for f in (rec, jpk)}
    out = os.path.join(tmp, "out.csv")
    cases = [
        (["modulus", rec, "-o", rec, "--overwrite"], "output = input"),
        (["modulus", rec, "--frequency", "abc"], "bad number"),
        (["modulus", rec, "--frequency", "nan"], "nan"),
        (["modulus", rec, "--frequency", "-100"], "negative"),
        (["modulus", rec, "--frequency", "1e400"], "overflow"),
        (["modulus", rec, "--columns", "time=x"], "missing column"),
        (["modulus", os.path.join(tmp, "missing.csv")], "missing file"),
        (["modulus", tmp + "/empty_dir"], "empty folder"),
        (["modulus", rec, "--bogus"], "unknown option"),
        (["forcelaw", jpk, "-o", jpk, "--overwrite"], "output = input"),
        (["forcelaw", jpk, "--radius", "-1", "-o", os.path.join(tmp, "l.h5"), "--overwrite"], "negative radius"),
        (["forcelaw", jpk, "--viscosity", "0", "-o", os.path.join(tmp, "l.h5"), "--overwrite"], "zero viscosity"),
        (["forcelaw", jpk, "--contact", "nonsense"], "bad choice"),
        (["fit", rec, "--model", "dlvo"], "wrong file kind"),
        (["fit", jpk, "--model", "nonsense"], "bad model"),
        (["--tolerance", "0", "-q", "--png", os.path.join(tmp, "x.png")], "tolerance 0"),
        (["--cycles", "-1", "-q", "--png", os.path.join(tmp, "x.png")], "negative cycles"),
        (["--output", rec, "--overwrite", "-q", "--cycles", "nan"], "nan cycles onto an input"),
        (["modulus", rec, "-o", out, "--overwrite", "--frequency", "100"], "a good run"),
    ]
    os.makedirs(tmp + "/empty_dir", exist_ok=True)
    for i in range(n):
        argv, what = cases[i % len(cases)]

        def run(argv=argv, what=what):
            try:
                code = main(list(argv))
            except SystemExit as exc:   # argparse's usage errors
                code = exc.code
            for f, b in originals.items():
                if open(f, "rb").read() != b:
                    with open(f, "wb") as fh:
                        fh.write(b)
                    raise Lost(f"{os.path.basename(f)} replaced ({what})")
            if what == "a good run":
                if code != 0:
                    raise Wrong(f"exit {code}")
            elif code == 0:
                raise Wrong(f"exit 0 for {what}")
            else:
                raise Refused(f"exit {code}")
        p.attempt("command line", " ".join(argv[:1] + [what]), run)


class Refused(Exception):
    """The command line ended with a non-zero status and a one-line message: its clear error."""


def modulus(p, rng, n):
    from afm_ehd.analysis import complex_modulus
    from modulus_noise import recording  # noqa: F401  (the tests' generator is the reference)

    G = 2 + 1j

    def record(seed, cycles=20.0, spc=41.3, f=100.0, snr=100.0):
        r = np.random.default_rng(seed)
        m = int(round(cycles * spc))
        t = 0.01 + np.arange(m) / (spc * f)
        e = np.exp(2j * np.pi * f * t)
        hh = 1e-9 * np.exp(0.4j)
        h = 2e-7 + (hh * e).real
        F = (-G * hh * e).real
        return t, h, F + abs(G * hh) / snr * r.standard_normal(m)

    kinds = ["clean", "flipped sign", "swapped channels", "clip 20%", "clip 60%", "clip 90%", "nan", "time in ms",
             "one cycle", "constant force", "repeated time", "reversed time", "short", "drive clipped"]
    for i in range(n):
        kind = kinds[i % len(kinds)]
        seed = int(rng.integers(1 << 30))

        def run(kind=kind, seed=seed):
            t, h, F = record(seed)
            freq = 100.0
            if kind == "flipped sign":
                F = -F
            elif kind == "swapped channels":
                h, F = 2e-7 + F * 1e-9, (h - 2e-7) * 1e9 * 1e-9
            elif kind.startswith("clip"):
                level = {"clip 20%": 0.95, "clip 60%": 0.6, "clip 90%": 0.15}[kind] * np.abs(F).max()
                F = np.clip(F, -level, level)
            elif kind == "drive clipped":
                h = np.clip(h, 2e-7 - 0.5e-9, None)
            elif kind == "nan":
                F = F.copy()
                F[len(F) // 3] = np.nan
            elif kind == "time in ms":
                t = t * 1e3
            elif kind == "one cycle":
                t, h, F = t[:41], h[:41], F[:41]
            elif kind == "short":
                t, h, F = t[:3], h[:3], F[:3]
            elif kind == "constant force":
                F = np.full_like(F, 1e-9)
            elif kind == "repeated time":
                t = t.copy()
                t[10] = t[9]
            elif kind == "reversed time":
                t = t[::-1]
            r = complex_modulus(t, h, F, freq)
            if kind == "constant force":
                if abs(r.G) > 5 * math.sqrt(np.trace(r.covariance)):
                    raise Wrong(f"G* = {r.G:.3g} from a constant force")
                return
            se = math.sqrt(float(np.trace(r.covariance)))
            if abs(r.G - G) > 5 * se + 1e-3 * abs(G):
                raise Wrong(f"G* = {r.G:.4g} +- {se:.2g}, truth {G}")
        p.attempt("complex_modulus", kind, run)


def stores(p, tmp, rng, n):
    import _batch_kinds
    from afm_ehd.batch import BatchStore, run_batch

    tasks = _batch_kinds.cheap_tasks(20)
    clean = os.path.join(tmp, "store.h5")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run_batch(tasks, clean, parallel=False, progress=False)
    with BatchStore.open(clean) as st:
        truth = {k: st.record(k).data["a"].tobytes() for k in st.keys()}
    data = open(clean, "rb").read()
    for i in range(n):
        kind = ["flip", "truncate", "zero", "append", "flip salvage"][i % 5]
        bad = os.path.join(tmp, f"bad_store{i}.h5")
        with open(bad, "wb") as fh:
            fh.write(damage(data, rng, kind.split()[0]))

        def run(bad=bad, kind=kind):
            if kind == "flip salvage":
                target = bad + ".salvaged"
                BatchStore.salvage(bad, target)
                with BatchStore.open(target) as st:
                    for k in st.keys():
                        if st.record(k).data["a"].tobytes() != truth[k]:
                            raise Wrong(f"salvaged record {k[:8]} altered")
                return
            with BatchStore.open(bad, verify=True) as st:   # damaged records left out, to be run again
                for k in st.keys():
                    if k in truth and st.record(k).data["a"].tobytes() != truth[k]:
                        raise Wrong(f"record {k[:8]} altered")
            run_batch(tasks, bad, parallel=False, progress=False, verify=True)
            with BatchStore.open(bad) as st:
                missing = [k for k in truth if k not in st or st.record(k).data["a"].tobytes() != truth[k]]
            if missing:
                raise Lost(f"{len(missing)} records not recovered by run_batch(verify=True)")
        p.attempt("batch store", kind, run)
        for f in (bad, bad + ".salvaged"):
            if os.path.exists(f):
                os.remove(f)


def results(p, tmp, rng, n):
    from afm_ehd.io import read_result, write_result
    from test_result_io import assert_results_equal, make_result

    path = os.path.join(tmp, "r.h5")
    write_result(make_result(), path)
    truth = read_result(path)
    data = open(path, "rb").read()
    for i in range(n):
        kind = ["flip", "truncate", "zero", "append"][i % 4]
        bad = os.path.join(tmp, "bad_r.h5")
        with open(bad, "wb") as fh:
            fh.write(damage(data, rng, kind))

        def run(bad=bad):
            got = read_result(bad)
            try:
                assert_results_equal(got, truth)
            except AssertionError as exc:
                raise Wrong(str(exc)[:100]) from None
        p.attempt("result files", kind, run)
        os.remove(bad)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--limit", type=float, default=20.0, help="time limit per attempt [s]")
    ap.add_argument("--scale", type=float, default=1.0, help="multiply the attempts per surface")
    ap.add_argument("--details", default="", help="print every outcome of the surfaces whose name contains this")
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    k = lambda m: max(1, int(round(m * args.scale)))
    cpu = lambda: time.process_time() + os.times().children_user + os.times().children_system  # noqa: E731
    load0, cpu0, wall0 = os.getloadavg(), cpu(), time.perf_counter()
    p = Pass(args.limit)
    with tempfile.TemporaryDirectory(prefix="adversarial_") as tmp:
        readers(p, tmp, rng, k(30))
        unit_slips(p, rng, k(60))
        toml_scenes(p, tmp, rng, k(182))
        cli(p, tmp, rng, k(57))
        modulus(p, rng, k(196))
        stores(p, tmp, rng, k(60))
        results(p, tmp, rng, k(40))
    total = Counter()
    print(f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; {platform.node()}: {os.cpu_count()} cores, python "
          f"{platform.python_version()}; load {' '.join(f'{x:.2f}' for x in load0)} before, "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())} after; {cpu() - cpu0:.0f} s CPU, "
          f"{time.perf_counter() - wall0:.0f} s wall; time limit {args.limit:g} s per attempt, seed {args.seed}\n")
    print("| surface | attempts | " + " | ".join(CLASSES) + " |")
    print("|---|" + "---|" * (len(CLASSES) + 1))
    for surface, c in p.counts.items():
        total.update(c)
        print(f"| {surface} | {sum(c.values())} | " + " | ".join(str(c[x]) for x in CLASSES) + " |")
    print(f"| **all** | **{sum(total.values())}** | " + " | ".join(f"**{total[x]}**" for x in CLASSES) + " |")
    if args.details:
        for row in p.log:
            if args.details in row[0]:
                print(" | ".join(row))
    print("\nDefects (surface, class, attempt, detail), one line per kind:")
    seen = Counter((s, o, lab) for s, o, lab, _ in p.defects)
    shown = set()
    for s, o, lab, d in p.defects:
        if (s, o, lab) not in shown:
            shown.add((s, o, lab))
            print(f"- {s} | {o} | {lab} (x{seen[(s, o, lab)]}) | {d}")


if __name__ == "__main__":
    main()
