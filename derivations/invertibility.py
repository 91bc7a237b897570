"""Prop. 5.1: the eigenvalues of V and when V is invertible.

(i) sim(3): V = a I + b Omega + c Omega^2 acts on the eigenvectors of Omega (eigenvalues
0, +-i theta) by a + b mu + c mu^2, i.e. phi(lam) and phi(lam +- i theta), phi(z) =
(e^z - 1)/z.  Prop. 5.1 as one result (``singular_set``): det V = phi(lam)^(n - 2m)
prod_j |phi(lam + i theta_j)|^2, and its zero set {lam = 0} x (2 pi Z \\ {0}), computed
by solveset and compared with the printed set.  (ii) any n: V = sum Gamma^k/(k+1)! has
eigenvalues phi(z) at the eigenvalues z of Gamma.  (iii) Section V prints "the eigenvalues
of V are 1 and lam +- i theta_j": an erratum (it lists eigenvalues of Gamma, not of V);
the invertibility conclusion is unaffected.
"""

from __future__ import annotations

import random
from functools import cache
from typing import Any

import mpmath as mp
import sympy as sp

from derivations._algebra import is_zero
from derivations._report import Check, Erratum
from derivations.common import hat3, lam, omega_matrix, t, theta
from derivations.theorem43 import paper_v_coefficients, phi, v_from_coefficients


@cache
def det_v() -> sp.Expr:
    """det V = ((e^lam - 1)/lam) (e^{2 lam} - 2 e^lam cos theta + 1)/(lam^2 + theta^2)."""
    el = sp.exp(lam)
    return (el - 1) / lam * (el**2 - 2 * el * sp.cos(theta) + 1) / (lam**2 + theta**2)


def _check_sim3_eigen() -> sp.Expr:
    mu = sp.Symbol("mu")
    om = omega_matrix()
    a, b, c = sp.symbols("a b c", real=True)
    charpoly = om.charpoly(mu).as_expr()
    assert sp.expand(charpoly - (mu**3 + (a**2 + b**2 + c**2) * mu)) == 0
    coef_a, coef_b, coef_c = paper_v_coefficients()
    z = lam + sp.I * theta
    # V is a polynomial in Omega, so on Omega v = mu v it acts as a + b mu + c mu^2.
    assert is_zero(coef_a - phi(lam))
    for sign in (1, -1):
        zz = lam + sign * sp.I * theta
        val = coef_a + coef_b * sign * sp.I * theta - coef_c * theta**2
        assert is_zero(sp.expand_complex(val - phi(zz)))
    # Explicit eigenvectors for the axis e_z.
    v_mat = v_from_coefficients(paper_v_coefficients(), theta * hat3((0, 0, 1)))
    for vec, ev in (
        (sp.Matrix([0, 0, 1]), phi(lam)),
        (sp.Matrix([1, -sp.I, 0]), phi(z)),
        (sp.Matrix([1, sp.I, 0]), phi(lam - sp.I * theta)),
    ):
        assert all(is_zero(sp.expand_complex(x)) for x in v_mat * vec - ev * vec)
    # det V with a unit axis n.
    n = sp.symbols("n1 n2 n3", real=True)
    v_n = v_from_coefficients(paper_v_coefficients(), theta * hat3(n))
    assert is_zero(v_n.det() - det_v(), axis=n)
    assert is_zero(sp.expand_complex(det_v() - phi(z) * phi(lam - sp.I * theta) * phi(lam)))
    return sp.factor(charpoly, mu)


def printed_singular_set() -> sp.Set:
    """Sec. V / Prop. 5.1 as printed: V singular iff lam = 0 and theta_j = k 2 pi, k in Z - {0}."""
    k = sp.Symbol("k", integer=True)
    thetas = sp.ImageSet(sp.Lambda(k, 2 * sp.pi * k), sp.Complement(sp.S.Integers, {0}))
    return sp.ProductSet(sp.FiniteSet(0), thetas)


def numerator() -> sp.Expr:
    """|e^z - 1|^2 = e^{2 lam} - 2 e^lam cos theta + 1, z = lam + i theta."""
    el = sp.exp(lam)
    return el**2 - 2 * el * sp.cos(theta) + 1


def _injective_image_minus_zero(image: sp.ImageSet) -> sp.ImageSet:
    """f(Z) - {0} = f(Z - {0}) for f(k) = s k, s != 0 (f injective, f(0) = 0)."""
    (var,), expr = image.lamda.variables, image.lamda.expr
    assert image.base_sets == (sp.S.Integers,)
    slope = sp.diff(expr, var)
    assert sp.diff(expr, var, 2) == 0 and slope.is_nonzero and expr.subs(var, 0) == 0
    return sp.ImageSet(image.lamda, sp.Complement(sp.S.Integers, {0}))


def singular_set(v2: sp.Matrix, printed: sp.Set | None = None) -> dict[str, Any]:
    """Prop. 5.1's "iff" as one result: det V and its zero set, compared with the printed set.

    det V = phi(lam)^(n - 2m) prod_j |phi(lam + i theta_j)|^2: a 2x2 block ``v2`` per
    rotation plane (integrated from the definition), phi(lam) on the kernel of Omega; n = 3
    with a unit axis exactly.  phi(lam) = int_0^1 e^{lam t} dt > 0 and lam^2 + theta_j^2 > 0,
    so det V = 0 iff some |e^{z_j} - 1|^2 = (e^lam - 1)^2 + 2 e^lam (1 - cos theta_j) = 0, a
    sum of two non-negative terms, zero iff both are: lam = 0 and cos theta_j = 1,
    theta_j != 0.  ``printed`` is the set compared with (default the paper's; a hook for the
    mutation tests).
    """
    printed = printed_singular_set() if printed is None else printed
    el, z = sp.exp(lam), lam + sp.I * theta
    abs2 = sp.expand_complex(phi(z) * phi(sp.conjugate(z)))
    assert is_zero(v2.det() - abs2)  # one rotation plane
    assert is_zero(abs2 - numerator() / (lam**2 + theta**2))
    n = sp.symbols("n1 n2 n3", real=True)
    v_n = v_from_coefficients(paper_v_coefficients(), theta * hat3(n))
    assert is_zero(v_n.det() - phi(lam) * abs2, axis=n)  # n = 3: phi(lam) |phi(z)|^2
    th1, th2 = sp.symbols("theta1 theta2", positive=True)
    blocks = sp.diag(v2.subs(theta, th1), v2.subs(theta, th2), phi(lam))  # n = 5, m = 2
    det5 = phi(lam) * abs2.subs(theta, th1) * abs2.subs(theta, th2)
    assert sp.simplify(blocks.det() - det5) == 0
    # The factors: phi(lam) > 0, and the numerator as two non-negative terms.
    assert sp.exp(lam * t).is_positive
    assert is_zero(sp.integrate(sp.exp(lam * t), (t, 0, 1), conds="none") - phi(lam))
    terms = ((el - 1) ** 2, 2 * el * (1 - sp.cos(theta)))
    assert is_zero(numerator() - sum(terms))
    assert sp.simplify(1 - sp.cos(theta) - 2 * sp.sin(theta / 2) ** 2) == 0  # >= 0
    lam_zeros = sp.solveset(terms[0], lam, sp.S.Reals)
    x = sp.Symbol("x", real=True)
    cos_zeros = sp.solveset(sp.cos(x) - 1, x, sp.S.Reals)
    assert isinstance(cos_zeros, sp.ImageSet)
    derived = sp.ProductSet(lam_zeros, _injective_image_minus_zero(cos_zeros))
    # Equal sets: the same point set for lam, the same base set and map for theta.
    (d_lam, d_th), (p_lam, p_th) = derived.args, printed.args
    assert d_lam == p_lam and d_th.base_sets == p_th.base_sets
    k = sp.Dummy("k", integer=True)
    assert sp.expand(d_th.lamda(k) - p_th.lamda(k)) == 0
    return {
        "det_n3": phi(lam) * abs2,
        "det_n5": det5,
        "terms": terms,
        "cos_zeros": cos_zeros,
        "derived": derived,
        "printed": printed,
    }


def _check_general_n() -> dict[str, sp.Basic]:
    """Eigenvalues phi(z) for the 2x2 block, a 4x4 block-diagonal and a dense 4x4."""
    th1, th2 = sp.symbols("theta1 theta2", positive=True)
    jmat = sp.Matrix([[0, -1], [1, 0]])
    gam2 = lam * sp.eye(2) + theta * jmat
    v2 = (t * gam2).exp().applyfunc(lambda x: sp.integrate(x, (t, 0, 1), conds="none"))
    for sign in (1, -1):
        vec = sp.Matrix([1, -sign * sp.I])
        zz = lam + sign * sp.I * theta
        assert all(is_zero(sp.expand_complex(x)) for x in v2 * vec - phi(zz) * vec)
    v4 = sp.diag(v2.subs(theta, th1), v2.subs(theta, th2))
    for col, (th, sign) in enumerate(((th1, 1), (th1, -1), (th2, 1), (th2, -1))):
        vec = sp.zeros(4, 1)
        vec[2 * (col // 2)], vec[2 * (col // 2) + 1] = 1, -sign * sp.I
        ev = phi(lam + sign * sp.I * th)
        assert all(is_zero(sp.expand_complex(x), trig_arg=th) for x in v4 * vec - ev * vec)
    # Dense 4x4: conjugate by a rational rotation (Cayley transform); truncated series.
    k_skew = sp.Matrix([[0, 1, 2, 0], [-1, 0, 1, 3], [-2, -1, 0, 1], [0, -3, -1, 0]]) / 3
    q = (sp.eye(4) - k_skew) * (sp.eye(4) + k_skew).inv()
    assert q.T * q == sp.eye(4)
    gam4 = lam * sp.eye(4) + q * sp.diag(th1 * jmat, th2 * jmat) * q.T
    order = 6
    v_trunc = sum((gam4**k / sp.factorial(k + 1) for k in range(order + 1)), sp.zeros(4, 4))
    zsym = sp.Symbol("z")
    phi_trunc = sum(zsym**k / sp.factorial(k + 1) for k in range(order + 1))
    for th, sign, blk in ((th1, 1, 0), (th1, -1, 0), (th2, 1, 1), (th2, -1, 1)):
        e = sp.zeros(4, 1)
        e[2 * blk], e[2 * blk + 1] = 1, -sign * sp.I
        vec = q * e
        zz = lam + sign * sp.I * th
        assert (gam4 * vec - zz * vec).expand() == sp.zeros(4, 1)
        assert (v_trunc * vec - phi_trunc.subs(zsym, zz) * vec).expand() == sp.zeros(4, 1)
    return {"V2": v2.applyfunc(sp.factor), "Gamma4": gam4, "Q": q}


def _numeric_general_n(n: int = 5, seed: int = 7) -> float:
    """Max |eig(V) - phi(eig(Gamma))| for a random sim(5) element, 50 digits.

    V is read off exp([[Gamma, I], [0, 0]]) (Prop. 4.1 with u = each basis vector), which
    does not use the eigenvalue claim being tested.
    """
    rng = random.Random(seed)
    with mp.workdps(50):
        om = mp.zeros(n, n)
        for i in range(n):
            for j in range(i + 1, n):
                om[i, j] = mp.mpf(rng.uniform(-2, 2))
                om[j, i] = -om[i, j]
        gam = om + mp.mpf("0.3") * mp.eye(n)
        big = mp.zeros(2 * n, 2 * n)
        for i in range(n):
            big[i, n + i] = 1
            for j in range(n):
                big[i, j] = gam[i, j]
        v = mp.expm(big)[0:n, n : 2 * n]
        ev_v = list(mp.eig(v)[0])
        want = [(mp.exp(z) - 1) / z if z != 0 else mp.mpf(1) for z in mp.eig(gam)[0]]
        err = 0.0
        for w in want:  # match greedily; the values are well separated
            best = min(ev_v, key=lambda x: abs(x - w))
            ev_v.remove(best)
            err = max(err, float(abs(best - w)))
        return err


def printed_eigenvalues(lv: Any, tv: Any) -> list[Any]:
    """Sec. V as printed: "the eigenvalues of V are 1 and lam +- i theta_j"."""
    return [mp.mpf(1), mp.mpc(lv, tv), mp.mpc(lv, -tv)]


def erratum_figures(
    lam_val: str = "0.5", theta_val: str = "1", printed_at: Any = printed_eigenvalues
) -> dict[str, list[complex]]:
    """Printed vs derived eigenvalues of V at one point, and eig(V) computed from exp.

    ``printed_at(lam, theta)`` gives the printed list (a hook for the mutation tests).
    """
    with mp.workdps(50):
        lv, tv = mp.mpf(lam_val), mp.mpf(theta_val)
        printed = printed_at(lv, tv)
        ph = [(mp.exp(z) - 1) / z for z in (mp.mpc(lv, 0), mp.mpc(lv, tv), mp.mpc(lv, -tv))]
        big = mp.zeros(6, 6)
        for i in range(3):
            big[i, i], big[i, 3 + i] = lv, 1
        big[0, 1], big[1, 0] = -tv, tv  # Omega = theta hat(e_z)
        v = mp.expm(big)[0:3, 3:6]
        measured = sorted(mp.eig(v)[0], key=lambda x: (float(x.imag), float(x.real)))
        for d in ph:  # the derived eigenvalues are V's
            assert min(abs(d - m) for m in measured) < mp.mpf(10) ** -40
        # The erratum: some printed eigenvalue is not one of V's.
        assert max(min(abs(x - m) for m in measured) for x in printed) > mp.mpf("0.1")
        return {
            "printed": [complex(x) for x in printed],
            "derived": [complex(x) for x in ph],
            "eig_of_V": [complex(x) for x in measured],
        }


def checks(
    printed_at: Any = printed_eigenvalues, printed_singular: sp.Set | None = None
) -> list[Check]:
    """Prop. 5.1 (i)-(iii); the hooks are the printed statements (for the mutation tests)."""
    charpoly = _check_sim3_eigen()
    general = _check_general_n()
    singular = singular_set(general["V2"], printed_singular)
    err5 = _numeric_general_n()
    assert err5 < 1e-40, err5
    figs = erratum_figures(printed_at=printed_at)
    return [
        _sim3_eigen_check(charpoly),
        _general_n_check(general, err5),
        _erratum_check(figs),
        _iff_check(singular),
    ]


# --- what the report shows of each check (LaTeX from SymPy objects) -------------------

_VARPHI = sp.Function(r"\varphi")
_EIG = sp.Function(r"\operatorname{eig}")
_V, _GAMMA = sp.symbols("V Gamma")


def _eigenvalues_of_v() -> sp.FiniteSet:
    """{phi(lam), phi(lam + i theta), phi(lam - i theta)}, rendered."""
    return sp.FiniteSet(_VARPHI(lam), _VARPHI(lam + sp.I * theta), _VARPHI(lam - sp.I * theta))


def _sim3_eigen_check(charpoly: sp.Expr) -> Check:
    z, mu = sp.Symbol("z"), sp.Symbol("mu")
    return Check(
        "v-eigenvalues-sim3",
        "Eigenvalues of V for sim(3)",
        "derived",
        "phi(lam), phi(lam +- i theta): V acts on eigenvectors of Omega as a + b mu + c mu^2",
        latex={
            "characteristic polynomial of Omega (14)": sp.latex(
                sp.Eq(
                    sp.Determinant(mu * sp.Identity(3) - sp.MatrixSymbol(r"\Omega", 3, 3)),
                    charpoly,
                )
            ),
            "phi": sp.latex(phi(z)),
            "eigenvalues (mu = 0, +- i theta)": sp.latex(
                sp.Eq(
                    sp.FiniteSet(
                        *(
                            sp.Symbol("a") + sp.Symbol("b") * m + sp.Symbol("c") * m**2
                            for m in (0, sp.I * theta, -sp.I * theta)
                        )
                    ),
                    _eigenvalues_of_v(),
                    evaluate=False,
                )
            ),
        },
    )


def _general_n_check(general: dict[str, sp.Basic], err5: float) -> Check:
    v2sym = sp.MatrixSymbol("V", 2, 2)
    return Check(
        "v-eigenvalues-general-n",
        "Eigenvalues of V = phi(eigenvalues of Gamma), any n",
        "derived",
        "2x2 and 4x4 block-diagonal (closed form), dense 4x4 (series to "
        f"order 6, exact), random sim(5) at 50 digits (max error {err5:.1e})",
        latex={
            "V of one 2x2 block, integrated": sp.latex(sp.Eq(v2sym, general["V2"]), mat_delim="("),
            "its eigenvectors": sp.latex(
                sp.Eq(
                    v2sym * sp.Matrix([1, -sp.I]),
                    _VARPHI(lam + sp.I * theta) * sp.Matrix([1, -sp.I]),
                    evaluate=False,
                ),
                mat_delim="(",
            ),
            "dense 4x4 Gamma (Cayley-rotated blocks)": sp.latex(
                sp.Eq(sp.MatrixSymbol("Gamma", 4, 4), general["Gamma4"]), mat_delim="("
            ),
            "random sim(5), 50 digits": sp.latex(
                sp.Eq(
                    sp.Function(r"\max")(sp.Abs(_EIG(_V) - _VARPHI(_EIG(_GAMMA)))),
                    sp.Float(err5, 3),
                    evaluate=False,
                )
            ),
        },
    )


def _complex_list(zs: list[complex]) -> str:
    return ", ".join(f"{z.real:.6f}{z.imag:+.6f}i" if z.imag else f"{z.real:.6f}" for z in zs)


def _complex_tuple(xs: list[complex]) -> sp.Tuple:
    return sp.Tuple(*(sp.Float(x.real, 7) + sp.I * sp.Float(x.imag, 7) for x in xs))


def _erratum_check(figs: dict[str, list[complex]]) -> Check:
    erratum = Erratum(
        key="eigenvalues-of-V",
        location="Section V, paragraph before Proposition 5.1",
        paper_claim="the eigenvalues of V are 1 and lam +- i theta_j, j = 1..m",
        derived=(
            "the eigenvalues of V are phi(lam) and phi(lam +- i theta_j), phi(z) = (e^z - 1)/z "
            "(phi(0) = 1); lam +- i theta_j are eigenvalues of Gamma, not of V, and 1 is one only "
            "if lam = 0. At lam = 0.5, theta = 1: "
            f"printed {_complex_list(figs['printed'])}; derived {_complex_list(figs['derived'])}; "
            f"eig(V) from exp of the 6x6 block matrix {_complex_list(figs['eig_of_V'])}"
        ),
        check="invertibility.erratum_figures",
    )
    return Check(
        "eigenvalues-of-V",
        "Section V: 'the eigenvalues of V are 1 and lam +- i theta_j'",
        "erratum",
        erratum.derived,
        erratum=erratum,
        latex={
            "paper (Sec. V)": sp.latex(
                sp.Eq(
                    _EIG(_V),
                    sp.FiniteSet(1, lam + sp.I * theta, lam - sp.I * theta),
                    evaluate=False,
                )
            ),
            "derived": sp.latex(sp.Eq(_EIG(_V), _eigenvalues_of_v(), evaluate=False)),
            "at lam = 0.5, theta = 1, printed": sp.latex(_complex_tuple(figs["printed"])),
            "at lam = 0.5, theta = 1, derived": sp.latex(_complex_tuple(figs["derived"])),
            "eig(V), V from the 6x6 matrix exponential": sp.latex(_complex_tuple(figs["eig_of_V"])),
        },
    )


def _iff_check(singular: dict[str, Any]) -> Check:
    xs = sp.Symbol("x")
    return Check(
        "prop51-iff",
        "Prop. 5.1 (iff): det V = phi(lam)^(n-2m) prod_j |phi(lam + i theta_j)|^2 = 0 "
        "iff lam = 0 and some theta_j in 2 pi Z \\ {0}",
        "verified",
        "det of each rotation plane's 2x2 block (integrated from the definition) is "
        "|phi(lam + i theta)|^2; n = 3 with a unit axis and a block-diagonal n = 5 "
        "exactly; phi(lam) > 0, lam^2 + theta^2 > 0, |e^z - 1|^2 = (e^lam - 1)^2 + "
        "2 e^lam (1 - cos theta), two non-negative terms; the zero set {0} x "
        "(2 pi Z \\ {0}) from solveset equals the printed one (same base set and map)",
        latex={
            "the statement": sp.latex(
                sp.Eq(
                    sp.Symbol(r"\det V"),
                    _VARPHI(lam) ** (sp.Symbol("n") - 2 * sp.Symbol("m"))
                    * sp.Product(
                        sp.Abs(_VARPHI(lam + sp.I * sp.Symbol("theta_j"))) ** 2,
                        (sp.Symbol("j"), 1, sp.Symbol("m")),
                    ),
                )
            ),
            "det V, n = 3 (derived with a unit axis)": sp.latex(
                sp.Eq(sp.Symbol(r"\det V"), phi(lam) * numerator() / (lam**2 + theta**2))
            ),
            "the numerator of |phi(z)|^2 as two non-negative terms": sp.latex(
                sp.Eq(numerator(), sp.Add(*singular["terms"], evaluate=False))
            ),
            "zero set of det V in (lam, theta_j), derived": sp.latex(singular["derived"]),
            "paper (Sec. V, Prop. 5.1)": sp.latex(singular["printed"]),
            "cos theta = 1": sp.latex(
                sp.Eq(
                    sp.ConditionSet(xs, sp.Eq(sp.cos(xs), 1), sp.S.Reals),
                    singular["cos_zeros"],
                    evaluate=False,
                )
            ),
        },
    )
