"""Hostile inputs to the public functions: each case here was found wrong once.

Every call runs with warnings turned into errors (``strict_call``).  The cases: long
double values beyond the float64 range, exact Python numbers (Fraction, Decimal, integers
beyond int64: refused, saying how to convert), masked arrays with masked entries, a
masked ``tol``, rotation axes whose squared norm over- or underflows, float16 data to
``log_branch``, and log-scales where ``psi(z) = z / (e^z - 1)`` overflows inside the
complex division (a silently wrong translation before).
"""

from __future__ import annotations

import math
from decimal import Decimal
from fractions import Fraction

import mpmath as mp
import numpy as np
import pytest
from reference import strict_call

import simlie
from simlie import simn
from simlie._generated.sim3 import LARGE_RE_SWITCH

LOG_MAX = math.log(np.finfo(np.float64).max)
# Smith's complex division of z by e^z - 1 forms |Re| + |Im| * (ratio) <= sqrt(2) e^lam:
# beyond this switch psi is evaluated as e^-z psi(-z) (derivations.kernel_series).
PSI_SWITCH = LARGE_RE_SWITCH
#: Log-scales on both sides of the switch, up to the largest a finite matrix has.
PSI_SIDES = [
    PSI_SWITCH - 1e-8,
    float(np.nextafter(PSI_SWITCH, 0)),
    float(np.nextafter(PSI_SWITCH, np.inf)),
    PSI_SWITCH + 1e-8,
    709.5,
    709.7,
    float(np.nextafter(LOG_MAX, 0)),
]


def _sim3(xi: list[float]) -> np.ndarray:
    return simlie.hat(np.array(xi, dtype=float))


# --- values float64 cannot hold ----------------------------------------------------------


def _longdouble_beyond_float64() -> np.ndarray:
    if np.finfo(np.longdouble).max <= np.finfo(np.float64).max:
        pytest.skip("long double is float64 here")
    x = np.zeros((2, 4, 4), dtype=np.longdouble)
    x[1, 0, 3] = np.longdouble(10) ** 400
    return x


@pytest.mark.parametrize("fname", ["exp", "vee", "simn.exp n=5"])
def test_longdouble_beyond_float64_is_refused_without_warning(fname: str) -> None:
    x = _longdouble_beyond_float64()
    if fname == "simn.exp n=5":
        x = np.pad(x, ((0, 0), (0, 2), (0, 2)))
    fn = {"exp": simlie.exp, "vee": simlie.vee, "simn.exp n=5": simn.exp}[fname]
    with pytest.raises(simlie.NonFiniteError, match=r"batch element \(1,\).*float64 range"):
        strict_call(fn, x)


def test_longdouble_group_beyond_float64_is_refused_without_warning() -> None:
    a = _longdouble_beyond_float64()
    a[:] += np.eye(4, dtype=np.longdouble)
    with pytest.raises(simlie.NonFiniteError, match=r"batch element \(1,\)"):
        strict_call(simlie.log, a)


@pytest.mark.parametrize(
    "kind", ["Fraction", "Decimal", "int beyond int64"], ids=lambda k: k.replace(" ", "_")
)
def test_python_numbers_are_refused_with_the_conversion(kind: str) -> None:
    """NumPy keeps them as objects; the message must not say they are not real numbers."""
    x = _sim3([1, 2, 3, 0.25, -0.5, 0.125, 0.3])
    rows = x.tolist()
    if kind == "Fraction":
        rows = [[Fraction(v) for v in row] for row in rows]
    elif kind == "Decimal":
        rows = [[Decimal(v) for v in row] for row in rows]
    else:
        rows[0][3] = 10**30
    with pytest.raises(simlie.DTypeError) as info:
        strict_call(simlie.exp, rows)
    msg = str(info.value)
    assert "Python numbers" in msg and "numpy.asarray(X, dtype=float)" in msg, msg
    assert np.isfinite(simlie.exp(np.asarray(rows, dtype=float))).all()


def test_object_array_of_other_things_is_refused_as_before() -> None:
    for bad in ("a", True, 1j, None):
        x = np.zeros((4, 4), dtype=object)
        x[0, 0] = bad
        with pytest.raises(simlie.DTypeError, match="must hold real numbers, got dtype object"):
            strict_call(simlie.exp, x)


# --- masked arrays -----------------------------------------------------------------------


@pytest.mark.parametrize("fname", ["exp", "log", "vee", "log_branch", "simn.log n=4"])
def test_masked_entries_are_refused_with_their_element(fname: str) -> None:
    """NumPy's asarray drops the mask: the masked entries' stale data must not be used."""
    if fname in ("exp", "vee"):
        data = np.broadcast_to(_sim3([1, 2, 3, 0.1, 0.2, 0.3, 0.4]), (3, 4, 4)).copy()
    elif fname == "simn.log n=4":
        data = np.broadcast_to(np.eye(5), (3, 5, 5)).copy()
    else:
        data = np.broadcast_to(simlie.exp(_sim3([1, 2, 3, 0.1, 0.2, 0.3, 0.4])), (3, 4, 4))
    mask = np.zeros(data.shape, dtype=bool)
    mask[2, 1, 1] = True
    x = np.ma.masked_array(data, mask=mask)
    fn = {
        "exp": simlie.exp,
        "log": simlie.log,
        "vee": simlie.vee,
        "log_branch": lambda a: simlie.log_branch(a, 1),
        "simn.log n=4": simn.log,
    }[fname]
    with pytest.raises(simlie.NonFiniteError, match=r"batch element \(2,\).*masked"):
        strict_call(fn, x)
    # Without masked entries a masked array is its data.
    assert np.array_equal(
        strict_call(fn, np.ma.masked_array(data, mask=False)), strict_call(fn, data)
    )


def test_masked_tol_is_refused() -> None:
    a = simlie.exp(_sim3([1, 2, 3, 0.1, 0.2, 0.3, 0.4]))
    with pytest.raises(simlie.ParameterError, match="tol"):
        strict_call(lambda: simlie.log(a, tol=np.ma.masked))


# --- tol given as an exact number ---------------------------------------------------------


@pytest.mark.parametrize("tol", [Fraction(1, 10**6), Decimal("1e-6")], ids=repr)
def test_exact_number_tol_is_accepted(tol: object) -> None:
    a = simlie.exp(_sim3([1, 2, 3, 0.1, 0.2, 0.3, 0.4]))
    assert np.array_equal(strict_call(lambda: simlie.log(a, tol=tol)), simlie.log(a))


def test_integer_tol_beyond_float64_is_refused_as_not_finite() -> None:
    with pytest.raises(simlie.ParameterError, match="finite"):
        strict_call(lambda: simlie.exp(np.zeros((4, 4)), tol=2**2000))


def test_negative_zero_tol_prints_as_zero() -> None:
    a = simlie.exp(_sim3([1, 2, 3, 0.1, 0.2, 0.3, 0.4]))
    with pytest.raises(simlie.NotInGroupError) as info:
        strict_call(lambda: simlie.log(a, tol=-0.0))
    assert "tol=0)" in str(info.value) and "tol=-0" not in str(info.value)


# --- log_branch's axis and precision note -------------------------------------------------


@pytest.mark.parametrize(
    "axis", [[1e308, 1e308, 0.0], [5e-324, 0.0, 0.0], [1e-320, -1e-320, 0.0], [0.0, 0.0, 1e200]]
)
def test_log_branch_axis_of_extreme_length(axis: list[float]) -> None:
    """The axis is normalised without its squared norm over- or underflowing (R = I,
    scale 2: the axis is the one given)."""
    x = strict_call(lambda: simlie.log_branch(np.diag([2.0, 2.0, 2.0, 1.0]), 1, axis=axis))
    w = np.array([x[2, 1], x[0, 2], x[1, 0]])
    a = np.array(axis)
    want = 2 * np.pi * (a / np.max(np.abs(a))) / np.linalg.norm(a / np.max(np.abs(a)))
    assert np.allclose(w, want, rtol=4e-16, atol=0)


def test_log_branch_float16_blames_precision() -> None:
    a = simlie.exp(_sim3([1, 2, 3, 0.1, 0.2, 0.3, 0.4])).astype(np.float16)
    with pytest.raises(simlie.NotInGroupError, match=r"float16.*precision is the likely cause"):
        strict_call(lambda: simlie.log_branch(a, 1))


# --- log-scales where psi's closed form would overflow -----------------------------------


def _log_cases(lam: float) -> dict[str, tuple[object, np.ndarray, np.ndarray]]:
    """(function, A, the exact u) for SIM(3), SIM(2), SIM(5) and log_branch at log-scale
    lam, rotation angle 1 (where e^z has |Re| ~ |Im|), u = (1, 2, ...)."""
    x3 = _sim3([1, 2, 3, 0, 0, 1.0, lam])
    x2 = np.array([[lam, -1.0, 1.0], [1.0, lam, 2.0], [0, 0, 0]])
    x5 = np.zeros((6, 6))
    x5[:5, :5] = lam * np.eye(5)
    x5[0, 1], x5[1, 0] = -1.0, 1.0
    x5[:5, 5] = [1, 2, 3, 4, 5]
    return {
        "log": (simlie.log, simlie.exp(x3), x3[:3, 3]),
        "sim3.log": (simlie.sim3.log, simlie.exp(x3), x3[:3, 3]),
        "simn.log n=2": (simn.log, simn.exp(x2), x2[:2, 2]),
        "simn.log n=5": (simn.log, simn.exp(x5), x5[:5, 5]),
        "log_branch k=0": (lambda a: simlie.log_branch(a, 0), simlie.exp(x3), x3[:3, 3]),
    }


@pytest.mark.parametrize("fname", sorted(_log_cases(0.0)))
@pytest.mark.parametrize("lam", PSI_SIDES)
def test_log_on_both_sides_of_the_psi_switch_is_accurate(fname: str, lam: float) -> None:
    """Before: u = (0, 0, 3) for (1, 2, 3) at lam = 709.7, silently; then a refusal beyond
    lam = 709.436 (alpha > 2^1023.5), where the result is representable."""
    fn, a, u = _log_cases(lam)[fname]
    got = strict_call(fn, np.stack([np.eye(a.shape[-1]), a]))[1]
    n = a.shape[-1] - 1
    # rtol: half an ulp of lam (1e-13 here) amplified by V^-1 ~ e^-lam (docs' accuracy page).
    assert np.allclose(got[:n, n], u, rtol=1e-12, atol=0), got[:n, n]


def test_c_backend_log_on_both_sides_of_the_psi_switch_is_accurate() -> None:
    """The C kernel returned the same wrong u = (0, 0, 3) at lam = 709.7."""
    from simlie import backend

    try:
        backend.set_backend("c")
    except backend.BackendUnavailableError:
        pytest.skip("no C compiler")
    try:
        for lam in PSI_SIDES:
            fn, a, u = _log_cases(lam)["log"]
            got = strict_call(fn, np.stack([np.eye(4), a]))[1]
            assert np.allclose(got[:3, 3], u, rtol=1e-12, atol=0), (lam, got[:3, 3])
    finally:
        backend.set_backend("numpy")


def _psi_mp(lam: float, theta: float) -> mp.mpc:
    with mp.workdps(40):
        z = mp.mpc(lam, theta)
        return z / mp.expm1(z)


def test_v_inverse_beyond_the_psi_switch_is_computed_not_singular() -> None:
    """Before: zeros at lam = 709.7 (exact entries ~1e-306), and 'singular (lam = 0 ...)'
    for lam = 710 or -1e300, where V is invertible (Prop. 5.1); then an overflow error
    beyond lam = 709.436.  Now the value on both sides of psi's switch and beyond (below
    it, lam = -1e300 or lam = 0 at a huge angle, the value as before)."""
    axis = np.array([0.0, 0.0, 1.0])
    for lam in (*PSI_SIDES, 710.0, 712.0):
        got = strict_call(simlie.v_inverse, axis, lam)
        # V^-1 = psi(lam) e3 e3^T + Re psi(z) (I - e3 e3^T) + Im psi(z) hat(e3), angle 1.
        pz, pl = _psi_mp(lam, 1.0), _psi_mp(lam, 0.0)
        want = np.array(
            [
                [float(pz.real), -float(pz.imag), 0.0],
                [float(pz.imag), float(pz.real), 0.0],
                [0.0, 0.0, float(pl.real)],
            ]
        )
        # Normwise within 4 ulps where the entries are normal floats (lam <= ~715).
        assert np.abs(got - want).max() <= 4 * 2.0**-52 * np.abs(want).max(), lam
    # At lam = 800 psi ~ 800 e^-800 is below the smallest subnormal: V^-1 rounds to 0.
    assert np.array_equal(strict_call(simlie.v_inverse, axis, 800.0), np.zeros((3, 3)))
    # At lam = -1e300, psi(z) ~ -z: V^-1 ~ 1e300 is representable and returned.
    got = strict_call(simlie.v_inverse, [0.0, 0.0, 1.0], -1e300)
    assert got[0, 0] == 1e300 and got[0, 1] == 1.0
    # With the angle reduced exactly, lam = 0 and theta = 1.4e300 is not singular: V^-1
    # (entries ~5e299) against the closed form of V inverted at 340 digits.
    w = [1e300, 1e300, 0.0]
    with mp.workdps(340):
        x, y, z3 = (mp.mpf(c) for c in w)
        th = mp.sqrt(x * x + y * y + z3 * z3)
        om = mp.matrix([[0, -z3, y], [z3, 0, -x], [-y, x, 0]])
        v = mp.eye(3) + (1 - mp.cos(th)) / th**2 * om + (th - mp.sin(th)) / th**3 * (om * om)
        vi = v**-1
        ref = np.array([[float(vi[i, j]) for j in range(3)] for i in range(3)])
    got = strict_call(simlie.v_inverse, w, 0.0)
    assert np.abs(got - ref).max() <= 4 * 2.0**-52 * np.abs(ref).max()


def _phi_mp(lam: float, theta: float) -> mp.mpc:
    with mp.workdps(40):
        z = mp.mpc(lam, theta)
        return mp.expm1(z) / z


@pytest.mark.parametrize("name", ["phi", "psi", "phi_reduced", "psi_reduced"])
@pytest.mark.parametrize("theta", [0.0, 1e-3, 1.0, 3.0, 17.0])
def test_phi_psi_kernels_on_both_sides_of_the_large_switch(name: str, theta: float) -> None:
    """The generated phi, psi (and their reduced forms, e^z taken at zr = z - 2 pi k i)
    within 4 ulps (complex, normwise) of 40-digit values on both sides of LARGE_RE_SWITCH,
    up to lam = ln(max) (psi) and to where phi overflows (phi ~ e^lam / |z|)."""
    from simlie._generated import sim3 as k

    lams = [*PSI_SIDES, LOG_MAX]
    if name.startswith("phi"):
        lams += [712.0, 716.0]
    lam = np.array(lams)
    rho = theta - 2 * math.pi * round(theta / (2 * math.pi))
    z = lam + 1j * theta if theta else lam
    zr = lam + 1j * rho if theta else lam
    fn = getattr(k, name)
    got = strict_call(fn, z, zr) if name.endswith("reduced") else strict_call(fn, z)
    for lv, g in zip(lams, got, strict=True):
        with mp.workdps(40):
            zz = mp.mpc(lv, theta)
            # The reduced forms take e^z at zr: their reference is f with e^zr.
            em1 = mp.expm1(mp.mpc(lv, rho)) if name.endswith("reduced") else mp.expm1(zz)
            want = zz / em1 if name.startswith("psi") else em1 / zz
            err = abs(mp.mpc(complex(g)) - want) / abs(want)
        assert err <= 4 * 2.0**-52, (name, lv, theta, float(err))


def test_v_matrix_computed_until_v_overflows() -> None:
    """Before: refused from lam ~709.8 (e^z overflows inside phi) although V ~ e^lam/|z|
    fits until lam ~716.35 at small angles; now V is computed there, and beyond it
    ResultOverflowError."""
    axis = np.array([0.0, 0.0, 0.5])
    for lam in (709.79, 712.0, 716.0, 716.3):
        got = strict_call(simlie.v_matrix, axis, lam)
        pz, pl = _phi_mp(lam, 0.5), _phi_mp(lam, 0.0)
        want = np.array(
            [
                [float(pz.real), -float(pz.imag), 0.0],
                [float(pz.imag), float(pz.real), 0.0],
                [0.0, 0.0, float(pl.real)],
            ]
        )
        assert np.abs(got - want).max() <= 4 * 2.0**-52 * np.abs(want).max(), lam
    with pytest.raises(simlie.ResultOverflowError, match=r"batch element \(1,\)"):
        strict_call(simlie.v_matrix, [axis, axis], [0.0, 716.4])


# --- entries near the largest float ------------------------------------------------------


def test_vee_of_entries_near_the_largest_float_is_exact() -> None:
    """(X[2, 1] - X[1, 2]) / 2 overflowed (RuntimeWarning, then inf) for |w| > 0.9e308."""
    xi = np.array([1e308, -1.7e308, 0.0, 1e308, -1.7e308, 1.5e308, 1.7e308])
    assert np.array_equal(strict_call(simlie.vee, simlie.hat(xi)), xi)
    tiny = np.array([5e-324, 0.0, 0.0, 5e-324, -5e-324, 1e-323, 5e-324])
    assert np.array_equal(strict_call(simlie.vee, simlie.hat(tiny)), tiny)


@pytest.mark.parametrize("n", [2, 4])
def test_simn_skew_part_of_huge_entries_is_exact(n: int) -> None:
    x = np.zeros((n + 1, n + 1))
    x[0, 1], x[1, 0] = -1.7e308, 1.7e308
    got = strict_call(simn.exp, x)  # a rotation by 1.7e308 (angle reduction: elsewhere)
    c = math.cos(1.7e308)
    assert math.isclose(got[0, 0], c, rel_tol=1e-12), (got[0, 0], c)
    cond = strict_call(lambda: simn.v_condition(x[:n, :n], 0.0))
    # n = 2: V is conformal; n = 4: phi(0) = 1 against |phi(i theta)| <= 2 / theta.
    assert cond == 1.0 if n == 2 else cond >= 1.7e308 / 2, cond
    assert not strict_call(lambda: simn.is_v_invertible(x[:n, :n], 0.0))


@pytest.mark.parametrize("fname", ["vee", "exp", "simn.exp n=4"])
def test_diagonal_of_opposite_huge_entries_is_refused_without_warning(fname: str) -> None:
    """diag(1e308, -1e308, 1e308): the differences overflow; the verdict stays 'not in
    the algebra', and with a huge tol lam is the mean, not -inf."""
    n = 4 if fname == "simn.exp n=4" else 3
    x = np.zeros((n + 1, n + 1))
    x[:n, :n] = np.diag([1e308, -1e308] + [1e308] * (n - 2))
    fn = {"vee": simlie.vee, "exp": simlie.exp, "simn.exp n=4": simn.exp}[fname]
    with pytest.raises(simlie.NotInAlgebraError):
        strict_call(fn, x)
    if fname == "vee":
        lam = strict_call(lambda: simlie.vee(x, tol=1e300))[6]
        assert math.isclose(lam, 1e308 / 3, rel_tol=1e-15), lam


def test_v_eigenvalues_that_overflow_raise() -> None:
    """Before: inf+nanj eigenvalues and a NaN condition number at lam = 800."""
    om = np.array([[0.0, -1.0], [1.0, 0.0]])
    with pytest.raises(simlie.ResultOverflowError, match=r"batch element \(1,\)"):
        strict_call(lambda: simn.v_eigenvalues(om, [0.0, 800.0]))
    # The condition number is a ratio in which e^lam cancels: finite (test_simn).
    assert np.isfinite(strict_call(lambda: simn.v_condition(om, [0.0, 800.0]))).all()
    with pytest.raises(simlie.ResultOverflowError):
        strict_call(lambda: simn.v_eigenvalues(np.zeros((5, 5)), 1e300))
    # Just representable: phi(709.78) = (e^709.78 - 1) / 709.78 ~ 2.5e305.
    eig = strict_call(lambda: simn.v_eigenvalues(om, 709.78))
    assert np.isfinite(eig).all() and abs(eig[0]) > 2e305


# --- a tol that admits far-from-orthogonal blocks ----------------------------------------


@pytest.mark.parametrize("n", [3, 4, 5])
@pytest.mark.parametrize(
    ("shear", "diag"), [(5.0, 0.2), (1e8, 1.0), (1.0, 1e-12)], ids=["shear", "huge", "thin"]
)
def test_log_with_a_huge_tol_uses_the_converged_polar_factor(
    n: int, shear: float, diag: float
) -> None:
    """The Newton step count came from a first-order model of the defect, valid below 1:
    defect = 2 divided by zero, larger ones gave 2 steps (RuntimeWarning in log1p for
    n = 3, a NaN scale reported as 'lam > 709.4' for n >= 4).  The result must be the log
    of the nearest similarity s R (R the polar factor, s = tr(R^T M) / n)."""
    from scipy.linalg import polar

    a = np.eye(n + 1)
    a[0, 1], a[1, 1] = shear, diag
    a[:n, n] = 1.0
    x = strict_call(lambda: simn.log(a, tol=1e300))
    r, _ = polar(a[:n, :n])
    s = np.trace(r.T @ a[:n, :n]) / n
    e = simn.exp(x)
    assert np.allclose(e[:n, :n], s * r, rtol=0, atol=8e-16 * s * n), e[:n, :n] - s * r
    assert np.allclose(e[:n, n], a[:n, n], rtol=1e-9, atol=0)


def test_polar_step_count_at_defect_two_does_not_divide_by_zero() -> None:
    from simlie._rotation import polar_iterations

    assert polar_iterations(2.0) is None and polar_iterations(1.0) is None
    assert isinstance(polar_iterations(0.999), int)
