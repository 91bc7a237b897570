"""simlie.simn: per-element exp/log times, and the SIM(n >= 4) log against its old routes.

    python benchmarks/bench_simn.py [--sizes 1000 10000] [--dims 4 5 6 8] [--repeat 5]
                                    [--baseline REV] [--schur-baseline REV]
                                    [--table BATCH] [--no-write]

The log for n >= 4 is timed against two baselines in this process, each
``src/simlie/simn.py`` as it was at a git revision, loaded from git as a module beside the
current one: ``--baseline`` (default 30b15dd: ``scipy.linalg.schur`` and a Python loop over
the Schur blocks per element, the route issue 15 measured) and ``--schur-baseline``
(default a511c37: LAPACK's ``dgees`` per element, everything after it batched).  All run
on the same inputs, alternating, best of ``--repeat``; the outputs are compared (largest
absolute difference), and the time of the batched ``numpy.linalg.eigh`` of the symmetric
parts alone is recorded beside them, with the fraction of elements that the current route
hands to the per-element Schur form.  Figures go to ``benchmarks/results/simn.json``.
``--table`` prints the older per-element exp/log table for n = 2, 3, 4, 6.

Inputs: random sim(n) elements (skew part from N(0, 1) entries, lam in [-1, 1],
u ~ N(0, 1)); log is timed on exp of them.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
import types
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from simlie import _simn_log, simn

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import machine

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results" / "simn.json"


def algebra(n: int, batch: int, rng: np.random.Generator) -> np.ndarray:
    g = rng.normal(size=(batch, n, n))
    x = np.zeros((batch, n + 1, n + 1))
    x[:, :n, :n] = (g - np.swapaxes(g, -1, -2)) / 2 + rng.uniform(-1, 1, (batch, 1, 1)) * np.eye(n)
    x[:, :n, n] = rng.normal(size=(batch, n))
    return x


def best(fn: Callable[[Any], Any], arg: Any, runs: int = 3) -> float:
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn(arg)
        times.append(time.perf_counter() - t0)
    return min(times)


def baseline_module(rev: str) -> types.ModuleType:
    """simlie/simn.py at git revision ``rev``, as a module (it imports simlie's helpers)."""
    src = subprocess.run(
        ["git", "-C", str(ROOT), "show", f"{rev}:src/simlie/simn.py"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    # The exceptions moved from the private simlie._errors to simlie.errors since.
    src = src.replace("from simlie._errors import", "from simlie.errors import")
    mod = types.ModuleType(f"simn_at_{rev}")
    exec(compile(src, f"simn.py@{rev}", "exec"), mod.__dict__)
    return mod


def rotations(a: np.ndarray, n: int) -> np.ndarray:
    """The polar factors (k, n, n) that simn.log computes for ``a``."""
    m1, _ = simn._group_block(a, n, simn.DEFAULT_TOL, "")
    return _simn_log.polar_newton(m1).reshape(-1, n, n)


def eigh_floor(r: np.ndarray) -> float:
    """Time of the batched symmetric eigendecomposition alone."""
    t0 = time.perf_counter()
    np.linalg.eigh((r + np.swapaxes(r, -1, -2)) / 2)
    return time.perf_counter() - t0


def schur_fraction(r: np.ndarray) -> float:
    """Fraction of the elements that the batched route leaves to the real Schur form."""
    k = r.shape[0]
    zero = np.zeros(k)
    planar = _simn_log._log_by_eigh(r, zero, zero, np.zeros(r.shape[:-1]))[2]
    return float(1 - planar.mean()) if k else 0.0


def compare(
    sizes: list[int], dims: list[int], repeat: int, rev: str, schur_rev: str
) -> list[dict[str, Any]]:
    old, schur = baseline_module(rev), baseline_module(schur_rev)
    rng = np.random.default_rng(0)
    rows = []
    for n in dims:
        for batch in sizes:
            a = simn.exp(algebra(n, batch, rng))
            r = rotations(a, n)
            new_t, old_t, schur_t, floor = [], [], [], []
            for _ in range(repeat):  # alternating, so that load changes hit all alike
                new_t.append(best(simn.log, a, runs=1))
                old_t.append(best(old.log, a, runs=1))
                schur_t.append(best(schur.log, a, runs=1))
                floor.append(eigh_floor(r))
            new = simn.log(a)
            row = {
                "n": n,
                "batch": batch,
                "new_us_per_element": min(new_t) / batch * 1e6,
                "old_us_per_element": min(old_t) / batch * 1e6,
                "schur_route_us_per_element": min(schur_t) / batch * 1e6,
                "eigh_us_per_element": min(floor) / batch * 1e6,
                "old_over_new": min(old_t) / min(new_t),
                "schur_route_over_new": min(schur_t) / min(new_t),
                "fraction_by_schur": schur_fraction(r),
                "max_abs_difference_old": float(np.abs(new - old.log(a)).max()),
                "max_abs_difference_schur_route": float(np.abs(new - schur.log(a)).max()),
            }
            rows.append(row)
            print(
                f"n = {n}, batch {batch:>6}: new {row['new_us_per_element']:7.2f} us  "
                f"old {row['old_us_per_element']:7.2f} us (x{row['old_over_new']:5.2f})  "
                f"schur route {row['schur_route_us_per_element']:7.2f} us "
                f"(x{row['schur_route_over_new']:5.2f})  eigh alone "
                f"{row['eigh_us_per_element']:6.2f} us; by Schur "
                f"{row['fraction_by_schur']:.3g}; differences "
                f"{row['max_abs_difference_old']:.2g} / "
                f"{row['max_abs_difference_schur_route']:.2g}"
            )
    return rows


def table(batch: int) -> None:
    rng = np.random.default_rng(0)
    print(f"simlie.simn, batch {batch}, per element (best of 3)")
    for n in (2, 3, 4, 6):
        x = algebra(n, batch, rng)
        a = simn.exp(x)
        te, tl = best(simn.exp, x), best(simn.log, a)
        print(f"n = {n}:  exp {te / batch * 1e6:7.2f} us   log {tl / batch * 1e6:7.2f} us")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000])
    p.add_argument("--dims", type=int, nargs="+", default=[4, 5, 6, 8])
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--baseline", default="30b15dd")
    p.add_argument("--schur-baseline", default="a511c37")
    p.add_argument("--table", type=int, default=0, metavar="BATCH")
    p.add_argument("--no-write", action="store_true")
    args = p.parse_args()
    if args.table:
        table(args.table)
        return
    start = machine()
    rows = compare(args.sizes, args.dims, args.repeat, args.baseline, args.schur_baseline)
    start["load_average_end"] = machine()["load_average"]
    out = {
        "machine": start,
        "baseline": args.baseline,
        "schur_baseline": args.schur_baseline,
        "repeat": args.repeat,
        "rows": rows,
    }
    if not args.no_write:
        RESULTS.write_text(json.dumps(out, indent=1) + "\n")
        print(f"wrote {RESULTS.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
