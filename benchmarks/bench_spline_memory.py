"""Peak memory of the "c2" fit (SimSpline construction) relative to the keyframes' bytes.

tracemalloc traces NumPy's allocations; the peak is the largest traced total during the
construction, the kept figure what the spline holds afterwards.  Issue 16's bound: the
fit's peak <= 8x the keyframes' bytes at m = 10^5.

    python benchmarks/bench_spline_memory.py [--sizes 10000 100000] [--save]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tracemalloc

import numpy as np

import simlie
from simlie import backend
from simlie.interpolate import SimSpline

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _machine import machine

RESULTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results", "spline_memory.json")


def keyframes(m: int) -> tuple[np.ndarray, np.ndarray]:
    """The motion of tests/test_interpolate.py's 10^5-keyframe contract test."""
    rng = np.random.default_rng(5)
    steps = rng.normal(size=(m + 1, 7)) * np.array([0.3] * 6 + [0.05])
    return simlie.exp(simlie.hat(steps)), np.cumsum(rng.uniform(0.5, 2.0, size=m + 1))


def measure(m: int) -> dict[str, float]:
    keys, times = keyframes(m)
    SimSpline(keys[:50], times[:50])  # imports and first-call allocations, untraced
    tracemalloc.start()
    spline = SimSpline(keys, times)
    kept, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    del spline
    return {"m": m, "keyframe_bytes": keys.nbytes, "peak_ratio": peak / keys.nbytes,
            "kept_ratio": kept / keys.nbytes}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[10_000, 100_000])
    ap.add_argument("--save", action="store_true", help=f"write {RESULTS}")
    args = ap.parse_args()
    rows = []
    for name in ("numpy", "c"):
        try:
            backend.set_backend(name)
        except simlie.SimlieError as exc:
            print(f"{name}: skipped ({exc})")
            continue
        for m in args.sizes:
            row = {"backend": name, **measure(m)}
            rows.append(row)
            print(f"{name:5s} m={m:>7d}: peak {row['peak_ratio']:.2f}x, kept "
                  f"{row['kept_ratio']:.2f}x the keyframes' bytes")  # fmt: skip
    backend.set_backend("numpy")
    if args.save:
        with open(RESULTS, "w") as f:
            json.dump({"machine": machine(), "bound": 8.0, "rows": rows}, f, indent=1)
            f.write("\n")


if __name__ == "__main__":
    main()
