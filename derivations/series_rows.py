"""The rows of the series table: each coefficient function at each removable singularity.

A :class:`Row` holds a closed form of the paper (Rodrigues' A, B of eq. (15), V's a, b, c
of eq. (20)) or of V^{-1} (p, q, r, :mod:`derivations.v_inverse`), the terms of its series
at one singularity, and a rigorous bound on the tail after N terms (the majorants listed in
:mod:`derivations.paper_series`, which derives each row's order and switch radius and
checks them).  :func:`check_majorants` and :func:`check_moments` verify the inequalities
and integrals the bounds rest on.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from typing import Any

import mpmath as mp
import sympy as sp

from derivations._algebra import is_zero
from derivations.common import lam, t, theta
from derivations.rodrigues import rodrigues_coefficients
from derivations.theorem43 import paper_v_coefficients
from derivations.v_inverse import v_inverse_coefficients

#: a(lam) = (e^lam - 1)/lam as an atom, given accurately (row "a"), in row c's strip form.
A_ATOM = sp.Symbol("a_lam")


def _zeta2() -> Any:
    return mp.pi**2 / 6  # at the working precision


def bernoulli_minus(k: int) -> sp.Rational:
    """B_k with B_1 = -1/2 (the convention of z/(e^z - 1); SymPy >= 1.12 uses +1/2)."""
    return sp.Rational(-1, 2) if k == 1 else sp.bernoulli(k)


def _im_part(k: int) -> sp.Expr:
    """Im(z^k)/theta as a polynomial in lam, theta."""
    return sp.expand(sp.im(sp.expand((lam + sp.I * theta) ** k)) / theta)


def _re_gap(k: int) -> sp.Expr:
    """(lam^k - Re z^k)/theta^2 as a polynomial in lam, theta."""
    return sp.expand((lam**k - sp.re(sp.expand((lam + sp.I * theta) ** k))) / theta**2)


@cache
def _moment(j: int) -> sp.Expr:
    """M_j(lam) = int_0^1 t^j e^{lam t} dt, closed form (lam != 0).

    By parts: M_j = e^lam/lam - (j/lam) M_{j-1}, M_0 = (e^lam - 1)/lam; the first few are
    checked against direct integration in :func:`check_moments`.
    """
    if j == 0:
        return (sp.exp(lam) - 1) / lam
    return sp.expand(sp.exp(lam) / lam - j * _moment(j - 1) / lam)


def check_moments(jmax: int = 3) -> None:
    for j in range(jmax + 1):
        direct = sp.integrate(t**j * sp.exp(lam * t), (t, 0, 1), conds="none")
        assert is_zero(direct - _moment(j))


@dataclass(frozen=True)
class Row:
    """A coefficient function, one of its singularities, and how its series is bounded.

    ``term(k)`` is the k-th series term (SymPy), ``first`` the first index, ``degree(k)`` the
    total degree of term k; ``geometry`` is "theta" or "lam" (1-D, other variable absent),
    "joint" (half disk |z| <= r, theta >= 0) or "strip" (0 <= theta <= r, any lam).
    ``bound(N, r)``: a bound on |tail after the terms k < N| on radius r, absolute, or
    relative to |f| if ``relative``.
    """

    function: str
    singularity: str
    closed: sp.Expr
    term: Callable[[int], sp.Expr]
    first: int
    degree: Callable[[int], int]
    geometry: str
    bound: Callable[[int, Any], Any]
    rmax: float
    relative: bool = False
    note: str = ""


def _geometric_tail(m: Callable[[int, Any], Any], n: int, r: Any) -> Any:
    """m_n/(1 - m_{n+1}/m_n) when the ratio of a nonincreasing-ratio majorant is < 1."""
    mn = m(n, r)
    if mn == 0:
        return mp.mpf(0)
    q = m(n + 1, r) / mn
    return mn / (1 - q) if q < 1 else mp.inf


def _m_phi(k: int, r: Any) -> Any:
    return r**k / mp.factorial(k + 1)


def _m_im_phi(k: int, r: Any) -> Any:
    return k * r ** (k - 1) / mp.factorial(k + 1)


def _m_gap_phi(k: int, r: Any) -> Any:
    return mp.mpf(k * (k - 1)) / 2 * r ** (k - 2) / mp.factorial(k + 1)


def _m_psi(k: int, r: Any) -> Any:
    return 2 * _zeta2() * (r / (2 * mp.pi)) ** k


def _m_im_psi(k: int, r: Any) -> Any:
    return 2 * _zeta2() * k * r ** (k - 1) / (2 * mp.pi) ** k


def _m_gap_psi(k: int, r: Any) -> Any:
    return 2 * _zeta2() * mp.mpf(k * (k - 1)) / 2 * r ** (k - 2) / (2 * mp.pi) ** k


def _psi_bound(m: Callable[[int, Any], Any]) -> Callable[[int, Any], Any]:
    # The Bernoulli majorant holds for k >= 2 only; N < 2 keeps too little to matter.
    return lambda n, r: _geometric_tail(m, n, r) if n >= 2 else mp.inf


def _strip_b_bound(n: int, r: Any) -> Any:
    q = r**2 / ((2 * n + 2) * (2 * n + 3))
    return r ** (2 * n) / (mp.factorial(2 * n + 1) * mp.sin(r) / r * (1 - q)) if q < 1 else mp.inf


def _strip_c_bound(n: int, r: Any) -> Any:
    q = r**2 / ((2 * n + 3) * (2 * n + 4))
    big_b = 2 * (mp.sin(r / 2) / r) ** 2  # (1 - cos r)/r^2 without cancellation
    return r ** (2 * n) / (mp.factorial(2 * n + 2) * big_b * (1 - q)) if q < 1 else mp.inf


@cache
def rows() -> tuple[Row, ...]:
    """All (function, singularity) pairs of the paper's forms and of V^{-1}."""
    return (*_rodrigues_rows(), *_v_rows(), *_v_inverse_rows())


def _rodrigues_rows() -> tuple[Row, ...]:
    """Rodrigues' A, B (eq. (15)) at theta -> 0."""
    big_a, big_b = rodrigues_coefficients()
    fact = sp.factorial
    return (
        Row(
            "A",
            "theta -> 0",
            big_a,
            lambda j: (-1) ** j * theta ** (2 * j) / fact(2 * j + 1),
            0,
            lambda j: 2 * j,
            "theta",
            lambda n, x: _geometric_tail(lambda j, y: y ** (2 * j) / mp.factorial(2 * j + 1), n, x),
            3.0,
        ),
        Row(
            "B",
            "theta -> 0",
            big_b,
            lambda j: (-1) ** j * theta ** (2 * j) / fact(2 * j + 2),
            0,
            lambda j: 2 * j,
            "theta",
            lambda n, x: _geometric_tail(lambda j, y: y ** (2 * j) / mp.factorial(2 * j + 2), n, x),
            6.0,
        ),
    )


def _v_rows() -> tuple[Row, ...]:
    """V's a, b, c (eq. (20)): a at lam -> 0, b and c jointly and on the theta-strip."""
    coef_a, coef_b, coef_c = paper_v_coefficients()
    fact = sp.factorial
    c_atom = sp.expand(coef_c - coef_a / theta**2 + A_ATOM / theta**2)
    return (
        Row(
            "a",
            "lam -> 0",
            coef_a,
            lambda k: lam**k / fact(k + 1),
            0,
            lambda k: k,
            "lam",
            lambda n, x: _geometric_tail(_m_phi, n, x),
            40.0,
        ),
        Row(
            "b",
            "(lam, theta) -> 0",
            coef_b,
            lambda k: _im_part(k) / fact(k + 1),
            1,
            lambda k: k - 1,
            "joint",
            lambda n, x: _geometric_tail(_m_im_phi, n, x),
            6.0,
        ),
        Row(
            "b",
            "theta -> 0, fixed lam",
            coef_b,
            lambda m: (-1) ** m * theta ** (2 * m) * _moment(2 * m + 1) / fact(2 * m + 1),
            0,
            lambda m: 2 * m,
            "strip",
            _strip_b_bound,
            3.0,
            relative=True,
            note="coefficients M_{2m+1}(lam)/(2m+1)! are themselves 0/0 at lam = 0",
        ),
        Row(
            "c",
            "(lam, theta) -> 0",
            coef_c,
            lambda k: _re_gap(k) / fact(k + 1),
            2,
            lambda k: k - 2,
            "joint",
            lambda n, x: _geometric_tail(_m_gap_phi, n, x),
            6.0,
            note="closed form cancels along the whole theta = 0 axis: a disk alone never "
            "suffices, use the strip row",
        ),
        Row(
            "c",
            "theta -> 0, fixed lam",
            c_atom,
            lambda m: (-1) ** m * theta ** (2 * m) * _moment(2 * m + 2) / fact(2 * m + 2),
            0,
            lambda m: 2 * m,
            "strip",
            _strip_c_bound,
            6.0,
            relative=True,
            note="with a(lam) from row a; coefficients M_{2m+2}(lam)/(2m+2)! are 0/0 at lam = 0",
        ),
    )


def _v_inverse_rows() -> tuple[Row, ...]:
    """V^{-1}'s p, q, r (:mod:`derivations.v_inverse`): p at lam -> 0, q and r jointly."""
    p, q, r = v_inverse_coefficients()
    fact = sp.factorial
    return (
        Row(
            "p",
            "lam -> 0",
            p,
            lambda k: bernoulli_minus(k) * lam**k / fact(k),
            0,
            lambda k: k,
            "lam",
            _psi_bound(_m_psi),
            6.0,
        ),
        Row(
            "q",
            "(lam, theta) -> 0",
            q,
            lambda k: bernoulli_minus(k) * _im_part(k) / fact(k),
            1,
            lambda k: k - 1,
            "joint",
            _psi_bound(_m_im_psi),
            6.0,
        ),
        Row(
            "r",
            "(lam, theta) -> 0",
            r,
            lambda k: bernoulli_minus(k) * _re_gap(k) / fact(k),
            2,
            lambda k: k - 2,
            "joint",
            _psi_bound(_m_gap_psi),
            6.0,
            note="closed form cancels along the whole theta = 0 axis (as c); a fixed-lam "
            "theta-strip is needed and not tabulated here (no lam-uniform majorant)",
        ),
    )


def truncation(row: Row, n: int) -> sp.Expr:
    """The series of ``row`` keeping the terms k < n."""
    return sp.expand(sum((row.term(k) for k in range(row.first, n)), sp.Integer(0)))


def check_majorants(kmax: int = 30) -> None:
    """|cos^k - cos k al| <= k(k-1)/2 sin^2 and |sin k al| <= k |sin al| on a grid, and
    |B_k|/k! <= 2 zeta(2)/(2 pi)^k: the inequalities behind the bounds."""
    with mp.workdps(30):
        for k in range(2, kmax):
            lhs = mp.mpf(abs(bernoulli_minus(k)) / sp.factorial(k))  # equality at k = 2
            assert lhs <= 2 * _zeta2() / (2 * mp.pi) ** k * (1 + mp.mpf("1e-25"))
            for al in (mp.pi * j / 97 for j in range(1, 97)):
                s, c = mp.sin(al), mp.cos(al)
                slack = 1 + mp.mpf("1e-25")  # equality at k = 2 in the second one
                assert abs(mp.sin(k * al)) <= k * abs(s) * slack
                assert abs(c**k - mp.cos(k * al)) <= mp.mpf(k * (k - 1)) / 2 * s**2 * slack
