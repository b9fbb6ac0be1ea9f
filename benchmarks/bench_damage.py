"""Damaged files afm_ehd wrote: how many are refused, read back unchanged, or read back altered (must be 0).

Run:  python benchmarks/bench_damage.py [--trials 200] [--bytes 5] [--seed 0]

For each kind of file the package writes -- a batch store of 40 records (a
quarter stored twice), a force-curve HDF5 file, a force-law HDF5 file, a
force-curve CSV file, a CSV table with its ``.sha256``, a fit's JSON --
``--trials`` copies get 1 to ``--bytes`` random bytes changed (XOR with a
non-zero byte) and are read back. The outcome classes:

- refused: reading raised the package's error naming the file
  (ChecksumError, or for a batch store: opening never refuses, the damaged
  records are left out, see below);
- unchanged: read back exactly what was written (the bytes hit padding or
  free space);
- altered: read back something else without an error (a silent wrong
  result: must stay 0);
- other error: anything else escaping (must stay 0).

For batch stores the classes are per record: a record is *lost* when its
bytes were hit (it is then left out and run again), *kept* when it reads
back as written; *altered* counts records read back changed. A store that
cannot be opened at all counts as *refused store* (must stay 0).
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "tests"))


def damage(data: bytes, rng, max_bytes: int) -> bytes:
    bad = bytearray(data)
    for o in rng.choice(len(data), int(rng.integers(1, max_bytes + 1)), replace=False):
        bad[o] ^= int(rng.integers(1, 256))
    return bytes(bad)


def file_kinds(tmp):
    """name -> (path of a clean file, read(path), equal(a, b)) for every single-file kind."""
    import pandas as pd

    from afm_ehd.cli._common import write_csv
    from afm_ehd.io import read_force_laws, write_force_laws
    from afm_ehd.io.checksums import read_json, read_table, seal_json
    from afm_ehd.io.curves_csv import read_curves_csv, write_curves_csv
    from afm_ehd.io.curves_hdf5 import read_curves_hdf5, write_curves_hdf5
    from test_own_file_checksums import curves, laws, same_curves, same_laws

    kinds = {}
    p = os.path.join(tmp, "curves.h5")
    write_curves_hdf5(curves(), p)
    kinds["force curves (HDF5)"] = (p, read_curves_hdf5, same_curves)
    p = os.path.join(tmp, "curves.csv")
    write_curves_csv(curves(), p)
    kinds["force curves (CSV)"] = (p, read_curves_csv, same_curves)
    p = os.path.join(tmp, "laws.h5")
    write_force_laws(laws(), p)
    kinds["force laws (HDF5)"] = (p, read_force_laws, same_laws)
    p = os.path.join(tmp, "table.csv")
    rng = np.random.default_rng(0)
    write_csv(pd.DataFrame({"gap": rng.random(50), "G_storage": rng.random(50)}), __import__("pathlib").Path(p), False)
    kinds["CSV table + .sha256"] = (p, read_table, lambda a, b: a.equals(b))
    p = os.path.join(tmp, "fit.json")
    with open(p, "w") as fh:
        json.dump(seal_json({"values": {"E": 2e6, "nu": 0.45}, "chisqr": 1.25, "warnings": []}), fh, indent=1)

    kinds["fit JSON"] = (p, read_json, lambda a, b: a == b)
    return kinds


def run_files(tmp, trials, max_bytes, rng):
    from afm_ehd.io.checksums import ChecksumError

    rows = []
    for name, (path, read, same) in file_kinds(tmp).items():
        original = read(path)
        data = open(path, "rb").read()
        side = path + ".sha256"
        counts = {"refused": 0, "unchanged": 0, "altered": 0, "other error": 0}
        for _ in range(trials):
            bad = os.path.join(tmp, "bad" + os.path.splitext(path)[1])
            with open(bad, "wb") as fh:
                fh.write(damage(data, rng, max_bytes))
            if os.path.exists(side):
                with open(side) as src, open(bad + ".sha256", "w") as dst:
                    dst.write(src.read())
            try:
                got = read(bad)
            except ChecksumError:
                counts["refused"] += 1
                continue
            except Exception as exc:  # noqa: BLE001 - counted, must stay 0
                counts["other error"] += 1
                print(f"  {name}: {type(exc).__name__}: {exc}")
                continue
            counts["unchanged" if same(got, original) else "altered"] += 1
        rows.append([name, trials, counts["refused"], counts["unchanged"], counts["altered"], counts["other error"]])
    return rows


def run_stores(tmp, trials, max_bytes, rng):
    import _batch_kinds
    from afm_ehd.batch import BatchStore, run_batch

    tasks = _batch_kinds.cheap_tasks(40)
    clean = os.path.join(tmp, "store.h5")
    run_batch(tasks, clean, parallel=False, progress=False)
    with BatchStore.open(clean, "a") as st:
        for t in tasks[::4]:
            rec = st.record(t.key)
            st.write(t.key, kind=rec.kind, label=rec.label, params=rec.params, options=rec.options,
                     status=rec.status, record={**rec.data, "timing": rec.timing})
    with BatchStore.open(clean) as st:
        truth = {k: st.record(k).data["a"].tobytes() for k in st.keys()}
    data = open(clean, "rb").read()
    counts = {"kept": 0, "lost": 0, "altered": 0, "refused store": 0, "recomputed": 0}
    for _ in range(trials):
        bad = os.path.join(tmp, "bad_store.h5")
        with open(bad, "wb") as fh:
            fh.write(damage(data, rng, max_bytes))
        try:
            with BatchStore.open(bad, verify=True) as st:
                for k in truth:
                    if k not in st:
                        counts["lost"] += 1
                    elif st.record(k).data["a"].tobytes() == truth[k]:
                        counts["kept"] += 1
                    else:
                        counts["altered"] += 1
            ran = []
            run_batch(tasks, bad, parallel=False, progress=False, verify=True, callback=lambda t, o: ran.append(1))
            counts["recomputed"] += len(ran)
        except Exception as exc:  # noqa: BLE001 - counted, must stay 0
            counts["refused store"] += 1
            print(f"  store: {type(exc).__name__}: {exc}")
    return counts


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--bytes", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    print(f"{platform.node()}: {os.cpu_count()} cores, python {platform.python_version()}, "
          f"load {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    rng = np.random.default_rng(args.seed)
    with tempfile.TemporaryDirectory(prefix="bench_damage_") as tmp:
        rows = run_files(tmp, args.trials, args.bytes, rng)
        store = run_stores(tmp, args.trials, args.bytes, rng)
    print(f"\n{args.trials} copies of each file, 1-{args.bytes} random bytes changed:")
    print("| file | copies | refused | unchanged | altered | other error |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print("| " + " | ".join(str(x) for x in r) + " |")
    print(f"\nbatch store of 40 records (10 stored twice), {args.trials} copies: "
          + ", ".join(f"{k} {v}" for k, v in store.items()) + " (records; 'refused store': stores)")
    print(f"load after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
