"""The standalone C99 kernel (``src/simlie/_generated/c``), compiled and called via ctypes.

The committed ``simlie_sim3.c`` is compiled with the system C compiler (``$CC``, else cc,
gcc or clang; the tests skip, saying so, when there is none) with the documented flags and
warnings as errors.  It is held to the bounds of the NumPy tests, against the same mpmath
references and in the same regimes: 4 * 2^-52 normwise for exp, log, V and V^-1 (+
UNDERFLOW for subnormal entries), log's branch-flip window near theta = pi as in
``test_log.py``.  It runs the NumPy path's algorithm, but not bit for bit: NumPy's exp,
expm1, log1p, arctan2, complex abs and complex products (SIMD code, fused multiply-adds)
differ from the C library's in the last bit, so C and NumPy are compared against the bound
their accuracy implies (both within 4 ulps of one reference: 8 ulps apart), and the
difference is recorded in the error table.
"""

from __future__ import annotations

import ctypes
import math
import os
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mpmath as mp
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from reference import (
    EPS,
    UNDERFLOW,
    check_close,
    describe_algebra,
    describe_group,
    record_error,
    ref_exp_mp,
    ref_log_details,
    ref_v_inverse_mp,
    ref_v_matrix_mp,
    rel_err,
    strict_call,
    to_mp,
)
from strategies import (
    ALGEBRA_REGIMES,
    angle_switch,
    group_matrix,
    hat_np,
    sim3_algebra,
    sim3_group,
    sim3_tangent,
)
from test_exp import EDGE_TANGENTS, switch_point_tangent
from test_hat_v import V_INVERSE_REGIMES, v_inverse_allowance
from test_log import (
    FORWARD_REGIMES,
    LOG_EDGE_CASES,
    NEAR_PI_REGIMES,
    _assert_log_structure,
    _omega,
    check_near_pi,
)

import simlie
from simlie import cli
from simlie.errors import (
    NonFiniteError,
    NotInAlgebraError,
    NotInGroupError,
    ResultOverflowError,
    SingularVError,
)

ROOT = Path(__file__).resolve().parent.parent
C_DIR = ROOT / "src" / "simlie" / "_generated" / "c"
WARNINGS = ("-Wall", "-Wextra", "-Wpedantic", "-Werror")
CFLAGS = ("-std=c99", "-O2", "-ffp-contract=off", *WARNINGS)
BOUND = 4 * EPS
TOL = simlie.DEFAULT_TOL
# Both within 4 ulps (+ UNDERFLOW) of the same reference.
AGREEMENT_ULPS = 8

OK, NONFINITE, NOT_IN_ALGEBRA, NOT_IN_GROUP, OVERFLOW, SINGULAR_V, SINGULAR_SYSTEM = range(7)
ANGLE_RANGE = 7
#: The Python exception of each status code.
EXCEPTION_OF = {
    NONFINITE: NonFiniteError,
    NOT_IN_ALGEBRA: NotInAlgebraError,
    NOT_IN_GROUP: NotInGroupError,
    OVERFLOW: ResultOverflowError,
    SINGULAR_V: SingularVError,
}

_P = ctypes.POINTER(ctypes.c_double)
_SIZE = ctypes.c_size_t


def _compiler(names: tuple[str, ...]) -> str | None:
    env = os.environ.get("CC")
    if env and shutil.which(env):
        return shutil.which(env)
    return next((path for name in names if (path := shutil.which(name))), None)


def _compile(args: list[str]) -> None:
    proc = subprocess.run(args, capture_output=True, text=True, check=False)
    assert proc.returncode == 0, f"{' '.join(args)}\n{proc.stdout}{proc.stderr}"


def _ptr(a: np.ndarray) -> Any:
    return a.ctypes.data_as(_P)


@dataclass
class CKernel:
    """The compiled library, with NumPy-shaped wrappers: each returns (status,
    bad_index, output); outputs not written by the C code are NaN."""

    lib: ctypes.CDLL
    path: Path

    def __post_init__(self) -> None:
        lib = self.lib
        for name in ("exp", "log"):
            fn = getattr(lib, f"simlie_sim3_{name}_batch")
            fn.argtypes = [_SIZE, _P, _P, ctypes.c_double, ctypes.POINTER(_SIZE)]
            fn.restype = ctypes.c_int
            one = getattr(lib, f"simlie_sim3_{name}")
            one.argtypes, one.restype = [_P, _P, ctypes.c_double], ctypes.c_int
        for name in ("v", "v_inv"):
            fn = getattr(lib, f"simlie_sim3_{name}_batch")
            fn.argtypes, fn.restype = [_SIZE, _P, _P, _P, ctypes.POINTER(_SIZE)], ctypes.c_int
        lib.simlie_sim3_exp_xi.argtypes, lib.simlie_sim3_exp_xi.restype = [_P, _P], ctypes.c_int
        lib.simlie_sim3_log_xi.argtypes = [_P, _P, ctypes.c_double]
        lib.simlie_sim3_log_xi.restype = ctypes.c_int
        factor, solve = lib.simlie_block_tridiagonal_factor, lib.simlie_block_tridiagonal_solve
        factor.argtypes = [_SIZE, ctypes.c_int, _P, _P, _P, _P, ctypes.POINTER(_SIZE)]
        factor.restype = ctypes.c_int
        solve.argtypes, solve.restype = [_SIZE, ctypes.c_int, _P, _SIZE, _P], None
        lib.simlie_status_name.argtypes, lib.simlie_status_name.restype = (
            [ctypes.c_int],
            ctypes.c_char_p,
        )

    def _matrix_batch(self, name: str, x: Any, tol: float) -> tuple[int, int, np.ndarray]:
        arr = np.ascontiguousarray(x, dtype=np.float64)
        out = np.full(arr.shape, np.nan)
        bad = _SIZE(0)
        n = arr.size // 16
        fn = getattr(self.lib, f"simlie_sim3_{name}_batch")
        status = fn(n, _ptr(arr), _ptr(out), tol, ctypes.byref(bad))
        return status, bad.value, out

    def exp(self, x: Any, tol: float = TOL) -> tuple[int, int, np.ndarray]:
        return self._matrix_batch("exp", x, tol)

    def log(self, a: Any, tol: float = TOL) -> tuple[int, int, np.ndarray]:
        return self._matrix_batch("log", a, tol)

    def _v_batch(self, name: str, omega: Any, lam: Any) -> tuple[int, int, np.ndarray]:
        w = np.ascontiguousarray(omega, dtype=np.float64)
        lm = np.ascontiguousarray(np.broadcast_to(lam, w.shape[:-1]), dtype=np.float64)
        out = np.full((*w.shape[:-1], 3, 3), np.nan)
        bad = _SIZE(0)
        fn = getattr(self.lib, f"simlie_sim3_{name}_batch")
        status = fn(lm.size, _ptr(w), _ptr(lm), _ptr(out), ctypes.byref(bad))
        return status, bad.value, out

    def v(self, omega: Any, lam: Any) -> tuple[int, int, np.ndarray]:
        return self._v_batch("v", omega, lam)

    def v_inv(self, omega: Any, lam: Any) -> tuple[int, int, np.ndarray]:
        return self._v_batch("v_inv", omega, lam)


def ok(result: tuple[int, int, np.ndarray]) -> np.ndarray:
    status, bad, out = result
    assert status == OK, f"status {status} at element {bad}"
    return out


@pytest.fixture(scope="session")
def clib(tmp_path_factory: pytest.TempPathFactory) -> CKernel:
    cc = _compiler(("cc", "gcc", "clang"))
    if cc is None:
        pytest.skip("no C compiler ($CC, cc, gcc, clang) on PATH: the C99 target is untested")
    lib = tmp_path_factory.mktemp("c_target") / "libsimlie_sim3.so"
    src = C_DIR / "simlie_sim3.c"
    _compile([cc, *CFLAGS, "-fPIC", "-shared", str(src), "-o", str(lib), "-lm"])
    return CKernel(ctypes.CDLL(str(lib)), lib)


def _agreement(quantity: str, regime: str, c_out: np.ndarray, np_out: np.ndarray) -> None:
    """C and NumPy within AGREEMENT_ULPS normwise of each other (measured, recorded)."""
    ok_, diff = check_close(c_out, to_mp(np_out), ulps=AGREEMENT_ULPS)
    record_error(f"C vs NumPy {quantity}", regime, diff)
    assert ok_, f"{quantity}, {regime}: C and NumPy differ by {diff / EPS:.3g} ulps"


# ---------------------------------------------------------------------------
# accuracy, regime by regime


def _reduced_in_c(omega: np.ndarray) -> bool:
    """Whether the C kernel reduces this angle itself: theta = fl(|omega|) <= its limit
    (SIMLIE_ANGLE_DD_LIMIT; above it returns SIMLIE_E_ANGLE_RANGE)."""
    with mp.workdps(40):
        theta = float(mp.sqrt(mp.fsum(mp.mpf(float(v)) ** 2 for v in omega)))
    return theta <= angle_switch()


@given(data=st.data())
def test_c_huge_theta_status(clib: CKernel, data: st.DataObject) -> None:
    """huge_theta, element by element: up to SIMLIE_ANGLE_DD_LIMIT the C kernel meets the
    4-ulp bound (exp and V; V^-1 with the reduced angle's sensitivity), above it returns
    SIMLIE_E_ANGLE_RANGE for exp, V and V^-1 and writes nothing; the Python C backend then
    hands the batch to NumPy, which is accurate there (test_exp, test_hat_v)."""
    xi = data.draw(sim3_tangent("huge_theta", shape=()), label="xi")
    omega, lam = xi[3:6], xi[6]
    results = {
        "exp": clib.exp(hat_np(xi)),
        "v": clib.v(omega, lam),
        "v_inv": clib.v_inv(omega, lam),
    }
    if not _reduced_in_c(omega):
        for name, (status, _, out) in results.items():
            assert status == ANGLE_RANGE, f"C {name}: status {status} above the angle limit"
            assert np.isnan(out).all()
        assert clib.lib.simlie_status_name(ANGLE_RANGE) == b"SIMLIE_E_ANGLE_RANGE"
        return
    good, err = check_close(ok(results["exp"]), ref_exp_mp(hat_np(xi)))
    record_error("C exp normwise", "huge_theta", err)
    assert good, f"C exp, huge_theta: {err / EPS:.3g} ulps; {describe_algebra(hat_np(xi))}"
    good, err = check_close(ok(results["v"]), ref_v_matrix_mp(omega, lam))
    record_error("C v_matrix", "huge_theta", err)
    assert good, f"C V, huge_theta: {err / EPS:.3g} ulps; omega={omega!r}, lam={lam!r}"
    ref = ref_v_inverse_mp(omega, lam)
    if results["v_inv"][0] == SINGULAR_V:  # V^-1 overflows
        assert max(abs(v) for v in ref) > 1.7976931348623157e308
        return
    err = rel_err(ok(results["v_inv"]), ref)
    record_error("C v_inverse", "huge_theta", err)
    assert err <= v_inverse_allowance(omega, float(lam)), f"C V^-1: {err / EPS:.3g} ulps"


@pytest.mark.parametrize("theta", ["below", "at", "above"])
def test_c_angle_limit_both_sides(clib: CKernel, theta: str) -> None:
    """At and one float below SIMLIE_ANGLE_DD_LIMIT the C kernel reduces (accurately),
    one float above it returns SIMLIE_E_ANGLE_RANGE; simlie.exp on the C backend gives
    the accurate NumPy result on both sides."""
    limit = angle_switch()
    value = {
        "below": math.nextafter(limit, 0),
        "at": limit,
        "above": math.nextafter(limit, 4 * limit),
    }
    xi = np.array([1.0, -0.5, 2.0, 0.0, value[theta], 0.0, 0.25])
    status, _, e = clib.exp(hat_np(xi))
    ref = ref_exp_mp(hat_np(xi))
    if theta == "above":
        assert status == ANGLE_RANGE
    else:
        good, err = check_close(ok((status, 0, e)), ref)
        assert good, f"C exp at the limit ({theta}): {err / EPS:.3g} ulps"
    previous = simlie.backend.get_backend()
    try:
        simlie.backend.set_backend("c")
        good, err = check_close(strict_call(simlie.exp, hat_np(xi)), ref)
    finally:
        simlie.backend.set_backend(previous)
    assert good, f"simlie.exp (C backend) at the limit ({theta}): {err / EPS:.3g} ulps"


@pytest.mark.parametrize("regime", [r for r in ALGEBRA_REGIMES if r != "huge_theta"])
@given(data=st.data())
def test_c_exp_accuracy(clib: CKernel, regime: str, data: st.DataObject) -> None:
    x = data.draw(sim3_algebra(regime), label="X")
    e = ok(clib.exp(x))
    numpy_e = simlie.exp(x)
    for idx in np.ndindex(x.shape[:-2]):
        good, err = check_close(e[idx], ref_exp_mp(x[idx]))
        record_error("C exp normwise", regime, err)
        assert good, f"C exp, {regime}: {err / EPS:.3g} ulps; {describe_algebra(x[idx])}"
        assert np.array_equal(e[idx][3], [0.0, 0.0, 0.0, 1.0])
        _agreement("exp", regime, e[idx], numpy_e[idx])


@pytest.mark.parametrize("regime", FORWARD_REGIMES)
@given(data=st.data())
def test_c_log_accuracy(clib: CKernel, regime: str, data: st.DataObject) -> None:
    # One element per example (log's reference is the costly one; batches: below).
    a = data.draw(sim3_group(regime, shape=()), label="A")
    lg = ok(clib.log(a))
    for idx in np.ndindex(a.shape[:-2]):
        _assert_log_structure(lg[idx], f"C log, {regime} element {idx}")
        good, err = check_close(lg[idx], ref_log_details(a[idx]).L)
        record_error("C log normwise", regime, err)
        assert good, f"C log, {regime}: {err / EPS:.3g} ulps; {describe_group(a[idx])}"
        # NumPy takes the Newton step count from the batch's worst element, C from each
        # element's own defect: compare with NumPy on the element alone.
        _agreement("log", regime, lg[idx], simlie.log(a[idx]))


@pytest.mark.parametrize("regime", NEAR_PI_REGIMES)
@given(data=st.data())
def test_c_log_near_pi(clib: CKernel, regime: str, data: st.DataObject) -> None:
    """As ``test_log.test_log_near_pi``: the 4-ulp bound outside the flip window; inside
    it either that bound or the other branch with the derived backward-error bound."""
    a = data.draw(sim3_group(regime, shape=()), label="A")
    check_near_pi(ok(clib.log(a)), a, regime, "C log")


def _v_parts(xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.array(xi[..., 3:6]), np.array(xi[..., 6])


@pytest.mark.parametrize("regime", [r for r in ALGEBRA_REGIMES if r != "huge_theta"])
@given(data=st.data())
def test_c_v_accuracy(clib: CKernel, regime: str, data: st.DataObject) -> None:
    omega, lam = _v_parts(data.draw(sim3_tangent(regime), label="xi"))
    v = ok(clib.v(omega, lam))
    numpy_v = simlie.v_matrix(omega, lam)
    for idx in np.ndindex(lam.shape):
        good, err = check_close(v[idx], ref_v_matrix_mp(omega[idx], lam[idx]))
        record_error("C v_matrix", regime, err)
        assert good, f"C V, {regime}: {err / EPS:.3g} ulps; omega={omega[idx]!r}, lam={lam[idx]!r}"
        _agreement("v_matrix", regime, v[idx], numpy_v[idx])


@pytest.mark.parametrize("regime", V_INVERSE_REGIMES)
@given(data=st.data())
def test_c_v_inverse_accuracy(clib: CKernel, regime: str, data: st.DataObject) -> None:
    omega, lam = _v_parts(data.draw(sim3_tangent(regime, max_theta=math.pi), label="xi"))
    w = ok(clib.v_inv(omega, lam))
    numpy_w = simlie.v_inverse(omega, lam)
    for idx in np.ndindex(lam.shape):
        good, err = check_close(w[idx], ref_v_inverse_mp(omega[idx], lam[idx]))
        record_error("C v_inverse", regime, err)
        assert good, f"C V^-1, {regime}: {err / EPS:.3g} ulps; omega={omega[idx]!r}"
        _agreement("v_inverse", regime, w[idx], numpy_w[idx])


@pytest.mark.parametrize("name", ["PHI_SERIES_RADIUS", "PSI_SERIES_RADIUS"])
@pytest.mark.parametrize("k", [-2, -1, 0, 1, 2])
@pytest.mark.parametrize("direction", ["lam+", "lam-", "theta", "diag"])
def test_c_at_switch_points(clib: CKernel, name: str, k: int, direction: str) -> None:
    """exp, V and V^-1 on both sides of each series switch (as test_exp/test_hat_v)."""
    xi = switch_point_tangent(name, k, direction)
    x = hat_np(xi)
    omega, lam = _v_parts(xi)
    where = f"{name} {k:+d} ulps {direction}"
    for what, got, ref in (
        ("exp", ok(clib.exp(x)), ref_exp_mp(x)),
        ("v_matrix", ok(clib.v(omega, lam)), ref_v_matrix_mp(omega, lam)),
        ("v_inverse", ok(clib.v_inv(omega, lam)), ref_v_inverse_mp(omega, lam)),
    ):
        good, err = check_close(got, ref)
        record_error(f"C {what}", f"switch {name[:3]}", err)
        assert good, f"C {what} at {where}: {err / EPS:.3g} ulps"


@pytest.mark.parametrize("name", list(EDGE_TANGENTS))
def test_c_exp_edge_cases(clib: CKernel, name: str) -> None:
    x = hat_np(np.array(EDGE_TANGENTS[name]))
    good, err = check_close(ok(clib.exp(x)), ref_exp_mp(x))
    assert good, f"C exp, {name}: {err / EPS:.3g} ulps"


@pytest.mark.parametrize("name", list(LOG_EDGE_CASES))
def test_c_log_edge_cases(clib: CKernel, name: str) -> None:
    theta, axis, lam, w = LOG_EDGE_CASES[name]
    a = group_matrix(math.cos(theta / 2), tuple(math.sin(theta / 2) * c for c in axis), lam, w)
    lg = ok(clib.log(a))
    _assert_log_structure(lg, name)
    good, err = check_close(lg, ref_log_details(a).L)
    assert good, f"C log, {name}: {err / EPS:.3g} ulps"


@given(data=st.data())
def test_c_log_exact_pi(clib: CKernel, data: st.DataObject) -> None:
    """Half-turns: either axis sign is a principal log; the reference takes C's."""
    a = data.draw(sim3_group("exact_pi", shape=()), label="A")
    lg = ok(clib.log(a))
    _assert_log_structure(lg, "C log, exact_pi")
    good, err = check_close(lg, ref_log_details(a, axis_hint=_omega(lg)).L)
    record_error("C log normwise", "exact_pi", err)
    assert good, f"C log, exact_pi: {err / EPS:.3g} ulps; A = {a.tolist()!r}"


def test_c_matches_numpy_on_a_large_sample(clib: CKernel) -> None:
    """10^4 elements of every kind (no reference needed): C within AGREEMENT_ULPS of
    NumPy, normwise per element; the largest difference is recorded."""
    rng = np.random.default_rng(20240607)
    n = 10_000
    xi = rng.normal(size=(n, 7))
    xi[:, 3:6] *= rng.choice([0.0, 1e-300, 1e-9, 1e-3, 0.5, 1.2, 3.0, 10.0, 40.0], size=(n, 1))
    xi[:, 6] *= rng.choice([0.0, 1e-300, 1e-9, 0.1, 1.0, 10.0, 100.0], size=n)
    x = hat_np(xi)
    pairs = {"exp": (ok(clib.exp(x)), simlie.exp(x))}
    omega, lam = _v_parts(xi)
    pairs["v_matrix"] = (ok(clib.v(omega, lam)), simlie.v_matrix(omega, lam))
    small = np.hypot(np.linalg.norm(omega, axis=-1), lam) < 3.0  # V^-1 and log: theta < pi
    pairs["v_inverse"] = (
        ok(clib.v_inv(omega[small], lam[small])),
        simlie.v_inverse(omega[small], lam[small]),
    )
    a = pairs["exp"][1][small]
    pairs["log"] = (ok(clib.log(a)), simlie.log(a))
    for what, (c_out, np_out) in pairs.items():
        axes = (-2, -1)
        diff = np.sqrt(((c_out - np_out) ** 2).sum(axis=axes))
        size = np.sqrt((np_out**2).sum(axis=axes))
        worst = float(np.max(np.maximum(diff - 2 * UNDERFLOW, 0.0) / size))
        record_error(f"C vs NumPy {what}", "random 1e4", worst)
        assert worst <= AGREEMENT_ULPS * EPS, f"{what}: C vs NumPy {worst / EPS:.3g} ulps"


# ---------------------------------------------------------------------------
# status codes and batches


def _reflection() -> np.ndarray:
    a = np.eye(4)
    a[0, 0] = -1.0
    return a


def _shear() -> np.ndarray:
    a = np.eye(4)
    a[0, 1] = 1e-3
    return a


def _with(entries: dict[tuple[int, int], float], base: np.ndarray | None = None) -> np.ndarray:
    a = np.eye(4) if base is None else base.copy()
    for key, value in entries.items():
        a[key] = value
    return a


ZERO = np.zeros((4, 4))
#: name -> (C function, argument, NumPy function, status code)
BAD_INPUTS: dict[str, tuple[str, Any, Any, int]] = {
    "exp NaN": ("exp", _with({(0, 3): math.nan}, ZERO), simlie.exp, NONFINITE),
    "exp inf": ("exp", _with({(1, 2): math.inf}, ZERO), simlie.exp, NONFINITE),
    "exp bottom row": ("exp", _with({(3, 3): 1.0}, ZERO), simlie.exp, NOT_IN_ALGEBRA),
    "exp symmetric part": ("exp", _with({(0, 1): 1.0}, ZERO), simlie.exp, NOT_IN_ALGEBRA),
    # Within tol of max|X| (the translation 1e9), 1e3 times tol beyond the block's scale:
    # the tolerance is relative to the 3x3 block, as in simlie.exp.
    "exp symmetric part, large translation": (
        "exp",
        _with({(0, 0): 1.0, (1, 1): 1.0, (2, 2): 1.0, (0, 1): 1e-3, (0, 3): 1e9}, ZERO),
        simlie.exp,
        NOT_IN_ALGEBRA,
    ),
    "exp bottom row, large translation": (
        "exp",
        _with({(0, 0): 1.0, (1, 1): 1.0, (2, 2): 1.0, (3, 1): 1e-3, (1, 3): 1e9}, ZERO),
        simlie.exp,
        NOT_IN_ALGEBRA,
    ),
    "exp unequal diagonal": (
        "exp",
        _with({(0, 0): 1.0, (1, 1): 2.0}, ZERO),
        simlie.exp,
        NOT_IN_ALGEBRA,
    ),
    "exp e^lam overflows": ("exp", 710.0 * _with({(3, 3): 0.0}), simlie.exp, OVERFLOW),
    "exp e^lam underflows": ("exp", -746.0 * _with({(3, 3): 0.0}), simlie.exp, OVERFLOW),
    "exp V u overflows": (
        "exp",
        hat_np(np.array([1e308, 1e308, 0.0, 0.0, 0.0, 0.0, 5.0])),
        simlie.exp,
        OVERFLOW,
    ),
    "log NaN": ("log", _with({(2, 3): math.nan}), simlie.log, NONFINITE),
    "log -inf": ("log", _with({(0, 0): -math.inf}), simlie.log, NONFINITE),
    "log bottom row": ("log", _with({(3, 0): 0.5}), simlie.log, NOT_IN_GROUP),
    "log zero block": (
        "log",
        _with({(0, 0): 0.0, (1, 1): 0.0, (2, 2): 0.0}),
        simlie.log,
        NOT_IN_GROUP,
    ),
    "log reflection": ("log", _reflection(), simlie.log, NOT_IN_GROUP),
    "log singular": ("log", _with({(2, 2): 0.0}), simlie.log, NOT_IN_GROUP),
    "log shear": ("log", _shear(), simlie.log, NOT_IN_GROUP),
    "log anisotropic": ("log", _with({(1, 1): 2.0}), simlie.log, NOT_IN_GROUP),
    "log u overflows": (
        "log",
        _with({(0, 0): 1e-300, (1, 1): 1e-300, (2, 2): 1e-300, (0, 3): 1e308}),
        simlie.log,
        OVERFLOW,
    ),
    "v NaN": ("v", (np.array([0.0, math.nan, 0.0]), 0.0), simlie.v_matrix, NONFINITE),
    "v overflows": ("v", (np.array([0.0, 0.0, 1.0]), 800.0), simlie.v_matrix, OVERFLOW),
    "v_inv inf": ("v_inv", (np.zeros(3), math.inf), simlie.v_inverse, NONFINITE),
    # V^-1 not finite (SingularVError) is out of the C kernel's reach: within its angle
    # range |w| mod 2 pi is never small enough (test_hat_v.test_v_inverse_overflow_raises).
    # |w| beyond the largest float (components finite): AngleOverflowError, a
    # ResultOverflowError.
    "v |w| overflows": (
        "v",
        (np.array([1.7976931348623157e308, 1.7976931348623157e308, 0.0]), 0.0),
        simlie.v_matrix,
        OVERFLOW,
    ),
    "v_inv |w| overflows": (
        "v_inv",
        (np.array([0.0, 1.7976931348623157e308, -1.7976931348623157e308]), 0.5),
        simlie.v_inverse,
        OVERFLOW,
    ),
}


def _call(clib: CKernel, fn: str, arg: Any) -> tuple[int, int, np.ndarray]:
    if fn in ("v", "v_inv"):
        return getattr(clib, fn)(*arg)
    return getattr(clib, fn)(arg)


@pytest.mark.parametrize("name", list(BAD_INPUTS))
def test_c_status_codes(clib: CKernel, name: str) -> None:
    """Each bad-input class gets its code, the one of the exception NumPy raises; the
    output is not written."""
    fn, arg, numpy_fn, code = BAD_INPUTS[name]
    with pytest.raises(EXCEPTION_OF[code]):
        numpy_fn(*arg) if isinstance(arg, tuple) else numpy_fn(arg)
    status, bad, out = _call(clib, fn, arg)
    assert (status, bad) == (code, 0), f"{name}: status {status}, expected {code}"
    assert np.isnan(out).all(), f"{name}: output written on error"
    assert clib.lib.simlie_status_name(code).decode() == [
        "SIMLIE_OK", "SIMLIE_E_NONFINITE", "SIMLIE_E_NOT_IN_ALGEBRA", "SIMLIE_E_NOT_IN_GROUP",
        "SIMLIE_E_OVERFLOW", "SIMLIE_E_SINGULAR_V", "SIMLIE_E_SINGULAR_SYSTEM",
        "SIMLIE_E_ANGLE_RANGE",
    ][code]  # fmt: skip


def test_c_status_name_unknown(clib: CKernel) -> None:
    assert clib.lib.simlie_status_name(OK) == b"SIMLIE_OK"
    assert clib.lib.simlie_status_name(SINGULAR_SYSTEM) == b"SIMLIE_E_SINGULAR_SYSTEM"
    assert clib.lib.simlie_status_name(99) == b"unknown"


@pytest.mark.parametrize("fn", ["exp", "log", "v", "v_inv"])
def test_c_batch_reports_first_bad_index(clib: CKernel, fn: str) -> None:
    """Elements before the first bad one are written (equal to single calls), the rest
    are not; *bad_index is that element; on success it is n."""
    name = {
        "exp": "exp NaN",
        "log": "log reflection",
        "v": "v overflows",
        "v_inv": "v_inv |w| overflows",
    }[fn]
    _, bad_arg, _, code = BAD_INPUTS[name]
    rng = np.random.default_rng(7)
    good_xi = rng.normal(size=(6, 7)) * 0.5
    if fn in ("v", "v_inv"):
        omega, lam = good_xi[:, 3:6].copy(), good_xi[:, 6].copy()
        omega[3], lam[3] = bad_arg
        omega[5], lam[5] = bad_arg
        status, bad, out = getattr(clib, fn)(omega, lam)
        singles = [ok(getattr(clib, fn)(omega[i : i + 1], lam[i : i + 1]))[0] for i in range(3)]
        full = getattr(clib, fn)(good_xi[:, 3:6], good_xi[:, 6])
    else:
        arg = hat_np(good_xi)
        if fn == "log":
            arg = simlie.exp(arg)
        arg[3], arg[5] = bad_arg, bad_arg
        status, bad, out = getattr(clib, fn)(arg)
        singles = [ok(getattr(clib, fn)(arg[i])) for i in range(3)]
        full = getattr(clib, fn)(np.delete(arg, [3, 5], axis=0))
    assert (status, bad) == (code, 3)
    assert np.array_equal(out[:3], np.stack(singles))
    assert np.isnan(out[3:]).all()
    assert full[0] == OK and full[1] == len(full[2]) and np.isfinite(full[2]).all()


def test_c_batch_in_place_and_empty(clib: CKernel) -> None:
    x = hat_np(np.random.default_rng(3).normal(size=(5, 7)))
    want = ok(clib.exp(x))
    buf = np.ascontiguousarray(x.copy())
    bad = _SIZE(99)
    assert clib.lib.simlie_sim3_exp_batch(5, _ptr(buf), _ptr(buf), TOL, ctypes.byref(bad)) == OK
    assert bad.value == 5 and np.array_equal(buf, want)
    assert clib.lib.simlie_sim3_log_batch(5, _ptr(buf), _ptr(buf), TOL, None) == OK
    assert np.array_equal(buf, ok(clib.log(want)))
    empty = np.zeros((0, 4, 4))
    assert clib.exp(empty)[:2] == (OK, 0)


def test_c_tangent_vector_entry_points(clib: CKernel) -> None:
    """exp_xi / log_xi equal exp(hat(xi)) / vee(log(A)) bit for bit."""
    xi = np.random.default_rng(11).normal(size=(8, 7))
    for row in xi:
        row = np.ascontiguousarray(row)
        a = np.full(16, np.nan)
        assert clib.lib.simlie_sim3_exp_xi(_ptr(row), _ptr(a)) == OK
        want = ok(clib.exp(hat_np(row)))
        assert np.array_equal(a.reshape(4, 4), want)
        back = np.full(7, np.nan)
        assert clib.lib.simlie_sim3_log_xi(_ptr(a), _ptr(back), TOL) == OK
        assert np.array_equal(hat_np(back), ok(clib.log(want)))
    nan = np.full(7, np.nan)
    assert clib.lib.simlie_sim3_exp_xi(_ptr(nan), _ptr(np.zeros(16))) == NONFINITE


# ---------------------------------------------------------------------------
# block-tridiagonal systems (the banded solves of the spline fits)


def _block_factor(
    clib: CKernel, lower: np.ndarray, diag: np.ndarray, upper: np.ndarray
) -> tuple[int, int, np.ndarray]:
    """(status, bad index, factors) for blocks (n, k, k)."""
    n, k = diag.shape[0], diag.shape[-1]
    blocks = [np.ascontiguousarray(a, dtype=np.float64) for a in (lower, diag, upper)]
    factors, bad = np.full(3 * k * k * n, np.nan), _SIZE(99)
    status = clib.lib.simlie_block_tridiagonal_factor(
        n, k, *(_ptr(b) for b in blocks), _ptr(factors), ctypes.byref(bad)
    )
    return status, bad.value, factors


def _dominant_system(
    rng: np.random.Generator, n: int, k: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Blocks (n, k, k) of a block diagonally dominant system like the fits' (couplings
    at most 0.3 of the diagonal, scaled by up to e^{+-20}) and its dense matrix; the
    unused lower_0 and upper_{n-1} are NaN (they must not be read)."""
    scale = math.exp(rng.uniform(-20, 20))
    lower = rng.uniform(-0.3, 0.3, (n, k, k)) / k * scale
    upper = rng.uniform(-0.3, 0.3, (n, k, k)) / k * scale
    diag = (
        np.eye(k) * rng.uniform(0.8, 4, (n, 1, 1)) + rng.uniform(-0.1, 0.1, (n, k, k)) / k
    ) * scale
    dense = np.zeros((n * k, n * k))
    for i in range(n):
        dense[i * k : (i + 1) * k, i * k : (i + 1) * k] = diag[i]
        if i:
            dense[i * k : (i + 1) * k, (i - 1) * k : i * k] = lower[i]
        if i + 1 < n:
            dense[i * k : (i + 1) * k, (i + 1) * k : (i + 2) * k] = upper[i]
    lower[0] = upper[-1] = np.nan
    return lower, diag, upper, dense


@pytest.mark.parametrize("k", [1, 3])
@pytest.mark.parametrize("n", [1, 2, 7, 300])
def test_c_block_tridiagonal_backward_error(clib: CKernel, k: int, n: int) -> None:
    """Factor and solve (three right-hand sides): normwise backward error
    ``|b - A x| / (|A| |x| + |b|)`` (infinity norms) at most 8 eps.  Each residual entry
    rounds inner products of at most 2k + 2 = 8 terms of the factors, whose growth is at
    most 2 for block diagonally dominant matrices (block LU, Demmel, Higham and Schreiber
    1995); measured over 200 random systems: 0.61 eps, NumPy's cyclic reduction 0.68."""
    rng = np.random.default_rng(100 * n + k)
    lower, diag, upper, dense = _dominant_system(rng, n, k)
    status, bad, factors = _block_factor(clib, lower, diag, upper)
    assert (status, bad) == (OK, n)
    b = rng.normal(size=(3, n * k))
    x = b.copy()
    clib.lib.simlie_block_tridiagonal_solve(n, k, _ptr(factors), 3, _ptr(x))
    for bj, xj in zip(b, x, strict=True):
        residual = np.abs(bj - dense @ xj).max()
        size = np.abs(dense).sum(axis=1).max() * np.abs(xj).max() + np.abs(bj).max()
        assert residual <= 8 * EPS * size


def test_c_block_tridiagonal_singular_pivot(clib: CKernel) -> None:
    """A singular or non-finite pivot block: SIMLIE_E_SINGULAR_SYSTEM and its block row;
    a block size other than 1 and 3: the same code, with bad index n."""
    eye = np.broadcast_to(np.eye(3), (5, 3, 3))
    # P_1 = D_1 - L_1 D_0^-1 U_0 = I - I = 0.
    assert _block_factor(clib, eye, eye, eye)[:2] == (SINGULAR_SYSTEM, 1)
    ones = np.ones((5, 1, 1))
    diag = 3 * ones
    diag[0] = 0.0
    assert _block_factor(clib, ones, diag, ones)[:2] == (SINGULAR_SYSTEM, 0)
    diag = 3 * ones
    diag[3] = np.nan
    assert _block_factor(clib, ones, diag, ones)[:2] == (SINGULAR_SYSTEM, 3)
    tiny = 3 * ones
    tiny[2] = 1e-320  # its inverse overflows
    lower = ones.copy()
    lower[1:] = 0.0
    assert _block_factor(clib, lower, tiny, lower)[:2] == (SINGULAR_SYSTEM, 2)
    two = np.broadcast_to(np.eye(2), (4, 2, 2))
    assert _block_factor(clib, two, two, two)[:2] == (SINGULAR_SYSTEM, 4)


# ---------------------------------------------------------------------------
# the files: regeneration through the CLI, C11, C++


def test_cli_writes_the_committed_files(tmp_path: Path, capsys: Any) -> None:
    out = tmp_path / "kernel"
    assert cli.main(["generate", "--target", "c", "--out", str(out)]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == ["simlie_sim3.c", "simlie_sim3.h"]
    for name in names:
        assert (out / name).read_text() == (C_DIR / name).read_text(), name
    assert cli.main(["generate", "--target", "c", "--check", "--out", str(out)]) == 0
    (out / "simlie_sim3.c").write_text(
        (out / "simlie_sim3.c").read_text().replace("expm1", "exp", 1)
    )
    assert cli.main(["generate", "--target", "c", "--check", "--out", str(out)]) == 1
    assert "regenerated/simlie_sim3.c" in capsys.readouterr().out


def test_compiles_as_c11(clib: CKernel, tmp_path: Path) -> None:
    cc = _compiler(("cc", "gcc", "clang"))
    assert cc is not None  # clib found one
    flags = [*WARNINGS, "-std=c11", "-O2", "-ffp-contract=off"]
    _compile([cc, *flags, "-c", str(C_DIR / "simlie_sim3.c"), "-o", str(tmp_path / "k.o")])


def test_header_works_from_cpp(clib: CKernel, tmp_path: Path) -> None:
    """The header compiles as C++ and links to the C object (extern "C")."""
    cxx = _compiler(("c++", "g++", "clang++"))
    cc = _compiler(("cc", "gcc", "clang"))
    if cxx is None or cc is None:
        pytest.skip("no C++ compiler (c++, g++, clang++) on PATH")
    main = tmp_path / "use.cpp"
    main.write_text(
        '#include "simlie_sim3.h"\n'
        "int main() {\n"
        "    double x[16] = {0}, a[16];\n"
        "    size_t bad = 1;\n"
        "    if (simlie_sim3_exp(x, a, SIMLIE_DEFAULT_TOL) != SIMLIE_OK) return 1;\n"
        "    if (simlie_sim3_log_batch(1, a, x, SIMLIE_DEFAULT_TOL, &bad) != SIMLIE_OK) return 2;\n"
        "    return (a[0] == 1.0 && x[0] == 0.0 && bad == 1) ? 0 : 3;\n"
        "}\n"
    )
    obj, exe = tmp_path / "k.o", tmp_path / "use"
    _compile([cc, *CFLAGS, "-c", str(C_DIR / "simlie_sim3.c"), "-o", str(obj)])
    _compile(
        [cxx, "-std=c++11", *WARNINGS, f"-I{C_DIR}", str(main), str(obj), "-o", str(exe), "-lm"]
    )
    assert subprocess.run([str(exe)], check=False).returncode == 0


@pytest.mark.parametrize("kernel", ["sim3_exp", "sim3_v", "sim3_v_inv"])
def test_series_switch_tested_once_per_element(kernel: str) -> None:
    """phi(z) (psi(z) for V^-1) and its derivative correction share one test of the series
    switch |z| <= R (derivations.codegen.backends.c_real merges consecutive branches on
    the same condition): the squared test appears once in the lowered kernel's body."""
    source = (C_DIR / "simlie_sim3.c").read_text()
    head = f"static inline void simlie_k_{kernel}("
    body = source[source.index(head) : source.index("\n}\n", source.index(head))]
    tests = [line.strip() for line in body.splitlines() if "_SERIES_RADIUS_SQ" in line]
    assert len(tests) == 1, f"{kernel}: the series switch is tested {len(tests)} times: {tests}"
