"""Input validation and error reporting of the public API.

Errors are subclasses of simlie.SimlieError (a ValueError); messages of per-element
errors name the batch index of the offending element. Every call runs with all
warnings turned into errors (``strict_call``): a rejected input must not leak a
RuntimeWarning either.
"""

from __future__ import annotations

import math
import re

import mpmath as mp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from reference import DPS, ref_exp_mp, ref_log_mp, strict_call
from strategies import group_matrix, hat_np

import simlie

FLOAT_MAX = np.finfo(np.float64).max
BATCH = (3, 2)
BAD_INDEX = (2, 1)

ERRORS = (
    "ShapeError",
    "NonFiniteError",
    "NotInAlgebraError",
    "NotInGroupError",
    "ResultOverflowError",
    "ParameterError",
)


@pytest.mark.parametrize("name", ERRORS)
def test_error_hierarchy(name: str) -> None:
    cls = getattr(simlie, name)
    assert issubclass(cls, simlie.SimlieError)
    assert issubclass(simlie.SimlieError, ValueError)


#: Built-in exceptions that code catching simlie's errors may rely on, beside ValueError.
BUILTIN_BASES = {
    "DTypeError": TypeError,
    "SingularVError": ArithmeticError,
    "ResultOverflowError": OverflowError,
    "AngleOverflowError": OverflowError,
    "SplineConvergenceError": ArithmeticError,
    "BackendUnavailableError": RuntimeError,
}


def test_simlie_errors_holds_every_error_under_simlie_error() -> None:
    """Each class of simlie.errors is defined there; errors derive from SimlieError (and
    keep their built-in bases), warnings from UserWarning; the top level and the old
    homes (simlie.backend, the shims) give the very same classes."""

    import simlie.backend
    from simlie import errors

    for name in errors.__all__:
        cls = getattr(errors, name)
        assert cls.__module__ == "simlie.errors", name
        if issubclass(cls, Warning):
            assert issubclass(cls, UserWarning) and not issubclass(cls, simlie.SimlieError)
            continue
        assert issubclass(cls, simlie.SimlieError), name
        assert issubclass(cls, BUILTIN_BASES.get(name, ValueError)), name
        if name != "NumericalFailure":  # the command line's own
            assert getattr(simlie, name) is cls, name
    assert simlie.backend.BackendUnavailableError is errors.BackendUnavailableError


def test_no_error_class_outside_simlie_errors() -> None:
    """No module of simlie defines a public exception or warning class of its own, except
    the command line's exit-status carriers (which never leave simlie.cli.main)."""
    import importlib
    import pkgutil

    cli_carriers = {"CLIError", "Terminated"}
    found = []
    for info in pkgutil.walk_packages(simlie.__path__, "simlie."):
        if info.name in ("simlie.__main__", "simlie.errors"):
            continue
        module = importlib.import_module(info.name)
        for name, obj in vars(module).items():
            if (
                isinstance(obj, type)
                and issubclass(obj, BaseException)
                and obj.__module__ == module.__name__
                and not name.startswith("_")
            ):
                found.append(name)
    assert set(found) <= cli_carriers, found


def names_index(message: str, idx: tuple[int, ...]) -> bool:
    """Does the message name the batch index idx, as (2, 1), [2, 1], (2,1) or [2][1]?"""
    inner = r"\s*,\s*".join(str(i) for i in idx)
    pattern = rf"[\(\[]\s*{inner}\s*,?\s*[\)\]]|" + "".join(rf"\[{i}\]" for i in idx)
    return re.search(pattern, message) is not None


def _generic_algebra(shape: tuple[int, ...]) -> np.ndarray:
    rng = np.random.default_rng(7)
    xi = rng.uniform(-1.0, 1.0, size=(*shape, 7))
    return hat_np(xi)


def _generic_group(shape: tuple[int, ...]) -> np.ndarray:
    out = np.empty((*shape, 4, 4))
    for k, idx in enumerate(np.ndindex(shape)):
        theta = 0.3 + 0.2 * k
        out[idx] = group_matrix(
            math.cos(theta / 2), (0.0, math.sin(theta / 2), 0.0), 0.1 * k, (1.0, -2.0, 0.5)
        )
    return out


def _check_raises(cls: type, fn, *args, idx: tuple[int, ...] | None = BAD_INDEX) -> str:
    with pytest.raises(cls) as info:
        strict_call(fn, *args)
    msg = str(info.value)
    if idx is not None:
        assert names_index(msg, idx), f"message does not name element {idx}: {msg!r}"
    return msg


# ---------------------------------------------------------------------------
# shapes and dtypes

FN_4X4 = {"exp": simlie.exp, "log": simlie.log, "vee": simlie.vee}


@pytest.mark.parametrize("fname", sorted(FN_4X4))
@pytest.mark.parametrize("shape", [(4, 5), (2, 4, 4, 1), (4,), (), (1, 1)])
def test_wrong_shape_4x4(fname: str, shape: tuple[int, ...]) -> None:
    # Not square, or smaller than 2x2: wrong for every n (exp and log take any SIM(n)).
    x = np.zeros(shape)
    _check_raises(simlie.ShapeError, FN_4X4[fname], x, idx=None)


@pytest.mark.parametrize("shape", [(3, 3), (5, 5)])
def test_wrong_shape_vee(shape: tuple[int, ...]) -> None:
    # vee is the 7-vector of sim(3) only.
    _check_raises(simlie.ShapeError, simlie.vee, np.zeros(shape), idx=None)


@pytest.mark.parametrize("shape", [(6,), (8,), (7, 1), (2, 6), ()])
def test_wrong_shape_hat(shape: tuple[int, ...]) -> None:
    _check_raises(simlie.ShapeError, simlie.hat, np.zeros(shape), idx=None)


@pytest.mark.parametrize("fname", ["v_matrix", "v_inverse"])
@pytest.mark.parametrize(("oshape", "lshape"), [((2,), ()), ((4,), ()), ((3, 1), ()), ((), ())])
def test_wrong_shape_v(fname: str, oshape: tuple, lshape: tuple) -> None:
    fn = getattr(simlie, fname)
    _check_raises(simlie.ShapeError, fn, np.zeros(oshape), np.zeros(lshape), idx=None)


BAD_DTYPES = {
    "complex": lambda a: a.astype(complex),
    "object": lambda a: a.astype(object),
    "strings": lambda a: a.astype(str),
}


@pytest.mark.parametrize("fname", ["exp", "log", "vee", "hat"])
@pytest.mark.parametrize("kind", sorted(BAD_DTYPES))
def test_wrong_dtype(fname: str, kind: str) -> None:
    """complex/object/str arrays are rejected with a SimlieError (ShapeError or a
    dtype error), even when their values would be valid."""
    good = np.zeros(7) if fname == "hat" else np.eye(4)
    if fname in ("exp", "vee"):
        good = np.zeros((4, 4))
    _check_raises(simlie.SimlieError, getattr(simlie, fname), BAD_DTYPES[kind](good), idx=None)


# ---------------------------------------------------------------------------
# non-finite entries


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("fname", ["exp", "log", "vee"])
@pytest.mark.parametrize("pos", [(0, 3), (1, 1), (3, 3)])
def test_non_finite_4x4(value: float, fname: str, pos: tuple[int, int]) -> None:
    a = _generic_group(BATCH) if fname == "log" else _generic_algebra(BATCH)
    a[(*BAD_INDEX, *pos)] = value
    _check_raises(simlie.NonFiniteError, FN_4X4[fname], a)


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("k", [0, 4, 6])
def test_non_finite_hat(value: float, k: int) -> None:
    xi = np.ones((*BATCH, 7))
    xi[(*BAD_INDEX, k)] = value
    _check_raises(simlie.NonFiniteError, simlie.hat, xi)


@pytest.mark.parametrize("fname", ["v_matrix", "v_inverse"])
@pytest.mark.parametrize("where", ["omega", "lam"])
def test_non_finite_v(fname: str, where: str) -> None:
    omega, lam = np.full((*BATCH, 3), 0.25), np.full(BATCH, 0.5)
    if where == "omega":
        omega[(*BAD_INDEX, 1)] = math.nan
    else:
        lam[BAD_INDEX] = math.inf
    _check_raises(simlie.NonFiniteError, getattr(simlie, fname), omega, lam)


# ---------------------------------------------------------------------------
# not in the algebra / group


def _bad_algebra_elements() -> dict[str, np.ndarray]:
    x = _generic_algebra(())
    cases = {}
    y = x.copy()
    y[:3, :3] = np.diag([1.0, 2.0, 3.0])
    cases["diag(1,2,3)"] = y
    y = x.copy()
    y[0, 1] = y[1, 0] = 0.7
    cases["symmetric off-diagonal"] = y
    y = x.copy()
    y[0, 1] += 1e-3
    cases["skew part off by 1e-3"] = y
    y = x.copy()
    y[3, 0] = 1.0
    cases["bottom row (1,0,0,0)"] = y
    y = x.copy()
    y[3, 3] = 1.0
    cases["bottom row (0,0,0,1)"] = y
    return cases


@pytest.mark.parametrize("case", sorted(_bad_algebra_elements()))
def test_exp_not_in_algebra(case: str) -> None:
    x = _generic_algebra(BATCH)
    x[BAD_INDEX] = _bad_algebra_elements()[case]
    _check_raises(simlie.NotInAlgebraError, simlie.exp, x)


def _bad_group_elements() -> dict[str, np.ndarray]:
    base = np.eye(4)
    base[:3, 3] = (1.0, 2.0, 3.0)
    cases = {}
    for name, blk in {
        "reflection diag(-1,1,1)": np.diag([-1.0, 1.0, 1.0]),
        "scaled reflection -2 I": -2.0 * np.eye(3),
        "shear": np.array([[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
        "anisotropic scale": np.diag([1.0, 2.0, 3.0]),
        "zero block": np.zeros((3, 3)),
        "rank one": np.outer([1.0, 2.0, 3.0], [1.0, 0.0, 1.0]),
    }.items():
        a = base.copy()
        a[:3, :3] = blk
        cases[name] = a
    for name, row in {
        "bottom (0,0,0,2)": [0.0, 0.0, 0.0, 2.0],
        "bottom (1,0,0,1)": [1.0, 0.0, 0.0, 1.0],
        "bottom (0,0,0,0)": [0.0, 0.0, 0.0, 0.0],
    }.items():
        a = base.copy()
        a[3] = row
        cases[name] = a
    return cases


@pytest.mark.parametrize("case", sorted(_bad_group_elements()))
def test_log_not_in_group(case: str) -> None:
    a = _generic_group(BATCH)
    a[BAD_INDEX] = _bad_group_elements()[case]
    _check_raises(simlie.NotInGroupError, simlie.log, a)


# ---------------------------------------------------------------------------
# results that do not fit in float64


def _exceeds_float(ref: mp.matrix) -> bool:
    with mp.workdps(DPS):
        return any(abs(v) > FLOAT_MAX for v in ref)


OVERFLOW_TANGENTS = {
    "lam=800": [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 800.0],
    "lam=709.9": [0.0, 0.0, 0.0, 0.3, 0.0, 0.0, 709.9],
    "lam=710, theta=0": [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 710.0],
    "lam=700, u=1e300": [1e300, 0.0, 0.0, 0.0, 0.5, 0.0, 700.0],
    "lam=50, u=1e300": [1e300, 1e300, 0.0, 0.0, 0.0, 0.0, 50.0],
}


@pytest.mark.parametrize("case", sorted(OVERFLOW_TANGENTS))
def test_exp_overflow(case: str) -> None:
    bad = hat_np(np.array(OVERFLOW_TANGENTS[case]))
    assert _exceeds_float(ref_exp_mp(bad)), "test case is representable after all"
    x = _generic_algebra(BATCH)
    x[BAD_INDEX] = bad
    _check_raises(simlie.ResultOverflowError, simlie.exp, x)


def test_exp_near_overflow_edge_is_finite() -> None:
    """lam = 709 still fits (e^709 = 8.2e307): a result, no error, no warning."""
    x = hat_np(np.array([1.0, 1.0, 1.0, 0.0, 0.0, 2.0, 709.0]))
    assert not _exceeds_float(ref_exp_mp(x))
    e = strict_call(simlie.exp, x)
    assert np.all(np.isfinite(e))


def test_log_overflow() -> None:
    """s = e^-700 and |w| = 1e308: u = V^-1 w ~ 700 w does not fit in float64."""
    bad = group_matrix(1.0, (0.0, 0.0, 0.0), -700.0, (1e308, 0.0, 0.0))
    assert _exceeds_float(ref_log_mp(bad)), "test case is representable after all"
    a = _generic_group(BATCH)
    a[BAD_INDEX] = bad
    _check_raises(simlie.ResultOverflowError, simlie.log, a)


# ---------------------------------------------------------------------------
# empty batches


@pytest.mark.parametrize("batch", [(0,), (2, 0)])
def test_empty_batches(batch: tuple[int, ...]) -> None:
    for fn, arg, out_shape in [
        (simlie.exp, np.zeros((*batch, 4, 4)), (*batch, 4, 4)),
        (simlie.log, np.zeros((*batch, 4, 4)), (*batch, 4, 4)),
        (simlie.hat, np.zeros((*batch, 7)), (*batch, 4, 4)),
        (simlie.vee, np.zeros((*batch, 4, 4)), (*batch, 7)),
    ]:
        out = strict_call(fn, arg)
        assert isinstance(out, np.ndarray) and out.shape == out_shape, (fn, out.shape)
        assert out.dtype == np.float64
    for fn in (simlie.v_matrix, simlie.v_inverse):
        out = strict_call(fn, np.zeros((*batch, 3)), np.zeros(batch))
        assert out.shape == (*batch, 3, 3)


# ---------------------------------------------------------------------------
# batches longer than one pass (simlie.sim3.CHUNK elements per pass)


@pytest.mark.parametrize("fname", ["exp", "log"])
def test_bad_element_in_a_later_pass_is_located(fname: str) -> None:
    """The first bad element of a 2-D batch spanning several passes is named in the
    caller's coordinates (not the pass-local index), and an earlier pass's results do not
    hide it."""
    from simlie.sim3 import CHUNK

    shape = (3, CHUNK - 5)  # flat index of (2, 7) is 2 * CHUNK - 3: inside the second pass
    bad_at = (2, 7)
    if fname == "exp":
        x = np.broadcast_to(_generic_algebra(()), (*shape, 4, 4)).copy()
        x[bad_at] = _bad_algebra_elements()["diag(1,2,3)"]
        cls, fn = simlie.NotInAlgebraError, simlie.exp
    else:
        x = np.broadcast_to(_generic_group(()), (*shape, 4, 4)).copy()
        x[bad_at] = _bad_group_elements()["shear"]
        cls, fn = simlie.NotInGroupError, simlie.log
    assert np.ravel_multi_index(bad_at, shape) > CHUNK
    _check_raises(cls, fn, x, idx=bad_at)


@pytest.mark.parametrize("fname", ["exp", "log"])
def test_passes_do_not_change_results(fname: str) -> None:
    """A batch of 2.5 passes gives, element for element, the bits of the same elements
    computed one pass at a time (exp) or one element at a time (log)."""
    from simlie.sim3 import CHUNK

    rng = np.random.default_rng(3)
    n = 5 * CHUNK // 2
    xi = rng.uniform(-2.0, 2.0, size=(n, 7))
    x = simlie.hat(xi)
    if fname == "exp":
        whole = strict_call(simlie.exp, x)
        parts = [strict_call(simlie.exp, x[s : s + CHUNK]) for s in range(0, n, CHUNK)]
        np.testing.assert_array_equal(whole, np.concatenate(parts))
    else:
        # Newton's step count depends on the worst defect of a pass; exact exp outputs
        # of one pass all take the same count, so element-wise calls must agree.
        a = strict_call(simlie.exp, x)
        whole = strict_call(simlie.log, a)
        picks = rng.integers(0, n, size=50)
        for i in picks:
            np.testing.assert_array_equal(whole[i], strict_call(simlie.log, a[i]))


# ---------------------------------------------------------------------------
# membership per block (issue 15): the 3x3 block against its own scale, the bottom row
# (sim(3): relative to the block; SIM(3): absolute), the translation column free


@pytest.fixture(params=["numpy", "c"])
def each_backend(request: pytest.FixtureRequest, c_kernel_cache: str, monkeypatch) -> str:
    """Both backends of SIM(3) exp/log (the C one where a compiler exists)."""
    from reference import HAS_CC

    import simlie.backend as backend

    if request.param == "c":
        if not HAS_CC:
            pytest.skip("no C compiler: the C backend is untested here")
        monkeypatch.setenv("SIMLIE_CACHE_DIR", c_kernel_cache)
    backend.set_backend(request.param, reload=request.param == "c")
    yield request.param
    backend.set_backend("numpy")


def _issue_algebra_rows() -> dict[str, np.ndarray]:
    """The issue's table: matrices refused with u = 1, accepted before with |u| = 1e7."""
    cases = {}
    for u in (1.0, 1e7):
        x = hat_np(np.array([u, 0.0, 0.0, 0.1, -0.2, 0.3, 0.05]))
        y = x.copy()
        y[3, 0] = 1.0
        cases[f"bottom row (1,0,0,0), u={u:g}"] = y
        y = np.zeros((4, 4))
        y[:3, :3] = np.diag([0.0, 5.0, 0.0])
        y[:3, 3] = (u, 0.0, 0.0)
        cases[f"diag(0,5,0), u={u:g}"] = y
        y = np.zeros((4, 4))
        y[1, 1], y[0, 3] = 5.0, u
        cases[f"X[1,1]=5, X[0,3]={u:g}"] = y
    return cases


@pytest.mark.parametrize("case", sorted(_issue_algebra_rows()))
def test_issue_rows_not_in_algebra(case: str, each_backend: str) -> None:
    x = _generic_algebra(BATCH)
    x[BAD_INDEX] = _issue_algebra_rows()[case]
    _check_raises(simlie.NotInAlgebraError, simlie.exp, x)
    _check_raises(simlie.NotInAlgebraError, simlie.vee, x)
    _check_raises(simlie.NotInAlgebraError, simlie.sim3.exp, x)


def _perturbed_algebra(lam: float, w: np.ndarray, kind: str, ratio: float) -> np.ndarray:
    """hat(0, w, lam) with a deviation of ``ratio`` times the block's largest entry: a
    symmetric off-diagonal pair, a traceless diagonal or a bottom-row entry."""
    x = hat_np(np.array([0.0, 0.0, 0.0, *w, lam]))
    size = float(np.abs(x[:3, :3]).max())
    d = ratio * size
    if kind == "symmetric":
        x[0, 1] += d
        x[1, 0] += d
    elif kind == "diagonal":
        x[0, 0] += d
        x[1, 1] -= d
    else:
        x[3, 1] = d
    return x


def _outcome(fn, *args) -> bool:
    """True if ``fn`` accepts the element (a non-membership error is acceptance too)."""
    try:
        strict_call(fn, *args)
    except (simlie.NotInAlgebraError, simlie.NotInGroupError):
        return False
    except simlie.ResultOverflowError:
        return True
    return True


@settings(max_examples=60, deadline=None)
@given(
    lam=st.floats(-3.0, 0.0),
    w=st.tuples(*[st.floats(-4.0, 4.0)] * 3),
    scale=st.floats(-250.0, 250.0),
    kind=st.sampled_from(["symmetric", "diagonal", "bottom"]),
    side=st.sampled_from([0.5, 2.0]),
    exps=st.lists(st.floats(-300.0, 300.0), min_size=1, max_size=4),
    data=st.data(),
)
def test_algebra_membership_depends_only_on_the_block(
    lam, w, scale, kind, side, exps, data
) -> None:
    """Accept/refuse follows the block's deviation (half or twice tol) at every scale of
    the block (10^-250 .. 10^250) and whatever the translation (|u| = 10^-300 .. 10^300)."""
    w = np.array(w)
    if np.abs(w).max() < 1e-3 and abs(lam) < 1e-3:
        w = w + 1.0  # a block of size ~0 has no scale to compare with
    tol = simlie.DEFAULT_TOL
    x = _perturbed_algebra(lam, w, kind, side * tol)
    x[:4, :3] *= 10.0**scale  # the whole block and bottom row scaled together
    want = side < 1
    assert _outcome(simlie.vee, x) is want
    for e in exps:
        direction = data.draw(st.tuples(*[st.floats(-1.0, 1.0)] * 3))
        y = x.copy()
        y[:3, 3] = np.array(direction) * 10.0**e
        assert _outcome(simlie.vee, y) is want, (e, direction)
        assert _outcome(simlie.exp, y) is want, (e, direction)
        assert _outcome(simlie.sim3.exp, y) is want, (e, direction)


@settings(max_examples=60, deadline=None)
@given(
    q=st.tuples(*[st.floats(-1.0, 1.0)] * 4).filter(lambda v: sum(c * c for c in v) > 0.01),
    alpha_exp=st.floats(-200.0, 200.0),
    kind=st.sampled_from(["shear", "anisotropic", "bottom", "corner"]),
    side=st.sampled_from([0.5, 2.0]),
    exps=st.lists(st.floats(-300.0, 300.0), min_size=1, max_size=4),
    data=st.data(),
)
def test_group_membership_depends_only_on_the_block(q, alpha_exp, kind, side, exps, data) -> None:
    """SIM(3): the orthogonality defect of alpha R (I + E) is 2 max|E| to first order, so
    E = side * tol / 2 lands on either side of tol for every alpha (10^-200 .. 10^200);
    a bottom-row entry off by side * tol (absolute); the translation never matters."""
    from simlie.sim3 import require_in_group

    norm = math.sqrt(sum(c * c for c in q))
    q0, qv = q[0] / norm, tuple(c / norm for c in q[1:])
    tol = simlie.DEFAULT_TOL
    a = group_matrix(abs(q0), qv if q0 >= 0 else tuple(-c for c in qv), 0.0, (0.0, 0.0, 0.0))
    pert = np.eye(3)
    if kind == "shear":
        pert[0, 1] = pert[1, 0] = side * tol / 2
    elif kind == "anisotropic":
        pert[0, 0] += side * tol / 2
        pert[1, 1] -= side * tol / 2
    a[:3, :3] = 10.0**alpha_exp * (a[:3, :3] @ pert)
    if kind == "bottom":
        a[3, 2] = side * tol
    elif kind == "corner":
        a[3, 3] = 1.0 + side * tol
    want = side < 1
    for e in [None, *exps]:
        y = a.copy()
        if e is not None:
            direction = data.draw(st.tuples(*[st.floats(-1.0, 1.0)] * 3))
            y[:3, 3] = np.array(direction) * 10.0**e
        assert _outcome(require_in_group, y, tol) is want, e
        assert _outcome(simlie.log, y) is want, e
        assert _outcome(simlie.sim3.log, y) is want, e


def test_membership_of_exact_elements_with_extreme_translations(each_backend: str) -> None:
    """Exact elements pass with tol = 0 whatever u: the translation column is free."""
    for mag in (1e-300, 1.0, 1e300):
        x = hat_np(np.array([mag, -mag, mag, 0.3, 0.0, -0.2, -0.5]))
        np.testing.assert_array_equal(
            strict_call(lambda y: simlie.vee(y, tol=0.0), x)[:3], x[:3, 3]
        )
        assert np.isfinite(strict_call(lambda y: simlie.exp(y, tol=0.0), x)).all()
        a = np.eye(4)
        a[:3, 3] = mag
        assert np.isfinite(strict_call(lambda y: simlie.log(y, tol=0.0), a)).all()


# ---------------------------------------------------------------------------
# tol is validated: a real number, finite, >= 0


BAD_TOLS = [math.inf, -math.inf, math.nan, -1e-12, "1e-6", True, 1j, [1e-6]]


def _tol_calls() -> dict[str, object]:
    from simlie.sim3 import require_in_group

    x4 = _generic_algebra(())
    a4 = _generic_group(())
    x5 = np.zeros((5, 5))
    a5 = np.eye(5)
    om = np.zeros((4, 4))
    return {
        "exp": lambda t: simlie.exp(x4, tol=t),
        "exp zeros": lambda t: simlie.exp(np.zeros((4, 4)), tol=t),
        "sim3.exp": lambda t: simlie.sim3.exp(x4, tol=t),
        "vee": lambda t: simlie.vee(x4, tol=t),
        "log": lambda t: simlie.log(a4, tol=t),
        "sim3.log": lambda t: simlie.sim3.log(a4, tol=t),
        "simn.exp n=4": lambda t: simlie.exp(x5, tol=t),
        "simn.log n=4": lambda t: simlie.log(a5, tol=t),
        "log_branch": lambda t: simlie.log_branch(a4, 1, tol=t),
        "v_eigenvalues": lambda t: simlie.v_eigenvalues(om, 0.0, tol=t),
        "v_condition": lambda t: simlie.v_condition(om, 0.0, tol=t),
        "is_v_invertible tol": lambda t: simlie.is_v_invertible(om, 0.0, tol=t),
        "is_v_invertible rtol": lambda t: simlie.is_v_invertible(om, 0.0, rtol=t),
        "require_in_group": lambda t: require_in_group(a4, t),
    }


@pytest.mark.parametrize("fname", sorted(_tol_calls()))
@pytest.mark.parametrize("tol", BAD_TOLS, ids=repr)
def test_bad_tol_is_refused(fname: str, tol: object) -> None:
    with pytest.raises(simlie.ParameterError, match="tol"):
        strict_call(_tol_calls()[fname], tol)


@pytest.mark.parametrize("fname", sorted(_tol_calls()))
@pytest.mark.parametrize("tol", [0.0, 0, np.float32(1e-3), 1e300, np.finfo(float).max])
def test_edge_tols_are_accepted(fname: str, tol: object) -> None:
    """tol = 0 (exact membership) and tol near the largest float, without a warning."""
    strict_call(_tol_calls()[fname], tol)


def test_huge_tol_on_huge_blocks_warns_nothing() -> None:
    x = hat_np(np.array([1.0, 2.0, 3.0, 1e300, 0.0, 0.0, 0.0]))
    x[0, 1] += 1e299  # a deviation of 0.1 of the block: within tol = 1e300 (bound = inf)
    strict_call(lambda y: simlie.vee(y, tol=1e300), x)


# ---------------------------------------------------------------------------
# messages that point to the fix (issue 15, item 6)


@pytest.mark.parametrize("fn", [simlie.exp, simlie.sim3.exp])
@pytest.mark.parametrize("shape", [(7,), (3, 7), (2, 1, 7)])
def test_seven_vector_to_exp_suggests_hat(fn, shape: tuple[int, ...]) -> None:
    with pytest.raises(simlie.ShapeError, match=r"simlie\.hat\(xi\)"):
        strict_call(fn, np.zeros(shape))


def test_no_hat_hint_for_other_shapes() -> None:
    assert strict_call(simlie.exp, np.zeros((7, 7))).shape == (7, 7)  # sim(6): no vector
    with pytest.raises(simlie.ShapeError) as info:
        strict_call(simlie.exp, np.zeros((4, 5)))
    assert "hat" not in str(info.value)
    with pytest.raises(simlie.ShapeError) as info:
        strict_call(simlie.log, np.zeros(7))
    assert "hat" not in str(info.value)


def test_three_by_three_rotation_to_log_says_sim2() -> None:
    c, s = math.cos(0.4), math.sin(0.4)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])  # a rotation of R^3
    with pytest.raises(simlie.NotInGroupError, match=r"read as .*SIM\(2\).*4x4") as info:
        strict_call(simlie.log, rx)
    assert "precision" not in str(info.value)
    rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])  # also a SIM(2) element
    np.testing.assert_allclose(strict_call(simlie.log, rz)[1, 0], 0.4, rtol=1e-15)
    skew = simlie.sim3.hat3(np.array([0.1, 0.2, 0.3]))
    with pytest.raises(simlie.NotInAlgebraError, match=r"sim\(2\).*simlie\.hat"):
        strict_call(simlie.exp, skew)


def test_four_by_four_errors_do_not_mention_sim2() -> None:
    a = _generic_group(())
    a[3, 0] = 1.0
    with pytest.raises(simlie.NotInGroupError) as info:
        strict_call(simlie.log, a)
    assert "SIM(2)" not in str(info.value)


@pytest.mark.parametrize("fname", ["log", "sim3.log"])
def test_float16_group_element_blames_precision(fname: str) -> None:
    a = _generic_group(BATCH)
    a16 = a.astype(np.float16)
    fn = {"log": simlie.log, "sim3.log": simlie.sim3.log}[fname]
    msg = _check_raises(simlie.NotInGroupError, fn, a16, idx=None)
    assert "float16" in msg and "precision is the likely cause" in msg, msg
    # The same rounded values given as float64 fail without the note (it follows the
    # input's dtype, not the size of the defect).
    msg = _check_raises(simlie.NotInGroupError, fn, a16.astype(np.float64), idx=None)
    assert "precision" not in msg, msg
    # float16 data within a tol its rounding can meet passes.
    assert np.isfinite(strict_call(lambda b: fn(b, tol=0.05), a16)).all()


def test_float32_note_only_when_its_rounding_can_exceed_tol() -> None:
    a = _generic_group(()).astype(np.float32)
    a[0, 1] += np.float32(1e-3)  # a real shear, far beyond either tol
    msg = _check_raises(simlie.NotInGroupError, simlie.log, a, idx=None)
    assert "precision" not in msg  # 4 eps(float32) = 4.8e-7 < tol = 1e-6
    msg = _check_raises(simlie.NotInGroupError, lambda b: simlie.log(b, tol=1e-8), a, idx=None)
    assert "float32" in msg and "precision" in msg


def test_float16_algebra_element_blames_precision() -> None:
    x = _generic_algebra(()).astype(np.float16)
    x[0, 1] += np.float16(0.01)
    msg = _check_raises(simlie.NotInAlgebraError, simlie.exp, x, idx=None)
    assert "float16" in msg and "precision" in msg


RAGGED = {
    "row too short": [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0, 0.0]],
    "number for a row": [[1.0, 0.0, 0.0, 0.0], 5.0, [0.0, 0.0, 1.0, 0.0], [0, 0, 0, 1.0]],
    "batch of unequal": [np.eye(4).tolist(), np.eye(3).tolist()],
}


@pytest.mark.parametrize("case", sorted(RAGGED))
@pytest.mark.parametrize(
    "fname", ["exp", "log", "vee", "sim3.exp", "sim3.log", "hat", "v_matrix", "log_branch"]
)
def test_ragged_lists_raise_shape_error(case: str, fname: str) -> None:
    fn = {
        "exp": simlie.exp,
        "log": simlie.log,
        "vee": simlie.vee,
        "sim3.exp": simlie.sim3.exp,
        "sim3.log": simlie.sim3.log,
        "hat": simlie.hat,
        "v_matrix": lambda x: simlie.v_matrix(x, 0.0),
        "log_branch": lambda x: simlie.log_branch(x, 1),
    }[fname]
    with pytest.raises(simlie.ShapeError, match="ragged") as info:
        strict_call(fn, RAGGED[case])
    msg = str(info.value)
    assert "inhomogeneous" not in msg
    assert re.search(r"\[\d\]", msg), msg  # names where the rows first differ


def test_ragged_message_names_the_first_difference() -> None:
    with pytest.raises(simlie.ShapeError, match=r"X\[1\] has 3 entries where X\[0\] has 4"):
        strict_call(simlie.exp, RAGGED["row too short"])
    with pytest.raises(simlie.ShapeError, match=r"X\[1\] is a number"):
        strict_call(simlie.exp, RAGGED["number for a row"])
    with pytest.raises(simlie.ShapeError, match=r"X\[1\] has 3 entries where X\[0\] has 4"):
        strict_call(simlie.exp, RAGGED["batch of unequal"])
