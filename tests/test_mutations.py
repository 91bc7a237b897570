"""Every check can fail: mutate what it checks, watch it fail (the audit of issue 17).

Each entry of :data:`MUTATIONS` runs one check (by its key) with the paper's claimed formula
mutated through the hook the check takes (a keyword argument, or a module-level printed
formula replaced with ``monkeypatch``): a sign flipped, a coefficient changed, for an
erratum the printed statement replaced by the true one.  The check must then fail: raise
``AssertionError`` (its derivation no longer holds) or, for ``interp_claims``' measured
claim, report another status.  A mutated derivation fails early, so all but one run in
the default profile (about a minute on two shared cores); the ODE check of eq. (17), ten
seconds, runs under ``SIMLIE_PROFILE=thorough``.

Covered: every check of ``paper_claims``, ``invertibility``, ``theorem43``, ``theorem52``
and ``interp_claims`` (tests/test_derivations.py's ``test_mutations_cover_the_checks``
keeps the list complete, on the checks it runs anyway).  The ``noted`` slips are not
checks and are not mutated.  Not covered here: the checks of ``integrals``,
``rodrigues``, ``v_inverse``, ``paper_series``, ``hermite``, ``kernel_series``,
``jacobians``, ``sim2`` (other than Thm. 5.2) and ``kernels``.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from functools import cache
from typing import Any

import mpmath as mp
import pytest
import sympy as sp

from derivations import interp_claims, invertibility, paper_claims, theorem43, theorem52
from derivations.common import lam, theta

THOROUGH = os.environ.get("SIMLIE_PROFILE") == "thorough"
COVERED = ("paper_claims", "invertibility", "theorem43", "theorem52", "interp_claims")

Patch = pytest.MonkeyPatch
Run = Callable[[Patch], Any]


def _keep_principal(logs: Any) -> tuple[Any, Any, Any]:
    """A branch rule that never leaves the principal log (not the paper's)."""
    import numpy as np

    return logs.copy(), np.zeros(0, dtype=int), np.zeros_like(logs)


def _mutated_eq20(sign_term: int) -> Callable[[], tuple[sp.Expr, sp.Expr, sp.Expr]]:
    """(20) with one coefficient changed: b's e^lam lam sin term flipped (0), c's first
    term doubled (1, changes the lam -> 0 limit), a's -1 turned into +1 (2)."""
    el, s, co = sp.exp(lam), sp.sin(theta), sp.cos(theta)
    d = lam**2 + theta**2
    a = (el - 1) / lam
    b = (theta * (1 - el * co) + el * lam * s) / (theta * d)
    c = (el - 1) / (lam * theta**2) - el * s / (theta * d) - lam * (el * co - 1) / (theta**2 * d)
    if sign_term == 0:
        b = (theta * (1 - el * co) - el * lam * s) / (theta * d)
    elif sign_term == 1:
        c = c + (el - 1) / (lam * theta**2)
    else:
        a = (el + 1) / lam
    return lambda: (a, b, c)


def _true_eigenvalues(lv: Any, tv: Any) -> list[Any]:
    """What Sec. V should print: phi(lam), phi(lam +- i theta)."""
    return [(mp.exp(z) - 1) / z for z in (lv, lv + 1j * tv, lv - 1j * tv)]


def _singular_set_with_zero() -> sp.Set:
    """Prop. 5.1's set with k = 0 let in."""
    k = sp.Symbol("k", integer=True)
    return sp.ProductSet(sp.FiniteSet(0), sp.ImageSet(sp.Lambda(k, 2 * sp.pi * k), sp.S.Integers))


def _doubled_eq6(g: sp.Matrix, u: sp.Matrix, k: int) -> sp.Matrix:
    return theorem43.printed_eq6(g, u, k) * 2


def _mutated_eq19() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    return sp.Integer(1), (1 + sp.cos(theta)) / theta**2, (theta - sp.sin(theta)) / theta**3


def _set(mp_: Patch, module: Any, name: str, value: Any) -> None:
    mp_.setattr(module, name, value)


def _status(check: Any) -> str:
    return str(check.status)


# key -> (thorough only?, the check run with its claim mutated)
MUTATIONS: dict[str, tuple[bool, Run]] = {
    # paper_claims
    "eq39-inner-product": (
        False,
        lambda m: paper_claims.check_inner_product(lambda b1, b2: (b1 * b2).trace() / 2),
    ),
    "sec6-example": (False, lambda m: paper_claims.check_example_34_38(5 * sp.pi / 3)),
    "eq42-second-log": (False, lambda m: paper_claims.check_eq42(lambda th: 2 * sp.pi - th)),
    "curve-length": (
        False,
        lambda m: paper_claims.length_figures(paper_claims.curve_length),
    ),
    "c2-at-junctions": (False, lambda m: paper_claims.junction_figures(jump=0)),
    "branch-rule-minimal": (
        False,
        lambda m: paper_claims.check_branch_rule_minimal(_keep_principal),
    ),
    "branch-rule-translation": (
        False,
        lambda m: paper_claims.check_branch_translation("principal"),
    ),
    "subsequence-range": (
        False,
        lambda m: paper_claims.check_subsequence_rule(lambda m1: m1 - 1),
    ),
    "half-turn": (False, lambda m: paper_claims.check_half_turn(sp.Interval.Lopen(0, sp.pi))),
    # interp_claims: the C^2 method measured as the paper's gives no jump to refute
    "c2-full-spline": (False, lambda m: interp_claims.check_spline_c2("c2")),
    # invertibility
    "eigenvalues-of-V": (
        False,
        lambda m: invertibility.erratum_figures(printed_at=_true_eigenvalues),
    ),
    "prop51-iff": (
        False,
        lambda m: invertibility.singular_set(_v2(), _singular_set_with_zero()),
    ),
    "v-eigenvalues-sim3": (
        False,
        lambda m: (
            _set(m, invertibility, "paper_v_coefficients", _mutated_eq20(0)),
            invertibility._check_sim3_eigen(),
        ),
    ),
    "v-eigenvalues-general-n": (
        False,
        lambda m: (
            _set(m, invertibility, "phi", lambda z: (sp.exp(z) + 1) / z),
            invertibility._check_general_n(),
        ),
    ),
    # theorem43
    "eq6-powers": (
        False,
        lambda m: theorem43._check_prop41_powers(printed=_doubled_eq6),
    ),
    "thm43-eq20": (
        False,
        lambda m: (
            _set(m, theorem43, "paper_v_coefficients", _mutated_eq20(0)),
            theorem43._check_cases(),
        ),
    ),
    "thm43-cases": (
        False,
        lambda m: (
            _set(m, theorem43, "paper_eq19_coefficients", _mutated_eq19),
            theorem43._check_cases(),
        ),
    ),
    "thm43-clause3-subsumed": (
        False,
        lambda m: (
            _set(m, theorem43, "paper_v_coefficients", _mutated_eq20(1)),
            theorem43._check_clause3_subsumed(),
        ),
    ),
    "eq17-exp": (
        True,
        lambda m: (
            _set(m, theorem43, "paper_v_coefficients", _mutated_eq20(0)),
            theorem43._check_ode(),
        ),
    ),
    "prop42-series": (
        False,
        lambda m: (
            _set(m, theorem43, "paper_v_coefficients", _mutated_eq20(2)),
            theorem43._check_series(),
        ),
    ),
    "v-spectral": (
        False,
        lambda m: (
            _set(m, theorem43, "paper_v_coefficients", _mutated_eq20(0)),
            theorem43._check_spectral(),
        ),
    ),
    # theorem52
    "thm52-sim3": (False, lambda m: theorem52.sim3_statement(axis_of=lambda r: (r.T - r) / 2)),
    "thm52-sim2": (False, lambda m: theorem52.sim2_statement(lambda c, s: sp.atan2(c, s))),
}


@cache
def _v2() -> sp.Matrix:
    """One rotation plane's V, integrated from its definition (as invertibility does)."""
    jmat = sp.Matrix([[0, -1], [1, 0]])
    t = sp.Symbol("t", real=True)
    gam = t * (lam * sp.eye(2) + theta * jmat)
    return gam.exp().applyfunc(lambda x: sp.integrate(x, (t, 0, 1), conds="none"))


def _run_unmutated(key: str) -> None:
    """The same entry points without a mutation pass (so the failure is the mutation's);
    the slow ones' unmutated runs are test_derivations' (the same functions, via checks())."""
    by_key = {
        "eq39-inner-product": paper_claims.check_inner_product,
        "sec6-example": paper_claims.check_example_34_38,
        "eq42-second-log": paper_claims.check_eq42,
        "curve-length": paper_claims.length_figures,
        "c2-at-junctions": paper_claims.junction_figures,
        "branch-rule-minimal": paper_claims.check_branch_rule_minimal,
        "branch-rule-translation": paper_claims.check_branch_translation,
        "subsequence-range": paper_claims.check_subsequence_rule,
        "half-turn": paper_claims.check_half_turn,
        "eigenvalues-of-V": invertibility.erratum_figures,
        "eq6-powers": theorem43._check_prop41_powers,
        "thm52-sim2": theorem52.sim2_statement,
    }
    if key in by_key:
        by_key[key]()


@pytest.mark.parametrize("key", sorted(MUTATIONS))
def test_mutated_check_fails(key: str, monkeypatch: pytest.MonkeyPatch) -> None:
    thorough_only, run = MUTATIONS[key]
    if thorough_only and not THOROUGH:
        pytest.skip("expensive symbolic mutation: SIMLIE_PROFILE=thorough")
    _run_unmutated(key)
    if key == "c2-full-spline":
        assert interp_claims.check_spline_c2().status == "erratum"
        assert _status(run(monkeypatch)) != "erratum"
        return
    with pytest.raises(AssertionError):
        run(monkeypatch)
