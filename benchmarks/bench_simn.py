"""simlie.simn: per-element exp/log times, and the SIM(n >= 4) log against its old loop.

    python benchmarks/bench_simn.py [--sizes 1000 10000] [--dims 4 5 6 8] [--repeat 5]
                                    [--baseline REV] [--table BATCH] [--no-write]

The log for n >= 4 is timed against a baseline in this process: ``src/simlie/simn.py`` as it
was at git revision ``--baseline`` (default 30b15dd, before the batch was vectorized:
``scipy.linalg.schur`` and a Python loop over the Schur blocks per element), loaded from
git as a module beside the current one.  Both run on the same inputs, alternating, best of
``--repeat``; their outputs are compared (largest absolute difference), and the time of the
per-element real Schur decomposition alone (the floor) is recorded beside them.  Figures go
to ``benchmarks/results/simn.json``.  ``--table`` prints the older per-element exp/log
table for n = 2, 3, 4, 6.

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

from simlie import simn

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
    mod = types.ModuleType(f"simn_at_{rev}")
    exec(compile(src, f"simn.py@{rev}", "exec"), mod.__dict__)
    return mod


def schur_floor(a: np.ndarray, n: int) -> float:
    """Time of the per-element real Schur decompositions alone on the polar factors."""
    m1, _ = simn._group_block(a, n, simn.DEFAULT_TOL, "")
    r = simn._polar_newton(m1).reshape(-1, n, n)
    t0 = time.perf_counter()
    simn._real_schur(r)
    return time.perf_counter() - t0


def compare(sizes: list[int], dims: list[int], repeat: int, rev: str) -> list[dict[str, Any]]:
    old = baseline_module(rev)
    rng = np.random.default_rng(0)
    rows = []
    for n in dims:
        for batch in sizes:
            a = simn.exp(algebra(n, batch, rng))
            new_t, old_t, floor = [], [], []
            for _ in range(repeat):  # alternating, so that load changes hit both alike
                new_t.append(best(simn.log, a, runs=1))
                old_t.append(best(old.log, a, runs=1))
                floor.append(schur_floor(a, n))
            diff = float(np.abs(simn.log(a) - old.log(a)).max())
            row = {
                "n": n,
                "batch": batch,
                "new_us_per_element": min(new_t) / batch * 1e6,
                "old_us_per_element": min(old_t) / batch * 1e6,
                "schur_us_per_element": min(floor) / batch * 1e6,
                "old_over_new": min(old_t) / min(new_t),
                "max_abs_difference": diff,
            }
            rows.append(row)
            print(
                f"n = {n}, batch {batch:>6}: new {row['new_us_per_element']:7.2f} us  "
                f"old {row['old_us_per_element']:7.2f} us  ratio {row['old_over_new']:5.2f}  "
                f"(Schur alone {row['schur_us_per_element']:6.2f} us; outputs differ by "
                f"{diff:.2g})"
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
    p.add_argument("--table", type=int, default=0, metavar="BATCH")
    p.add_argument("--no-write", action="store_true")
    args = p.parse_args()
    if args.table:
        table(args.table)
        return
    start = machine()
    rows = compare(args.sizes, args.dims, args.repeat, args.baseline)
    start["load_average_end"] = machine()["load_average"]
    out = {"machine": start, "baseline": args.baseline, "repeat": args.repeat, "rows": rows}
    if not args.no_write:
        RESULTS.write_text(json.dumps(out, indent=1) + "\n")
        print(f"wrote {RESULTS.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
