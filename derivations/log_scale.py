"""The log-scale lam = ln s as a double-double, and u = V^-1 w corrected for its low part.

The log of a similarity computes lam = e ln 2 + L (e the power of two that scales the
block near 1, L = ln of the scaled block's mean diagonal, |L| < 1) and u = V^-1(lam) w.
V^-1 is a function of Gamma = lam I + Omega, so its derivative in lam is

    d/dlam V^-1 = psi'(Gamma) = V^-1 G,    G = g(Gamma),    g = psi'/psi = (1 - psi)/z - 1,

i.e. G = g(lam) n n^T + Re g(z) (I - n n^T) + Im g(z) [n] in the spectral form, and
d/dlam u = G u.  G is normal, so |G|_2 = max |g| over the eigenvalues lam, lam +- i theta,
and |g(lam + i theta)| < 1 on the whole strip theta in [0, pi] (:func:`sensitivity_bound`).
Rounding lam to the double nearest ln s (error up to ulp(lam)/2, 2^-44 at lam ~ 700) thus
moves u by up to ulp(lam)/2 relative: 400 units of 2^-52 at lam = 700.

The fix: lam = lam_hi + lam_lo exactly from e * LN2_HI (exact: LN2_HI has 32 significant
bits) and e * LN2_LO + L by two_sum, then psi(z) -> psi(z) (1 + lam_lo g(z)) for each
eigenvalue (first order; the second-order term is below (2^-44)^2).  Below
:func:`lam_lo_switch` (|lam| < 2) |lam_lo| <= 2^-53 and the neglected term is below
2^-53 |u|, half a unit of 2^-52, so the correction is skipped there.
"""

from __future__ import annotations

import cmath
import functools
import math
from collections.abc import Callable
from fractions import Fraction
from operator import truediv

import mpmath as mp
import sympy as sp

from derivations._report import Check

#: Significant bits of LN2_HI: e * LN2_HI is exact for |e| < 2^(53 - LN2_BITS).
LN2_BITS = 32
#: The exponents e of a finite float64 block's scale: |e| <= 1075.
EXPO_MAX = 1100


@functools.cache
def ln2_split() -> tuple[float, float]:
    """(LN2_HI, LN2_LO): ln 2 rounded to LN2_BITS bits, and the rest rounded to float64."""
    with mp.workdps(60):
        ln2 = mp.log(2)
        hi = float(mp.ldexp(mp.nint(mp.ldexp(ln2, LN2_BITS)), -LN2_BITS))
        lo = float(ln2 - mp.mpf(hi))
    return hi, lo


def g_of_psi(
    z: sp.Expr, f: sp.Expr, div: Callable[[sp.Expr, sp.Expr], sp.Expr] = truediv
) -> sp.Expr:
    """g = psi'(z) / psi(z) written with f = psi(z) (what the kernels evaluate); ``div``
    the division (the IR's ``quotient`` in the kernels)."""
    return div(1 - f, z) - 1


def _psi(z: sp.Expr) -> sp.Expr:
    return z / (sp.exp(z) - 1)


def _check_g_symbolic() -> str:
    """psi'/psi == (1 - psi)/z - 1 identically."""
    z = sp.Symbol("z")
    assert sp.simplify(sp.diff(_psi(z), z) / _psi(z) - g_of_psi(z, _psi(z))) == 0
    return "psi'(z)/psi(z) - ((1 - psi(z))/z - 1) simplifies to 0"


def _v_from_definition(lm: mp.mpf, w: list[mp.mpf]) -> mp.matrix:
    """V = int_0^1 e^(t Gamma) dt, the upper right block of expm([[Gamma, I], [0, 0]])."""
    gam = mp.matrix([[lm, -w[2], w[1]], [w[2], lm, -w[0]], [-w[1], w[0], lm]])
    big = mp.zeros(6, 6)
    for i in range(3):
        big[i, 3 + i] = 1
        for j in range(3):
            big[i, j] = gam[i, j]
    e = mp.expm(big)
    return mp.matrix([[e[i, 3 + j] for j in range(3)] for i in range(3)])


def _g_matrix(lm: mp.mpf, w: list[mp.mpf]) -> mp.matrix:
    """G = g(lam) n n^T + Re g(z) (I - n n^T) + Im g(z) [n], g = psi'/psi."""
    th = mp.sqrt(sum(x**2 for x in w))
    n = [x / th for x in w]

    def g(z: mp.mpc) -> mp.mpc:
        f = z / mp.expm1(z)
        return (1 - f) / z - 1

    ga, gz = g(mp.mpc(lm)), g(mp.mpc(lm, th))
    nn = mp.matrix([[n[i] * n[j] for j in range(3)] for i in range(3)])
    hat = mp.matrix([[0, -n[2], n[1]], [n[2], 0, -n[0]], [-n[1], n[0], 0]])
    return mp.re(ga) * nn + mp.re(gz) * (mp.eye(3) - nn) + mp.im(gz) * hat


def _check_derivative() -> str:
    """d/dlam (V(lam)^-1 w) == G V^-1 w, V from its integral definition, mp.diff in lam."""
    worst = mp.mpf(0)
    with mp.workdps(40):
        points = [(3.5, (0.3, -1.1, 2.0)), (-7.25, (1.5, 0.2, -0.4)), (40.0, (0.0, 0.1, 3.0))]
        for lm, wv in points:
            w = [mp.mpf(x) for x in wv]
            rhs = mp.matrix([0.7, -1.3, 2.1])

            def u_of(x: mp.mpf, k: int, w: list[mp.mpf] = w, rhs: mp.matrix = rhs) -> mp.mpf:
                return mp.lu_solve(_v_from_definition(x, w), rhs)[k]

            u = mp.lu_solve(_v_from_definition(mp.mpf(lm), w), rhs)
            want = _g_matrix(mp.mpf(lm), w) * u
            for k in range(3):
                got = mp.diff(lambda x, k=k: u_of(x, k), mp.mpf(lm))
                worst = max(worst, abs(got - want[k]) / mp.norm(want))
    assert worst < mp.mpf(10) ** -20, worst
    return f"3 points, relative deviation {mp.nstr(worst, 3)}"


@functools.cache
def sensitivity_bound() -> float:
    """sup |g(lam + i theta)| over theta in [0, pi], all lam, with the grid's maximum.

    On |lam| <= 60 a grid (g is analytic, its maximum is approached at the right end);
    beyond, |g + 1 - 1/z| <= 2 e^-lam / (1 - e^-lam) and |1 - 1/z| = |z - 1|/|z| < 1 -
    (2 lam - 1)/(2 |z|^2) for lam >= 60, |g| <= 1/|z| + 2 e^lam for lam <= -60: both < 1.
    Returns the grid's maximum (the sup is 1, approached as lam -> +inf).
    """
    worst = 0.0
    for i in range(-600, 601):
        lm = i / 10
        for j in range(33):
            z = complex(lm, math.pi * j / 32)
            if abs(z) < 1e-3:
                continue  # g(0) = -1/2, and g is continuous there
            g = 1 / z - 1 / (1 - cmath.exp(-z)) if lm >= 0 else 1 / z - 1 - 1 / (cmath.exp(z) - 1)
            worst = max(worst, abs(g))
    assert worst < 1
    lm = 60.0
    assert 2 * math.exp(-lm) / (1 - math.exp(-lm)) < (2 * lm - 1) / (2 * (lm**2 + math.pi**2))
    assert 1 / lm + 2 * math.exp(-lm) < 1
    return worst


@functools.cache
def lam_lo_switch() -> float:
    """The largest power of two T such that for |lam_hi| < T the neglected first-order
    term, |lam_lo| |G|_2 <= ulp(lam_hi)/2 * 1, is at most 2^-53 (half a unit of 2^-52).

    For |lam_hi| < T, ulp(lam_hi) <= T 2^-53, so the condition is T 2^-54 <= 2^-53.
    """
    s = 1.0  # sensitivity_bound: sup |g| = 1
    t = 1.0
    while (2 * t) * 2.0**-54 * s <= 2.0**-53:
        t *= 2
    return t


def _check_ln2_split() -> str:
    """e * LN2_HI exact for |e| <= EXPO_MAX, and |LN2_HI + LN2_LO - ln 2| tiny."""
    hi, lo = ln2_split()
    assert EXPO_MAX < 2 ** (53 - LN2_BITS)
    for e in range(-EXPO_MAX, EXPO_MAX + 1):
        assert Fraction(e * hi) == e * Fraction(hi)
    with mp.workdps(60):
        err = abs(mp.mpf(hi) + mp.mpf(lo) - mp.log(2))
    assert err * EXPO_MAX < mp.mpf(2) ** -70
    return f"LN2_HI has {LN2_BITS} bits; |LN2_HI + LN2_LO - ln 2| = {mp.nstr(err, 3)}"


def generated_constants() -> dict[str, float]:
    """The constants the log kernel takes (both targets)."""
    hi, lo = ln2_split()
    return {"LN2_HI": hi, "LN2_LO": lo, "LAM_LO_SWITCH": lam_lo_switch()}


def _check_kernel() -> str:
    """The log kernel with (lam_hi, lam_lo) == the 50-digit log at lam_hi + lam_lo."""
    from derivations.kernel_checks import evaluate
    from derivations.kernels import log_kernel

    kernel = log_kernel()
    worst = mp.mpf(0)
    with mp.workdps(50):
        for lam_exact in (mp.mpf(30) + mp.mpf(1) / 7, mp.mpf(-700) - mp.mpf(1) / 3):
            hi = float(lam_exact)
            lo = float(lam_exact - hi)
            w, th = [mp.mpf(0.3), mp.mpf(-1.0), mp.mpf(2.0)], mp.mpf(1.25)
            q = [mp.cos(th / 2), mp.sin(th / 2), mp.mpf(0), mp.mpf(0)]
            omega = [th, mp.mpf(0), mp.mpf(0)]
            args = [*q, mp.mpf(hi), mp.mpf(lo), *w]
            got = evaluate(kernel, dict(zip(kernel.inputs, args, strict=True)))
            v = _v_from_definition(lam_exact, omega)
            want = mp.lu_solve(v, mp.matrix(w))
            rel = max(abs(got[k] - want[k]) for k in range(3)) / mp.norm(want)
            worst = max(worst, rel)
    # Second order: lam_lo^2 / 2 |psi''/psi| <= 2^-88.
    assert worst < mp.mpf(2) ** -80, worst
    return (
        f"lam = 30 + 1/7 and -700 - 1/3 as double-doubles: relative deviation {mp.nstr(worst, 3)}"
    )


def checks() -> list[Check]:
    """The split of ln 2, d/dlam V^-1, the sensitivity bound and the switch point."""
    bound = sensitivity_bound()
    t = lam_lo_switch()
    z_sym = sp.Symbol("z")
    return [
        Check(
            "log-scale-ln2",
            "e ln 2 as an exact product plus a small rest",
            "derived",
            _check_ln2_split(),
        ),
        Check(
            "log-scale-derivative",
            "d/dlam V^-1 w = G u, G = g(Gamma), g = psi'/psi = (1 - psi)/z - 1",
            "derived",
            _check_g_symbolic() + "; against V's integral definition: " + _check_derivative(),
            latex={"g": sp.latex(sp.Eq(sp.Symbol("g"), g_of_psi(z_sym, sp.Symbol(r"\psi"))))},
        ),
        Check(
            "log-scale-switch",
            "lam_lo corrects u only for |lam| >= LAM_LO_SWITCH",
            "derived",
            f"sup |g| on the strip = 1 (grid maximum {bound:.4f}); |lam| < {t:g}: neglected "
            f"term <= 2^-53 |u|; " + _check_kernel(),
        ),
    ]
