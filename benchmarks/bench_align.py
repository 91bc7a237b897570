"""Time of simlie.align against evo's umeyama_alignment and a naive vectorized Umeyama.

Two workloads: a batch of 10^5 problems of N = 10 points, and one problem of N = 10^6.
Baselines, run in this process on the same data (ratios simlie / baseline, < 1: simlie
faster):

* ``naive``: the textbook formula vectorized over the batch in plain NumPy (mean,
  subtract, ``matmul``, batched SVD, sign fix): what simlie's careful centring, scaling
  and pairwise sums cost;
* ``evo``: ``evo.core.geometry.umeyama_alignment`` (one problem per call, so the batch is
  a Python loop; timed on a subset and scaled per problem), if evo is installed
  (``pip install --no-deps evo`` is enough: that module needs only NumPy).

The largest difference of the transforms to evo's (relative to the largest entry) is
recorded too.

    python benchmarks/bench_align.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "src"))
import simlie

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import machine

RESULTS = Path(__file__).resolve().parent / "results" / "align.json"


def problems(k: int, n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """k problems of n points: Q = s R P + t + noise."""
    rng = np.random.default_rng(seed)
    p = rng.normal(size=(k, n, 3)) + rng.normal(size=(k, 1, 3)) * 10
    rv = rng.normal(size=(k, 3))
    a = simlie.from_parts(rotation_vector=rv, translation=rng.normal(size=(k, 3)), scale=2.0)
    q = np.einsum("kij,knj->kni", a[:, :3, :3], p) + a[:, None, :3, 3]
    return p, q + 0.01 * rng.normal(size=q.shape)


def naive(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Umeyama as usually written, vectorized over the batch."""
    mp_, mq_ = p.mean(axis=-2), q.mean(axis=-2)
    cp, cq = p - mp_[..., None, :], q - mq_[..., None, :]
    u, sv, vt = np.linalg.svd(np.swapaxes(cq, -1, -2) @ cp)
    d = np.sign(np.linalg.det(u) * np.linalg.det(vt))
    u[..., :, 2] *= d[..., None]
    r = u @ vt
    s = (sv[..., 0] + sv[..., 1] + d * sv[..., 2]) / (cp**2).sum(axis=(-1, -2))
    out = np.zeros((*p.shape[:-2], 4, 4))
    out[..., :3, :3] = s[..., None, None] * r
    out[..., :3, 3] = mq_ - np.einsum("...ij,...j->...i", out[..., :3, :3], mp_)
    out[..., 3, 3] = 1.0
    return out


def evo_batch(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    from evo.core.geometry import umeyama_alignment

    out = np.zeros((p.shape[0], 4, 4))
    for i in range(p.shape[0]):
        r, t, c = umeyama_alignment(p[i].T, q[i].T, with_scale=True)
        out[i, :3, :3], out[i, :3, 3], out[i, 3, 3] = c * r, t, 1.0
    return out


def best_time(fn: Callable[[], Any], repeat: int) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return float(best)


def has_evo() -> bool:
    try:
        import evo.core.geometry  # noqa: F401
    except ImportError:
        return False
    return True


def workload(k: int, n: int, repeat: int, evo_subset: int) -> dict[str, Any]:
    p, q = problems(k, n)
    ours = simlie.align(p, q).transform
    row: dict[str, Any] = {"problems": k, "points": n}
    t_simlie = best_time(lambda: simlie.align(p, q), repeat)
    t_naive = best_time(lambda: naive(p, q), repeat)
    row["simlie_s"] = t_simlie
    row["naive_s"] = t_naive
    row["simlie_over_naive"] = t_simlie / t_naive
    if has_evo():
        m = min(k, evo_subset)
        t_evo = best_time(lambda: evo_batch(p[:m], q[:m]), repeat) * k / m
        theirs = evo_batch(p[:m], q[:m])
        row["evo_s"] = t_evo
        row["evo_timed_on"] = m
        row["simlie_over_evo"] = t_simlie / t_evo
        row["max_rel_diff_to_evo"] = float(
            (np.abs(ours[:m] - theirs).max(axis=(1, 2)) / np.abs(theirs).max(axis=(1, 2))).max()
        )
    else:
        row["evo"] = "not installed"
    return row


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args(argv)
    rows = [
        workload(100_000, 10, args.repeat, evo_subset=2000),
        workload(1, 1_000_000, args.repeat, evo_subset=1),
    ]
    for r in rows:
        print(json.dumps(r))
    args.out.write_text(json.dumps({"machine": machine(), "align": rows}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
