"""The directional derivative of J_r as a spectral contraction (second divided differences).

N(xi, eta) = (D J_r(xi)[eta]) eta is the term of the body acceleration of exp(p(t)) that
is quadratic in p' (a = J_r(p) p'' + N(p, p')).  With M = -ad_xi and E = -ad_eta,
D phi(M)[E] is the upper-right 7x7 block of phi([[M, E], [0, M]]); that 14x14 matrix is
block upper triangular with diagonal blocks A, D, 0, A, D, 0 (eigenvalues a_s, d_t, 0), so
its blocks are sums over block paths of divided differences times P_s T P_t T' P_r (the
resolvent expansion).  With A' = -(lam' I + [w']), D' = -[w'], B' = -[u'] the nonzero
paths give

  N_u = sum phi[a_s, a_t] P_s A' P_t u'
      + sum (phi[a_s, d_t] P_s B' P_t + phi[a_s, d_t, d_r] P_s B P_t D' P_r
             + phi[a_s, a_t, d_r] P_s A' P_t B P_r) w'
      + (sum phi[a_s, 0] P_s u' + sum phi[a_s, a_t, 0] P_s A' P_t u) lam',
  N_w = sum phi[d_s, d_t] P_s D' P_t w',          N_lam = 0.

The divided differences are :mod:`derivations.divided` and :mod:`derivations.divided2`;
the pieces here (:class:`Coefficients`, :class:`Vectors`, :func:`chain`,
:class:`CurvatureTerms`) build the contraction's steps.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from typing import Any

import sympy as sp

from derivations.codegen.ir import Assignment, Branch, Step
from derivations.common import hat3, real_symbols, unit_axis_steps
from derivations.divided import phi_confluent, phi_divided
from derivations.divided2 import SIGNS, phi_confluent2, phi_divided2


class Coefficients:
    """Steps computing each divided difference once; a conjugate key reuses (re, -im)."""

    def __init__(self, lam: sp.Symbol, th: sp.Symbol) -> None:
        self.lam, self.th = lam, th
        # d_0 = 0 must reach the scalar kernels as an array (they index by masks): a
        # branch with equal sides is the generator's way to allocate it.
        self.zero = sp.Symbol("zero", real=True)
        self.steps: list[Step] = [
            Branch(sp.Ge(th, 0), (self.zero,), (sp.Integer(0),), (sp.Integer(0),))
        ]
        self.parts: dict[tuple[Any, ...], tuple[Any, ...]] = {}

    def point(self, kind: str, s: int) -> sp.Expr:
        """a_s = -lam - i s theta, d_s = -i s theta (of -ad), o_s = lam + i s theta (of
        Omega = lam I + [w])."""
        if kind == "d" and s == 0:
            return self.zero
        if kind == "o":
            return self.lam + sp.I * s * self.th
        return (-self.lam if kind == "a" else 0) - sp.I * s * self.th

    def get(self, key: tuple[Any, ...]) -> tuple[Any, ...]:
        """key = tuple of (kind, s) points, kind 'a' (a_s) or 'd' (d_s)."""
        key = tuple(sorted(key))
        conj = tuple(sorted((k, -s) for k, s in key))
        if key in self.parts:
            return self.parts[key]
        if conj in self.parts:
            re_, im_ = self.parts[conj]
            return (re_, -im_)
        name = "c_" + "".join(f"{k}{'m0p'[s + 1]}" for k, s in key)
        pts = [self.point(k, s) for k, s in key]
        if len(set(key)) == 1:  # one point repeated: the one-variable kernels
            value = (phi_confluent if len(pts) == 2 else phi_confluent2)(pts[0])
        else:
            value = (phi_divided if len(pts) == 2 else phi_divided2)(*pts)
        c = sp.Symbol(name)
        re_, im_ = sp.symbols(f"{name}_re {name}_im", real=True)
        self.steps += [(c, value), (re_, sp.re(c)), (im_, sp.im(c))]
        self.parts[key] = (re_, im_)
        return self.parts[key]


class Vectors:
    """Intermediate complex 3-vectors of the contraction, each assigned once (shared)."""

    def __init__(self, n: tuple[Any, ...]) -> None:
        self.n = sp.Matrix(n)
        self.steps: list[Assignment] = []
        self.cache: dict[tuple[Any, ...], sp.Matrix] = {}

    def _store(self, key: tuple[Any, ...], expr: sp.Matrix) -> sp.Matrix:
        syms = sp.symbols(f"v{len(self.cache)}_0:3")
        self.steps += [(sym, e) for sym, e in zip(syms, expr, strict=True)]
        self.cache[key] = sp.Matrix(syms)
        return self.cache[key]

    def proj(self, s: int, key: tuple[Any, ...], v: sp.Matrix) -> sp.Matrix:
        """P_s v: P_0 = n n^T, P_+- = (I - n n^T -+ i [n])/2."""
        k = ("P", s, key)
        if k not in self.cache:
            along = self.n * self.n.dot(v)
            expr = along if s == 0 else ((v - along) - s * sp.I * self.n.cross(v)) / 2
            self._store(k, expr)
        return self.cache[k]

    def apply(self, name: str, mat: sp.Matrix, key: tuple[Any, ...], v: sp.Matrix) -> sp.Matrix:
        k = (name, key)
        if k not in self.cache:
            self._store(k, mat * v)
        return self.cache[k]


def chain(
    coef: Coefficients,
    vecs: Vectors,
    keys: Callable[..., Any],
    mats: tuple[Any, ...],
    v: tuple[Any, ...],
) -> sp.Matrix:
    """sum over (s, t[, r]) of c P_s T1 P_t [T2 P_r] v, conjugate pairs as 2 Re; mats and v
    are (name, matrix) pairs so shared partial products are computed once."""
    depth = len(mats) + 1
    total = sp.zeros(3, 1)
    for idx in itertools.product(SIGNS, repeat=depth):
        neg = tuple(-i for i in idx)
        if neg < idx:
            continue  # the conjugate partner, counted as 2 Re of this term
        key: tuple[Any, ...] = (v[0],)
        vec = vecs.proj(idx[-1], key, v[1])
        key = (idx[-1], *key)
        for (name, mat), s in zip(mats[::-1], idx[-2::-1], strict=True):
            vec = vecs.apply(name, mat, key, vec)
            key = (name, *key)
            vec = vecs.proj(s, key, vec)
            key = (s, *key)
        re_, im_ = coef.get(keys(*idx))
        weight = 1 if neg == idx else 2
        total += weight * vec.applyfunc(lambda e, re_=re_, im_=im_: (re_ + sp.I * im_) * e)
    return total


class CurvatureTerms:
    """The pieces of N(xi, eta) = (D J_r(xi)[eta]) eta, one chain each (see above), over one
    shared set of divided-difference coefficients; a kernel built from them gets its own
    unit-axis and intermediate-vector steps."""

    def __init__(self) -> None:
        self.u, self.w = real_symbols("u0:3"), real_symbols("w0:3")
        (self.lam,), (self.th,) = real_symbols("lam"), real_symbols("theta")
        self.e = real_symbols("e0:7")
        self.coef = Coefficients(self.lam, self.th)

    def start(self) -> tuple[list[Any], Vectors]:
        steps, _, n = unit_axis_steps(self.w, "n", norm=self.th)
        return list(steps), Vectors(n)

    def operators(self) -> dict[str, tuple[str, sp.Matrix]]:
        """A' = -(lam' I + [w']), D' = -[w'] (eta's parts) and B = -[u] (xi's)."""
        e = self.e
        return {
            "Ap": ("Ap", -(e[6] * sp.eye(3) + hat3(e[3:6]))),
            "Dp": ("Dp", -hat3(e[3:6])),
            "B": ("B", -hat3(self.u)),
        }

    def u_linear(self, vecs: Vectors, du: tuple[str, sp.Matrix], bp: tuple[Any, ...]) -> sp.Matrix:
        """The terms of N_u linear in u' (u' as the vector du and inside B' = bp)."""
        c, op, dl = self.coef, self.operators(), self.e[6]
        dw = ("dw", sp.Matrix(self.e[3:6]))
        out = chain(c, vecs, lambda s, t: (("a", s), ("a", t)), (op["Ap"],), du)
        out += chain(c, vecs, lambda s, t: (("a", s), ("d", t)), (bp,), dw)
        out += dl * chain(c, vecs, lambda s: (("a", s), ("d", 0)), (), du)
        return out

    def u_rest(self, vecs: Vectors) -> sp.Matrix:
        """The terms of N_u free of u' (quadratic in (w', lam'))."""
        c, op, dl = self.coef, self.operators(), self.e[6]
        dw, vu = ("dw", sp.Matrix(self.e[3:6])), ("u", sp.Matrix(self.u))
        keys3 = lambda s, t, r: (("a", s), ("d", t), ("d", r))  # noqa: E731
        out = chain(c, vecs, keys3, (op["B"], op["Dp"]), dw)
        out += chain(
            c, vecs, lambda s, t, r: (("a", s), ("a", t), ("d", r)), (op["Ap"], op["B"]), dw
        )
        out += dl * chain(c, vecs, lambda s, t: (("a", s), ("a", t), ("d", 0)), (op["Ap"],), vu)
        return out

    def w_part(self, vecs: Vectors) -> sp.Matrix:
        """N_w, quadratic in w'."""
        dw = ("dw", sp.Matrix(self.e[3:6]))
        keys = lambda s, t: (("d", s), ("d", t))  # noqa: E731
        return chain(self.coef, vecs, keys, (self.operators()["Dp"],), dw)

    def parts(self) -> tuple[sp.Symbol, ...]:
        return tuple(p for pair in self.coef.parts.values() for p in pair)
