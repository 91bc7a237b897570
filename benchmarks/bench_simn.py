"""Per-element exp/log times of simlie.simn for n = 2, 3, 4, 6 at batch 10^5.

    python benchmarks/bench_simn.py [batch]

Inputs: random sim(n) elements (angles ~ N(0, 1) entries of the skew part, lam in
[-1, 1], u ~ N(0, 1)); log is timed on exp of them.  Best of 3 runs.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from simlie import simn


def algebra(n: int, batch: int, rng: np.random.Generator) -> np.ndarray:
    g = rng.normal(size=(batch, n, n))
    x = np.zeros((batch, n + 1, n + 1))
    x[:, :n, :n] = (g - np.swapaxes(g, -1, -2)) / 2 + rng.uniform(-1, 1, (batch, 1, 1)) * np.eye(n)
    x[:, :n, n] = rng.normal(size=(batch, n))
    return x


def best(fn, arg, runs: int = 3) -> float:
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn(arg)
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    batch = int(sys.argv[1]) if len(sys.argv) > 1 else 100_000
    rng = np.random.default_rng(0)
    print(f"simlie.simn, batch {batch}, per element (best of 3)")
    for n in (2, 3, 4, 6):
        x = algebra(n, batch, rng)
        a = simn.exp(x)
        te, tl = best(simn.exp, x), best(simn.log, a, runs=1 if n >= 4 else 3)
        print(f"n = {n}:  exp {te / batch * 1e6:7.2f} us   log {tl / batch * 1e6:7.2f} us")


if __name__ == "__main__":
    main()
