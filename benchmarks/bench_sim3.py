"""Per-element time of simlie.exp / simlie.log against the paper's printed formulas.

The baseline is Theorem 4.3 as printed: Rodrigues (15) and the coefficients of (20),
lambdified from ``derivations.theorem43.paper_v_coefficients`` (not retyped), vectorized in
plain NumPy with only the exact-zero special cases (theta = 0, lambda = 0); its log is the
textbook one (arccos of the trace, the skew part, u = solve(V, w)).  Both run in this
process on the same inputs; the ratio simlie / baseline is printed (< 1: simlie faster),
and beside it the ratio against the baseline run in passes of simlie's length, since
simlie's pass structure (``simlie.sim3.CHUNK``) would speed the baseline up too.

    python benchmarks/bench_sim3.py [--sizes 1000 10000 100000 1000000] [--repeat 5]
    python benchmarks/bench_sim3.py --chunk 2048 4096 8192 16384 [--sizes ...]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import sympy as sp

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import simlie
import simlie.backend
from derivations.common import lam as LAM
from derivations.common import theta as THETA
from derivations.rodrigues import rodrigues_coefficients
from derivations.theorem43 import paper_v_coefficients
from simlie.sim3 import hat3

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import machine

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results" / "sim3.json"


def _lambdify(expr: sp.Expr) -> Callable[..., np.ndarray]:
    return sp.lambdify((LAM, THETA), expr, modules="numpy")


_A, _B = (_lambdify(e) for e in rodrigues_coefficients())
_VA, _VB, _VC = (_lambdify(e) for e in paper_v_coefficients())


def _paper_coefficients(lam: np.ndarray, th: np.ndarray) -> tuple[np.ndarray, ...]:
    """(A, B, a, b, c) of (15) and (20), with the exact-zero cases of Theorem 4.3."""
    t0, l0 = th == 0, lam == 0
    ts, ls = np.where(t0, 1.0, th), np.where(l0, 1.0, lam)
    rod_a = np.where(t0, 1.0, _A(ls, ts))
    rod_b = np.where(t0, 0.5, _B(ls, ts))
    a = np.where(l0, 1.0, _VA(ls, ts))
    b = np.where(t0, 0.0, np.where(l0, (1 - np.cos(ts)) / ts**2, _VB(ls, ts)))
    c = np.where(t0, 0.0, np.where(l0, (ts - np.sin(ts)) / ts**3, _VC(ls, ts)))
    return rod_a, rod_b, a, b, c


def baseline_exp(x: np.ndarray) -> np.ndarray:
    w = np.stack([x[..., 2, 1], x[..., 0, 2], x[..., 1, 0]], -1)
    lam, u = x[..., 0, 0], x[..., :3, 3]
    th = np.linalg.norm(w, axis=-1)
    rod_a, rod_b, a, b, c = _paper_coefficients(lam, th)
    om = hat3(w)
    om2 = om @ om
    eye = np.eye(3)
    r = eye + rod_a[..., None, None] * om + rod_b[..., None, None] * om2
    v = a[..., None, None] * eye + b[..., None, None] * om + c[..., None, None] * om2
    out = np.zeros_like(x)
    out[..., :3, :3] = np.exp(lam)[..., None, None] * r
    out[..., :3, 3] = np.einsum("...ij,...j->...i", v, u)
    out[..., 3, 3] = 1
    return out


def baseline_log(a_mat: np.ndarray) -> np.ndarray:
    m, wv = a_mat[..., :3, :3], a_mat[..., :3, 3]
    alpha = np.cbrt(np.linalg.det(m))
    r = m / alpha[..., None, None]
    th = np.arccos(np.clip((np.trace(r, axis1=-2, axis2=-1) - 1) / 2, -1, 1))
    ts = np.where(th == 0, 1.0, th)
    k = np.where(th == 0, 0.5, ts / (2 * np.sin(ts)))
    om = k[..., None, None] * (r - np.swapaxes(r, -1, -2))
    lam = np.log(alpha)
    _, _, a, b, c = _paper_coefficients(lam, th)
    v = a[..., None, None] * np.eye(3) + b[..., None, None] * om + c[..., None, None] * (om @ om)
    u = np.linalg.solve(v, wv[..., None])[..., 0]
    out = np.zeros_like(a_mat)
    out[..., :3, :3] = om + lam[..., None, None] * np.eye(3)
    out[..., :3, 3] = u
    return out


def _time(f: Callable[[np.ndarray], np.ndarray], x: np.ndarray, repeat: int) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        f(x)
        best = min(best, time.perf_counter() - t0)
    return best / x.shape[0]


def inputs(n: int, seed: int = 0) -> np.ndarray:
    """Mixed regimes: generic, small angles and scales, angles near pi."""
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
    theta = rng.uniform(0, np.pi, n)
    theta[: n // 4] = 10 ** rng.uniform(-8, 0, n // 4)
    lam = rng.uniform(-2, 2, n)
    lam[n // 4 : n // 2] = 10 ** rng.uniform(-8, 0, n // 2 - n // 4)
    xi = np.concatenate([rng.normal(size=(n, 3)), axis * theta[:, None], lam[:, None]], -1)
    return simlie.hat(xi)


def in_passes(f: Callable[[np.ndarray], np.ndarray]) -> Callable[[np.ndarray], np.ndarray]:
    """``f`` applied in runs of simlie.sim3.CHUNK elements, as simlie itself runs."""

    def run(x: np.ndarray) -> np.ndarray:
        out = np.empty_like(x)
        for s in range(0, x.shape[0], simlie.sim3.CHUNK):
            out[s : s + simlie.sim3.CHUNK] = f(x[s : s + simlie.sim3.CHUNK])
        return out

    return run


def _time_c_backend(
    f: Callable[[np.ndarray], np.ndarray], x: np.ndarray, repeat: int
) -> float | None:
    """Per-element time of ``f`` with simlie's optional C backend (None: no compiler)."""
    try:
        simlie.backend.set_backend("c")
    except simlie.backend.BackendUnavailableError:
        return None
    try:
        return _time(f, x, repeat)
    finally:
        simlie.backend.set_backend("numpy")


def sweep(sizes: list[int], chunks: list[int], repeat: int) -> None:
    """Per-element time of simlie.exp / log for each pass length (simlie.sim3.CHUNK)."""
    print(f"{'op':4s} {'batch':>8s} " + " ".join(f"{c:>9d}" for c in chunks) + "  (ns/el)")
    default = simlie.sim3.CHUNK
    try:
        for n in sizes:
            x = inputs(n)
            a = simlie.exp(x)
            for name, fn, arg in (("exp", simlie.exp, x), ("log", simlie.log, a)):
                times = []
                for c in chunks:
                    simlie.sim3.CHUNK = c
                    times.append(_time(fn, arg, repeat) * 1e9)
                print(f"{name:4s} {n:8d} " + " ".join(f"{t:9.0f}" for t in times))
    finally:
        simlie.sim3.CHUNK = default


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000, 100000, 1000000])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument(
        "--chunk", type=int, nargs="+", metavar="N", help="sweep simlie's pass length instead"
    )
    parser.add_argument(
        "--save", action="store_true", help=f"write the figures to {RESULTS.relative_to(ROOT)}"
    )
    args = parser.parse_args()
    warnings.simplefilter("ignore")  # the baseline divides by zero in its unused branches
    if args.chunk:
        sweep(args.sizes, args.chunk, args.repeat)
        return
    print(
        f"pass length simlie.sim3.CHUNK = {simlie.sim3.CHUNK}; 'ratio' is against the baseline "
        "on the whole batch, 'ratio*' against the baseline run in passes of the same length"
    )
    print(
        f"{'op':4s} {'batch':>8s} {'simlie ns/el':>13s} {'baseline ns/el':>15s} {'ratio':>6s}"
        f" {'ratio*':>7s} {'C ns/el':>7s}"
    )
    rows = []
    info = machine()
    for n in args.sizes:
        x = inputs(n)
        a = simlie.exp(x)
        for name, ours, base, arg in (
            ("exp", simlie.exp, baseline_exp, x),
            ("log", simlie.log, baseline_log, a),
        ):
            t_ours, t_base = _time(ours, arg, args.repeat), _time(base, arg, args.repeat)
            t_pass = _time(in_passes(base), arg, args.repeat)
            t_c = _time_c_backend(ours, arg, args.repeat)
            c_text = "" if t_c is None else f" {t_c * 1e9:7.0f}"
            print(
                f"{name:4s} {n:8d} {t_ours * 1e9:13.0f} {t_base * 1e9:15.0f} "
                f"{t_ours / t_base:6.2f} {t_ours / t_pass:7.2f}{c_text}"
            )
            rows.append(
                {
                    "op": name,
                    "batch": n,
                    "simlie_ns": t_ours * 1e9,
                    "baseline_ns": t_base * 1e9,
                    "baseline_in_passes_ns": t_pass * 1e9,
                    "simlie_c_backend_ns": None if t_c is None else t_c * 1e9,
                }
            )
    if args.save:
        info["load_average_end"] = machine()["load_average"]
        out = {"machine": info, "chunk": simlie.sim3.CHUNK, "repeat": args.repeat, "rows": rows}
        RESULTS.parent.mkdir(exist_ok=True)
        RESULTS.write_text(json.dumps(out, indent=1) + "\n")
        print(f"wrote {RESULTS.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
