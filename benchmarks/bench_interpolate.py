"""Fit and evaluation time of simlie.SimSpline beside scipy's RotationSpline.

Both run in this process on the same keyframes (scipy on their rotation parts) and the same
sample times; the ratio simlie / scipy is printed (< 1: simlie faster).  Each figure is the
best of ``--repeat`` runs after one untimed warm-up run (first calls pay for imports, page
faults of fresh memory and caches); fits of m >= 10^5 are timed once, without warm-up, to
keep the run within a few minutes.  The "c2" iteration count is printed beside its fit.
Method "c2/C" is "c2" with the C backend (``simlie.backend.set_backend("c")``: the
Jacobian and curvature kernels, and SIM(3) log and exp, in C; skipped without a compiler).
The machine's load average is printed first: figures taken under load are not comparable.

    python benchmarks/bench_interpolate.py [--sizes 1000 10000 100000] [--samples 1000000]
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation, RotationSpline

import simlie
from simlie import backend
from simlie.interpolate import SimSpline

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _machine import machine

RESULTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results", "interpolate.json")


def keyframes(m: int, seed: int = 0) -> np.ndarray:
    """A smooth random motion: relative steps of angle ~0.5, scale steps ~0.05."""
    rng = np.random.default_rng(seed)
    steps = rng.normal(size=(m + 1, 7)) * np.array([0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.05])
    keys = simlie.exp(simlie.hat(steps))
    out = np.empty_like(keys)
    out[0] = keys[0]
    for i in range(1, m + 1):
        out[i] = out[i - 1] @ keys[i]
        out[i, :3, :3] /= np.cbrt(np.linalg.det(out[i, :3, :3])) / np.exp(0.05 * np.sin(i))
    return out


def best(fn: Callable[[], Any], repeat: int) -> float:
    """Best wall time of ``repeat`` runs of ``fn`` after one untimed warm-up run."""
    fn()
    return timed(fn, repeat)


def timed(fn: Callable[[], Any], repeat: int) -> float:
    """Best wall time of ``repeat`` runs of ``fn``."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000, 100000])
    ap.add_argument("--samples", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--methods", nargs="+", default=["c2", "c2/C", "paper"])
    ap.add_argument("--save", action="store_true", help="write benchmarks/results/interpolate.json")
    args = ap.parse_args()
    info = machine()
    rows = []
    load = " ".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"load average (1, 5, 15 min): {load}; {os.cpu_count()} cores; best of {args.repeat}")
    print(f"{'m':>7} {'method':>9} {'iter':>4} {'fit simlie':>11} {'fit scipy':>10} "
          f"{'ratio':>6} {'eval simlie':>12} {'eval scipy':>11} {'ratio':>6}")  # fmt: skip
    samples = np.random.default_rng(1).uniform(0, 1, size=args.samples)
    for m in args.sizes:
        keys = keyframes(m)
        t = np.arange(m + 1.0)
        rot = keys[:, :3, :3] / np.cbrt(np.linalg.det(keys[:, :3, :3]))[:, None, None]
        rots = Rotation.from_matrix(rot)
        at = samples * m
        # Fits of m >= 10^5 take seconds: no warm-up (the small sizes did it), one run.
        fit_time = best if m < 100_000 else timed
        fit_rep = args.repeat if m < 100_000 else 1
        fit_sc = fit_time(functools.partial(RotationSpline, t, rots), fit_rep)
        ev_sc = best(functools.partial(RotationSpline(t, rots), at), args.repeat)
        for label in args.methods:
            method, _, engine = label.partition("/")
            try:
                backend.set_backend("c" if engine == "C" else "numpy")
            except backend.BackendUnavailableError as exc:
                print(f"{m:>7} {label:>9} skipped: {exc}")
                continue
            fit = fit_time(functools.partial(SimSpline, keys, t, method=method), fit_rep)
            s = SimSpline(keys, t, method=method)
            ev = best(functools.partial(s, at), args.repeat)
            backend.set_backend("numpy")
            print(f"{m:>7} {label:>9} {s.iterations:>4} {fit:>10.3f}s {fit_sc:>9.3f}s "
                  f"{fit / fit_sc:>6.2f} {ev:>11.3f}s {ev_sc:>10.3f}s "
                  f"{ev / ev_sc:>6.2f}")  # fmt: skip
            rows.append({"m": m, "method": label, "iterations": s.iterations, "fit_s": fit,
                         "fit_scipy_s": fit_sc, "eval_s": ev, "eval_scipy_s": ev_sc})  # fmt: skip
    if args.save:
        info["load_average_end"] = machine()["load_average"]
        out = {"machine": info, "samples": args.samples, "repeat": args.repeat, "rows": rows}
        with open(RESULTS, "w", encoding="utf-8") as f:
            f.write(json.dumps(out, indent=1) + "\n")
        print(f"wrote {RESULTS}")


if __name__ == "__main__":
    main()
