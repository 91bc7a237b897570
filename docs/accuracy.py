"""Accuracy of simlie.exp and simlie.log per regime, against the tests' mpmath reference.

    python docs/accuracy.py --out DIR        (run by the docs build; about a minute)

Writes ``DIR/accuracy.json`` (max and median normwise error per regime, in units of
2^-52) and ``DIR/accuracy.png`` (error against theta and lambda across the series switch
points, log-log).  The inputs are drawn with NumPy from a fixed seed, with plain NumPy
(no simlie call), in the regimes of ``tests/strategies.py``; the reference is
``tests/reference.py`` (50 digits, the log of the nearest similarity for float input).
The figure also shows, as a baseline, the error of exp computed by the paper's printed
formulas, Rodrigues (15) and Eq. (20), evaluated in float64 on the same inputs: what the
series branches of simlie's kernels buy.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import mpmath as mp
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "tests"), str(ROOT)]

import reference  # noqa: E402

import simlie  # noqa: E402
from simlie._generated import sim3 as kernels  # noqa: E402
from simlie.sim3 import hat3  # noqa: E402

SEED = 20261213
N_EXP = 100  # inputs per exp regime
N_LOG = 60  # inputs per log regime (the log reference costs ~3x the exp one)
SWEEP_POINTS = 90
FLOOR = 1e-2  # where exactly zero errors are drawn on the log axis (units of 2^-52)
PHI_R = float(kernels.PHI_SERIES_RADIUS)
PSI_R = float(kernels.PSI_SERIES_RADIUS)
LOG_MAX = float(np.nextafter(np.log(np.finfo(np.float64).max), 0))  # e^LOG_MAX is finite

Rng = np.random.Generator


# --- inputs -------------------------------------------------------------------------------


def _axis(rng: Rng) -> np.ndarray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def _logu(rng: Rng, lo: float, hi: float) -> float:
    """Log-uniform in [10^lo, 10^hi]."""
    return float(10.0 ** rng.uniform(lo, hi))


def _near(rng: Rng, radius: float, side: int) -> tuple[float, float]:
    """(lam, theta) with |lam + i theta| within 1e-16 .. 1e-6 relative of ``radius``."""
    r = radius * (1 + side * _logu(rng, -16, -6))
    ang = rng.uniform(0, math.pi)
    return r * math.cos(ang), abs(r * math.sin(ang))


def _tiny(rng: Rng) -> float:
    return 0.0 if rng.random() < 0.1 else float(rng.choice([-1, 1])) * _logu(rng, -300, -3)


#: (description, sampler) per exp regime: sampler(rng) -> (u, theta, lam).
EXP_REGIMES: dict[str, tuple[str, Callable[[Rng], tuple[np.ndarray, float, float]]]] = {
    "generic": (
        "theta in [0, 3], lambda in [-3, 3], u ~ N(0, 1)",
        lambda g: (g.normal(size=3), g.uniform(0, 3), g.uniform(-3, 3)),
    ),
    "tiny": (
        "|theta|, |lambda| log-uniform in [1e-300, 1e-3] (or 0)",
        lambda g: (g.normal(size=3), abs(_tiny(g)), _tiny(g)),
    ),
    "phi_below": (
        "|z| within 1e-16..1e-6 below the phi switch radius",
        lambda g: (g.normal(size=3), *_near(g, PHI_R, -1)[::-1]),
    ),
    "phi_above": (
        "|z| within 1e-16..1e-6 above the phi switch radius",
        lambda g: (g.normal(size=3), *_near(g, PHI_R, 1)[::-1]),
    ),
    "large_theta": (
        "theta in [pi, 50], lambda in [-3, 3]",
        lambda g: (g.normal(size=3), g.uniform(math.pi, 50), g.uniform(-3, 3)),
    ),
    "huge_theta": (
        "theta log-uniform in [50, 1e300], lambda in [-3, 3] (exact reduction mod 2 pi)",
        lambda g: (g.normal(size=3), _logu(g, math.log10(50), 300), g.uniform(-3, 3)),
    ),
    "large_lam": (
        "|lambda| in [10, 700], theta in [0, 3]",
        lambda g: (
            g.normal(size=3),
            g.uniform(0, 3),
            float(g.choice([-1, 1])) * g.uniform(10, 700),
        ),
    ),
    "extreme_translation": (
        "|u| log-uniform in [1e-300, 1e300], theta in [0, 3], lambda in [-3, 3]",
        lambda g: (_axis(g) * _logu(g, -300, 300), g.uniform(0, 3), g.uniform(-3, 3)),
    ),
}


def _algebra(u: np.ndarray, theta: float, lam: float, rng: Rng) -> np.ndarray:
    return simlie.hat(np.concatenate([u, theta * _axis(rng), [lam]]))


def _quat_rotation(theta: float, n: np.ndarray, qw: float | None = None) -> np.ndarray:
    qw = math.cos(theta / 2) if qw is None else qw
    x, y, z = math.sin(theta / 2) * n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * qw), 2 * (x * z + y * qw)],
            [2 * (x * y + z * qw), 1 - 2 * (x * x + z * z), 2 * (y * z - x * qw)],
            [2 * (x * z - y * qw), 2 * (y * z + x * qw), 1 - 2 * (x * x + y * y)],
        ]
    )


def _group(
    theta: float, lam: float, w: np.ndarray, rng: Rng, qw: float | None = None, noise: float = 0
) -> np.ndarray:
    a = np.eye(4)
    block = math.exp(lam) * _quat_rotation(theta, _axis(rng), qw)
    if noise:
        block += noise * np.abs(block).max() * rng.normal(size=(3, 3))
    a[:3, :3] = block
    a[:3, 3] = w
    return a


#: (description, sampler) per log regime: sampler(rng) -> 4x4 float matrix.
LOG_REGIMES: dict[str, tuple[str, Callable[[Rng], np.ndarray]]] = {
    "generic": (
        "theta in [0, 3], lambda in [-3, 3], w ~ N(0, 1)",
        lambda g: _group(g.uniform(0, 3), g.uniform(-3, 3), g.normal(size=3), g),
    ),
    "tiny": (
        "|theta|, |lambda| log-uniform in [1e-300, 1e-3] (or 0)",
        lambda g: _group(abs(_tiny(g)), _tiny(g), g.normal(size=3), g),
    ),
    "psi_below": (
        "|z| within 1e-16..1e-6 below the psi switch radius",
        lambda g: _group(*_near(g, PSI_R, -1)[::-1], g.normal(size=3), g),
    ),
    "psi_above": (
        "|z| within 1e-16..1e-6 above the psi switch radius",
        lambda g: _group(*_near(g, PSI_R, 1)[::-1], g.normal(size=3), g),
    ),
    "near_pi": (
        "theta = pi - 10^-k, k in 1..16",
        lambda g: _group(
            math.pi - 10.0 ** -g.integers(1, 17), g.uniform(-3, 3), g.normal(size=3), g
        ),
    ),
    "exact_pi": (
        "quaternion scalar part exactly 0 (a half-turn)",
        lambda g: _group(math.pi, g.uniform(-3, 3), g.normal(size=3), g, qw=0.0),
    ),
    "large_scale": (
        "|lambda| in [10, 690], theta in [0, 3]",
        lambda g: _group(
            g.uniform(0, 3), float(g.choice([-1, 1])) * g.uniform(10, 690), g.normal(size=3), g
        ),
    ),
    "extreme_translation": (
        "|w| log-uniform in [1e-300, 1e300], theta in [0, 3], lambda in [-3, 3]",
        lambda g: _group(g.uniform(0, 3), g.uniform(-3, 3), _axis(g) * _logu(g, -300, 300), g),
    ),
    "noisy": (
        "generic, 3x3 block perturbed by 1e-14 relative (not a similarity)",
        lambda g: _group(g.uniform(0, 3), g.uniform(-3, 3), g.normal(size=3), g, noise=1e-14),
    ),
    "top_scale": (
        "lambda in [709, ln(max float)], both sides of psi's large-Re-z switch; theta in [0, 3]",
        lambda g: _group(g.uniform(0, 3), g.uniform(709.0, LOG_MAX), g.normal(size=3), g),
    ),
    "arbitrary_scale": (
        "alpha an arbitrary double (ln alpha in [-707, 709.78]), |u| = 1e2..1e6 |lambda|",
        lambda g: _arbitrary_scale(g),
    ),
}


def _arbitrary_scale(rng: Rng) -> np.ndarray:
    """fl(alpha R), alpha with random exponent and 52 mantissa bits (not e^(float lam)),
    and |w| such that u = V^-1 w dominates ||log A||_F (where |w| stays finite)."""
    alpha = math.ldexp(1 + int(rng.integers(0, 2**52)) / 2**52, int(rng.integers(-1020, 1024)))
    lam = math.log(alpha)
    r = _quat_rotation(rng.uniform(0, 3), _axis(rng), None)
    a = np.eye(4)
    a[:3, :3] = alpha * (r / max(1.0, float(np.abs(r).max())))
    log_psi = math.log10(max(abs(lam), 1.0)) - max(lam, 0.0) / math.log(10)
    log_w = min(rng.uniform(2, 6) + math.log10(max(abs(lam), 1.0)) - log_psi, 306.0)
    a[:3, 3] = _axis(rng) * 10**log_w
    return a


# --- errors -------------------------------------------------------------------------------


def exp_error(x: np.ndarray) -> float:
    """Normwise error of simlie.exp(x) in units of 2^-52."""
    return reference.rel_err(simlie.exp(x), reference.ref_exp_mp(x)) / reference.EPS


def log_error(a: np.ndarray) -> float:
    """Normwise error of simlie.log(a) against the log of the nearest similarity."""
    got = simlie.log(a)
    try:
        ref = reference.ref_log_mp(a)
    except reference.AmbiguousLogError:
        # theta = pi to 50 digits: both axis signs are principal logs; compare with the
        # one simlie chose.
        ref = reference.ref_log_mp(a, axis_hint=[got[2, 1], got[0, 2], got[1, 0]])
    return reference.rel_err(got, ref) / reference.EPS


def _summary(description: str, errors: list[float]) -> dict[str, Any]:
    return {
        "description": description,
        "n": len(errors),
        "max": float(np.max(errors)),
        "median": float(np.median(errors)),
    }


#: Regimes also measured with the C backend (rows "<name>, C backend"), where a compiler
#: is present: huge angles take the C kernel's reduction up to its limit and the NumPy
#: path (exact integers) beyond.
C_BACKEND_REGIMES = ("generic", "large_theta", "huge_theta")


def _exp_rows(rng: Rng, sample: Callable[[Rng], tuple[np.ndarray, float, float]]) -> list:
    """N_EXP errors of simlie.exp (current backend) on one regime's inputs."""
    errs = []
    for _ in range(N_EXP):
        u, theta, lam = sample(rng)
        errs.append(exp_error(_algebra(u, theta, lam, rng)))
    return errs


def _c_backend_rows(rng: Rng, exp_table: dict[str, Any]) -> None:
    """The C_BACKEND_REGIMES again on the C backend (skipped without a compiler)."""
    try:
        simlie.backend.set_backend("c")
    except simlie.backend.BackendUnavailableError:
        return
    try:
        for name in C_BACKEND_REGIMES:
            desc, sample = EXP_REGIMES[name]
            exp_table[f"{name}, C backend"] = _summary(desc, _exp_rows(rng, sample))
    finally:
        simlie.backend.set_backend("numpy")


def regime_tables(rng: Rng) -> tuple[dict[str, Any], dict[str, Any]]:
    exp_table = {}
    for name, (desc, sample) in EXP_REGIMES.items():
        exp_table[name] = _summary(desc, _exp_rows(rng, sample))
    _c_backend_rows(rng, exp_table)
    log_table = {
        name: _summary(desc, [log_error(sample(rng)) for _ in range(N_LOG)])
        for name, (desc, sample) in LOG_REGIMES.items()
    }
    return exp_table, log_table


# --- the printed formulas in float64 (the figure's baseline) ----------------------------


def _printed_coefficients() -> Callable[[float, float], tuple[float, ...]]:
    """(A, B, a, b, c) of Rodrigues (15) and Eq. (20) as float64 functions of (lam, theta).

    The SymPy expressions are the derivations' transcriptions of the printed formulas
    (``derivations.rodrigues``, ``derivations.theorem43.paper_v_coefficients``), each
    checked there against the definition.  At lam = 0, the paper's own convention
    (e^lam - 1)/lam = 1 (after Theorem 4.3) stands in for the 0/0 of (20).
    """
    import sympy as sp

    from derivations.common import lam, theta
    from derivations.rodrigues import rodrigues_coefficients
    from derivations.theorem43 import paper_v_coefficients

    a_sym = sp.Symbol("a_printed")
    exprs = [*rodrigues_coefficients(), *paper_v_coefficients()]
    exprs = [e.subs((sp.exp(lam) - 1) / lam, a_sym) for e in exprs]
    funcs = sp.lambdify((a_sym, lam, theta), exprs, modules="math")

    def coefficients(lam_v: float, theta_v: float) -> tuple[float, ...]:
        a_v = 1.0 if lam_v == 0 else math.expm1(lam_v) / lam_v
        return tuple(float(x) for x in funcs(a_v, lam_v, theta_v))

    return coefficients


def printed_exp(x: np.ndarray) -> np.ndarray:
    """exp of a 4x4 sim(3) matrix by (15) and (20) in float64 (theta > 0)."""
    w = np.array([x[2, 1], x[0, 2], x[1, 0]])
    lam, theta = float(x[0, 0]), float(np.linalg.norm(w))
    big_a, big_b, a, b, c = _PRINTED(lam, theta)
    om = hat3(w)
    om2 = om @ om
    out = np.eye(4)
    out[:3, :3] = math.exp(lam) * (np.eye(3) + big_a * om + big_b * om2)
    out[:3, 3] = (a * np.eye(3) + b * om + c * om2) @ x[:3, 3]
    return out


def printed_exp_error(x: np.ndarray) -> float:
    """Normwise error of :func:`printed_exp` in units of 2^-52."""
    return reference.rel_err(printed_exp(x), reference.ref_exp_mp(x)) / reference.EPS


_PRINTED = _printed_coefficients()


# --- sweeps across the switch points ----------------------------------------------------


def _sweep_values(lo: float, hi: float, radius: float) -> np.ndarray:
    """Log-spaced in [lo, hi], plus points within 1e-15..1e-3 relative of ``radius``."""
    rel = np.logspace(-15, -3, 12)
    near = np.concatenate([radius * (1 - rel), radius * (1 + rel)])
    return np.sort(
        np.concatenate([np.logspace(math.log10(lo), math.log10(hi), SWEEP_POINTS), near])
    )


def sweeps(rng: Rng) -> dict[str, Any]:
    lam_fixed, theta_fixed = 0.0, 1e-3
    u = rng.normal(size=3)
    w = rng.normal(size=3)
    n = _axis(rng)
    out: dict[str, Any] = {"lam_fixed": lam_fixed, "theta_fixed": theta_fixed}
    thetas = _sweep_values(1e-4, 10.0, PHI_R)
    out["theta"] = {
        "x": thetas.tolist(),
        "exp": [exp_error(simlie.hat(np.r_[u, th * n, lam_fixed])) for th in thetas],
        "printed": [printed_exp_error(simlie.hat(np.r_[u, th * n, lam_fixed])) for th in thetas],
        # the principal log needs theta <= pi
        "log": [
            log_error(_group(th, lam_fixed, w, np.random.default_rng(SEED))) if th < 3.1 else None
            for th in thetas
        ],
    }
    lams = _sweep_values(1e-4, 20.0, PHI_R)
    out["lam"] = {"x": lams.tolist()}
    for sign, tag in ((1, "+"), (-1, "-")):
        out["lam"][f"exp{tag}"] = [
            exp_error(simlie.hat(np.r_[u, theta_fixed * n, sign * lm])) for lm in lams
        ]
        out["lam"][f"printed{tag}"] = [
            printed_exp_error(simlie.hat(np.r_[u, theta_fixed * n, sign * lm])) for lm in lams
        ]
        out["lam"][f"log{tag}"] = [
            log_error(_group(theta_fixed, sign * lm, w, np.random.default_rng(SEED))) for lm in lams
        ]
    return out


def plot(data: dict[str, Any], path: Path) -> tuple[int, int]:
    """The two log-log panels; returns (number of exactly zero errors, number of points)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    zeros = total = 0

    def curve(ax: Any, x: list[float], y: list[float | None], **kw: Any) -> None:
        nonlocal zeros, total
        pts = [(a, b) for a, b in zip(x, y, strict=True) if b is not None]
        zeros += sum(b == 0 for _, b in pts)
        total += len(pts)
        ax.loglog([a for a, _ in pts], [max(b, FLOOR) for _, b in pts], **kw)

    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    th = data["theta"]
    curve(left, th["x"], th["exp"], marker=".", lw=0.8, label="exp")
    curve(left, th["x"], th["log"], marker="x", ms=4, lw=0.8, label="log")
    printed = {"color": "0.35", "lw": 1.2}
    curve(left, th["x"], th["printed"], label="exp by the printed (15), (20)", **printed)
    left.set_xlabel(r"$\theta$")
    left.set_ylabel(r"normwise error / $2^{-52}$")
    lm = data["lam"]
    curve(right, lm["x"], lm["exp+"], marker=".", lw=0.8, label=r"exp, $\lambda > 0$")
    curve(right, lm["x"], lm["exp-"], marker=".", lw=0.8, label=r"exp, $\lambda < 0$")
    curve(right, lm["x"], lm["log+"], marker="x", ms=4, lw=0.8, label=r"log, $\lambda > 0$")
    curve(right, lm["x"], lm["log-"], marker="x", ms=4, lw=0.8, label=r"log, $\lambda < 0$")
    curve(right, lm["x"], lm["printed+"], label=r"printed (20), $\lambda > 0$", **printed)
    lighter = {**printed, "color": "0.65"}
    curve(right, lm["x"], lm["printed-"], label=r"printed (20), $\lambda < 0$", **lighter)
    right.set_xlabel(r"$|\lambda|$")
    for ax in (left, right):
        ax.axvline(PHI_R, ls="--", color="0.4", lw=0.8)
        ax.axvline(PSI_R, ls=":", color="0.4", lw=0.8)
        ax.grid(True, which="major", alpha=0.3)
        ax.legend(fontsize=8, loc="lower left", ncols=2)
    left.set_title(rf"$\lambda = {data['lam_fixed']}$", fontsize=10)
    right.set_title(rf"$\theta = {data['theta_fixed']}$", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return zeros, total


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "_build" / "simlie-generated")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    rng = np.random.default_rng(SEED)
    exp_table, log_table = regime_tables(rng)
    sweep = sweeps(rng)
    zeros, points = plot(sweep, args.out / "accuracy.png")
    result = {
        "exp": exp_table,
        "log": log_table,
        "figure": {
            "file": "accuracy.png",
            "lam_fixed": sweep["lam_fixed"],
            "theta_fixed": sweep["theta_fixed"],
            "phi_radius": PHI_R,
            "psi_radius": PSI_R,
            "zeros": zeros,
            "points": points,
            "floor": FLOOR,
        },
        "sweep": sweep,
        "meta": {
            "seed": SEED,
            "numpy": np.__version__,
            "mpmath": mp.__version__,
            "dps": reference.DPS,
            "seconds": time.perf_counter() - t0,
        },
    }
    (args.out / "accuracy.json").write_text(json.dumps(result, indent=1))
    print(f"accuracy: {time.perf_counter() - t0:.1f} s, written to {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
