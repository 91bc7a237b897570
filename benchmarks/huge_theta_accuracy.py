"""Worst normwise errors of exp, V and V^-1 per decade of theta = |w|, both backends.

    python benchmarks/huge_theta_accuracy.py [--out FILE] [--n N]

Inputs: xi = (u, theta n, lam), u ~ N(0, 1), n uniform on the sphere, lam in [-3, 3],
theta = 10^d (1 + uniform(0, 1)) for each decade d; errors in units of 2^-52 against the
closed-form mpmath reference of ``tests/reference.py`` (digits grown with theta), and
||V V^-1 - I||_F.  Runs against whatever ``simlie`` imports (so the same script measures
an older checkout: put its ``src`` first on ``PYTHONPATH``).  A raised error counts as inf.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import mpmath as mp
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import reference  # noqa: E402

import simlie  # noqa: E402
import simlie.backend  # noqa: E402

DECADES = (1, 2, 4, 6, 8, 9, 10, 12, 14, 16, 20, 50, 100, 200, 300)


def _errors(xi: np.ndarray) -> dict[str, float]:
    x = reference._as_4x4(np.asarray(simlie.hat(xi)))
    omega, lam = xi[3:6], float(xi[6])
    out = {}
    try:
        out["exp"] = reference.rel_err(simlie.exp(x), reference.ref_exp_mp(x)) / reference.EPS
    except (ValueError, ArithmeticError):
        out["exp"] = math.inf
    try:
        v = simlie.v_matrix(omega, lam)
        out["v"] = reference.rel_err(v, reference.ref_v_matrix_mp(omega, lam)) / reference.EPS
        w = simlie.v_inverse(omega, lam)
        out["v_inv"] = reference.rel_err(w, reference.ref_v_inverse_mp(omega, lam)) / reference.EPS
        with mp.workdps(30):
            out["vvinv_minus_i"] = float(
                reference.fro(reference.to_mp(v) * reference.to_mp(w) - mp.eye(3))
            )
    except (ValueError, ArithmeticError):
        out.update(v=math.inf, v_inv=math.inf, vvinv_minus_i=math.inf)
    return out


def measure(n: int, seed: int) -> dict[str, dict[str, float]]:
    rng = np.random.default_rng(seed)
    table: dict[str, dict[str, float]] = {}
    for d in DECADES:
        worst: dict[str, float] = {}
        for _ in range(n):
            axis = rng.normal(size=3)
            axis /= np.linalg.norm(axis)
            theta = 10.0**d * (1 + rng.uniform())
            xi = np.r_[rng.normal(size=3), theta * axis, rng.uniform(-3, 3)]
            for k, e in _errors(xi).items():
                worst[k] = max(worst.get(k, 0.0), e)
        table[f"1e{d}"] = worst
    return table


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path)
    parser.add_argument("--n", type=int, default=20)
    args = parser.parse_args()
    result = {"numpy": measure(args.n, 1)}
    try:
        simlie.backend.set_backend("c")
        result["c"] = measure(args.n, 1)
    except simlie.backend.BackendUnavailableError as exc:
        print(f"C backend skipped: {exc}")
    result["meta"] = {"n_per_decade": args.n, "simlie": str(Path(simlie.__file__).parent)}
    text = json.dumps(result, indent=1)
    if args.out:
        args.out.write_text(text + "\n")
    for backend in ("numpy", "c"):
        for decade, row in result.get(backend, {}).items():
            cells = "  ".join(f"{k} {v:.3g}" for k, v in row.items())
            print(f"{backend:5s} theta ~ {decade:6s} {cells}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
