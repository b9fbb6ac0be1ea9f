"""Plain-text or Markdown tables for the benchmark scripts, their common options and the machine line."""
import argparse
import os
import platform


def print_table(head, rows, markdown=False):
    """Print ``rows`` (lists of strings) under ``head``, aligned or as a Markdown table."""
    if markdown:
        print("| " + " | ".join(head) + " |")
        print("|" + "---|" * len(head))
        for r in rows:
            print("| " + " | ".join(r) + " |")
        return
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(head)]
    print("  ".join(h.ljust(w) for h, w in zip(head, widths)))
    for r in rows:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths)))


def table_arguments(description: str, repeat: int):
    """``--markdown`` and ``--repeat`` (timed runs per case, best shown, >= 1; default ``repeat``), parsed."""
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--markdown", action="store_true", help="print a Markdown table")
    ap.add_argument("--repeat", type=int, default=repeat, help="timed runs per case (best is shown), >= 1")
    args = ap.parse_args()
    if args.repeat < 1:
        ap.error(f"--repeat must be >= 1, got {args.repeat}")
    return args


def machine_line() -> str:
    """Processor, cores, 1-minute load average and the Python and numpy versions: the figures' context."""
    import numpy as np

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return (f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, load {load:.1f}, "
            f"python {platform.python_version()}, numpy {np.__version__}")
