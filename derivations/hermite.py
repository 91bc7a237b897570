"""The cubic Hermite pieces of the "c2" spline and its knot equations, derived.

Piece i of ``SimSpline(method="c2")`` is the cubic ``p(tau) = v tau + c_2 tau^2 + c_3 tau^3``
on ``[0, h]`` (in the chart at keyframe i) with ``p(0) = 0``, ``p'(0) = v``, ``p(h) = r``
and ``p'(h) = q``.  Solving these four conditions gives ``c_2, c_3``; differentiating twice
gives the accelerations at the ends as linear forms in ``(v, q, r)``,

    p''(0) = s_v v + s_q q + s_r r,        p''(h) = e_v v + e_q q + e_r r,

whose six weights (functions of h) are the entries of the knot velocities' system: at
interior knot k, the body acceleration ``J_{k-1} p_{k-1}''(h_{k-1}) + N_{k-1}`` arriving
equals ``p_k''(0)`` leaving, with ``q_{k-1} = J_{k-1}^-1 v_k`` and ``J r = r``, i.e.

    e_v(h_{k-1}) J_{k-1} v_{k-1} + (e_q(h_{k-1}) - s_v(h_k)) v_k - s_q(h_k) J_k^-1 v_{k+1}
        = s_r(h_k) r_k - e_r(h_{k-1}) r_{k-1} - N_{k-1},

and the natural (given end acceleration) rows are ``p_0''(0) = a_0`` and
``J_{m-1} p_{m-1}''(h) + N_{m-1} = a_m``.  The generated kernels
(``simlie/_generated/hermite.py``) are what :mod:`simlie.interpolate` assembles; the
checks confirm the cubic meets its four conditions, and that the assembled interior row,
with J a free (non-commuting) matrix symbol, is the acceleration-continuity equation and
equals the one :func:`simlie.interpolate._c2_velocities` documents.
"""

from __future__ import annotations

import functools

import sympy as sp

from derivations._report import Check
from derivations.codegen.ir import Kernel
from derivations.common import tex

h, r, v, q, tau = sp.symbols("h r v q tau", real=True)


def _cubic() -> tuple[sp.Expr, sp.Expr]:
    """(c_2, c_3) of ``p = v tau + c_2 tau^2 + c_3 tau^3`` with ``p(h) = r``, ``p'(h) = q``
    (``p(0) = 0`` and ``p'(0) = v`` hold by the form)."""
    c2, c3 = sp.symbols("c2 c3")
    p = v * tau + c2 * tau**2 + c3 * tau**3
    sol = sp.solve([p.subs(tau, h) - r, sp.diff(p, tau).subs(tau, h) - q], [c2, c3], dict=True)
    (only,) = sol
    return sp.expand(only[c2]), sp.expand(only[c3])


def piece(at: sp.Expr = tau) -> sp.Expr:
    """The derived cubic piece p(at)."""
    c2, c3 = _cubic()
    return v * at + c2 * at**2 + c3 * at**3


def acceleration_weights() -> tuple[sp.Expr, ...]:
    """``(s_v, s_q, s_r, e_v, e_q, e_r)``: ``p''(0)`` and ``p''(h)`` as linear forms in
    ``(v, q, r)``."""
    acc = sp.diff(piece(), tau, 2)
    out = []
    for end in (sp.Integer(0), h):
        form = sp.expand(acc.subs(tau, end))
        weights = [form.coeff(x) for x in (v, q, r)]
        assert sp.expand(form - sum(w * x for w, x in zip(weights, (v, q, r), strict=True))) == 0
        out += [sp.simplify(w) for w in weights]
    return tuple(out)


@functools.cache
def hermite_cubic_kernel() -> Kernel:
    c2, c3 = _cubic()
    return Kernel(
        name="hermite_cubic",
        summary="c2, c3 of the cubic Hermite piece p = v tau + c2 tau^2 + c3 tau^3 on [0, h] "
        "with p(h) = r, p'(h) = q (elementwise; broadcasts).",
        source="derivations.hermite.hermite_cubic_kernel",
        inputs=(h, r, v, q),
        steps=(),
        outputs=(c2, c3),
        output_names=("c2", "c3"),
    )


@functools.cache
def hermite_acceleration_kernel() -> Kernel:
    return Kernel(
        name="hermite_end_accelerations",
        summary="The weights of p''(0) = s_v v + s_q q + s_r r and p''(h) = e_v v + e_q q + "
        "e_r r for the cubic Hermite piece on [0, h] (elementwise).",
        source="derivations.hermite.hermite_acceleration_kernel",
        inputs=(h,),
        steps=(),
        outputs=acceleration_weights(),
        output_names=("s_v", "s_q", "s_r", "e_v", "e_q", "e_r"),
    )


@functools.cache
def generated_kernels() -> tuple[Kernel, ...]:
    """The kernels of ``simlie/_generated/hermite.py`` (the generator's entry point)."""
    return (hermite_cubic_kernel(), hermite_acceleration_kernel())


Latex = dict[str, str]


def _latex(expr: sp.Basic) -> str:
    """LaTeX with matrices in brackets (SymPy's default), as this module's report shows them."""
    return tex(expr, mat_delim="[")


def _check_interpolation() -> tuple[str, Latex]:
    """The piece meets p(0) = 0, p'(0) = v, p(h) = r, p'(h) = q exactly."""
    p = piece()
    dp = sp.diff(p, tau)
    conds = [p.subs(tau, 0), dp.subs(tau, 0) - v, p.subs(tau, h) - r, dp.subs(tau, h) - q]
    assert all(sp.simplify(c) == 0 for c in conds), conds
    c2, c3 = hermite_cubic_kernel().outputs
    latex = {
        "the piece": _latex(sp.Eq(sp.Function("p")(tau), p.collect(tau), evaluate=False)),
        "coefficients": _latex(sp.Eq(sp.Symbol("c_2"), c2, evaluate=False))
        + r",\quad "
        + _latex(sp.Eq(sp.Symbol("c_3"), c3, evaluate=False)),
    }
    return "p(0) = 0, p'(0) = v, p(h) = r, p'(h) = q hold exactly", latex


def documented_knot_row(h0: sp.Expr, h1: sp.Expr) -> tuple[sp.Expr, ...]:
    """The weights of simlie.interpolate._c2_velocities' interior row, as documented there
    (the mutation tests replace it)."""
    return (2 / h0, 4 / h0 + 4 / h1, 2 / h1, 6 / h0**2, 6 / h1**2)


def _check_knot_rows() -> tuple[str, Latex]:
    """The assembled rows are acceleration continuity, and equal the documented ones."""
    s_v, s_q, s_r, e_v, e_q, e_r = acceleration_weights()
    h0, h1 = sp.symbols("h_0 h_1", positive=True)
    n = sp.Symbol("n", integer=True, positive=True)
    j0, j1 = sp.MatrixSymbol("J_0", n, n), sp.MatrixSymbol("J_1", n, n)
    v0, v1, v2, r0, r1, nn = (sp.MatrixSymbol(x, n, 1) for x in ("v0 v1 v2 r0 r1 N".split()))
    at0 = {h: h0}
    at1 = {h: h1}
    # Arriving at knot k: J_{k-1} p''_{k-1}(h_{k-1}) + N, with q_{k-1} = J_{k-1}^-1 v_k and
    # J_{k-1} r_{k-1} = r_{k-1} (ad_r r = 0, so every power of ad_r fixes r: J_r(r) r = r).
    arriving = e_v.subs(at0) * j0 * v0 + e_q.subs(at0) * j0 * j0.I * v1 + e_r.subs(at0) * r0 + nn
    leaving = s_v.subs(at1) * v1 + s_q.subs(at1) * j1.I * v2 + s_r.subs(at1) * r1
    # The row as the code assembles it, moved to one side.
    row = (
        e_v.subs(at0) * j0 * v0
        + (e_q.subs(at0) - s_v.subs(at1)) * v1
        - s_q.subs(at1) * j1.I * v2
        - (s_r.subs(at1) * r1 - e_r.subs(at0) * r0 - nn)
    )
    residual = sp.simplify(((arriving - leaving) - row).doit())
    assert residual == sp.ZeroMatrix(n, 1) or residual == 0, residual
    # The row documented in simlie.interpolate._c2_velocities:
    # 2/h_{k-1} J v_{k-1} + (4/h_{k-1} + 4/h_k) v_k + 2/h_k J^-1 v_{k+1}
    #   = 6 r_{k-1}/h_{k-1}^2 + 6 r_k/h_k^2 - N_{k-1}.
    documented = documented_knot_row(h0, h1)
    assembled = (
        e_v.subs(at0),
        e_q.subs(at0) - s_v.subs(at1),
        -s_q.subs(at1),
        -e_r.subs(at0),
        s_r.subs(at1),
    )
    assert all(sp.simplify(a - d) == 0 for a, d in zip(assembled, documented, strict=True))
    # Natural end rows: p_0''(0) = a_0 (negated: positive diagonal) and J p''(h) + N = a_m.
    ends = {(-s_v, -s_q, s_r): (4 / h, 2 / h, 6 / h**2), (e_v, e_q, -e_r): (2 / h, 4 / h, 6 / h**2)}
    for got, want in ends.items():
        assert all(sp.simplify(x - y) == 0 for x, y in zip(got, want, strict=True)), got
    lhs = sp.Symbol(r"\mathrm{row}_k")
    latex = {
        "end accelerations": _latex(
            sp.Eq(sp.Symbol("p''(0)"), s_v * v + s_q * q + s_r * r, evaluate=False)
        )
        + r",\quad "
        + _latex(sp.Eq(sp.Symbol("p''(h)"), e_v * v + e_q * q + e_r * r, evaluate=False)),
        "interior knot row (weights)": _latex(sp.Eq(lhs, sp.Matrix([documented]), evaluate=False)),
    }
    detail = (
        "J p''_{k-1}(h) + N = p''_k(0) is the assembled row (J a free matrix symbol); the "
        "weights equal the documented 2/h_{k-1}, 4/h_{k-1} + 4/h_k, 2/h_k, 6/h^2"
    )
    return detail, latex


def checks() -> list[Check]:
    """The c2 spline's pieces and knot equations derived from the Hermite conditions."""
    rows = (
        ("hermite-piece", "cubic Hermite piece from its end conditions", _check_interpolation),
        ("hermite-knot-rows", "c2 knot equations = acceleration continuity", _check_knot_rows),
    )
    out = []
    for key, title, check in rows:
        detail, latex = check()
        out.append(Check(key, title, "derived", detail, latex=latex))
    return out
