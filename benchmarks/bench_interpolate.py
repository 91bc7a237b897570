"""Fit and evaluation time of simlie.SimSpline beside scipy's RotationSpline.

Both run in this process on the same keyframes (scipy on their rotation parts) and the same
sample times; the ratio simlie / scipy is printed (< 1: simlie faster).

    python benchmarks/bench_interpolate.py [--sizes 1000 10000 100000] [--samples 1000000]
"""

from __future__ import annotations

import argparse
import functools
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation, RotationSpline

import simlie
from simlie.interpolate import SimSpline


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
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--methods", nargs="+", default=["c2", "paper"])
    args = ap.parse_args()
    print(f"{'m':>7} {'method':>9} {'fit simlie':>11} {'fit scipy':>10} {'ratio':>7} "
          f"{'eval simlie':>12} {'eval scipy':>11} {'ratio':>7}")  # fmt: skip
    for m in args.sizes:
        keys = keyframes(m)
        t = np.arange(m + 1.0)
        rot = keys[:, :3, :3] / np.cbrt(np.linalg.det(keys[:, :3, :3]))[:, None, None]
        rots = Rotation.from_matrix(rot)
        samples = np.random.default_rng(1).uniform(0, m, size=args.samples)
        fit_sc = best(functools.partial(RotationSpline, t, rots), args.repeat)
        rs = RotationSpline(t, rots)
        ev_sc = best(functools.partial(rs, samples), args.repeat)
        for method in args.methods:
            fit = best(functools.partial(SimSpline, keys, t, method=method), args.repeat)
            s = SimSpline(keys, t, method=method)
            ev = best(functools.partial(s, samples), args.repeat)
            print(f"{m:>7} {method:>9} {fit:>10.3f}s {fit_sc:>9.3f}s {fit / fit_sc:>7.2f} "
                  f"{ev:>11.3f}s {ev_sc:>10.3f}s {ev / ev_sc:>7.2f}")  # fmt: skip


if __name__ == "__main__":
    main()
