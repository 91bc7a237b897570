"""simlie.chunked: the NumPy kernels over chunked Dask arrays, bit for bit the NumPy path.

Every array here spans several Dask chunks (and several of the kernels' runs of
``simlie.sim3.CHUNK`` elements), and is computed with Dask's synchronous and threaded local
schedulers.  Bad elements sit in a later block, so that a block-local index would differ
from the global one the NumPy path names.
"""

from __future__ import annotations

import doctest
import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from stacks import require

import simlie
from simlie import chunked, sim3

da = require("dask.array")

SCHEDULERS = ("synchronous", "threads")
RUN = sim3.CHUNK
#: Larger than two of the kernels' runs, not a multiple of them; user chunks of 5000
#: elements, which straddle the runs' boundaries.
N = 2 * RUN + 3001
USER_CHUNK = 5000


def bits(a: np.ndarray) -> np.ndarray:
    """The float64 bit patterns (signed zeros and NaN payloads distinguished)."""
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def assert_same_bits(got: np.ndarray, want: np.ndarray) -> None:
    assert got.shape == want.shape and got.dtype == want.dtype == np.float64
    differ = bits(got) != bits(want)
    assert not differ.any(), (
        f"{int(differ.sum())} entries differ, first at {np.argwhere(differ)[0]}"
    )


def mixed_tangents(n: int, seed: int = 0) -> np.ndarray:
    """(n, 7) vectors (u, w, lam) cycling through the kernels' regimes: theta = 0, tiny,
    generic, near and at pi, large and huge; lam = 0, tiny, generic, large of either sign;
    |u| from 0 to 1e30."""
    rng = np.random.default_rng(seed)
    thetas = np.array([0.0, 1e-300, 1e-8, 0.7, 2.9, np.pi - 1e-12, np.pi, 50.0, 1e15])
    lams = np.array([0.0, 5e-324, -1e-9, 1.3, -2.2, 600.0, -600.0])
    sizes = np.array([0.0, 1e-300, 1.0, 1e30])
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    u = rng.normal(size=(n, 3))
    u *= (sizes[np.arange(n) % sizes.size] / np.linalg.norm(u, axis=1))[:, None]
    theta = thetas[np.arange(n) % thetas.size]
    lam = lams[(np.arange(n) // thetas.size) % lams.size]
    return np.concatenate([u, theta[:, None] * axis, lam[:, None]], axis=1)


@pytest.fixture(scope="module")
def tangents() -> np.ndarray:
    return mixed_tangents(N)


@pytest.fixture(scope="module")
def group(tangents: np.ndarray) -> np.ndarray:
    return simlie.exp(simlie.hat(tangents))


def lazy(a: np.ndarray, core_ndim: int) -> Any:
    """``a`` as a Dask array chunked by USER_CHUNK along every batch axis."""
    chunks = (USER_CHUNK,) * (a.ndim - core_ndim) + a.shape[a.ndim - core_ndim :]
    x = da.from_array(a, chunks=chunks)
    assert x.npartitions > 1 or a.ndim == core_ndim
    return x


CASES: list[tuple[str, Callable[..., Any], Callable[..., np.ndarray], str]] = [
    ("exp", chunked.exp, simlie.exp, "algebra"),
    ("log", chunked.log, simlie.log, "group"),
    ("hat", chunked.hat, simlie.hat, "tangent"),
    ("vee", chunked.vee, simlie.vee, "algebra"),
    ("right_jacobian", chunked.right_jacobian, simlie.right_jacobian, "tangent"),
    (
        "right_jacobian_inverse",
        chunked.right_jacobian_inverse,
        simlie.right_jacobian_inverse,
        "tangent",
    ),
    (
        "inverse",
        lambda x: chunked.map_elements(simlie.inverse, x, 2),
        simlie.inverse,
        "group",
    ),
]


def case_input(kind: str, tangents: np.ndarray, group: np.ndarray) -> tuple[np.ndarray, int]:
    if kind == "tangent":
        return tangents, 1
    return (simlie.hat(tangents), 2) if kind == "algebra" else (group, 2)


@pytest.mark.parametrize("scheduler", SCHEDULERS)
@pytest.mark.parametrize(("name", "lazy_fn", "numpy_fn", "kind"), CASES, ids=[c[0] for c in CASES])
def test_bit_for_bit_the_numpy_path(
    name: str,
    lazy_fn: Callable[..., Any],
    numpy_fn: Callable[..., np.ndarray],
    kind: str,
    scheduler: str,
    tangents: np.ndarray,
    group: np.ndarray,
) -> None:
    a, core = case_input(kind, tangents, group)
    out = lazy_fn(lazy(a, core))
    want = numpy_fn(a)
    assert out.shape == want.shape and out.dtype == want.dtype
    assert_same_bits(out.compute(scheduler=scheduler), want)


def test_a_function_of_the_whole_batch_runs_on_each_aligned_block(
    tangents: np.ndarray, group: np.ndarray
) -> None:
    # simlie.log_branch works on its whole batch at once, and NumPy rounds some of its
    # results differently with the batch length (last bits of u near 1e-300): the
    # contract is then func of each block of whole runs, which is what is checked.
    rotates = np.linalg.norm(tangents[:, 3:6], axis=1) > 1e-3
    a = group[rotates | (np.abs(tangents[:, 6]) > 1e-3)]  # V of branch 1 is regular
    got = chunked.map_elements(simlie.log_branch, lazy(a, 2), 2, k=1).compute()
    size = round(USER_CHUNK / RUN) * RUN
    blocks = [simlie.log_branch(a[i : i + size], 1) for i in range(0, len(a), size)]
    assert len(blocks) > 1
    assert_same_bits(got, np.concatenate(blocks))


def defect_mix() -> np.ndarray:
    """N elements of SIM(3), exact but for one near index 3 RUN / 2 whose 3x3 block is
    off a similarity by 1e-7 relative (orthogonality defect about 2e-7, within the
    default tol): the kernels' run holding it takes one more Newton step than the
    others, which moves the last bits of its other elements."""
    a = simlie.exp(simlie.hat(mixed_tangents(N, seed=1)))
    bad = 3 * RUN // 2
    a[bad, :3, :3] *= 1 + 1e-7 * np.random.default_rng(2).normal(size=(3, 3))
    return a


def test_log_blocks_are_realigned_to_the_kernels_runs() -> None:
    a = defect_mix()
    want = simlie.log(a)
    # The input detects misalignment: the log of each user chunk on its own differs.
    per_chunk = np.concatenate([simlie.log(a[i : i + USER_CHUNK]) for i in range(0, N, USER_CHUNK)])
    assert (bits(per_chunk) != bits(want)).any()
    for scheduler in SCHEDULERS:
        assert_same_bits(chunked.log(lazy(a, 2)).compute(scheduler=scheduler), want)


def test_without_the_realignment_the_bits_differ(monkeypatch: pytest.MonkeyPatch) -> None:
    a = defect_mix()
    monkeypatch.setattr(chunked, "_aligned_runs", lambda flat, run: flat)
    got = chunked.log(lazy(a, 2)).compute(scheduler="synchronous")
    assert (bits(got) != bits(simlie.log(a))).any()


def test_blocks_are_whole_runs_and_the_meta_call_is_the_only_one() -> None:
    calls: list[tuple[int, ...]] = []

    def recording(x: np.ndarray) -> np.ndarray:
        calls.append(x.shape)
        return simlie.exp(x)

    x = lazy(simlie.hat(mixed_tangents(N)), 2)
    out = chunked.map_elements(recording, x, 2)
    assert calls == [(0, 4, 4)]  # building the graph: the one call on an empty batch
    out.compute(scheduler="synchronous")
    sizes = [s[0] for s in calls[1:]]
    assert sum(sizes) == N and len(sizes) > 1
    assert all(s % RUN == 0 for s in sizes[:-1]), sizes
    assert all(s[1:] == (4, 4) for s in calls)


@pytest.mark.parametrize("scheduler", SCHEDULERS)
def test_batches_of_several_axes(scheduler: str) -> None:
    xi = mixed_tangents(3 * 7001, seed=3).reshape(3, 7001, 7)
    x = da.from_array(xi, chunks=(2, 3000, 7))
    assert_same_bits(chunked.hat(x).compute(scheduler=scheduler), simlie.hat(xi))
    a = simlie.exp(simlie.hat(xi))
    got = chunked.log(chunked.exp(chunked.hat(x))).compute(scheduler=scheduler)
    assert_same_bits(got, simlie.log(a))


@pytest.mark.parametrize("n", [1, 2, 5])
def test_other_dimensions(n: int) -> None:
    rng = np.random.default_rng(n)
    x = np.zeros((3000, n + 1, n + 1))
    x[:, :n, n] = rng.normal(size=(3000, n))
    skew = rng.normal(size=(3000, n, n))
    x[:, :n, :n] = skew - skew.transpose(0, 2, 1) + rng.normal(size=(3000, 1, 1)) * np.eye(n)
    lazy_x = da.from_array(x, chunks=(700, n + 1, n + 1))
    a = simlie.exp(x)
    assert_same_bits(chunked.exp(lazy_x).compute(scheduler="threads"), a)
    # n >= 4: bitwise here because every element's defect gives the same Newton step
    # count (the module docstring's caveat for mixed defects).
    assert_same_bits(chunked.log(chunked.exp(lazy_x)).compute(scheduler="threads"), simlie.log(a))


def numpy_error(fn: Callable[[], Any]) -> BaseException:
    with pytest.raises(simlie.SimlieError) as info:
        fn()
    return info.value


@pytest.mark.parametrize("scheduler", SCHEDULERS)
@pytest.mark.parametrize(
    ("spoil", "error"),
    [
        (lambda a: a.__setitem__((2 * RUN + 17, 1, 2), np.nan), simlie.NonFiniteError),
        (lambda a: a.__setitem__((RUN + 5, 2, 2), -a[RUN + 5, 2, 2]), simlie.NotInGroupError),
        (lambda a: a.__setitem__((RUN + 4999, 3, 0), 0.5), simlie.NotInGroupError),
    ],
    ids=["nan", "reflection", "bottom-row"],
)
def test_a_bad_element_is_named_by_its_global_index(
    spoil: Callable[[np.ndarray], None],
    error: type[Exception],
    scheduler: str,
    group: np.ndarray,
) -> None:
    a = group.copy()
    spoil(a)
    want = numpy_error(lambda: simlie.log(a))
    assert type(want) is error and "at batch element" in str(want)
    out = chunked.log(lazy(a, 2))
    got = numpy_error(lambda: out.compute(scheduler=scheduler))
    assert type(got) is type(want)
    assert str(got) == str(want)


@pytest.mark.parametrize("scheduler", SCHEDULERS)
def test_a_bad_element_in_a_batch_of_several_axes(scheduler: str) -> None:
    xi = mixed_tangents(4 * 5000, seed=4).reshape(4, 5000, 7)
    xi[3, 4321, 6] = 800.0  # e^lam overflows
    want = numpy_error(lambda: simlie.exp(simlie.hat(xi)))
    assert "(3, 4321)" in str(want)
    out = chunked.exp(chunked.hat(da.from_array(xi, chunks=(1, 1200, 7))))
    got = numpy_error(lambda: out.compute(scheduler=scheduler))
    assert type(got) is type(want) is simlie.ResultOverflowError
    assert str(got) == str(want)


def test_a_single_element_without_batch() -> None:
    bad = np.diag([1.0, 1.0, -1.0, 1.0])
    want = numpy_error(lambda: simlie.log(bad))
    got = numpy_error(lambda: chunked.log(da.from_array(bad)).compute())
    assert str(got) == str(want) and "batch element" not in str(got)
    good = simlie.exp(simlie.hat([1.0, 2, 3, 0.1, 0.2, 0.3, 0.4]))
    assert_same_bits(chunked.log(da.from_array(good)).compute(), simlie.log(good))


def test_split_element_axes_are_refused_with_the_fix() -> None:
    x = da.zeros((100, 4, 4), chunks=(50, 2, 4))
    with pytest.raises(simlie.ShapeError, match=r"axis -2 is split into \(2, 2\).*rechunk"):
        chunked.exp(x)
    y = da.zeros((100, 7), chunks=(50, 3))
    with pytest.raises(simlie.ShapeError, match=r"x\.rechunk\(\{-1: -1\}\)"):
        chunked.hat(y)
    assert chunked.exp(x.rechunk({-2: -1, -1: -1})).shape == (100, 4, 4)


def test_unknown_chunk_sizes_are_refused() -> None:
    x = da.from_array(np.zeros((100, 4, 4)), chunks=(30, 4, 4))
    unknown = x[x[:, 0, 0] == 0]
    assert math.isnan(unknown.shape[0])
    with pytest.raises(simlie.ShapeError, match="compute_chunk_sizes"):
        chunked.exp(unknown)


@pytest.mark.parametrize(
    ("build", "error"),
    [
        (lambda: chunked.exp(da.zeros((10, 3, 4))), simlie.ShapeError),
        (lambda: chunked.exp(da.zeros((10, 7))), simlie.ShapeError),
        (lambda: chunked.hat(da.zeros((10, 6))), simlie.ShapeError),
        (lambda: chunked.log(da.zeros((10, 4, 4), dtype=complex)), simlie.DTypeError),
        (lambda: chunked.log(da.zeros((10, 4, 4)), tol=-1.0), simlie.ParameterError),
        (lambda: chunked.map_elements(simlie.exp, da.zeros((10, 4, 4)), 4), simlie.ShapeError),
        (lambda: chunked.map_elements(simlie.exp, da.zeros((10, 4, 4)), 0), simlie.ShapeError),
    ],
    ids=["not-square", "a-vector-to-exp", "six-vector", "complex", "tol", "ndim-4", "ndim-0"],
)
def test_malformed_input_fails_when_the_graph_is_built(
    build: Callable[[], Any], error: type[Exception]
) -> None:
    with pytest.raises(error):
        build()


def test_empty_batches() -> None:
    assert_same_bits(chunked.exp(da.zeros((0, 4, 4))).compute(), np.zeros((0, 4, 4)))
    got = chunked.hat(da.zeros((3, 0, 7), chunks=(1, 1, 7))).compute()
    assert got.shape == (3, 0, 4, 4)


def test_other_dtypes_give_float64_as_numpy() -> None:
    xi = mixed_tangents(3000, seed=5)[:, 3:]
    small = np.concatenate([np.zeros((3000, 3)), np.clip(xi, -3, 3)], axis=1)
    for dtype in (np.float32, np.int64):
        x = (small * 100).astype(dtype)
        out = chunked.right_jacobian(da.from_array(x, chunks=(1000, 7)))
        assert out.dtype == np.float64
        assert_same_bits(out.compute(), simlie.right_jacobian(x))


def test_numpy_input_is_wrapped(group: np.ndarray) -> None:
    out = chunked.log(group[:100])
    assert isinstance(out, da.Array)
    assert_same_bits(out.compute(), simlie.log(group[:100]))


def test_module_examples() -> None:
    result = doctest.testmod(chunked, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
