"""The curvature kernels: (D J_r(xi)[eta]) eta, and its split for the "c2" fit.

The divided differences N needs depend on (lam, theta) only: one kernel, computed once per
chart point.  The contraction with the axis, u and eta is another (called for each eta)
(:mod:`derivations.curvature_terms`).  The fit splits N: ``N_w`` depends on w' only (its
real form, below), and ``N_u`` is affine in u', ``N_u = L u' + n_0``
(:mod:`derivations.curvature_fit`), so the translation velocities solve a linear system
once the rotation ones are known; their coefficients are a kernel of their own.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import sympy as sp

from derivations.codegen.ir import Branch, Kernel, Step, step_expressions
from derivations.common import hat3, real_symbols, unit_axis_steps
from derivations.curvature_fit import (
    fit_coefficient_steps,
    fit_jacobian_outputs,
    fit_value_symbols,
    jacobian_ur_times,
    translation_affine,
)
from derivations.curvature_terms import Coefficients, CurvatureTerms

COEFFICIENTS = "sim3_curvature_coefficients"
FIT_COEFFICIENTS = "sim3_curvature_fit_coefficients"
FIT_SUMMARY = (
    "phi and psi at -lam, -lam - i theta and -i theta, and the divided differences "
    "of phi that the rotation, translation-affine and fit-Jacobian kernels need "
    "(re, im)."
)
#: (name, what it computes, how) of the kernels fed by a coefficient kernel.
CONTRACTION = (
    "sim3_right_jacobian_curvature",
    "(D J_r(xi)[eta]) eta, components (u, w) (the lam component is 0), theta = |w|",
    "second divided differences",
)
ROTATION = (
    "sim3_curvature_rotation",
    "The w components of (D J_r(xi)[eta]) eta (they depend on w' only)",
    "the D-D terms, real form",
)
ROTATION_JACOBIAN = (
    "sim3_curvature_rotation_jacobian",
    "d N_w / d w' (3x3, row major) of the w components N_w of (D J_r(xi)[eta]) eta at eta's w part",
    "derivative of the real form",
)
AFFINE = (
    "sim3_curvature_translation_affine",
    "L (3x3, row major) and n_0 with N_u = L u' + n_0, N_u the u components of "
    "(D J_r(xi)[eta]) eta, eta = (u', w', lam'), b = (b3..b6) the (w, lam) part "
    "of the body velocity J_r(xi) eta",
    "from the 4x4 representation",
)
AFFINE_NAMES = (
    *(f"l{i}{j}" for i in range(3) for j in range(3)),
    "m0",
    "m1",
    "m2",
    "j0",
    "j1",
    "j2",
)
FIT_JACOBIANS = (
    "sim3_fit_jacobians",
    "The diagonal blocks of J_r(xi) and J_r(xi)^-1: J_uu = phi(-Omega), J_uu^-1, "
    "J_ww = phi(-[w]), J_ww^-1 (each 3x3 row major; the lam block is 1)",
    "the fit's Jacobian blocks",
)
JACOBIAN_UR = (
    "sim3_jacobian_ur_times",
    "J_ur a, the (u, (w, lam)) block of J_r(xi) times a = (a3..a6), from the 4x4 representation",
    "the fit's Jacobian blocks",
)


def _rotation_real_form(terms: CurvatureTerms) -> tuple[list[Any], list[sp.Expr]]:
    """N_w in real form: steps and the 3 outputs.

    N_w(b) (b = w') is quadratic in b and equivariant under rotations about the axis n, so
    it is ``k1 (n.b) n x b + k2 (n.b)^2 n + k3 (n.b) b + k4 |b|^2 n`` (the plane part of a
    quadratic equivariant map is (n.b) times a linear one, the axial part a combination of
    (n.b)^2 and |b|^2).  The k's are read off the spectral chain at n = e_3, and the form
    is asserted to equal the chain there, symbolically; at general n the check
    ``jacobian-curvature-split`` compares the kernels numerically.
    """
    steps, vecs = terms.start()
    chain = terms.w_part(vecs)
    env: dict[Any, Any] = {}
    for target, expr in vecs.steps:
        env[target] = expr.xreplace(env)
    axis = dict(zip(real_symbols("n0:3"), (0, 0, 1), strict=True))
    at_e3 = [sp.expand(sp.re(sp.expand(c.xreplace(env).xreplace(axis)))) for c in chain]
    b0, b1, b2 = terms.e[3:6]
    k1 = -at_e3[0].coeff(b1).coeff(b2)
    k3 = at_e3[0].coeff(b0).coeff(b2)
    k4 = at_e3[2].coeff(b0, 2)
    k2 = at_e3[2].coeff(b2, 2) - k3 - k4
    form = [
        -k1 * b2 * b1 + k3 * b2 * b0,
        k1 * b2 * b0 + k3 * b2 * b1,
        (k2 + k3) * b2**2 + k4 * (b0**2 + b1**2 + b2**2),
    ]
    assert all(sp.expand(f - c) == 0 for f, c in zip(form, at_e3, strict=True))
    ks = sp.symbols("k1:5", real=True)
    n, b = sp.Matrix(real_symbols("n0:3")), sp.Matrix(terms.e[3:6])
    nb, bb = sp.symbols("nb bb", real=True)
    steps += [*zip(ks, (k1, k2, k3, k4), strict=True), (nb, n.dot(b)), (bb, b.dot(b))]
    out = ks[0] * nb * n.cross(b) + (ks[1] * nb**2 + ks[3] * bb) * n + ks[2] * nb * b
    return steps, list(out)


def _rotation_jacobian(
    terms: CurvatureTerms, steps: list[Any], rot: list[Any]
) -> tuple[list[Any], list[Any]]:
    """d N_w / d b (b = w'), row major, from the real form of :func:`_rotation_real_form`:
    its (n.b) and |b|^2 steps substituted, then differentiated (N_w is quadratic in b, so
    N_w(b + d) - N_w(b - d) = 2 (d N_w / d b) d exactly; checked in
    jacobian-curvature-split).  The fit's chord iteration preconditions with it."""
    nb, bb = sp.symbols("nb bb", real=True)
    n, b = sp.Matrix(real_symbols("n0:3")), sp.Matrix(terms.e[3:6])
    sub = {nb: n.dot(b), bb: b.dot(b)}
    out = [sp.diff(c.xreplace(sub), bj) for c in rot for bj in terms.e[3:6]]
    kept = [st for st in steps if isinstance(st, Branch) or st[0] not in sub]
    return kept, out


def _used(
    kernel_steps: list[Step], outputs: list[sp.Expr], among: tuple[sp.Symbol, ...]
) -> tuple[sp.Symbol, ...]:
    """The symbols of ``among`` that the steps or the outputs read, in ``among``'s order."""
    exprs = [*outputs, *(x for st in kernel_steps for x in step_expressions(st))]
    free = set().union(*(sp.sympify(x).free_symbols for x in exprs))
    return tuple(q for q in among if q in free)


@dataclass(frozen=True)
class _Fed:
    """A kernel fed by coefficient kernel ``by`` (whose outputs are ``among``): inputs
    ``before``, then the outputs of ``by`` its steps use (named alike), then ``after``."""

    name: str
    what: str
    source: str
    before: tuple[sp.Symbol, ...]
    after: tuple[sp.Symbol, ...]
    names: tuple[str, ...]

    def kernel(
        self,
        steps: list[Step],
        outputs: list[sp.Expr],
        among: tuple[sp.Symbol, ...],
        by: str = FIT_COEFFICIENTS,
    ) -> Kernel:
        return Kernel(
            name=self.name,
            summary=f"{self.what}, from the outputs of {by}(theta, lam) that it uses "
            "(named alike).",
            source=f"derivations.curvature.curvature_kernels ({self.source})",
            inputs=(*self.before, *_used(steps, outputs, among), *self.after),
            steps=tuple(steps),
            outputs=tuple(outputs),
            output_names=self.names,
        )


def _coefficient_kernel(
    name: str,
    summary: str,
    source: str,
    terms: CurvatureTerms,
    steps: list[Step],
    parts: tuple[Any, ...],
) -> Kernel:
    """A kernel of (theta, lam) whose outputs are the real symbols ``parts``."""
    return Kernel(
        name=name,
        summary=summary,
        source=f"derivations.curvature.curvature_kernels{source}",
        inputs=(terms.th, terms.lam),
        steps=tuple(steps),
        outputs=parts,
        output_names=tuple(p.name for p in parts),
    )


def _contraction(terms: CurvatureTerms) -> tuple[list[Step], list[sp.Expr]]:
    """The steps and the six outputs of the full contraction (u and w components)."""
    e = terms.e
    steps, vecs = terms.start()
    du = ("du", sp.Matrix(e[:3]))
    top = terms.u_linear(vecs, du, ("Bp", -hat3(e[:3]))) + terms.u_rest(vecs)
    mid = terms.w_part(vecs)
    steps += vecs.steps
    return steps, [sp.re(v) for v in [*top, *mid]]


def _fit_coefficients(terms: CurvatureTerms, rot_used: set[sp.Symbol]) -> Coefficients:
    """The fit's divided differences: first those the rotation kernel uses, in the
    contraction's order (the translation kernels add theirs)."""
    fit = Coefficients(terms.lam, terms.th)
    for key, pair in terms.coef.parts.items():
        if set(pair) & rot_used:
            fit.get(key)
    return fit


@functools.cache
def curvature_kernels() -> tuple[Kernel, ...]:
    """(coefficients, contraction, rotation part, fit coefficients, translation part affine
    in u', the fit's diagonal Jacobian blocks, J_ur times a direction, the rotation part's
    Jacobian); the module docstring says how they divide the work."""
    terms = CurvatureTerms()
    u, w, th, e = terms.u, terms.w, terms.th, terms.e
    steps, contraction_out = _contraction(terms)
    rot_steps, rot = _rotation_real_form(terms)
    rjac_steps, rjac = _rotation_jacobian(terms, rot_steps, rot)
    # Every key is in terms.coef now: the coefficient kernel computes them all; the
    # contraction takes those its steps use (named as the coefficient kernel's outputs).
    parts = terms.parts()
    fit = _fit_coefficients(terms, set(_used(rot_steps, rot, parts)))
    aff_steps, aff, body = translation_affine(terms, fit)
    ur_steps, ur, direction = jacobian_ur_times(terms, fit)
    fit_steps = fit_coefficient_steps(fit, terms.lam, th)
    fit_parts = (*fit_value_symbols(), *(p for pair in fit.parts.values() for p in pair))
    jac_steps, _, axis = unit_axis_steps(w, "n", norm=th)
    jac_out, jac_names = fit_jacobian_outputs(axis)
    w_part = ((*w, th), e[3:6])
    return (
        _coefficient_kernel(
            COEFFICIENTS,
            "The divided differences of phi that (D J_r(xi)[eta]) eta needs (re, im).",
            "",
            terms,
            terms.coef.steps,
            parts,
        ),
        _Fed(*CONTRACTION, (*u, *w, th), e, ("n0", "n1", "n2", "n3", "n4", "n5")).kernel(
            steps, contraction_out, parts, by=COEFFICIENTS
        ),
        _Fed(*ROTATION, *w_part, ("n3", "n4", "n5")).kernel(rot_steps, rot, fit_parts),
        _coefficient_kernel(
            FIT_COEFFICIENTS, FIT_SUMMARY, " (the fit's split)", terms, fit_steps, fit_parts
        ),
        _Fed(*AFFINE, (*u, *w, th, terms.lam), (*e[3:7], *body), AFFINE_NAMES).kernel(
            aff_steps, [sp.re(v) for v in aff], fit_parts
        ),
        _Fed(*FIT_JACOBIANS, (*w, th), (), tuple(jac_names)).kernel(
            list(jac_steps), list(jac_out), fit_parts
        ),
        _Fed(*JACOBIAN_UR, (*u, *w, th, terms.lam), tuple(direction), ("j0", "j1", "j2")).kernel(
            ur_steps, [sp.re(v) for v in ur], fit_parts
        ),
        _Fed(
            *ROTATION_JACOBIAN, *w_part, tuple(f"g{i}{j}" for i in range(3) for j in range(3))
        ).kernel(rjac_steps, rjac, fit_parts),
    )
