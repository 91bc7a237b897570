"""simlie beside its peers: scipy, GTSAM and pypose, in one process on the same inputs.

Three parts, in this order:

(a) Conventions.  For each peer, which ordering of simlie's 7-vector ``(u, w, lam)`` and
    which matrix make the peer's exp equal to ``scipy.linalg.expm`` of the 4x4 hat, on a few
    generic inputs (all six block orderings are tried, so a peer that matches none is
    reported as such).
(b) Accuracy per regime against the 50-digit mpmath reference of ``tests/reference.py``,
    on fixed-seed samples of the regimes of ``tests/strategies.py`` (hypothesis strategies
    under ``@seed``: the same inputs on every run with the same hypothesis version).  Errors
    are normwise, ``||A_hat - A||_F / ||A||_F`` in units of 2^-52, max and median; failures
    (exceptions, non-finite results, complex logs, the other branch at theta = pi) are
    counted apart.
(c) Per-element time at batch 10^4 and 10^5 (best of ``--repeat``), on the mixed inputs of
    ``benchmarks/bench_sim3.py``.  Peers without a batch API run in a Python loop; a loop
    that would take long is timed on its first elements only.  Everything runs on one
    thread (torch.set_num_threads(1); the script re-executes itself with the BLAS thread
    variables set to 1).

RotationSpline against SimSpline is ``benchmarks/bench_interpolate.py``, not repeated here.
The tables are printed and written to ``docs/peers_report.rst.inc`` (included by
``docs/peers.rst``).  Peers that are not installed are reported as missing.

    python benchmarks/bench_peers.py [--samples 60] [--sizes 10000 100000] [--repeat 3]

Needs the ``bench`` extra (``make bench-peers``: gtsam, pypose, and torch installed first).
"""

from __future__ import annotations

import argparse
import datetime
import importlib.metadata
import itertools
import math
import os
import platform
import statistics
import sys
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
REPORT = ROOT / "docs" / "peers_report.rst.inc"
EPS = 2.0**-52
FLIP_WINDOW = 32 * EPS  # as tests/test_log.py: below it the axis sign is float noise
BLOCKS = {"u": slice(0, 3), "w": slice(3, 6), "lam": slice(6, 7)}

# ---------------------------------------------------------------------------
# Convention mappings (plain numpy: importable without the bench extra)


def reorder(xi: np.ndarray, order: tuple[str, ...]) -> np.ndarray:
    """simlie's 7-vector ``(u, w, lam)`` with its blocks in ``order``, e.g. ("w", "u", "lam")."""
    xi = np.asarray(xi, dtype=np.float64)
    return np.concatenate([xi[..., BLOCKS[b]] for b in order], axis=-1)


def unorder(v: np.ndarray, order: tuple[str, ...]) -> np.ndarray:
    """Inverse of :func:`reorder`: a 7-vector with blocks in ``order`` back to ``(u, w, lam)``."""
    v = np.asarray(v, dtype=np.float64)
    sizes = {"u": 3, "w": 3, "lam": 1}
    parts, start = {}, 0
    for b in order:
        parts[b] = v[..., start : start + sizes[b]]
        start += sizes[b]
    return np.concatenate([parts["u"], parts["w"], parts["lam"]], axis=-1)


GTSAM_ORDER = ("w", "u", "lam")
PYPOSE_ORDER = ("u", "w", "lam")


def hat3(w: np.ndarray) -> np.ndarray:
    """Skew matrices (..., 3, 3) of (..., 3): hat3(w) @ x = w x x."""
    w = np.asarray(w, dtype=np.float64)
    out = np.zeros((*w.shape[:-1], 3, 3))
    out[..., 0, 1], out[..., 0, 2] = -w[..., 2], w[..., 1]
    out[..., 1, 0], out[..., 1, 2] = w[..., 2], -w[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -w[..., 1], w[..., 0]
    return out


def simlie_hat(xi: np.ndarray) -> np.ndarray:
    """(..., 7) (u, w, lam) -> [[lam I + hat3(w), u], [0, 0]] (..., 4, 4)."""
    xi = np.asarray(xi, dtype=np.float64)
    x = np.zeros((*xi.shape[:-1], 4, 4))
    x[..., :3, :3] = hat3(xi[..., 3:6]) + xi[..., 6, None, None] * np.eye(3)
    x[..., :3, 3] = xi[..., 0:3]
    return x


def gtsam_hat(v: np.ndarray) -> np.ndarray:
    """GTSAM's ``Similarity3::Hat`` of (w, u, lam): [[hat3(w), u], [0, -lam]]."""
    v = np.asarray(v, dtype=np.float64)
    x = np.zeros((*v.shape[:-1], 4, 4))
    x[..., :3, :3] = hat3(v[..., 0:3])
    x[..., :3, 3] = v[..., 3:6]
    x[..., 3, 3] = -v[..., 6]
    return x


def simlie_to_gtsam_matrix(a: np.ndarray) -> np.ndarray:
    """[[s R, w], [0, 1]] -> GTSAM's [[R, w / s], [0, 1 / s]] (the same matrix / s)."""
    return np.asarray(a, dtype=np.float64) / similarity_scale(a)[..., None, None]


def gtsam_to_simlie_matrix(m: np.ndarray) -> np.ndarray:
    """GTSAM's [[R, t], [0, 1/s]] -> [[s R, s t], [0, 1]] (divide by the corner)."""
    m = np.asarray(m, dtype=np.float64)
    return m / m[..., 3:4, 3:4]


def similarity_scale(a: np.ndarray) -> np.ndarray:
    """s = det(M)^(1/3) of the 3x3 block, with an exact power-of-two prescale (no overflow
    for s up to 1e300; for M = I + tiny it gives s = 1 exactly, so M / s = M)."""
    m = np.asarray(a, dtype=np.float64)[..., :3, :3]
    size = np.max(np.abs(m), axis=(-2, -1))
    e = np.rint(np.log2(np.where(size > 0, size, 1.0))).astype(int)
    scaled = np.ldexp(m, -e[..., None, None])
    return np.ldexp(np.cbrt(np.linalg.det(scaled)), e)


def split_similarity(a: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """(R, t, s) of one SIM(3) matrix in GTSAM's sense: R = M / s, t = w / s."""
    s = float(similarity_scale(a))
    a = np.asarray(a, dtype=np.float64)
    return a[:3, :3] / s, a[:3, 3] / s, s


def quat_xyzw_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix of a quaternion stored scalar-last (x, y, z, w), as pypose stores it."""
    x, y, z, w = (np.asarray(q, dtype=np.float64)[..., i] for i in range(4))
    n = np.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    rows = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def similarity_to_pypose_vector(a: np.ndarray) -> np.ndarray:
    """(..., 4, 4) [[s R, w], [0, 1]] -> pypose's Sim3 storage (w, q_xyzw, s) (..., 8).

    s as :func:`similarity_scale`, q from scipy's ``Rotation.from_matrix(M / s)``
    (scalar-last, like pypose).  Used instead of ``pypose.mat2Sim3``, whose own conversion
    fails for s <= 1e-5 and s >~ 5.6e102 and takes O(n^2) memory (docs/peers.rst).
    """
    from scipy.spatial.transform import Rotation

    a = np.asarray(a, dtype=np.float64)
    s = similarity_scale(a)
    m = a[..., :3, :3] / s[..., None, None]
    q = Rotation.from_matrix(m.reshape(-1, 3, 3)).as_quat().reshape(*a.shape[:-2], 4)
    return np.concatenate([a[..., :3, 3], q, s[..., None]], axis=-1)


def pypose_vector_to_matrix(v: np.ndarray) -> np.ndarray:
    """pypose's Sim3 storage (t, q_xyzw, s) -> [[s R(q), t], [0, 1]]."""
    v = np.asarray(v, dtype=np.float64)
    a = np.zeros((*v.shape[:-1], 4, 4))
    a[..., :3, :3] = v[..., 7, None, None] * quat_xyzw_to_matrix(v[..., 3:7])
    a[..., :3, 3] = v[..., 0:3]
    a[..., 3, 3] = 1.0
    return a


# ---------------------------------------------------------------------------
# The libraries, behind one interface


@dataclass
class Library:
    """One implementation: per-element exp/log in simlie's layout, and batch kernels to time.

    ``exp_one(xi)`` returns the 4x4 similarity [[s R, w], [0, 1]] (a float array, or an
    exact mpmath matrix when the library's output needs a product to get there, so the
    conversion adds no rounding); ``log_one(A)`` returns the 4x4 algebra matrix.
    ``prepare_*`` convert the timing inputs once (not timed); ``time_*`` run on them.
    """

    name: str
    version: str
    exp_one: Callable[[np.ndarray], Any]
    log_one: Callable[[np.ndarray], np.ndarray]
    prepare_exp: Callable[[np.ndarray], Any]
    time_exp: Callable[[Any], Any]
    prepare_log: Callable[[np.ndarray], Any]
    time_log: Callable[[Any], Any]
    exp_loop: bool = False
    log_loop: bool = False
    notes: list[str] = field(default_factory=list)


def _version(dist: str) -> str:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def simlie_library() -> Library:
    import simlie

    return Library(
        "simlie",
        _version("simlie"),
        exp_one=lambda xi: simlie.exp(simlie_hat(xi)),
        log_one=simlie.log,
        prepare_exp=simlie_hat,
        time_exp=simlie.exp,
        prepare_log=lambda a: a,
        time_log=simlie.log,
        notes=["batched (NumPy)"],
    )


def _scipy_logm_real(a: np.ndarray) -> np.ndarray:
    import scipy.linalg

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = scipy.linalg.logm(a)
    if np.iscomplexobj(out):
        imag = float(np.max(np.abs(out.imag)))
        if imag > 1e-8 * max(float(np.max(np.abs(out.real))), 1e-300):
            raise ComplexLogError(f"complex logm, max |imag| = {imag:.3g}")
        out = out.real
    return np.asarray(out, dtype=np.float64)


class ComplexLogError(ArithmeticError):
    """scipy's logm returned a genuinely complex matrix (eigenvalue on the negative axis)."""


def scipy_library() -> Library:
    import scipy
    import scipy.linalg

    def expm_quiet(x: np.ndarray) -> np.ndarray:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            return scipy.linalg.expm(x)

    return Library(
        "scipy",
        scipy.__version__,
        exp_one=lambda xi: expm_quiet(simlie_hat(xi)),
        log_one=_scipy_logm_real,
        prepare_exp=simlie_hat,
        time_exp=expm_quiet,  # expm takes (..., n, n)
        prepare_log=lambda a: list(a),
        time_log=lambda mats: [_scipy_logm_real(m) for m in mats],
        log_loop=True,
        notes=["expm batched over (..., 4, 4)", "logm per matrix (Python loop), real part kept"],
    )


def _mp_similarity_from_gtsam(r: np.ndarray, t: np.ndarray, s: float) -> Any:
    """[[s R, s t], [0, 1]] as an exact mpmath matrix (products of two doubles fit)."""
    import mpmath as mp

    out = mp.eye(4)
    ms = mp.mpf(s)
    with mp.workdps(60):
        for i in range(3):
            for j in range(3):
                out[i, j] = ms * mp.mpf(float(r[i, j]))
            out[i, 3] = ms * mp.mpf(float(t[i]))
    return out


def gtsam_library() -> Library | None:
    try:
        import gtsam
    except ImportError:
        return None
    sim3 = gtsam.Similarity3

    def exp_one(xi: np.ndarray) -> Any:
        g = sim3.Expmap(reorder(xi, GTSAM_ORDER))
        return _mp_similarity_from_gtsam(g.rotation().matrix(), g.translation(), g.scale())

    def to_gtsam(a: np.ndarray) -> Any:
        r, t, s = split_similarity(a)
        return sim3(r, t, s)

    def log_one(a: np.ndarray) -> np.ndarray:
        return simlie_hat(unorder(sim3.Logmap(to_gtsam(a)), GTSAM_ORDER))

    return Library(
        "gtsam",
        _version("gtsam"),
        exp_one=exp_one,
        log_one=log_one,
        prepare_exp=lambda xi: list(reorder(xi, GTSAM_ORDER)),
        time_exp=lambda vs: [sim3.Expmap(v) for v in vs],
        prepare_log=lambda a: [to_gtsam(m) for m in a],
        time_log=lambda gs: [sim3.Logmap(g) for g in gs],
        exp_loop=True,
        log_loop=True,
        notes=[
            "Expmap/Logmap per element (Python loop over the pybind11 calls)",
            "log input: Similarity3(M / s, w / s, s), s = det(M)^(1/3)",
        ],
    )


def pypose_library() -> Library | None:
    try:
        import pypose as pp
        import torch
    except ImportError:
        return None
    torch.set_num_threads(1)

    def tensor(a: np.ndarray) -> Any:
        return torch.from_numpy(np.ascontiguousarray(a, dtype=np.float64))

    def exp_one(xi: np.ndarray) -> np.ndarray:
        return pp.sim3(tensor(reorder(xi, PYPOSE_ORDER))).Exp().matrix().numpy()

    def log_one(a: np.ndarray) -> np.ndarray:
        v = pp.Sim3(tensor(similarity_to_pypose_vector(a))).Log().tensor().numpy()
        return simlie_hat(unorder(v, PYPOSE_ORDER))

    def prepare_exp(xi: np.ndarray) -> Any:
        return pp.sim3(tensor(reorder(xi, PYPOSE_ORDER)))

    def prepare_log(a: np.ndarray) -> Any:
        return pp.Sim3(tensor(similarity_to_pypose_vector(a)))

    def run(fn: Callable[[Any], Any]) -> Callable[[Any], Any]:
        def timed(x: Any) -> Any:
            with torch.no_grad():
                return fn(x)

        return timed

    return Library(
        "pypose",
        _version("pypose"),
        exp_one=exp_one,
        log_one=log_one,
        prepare_exp=prepare_exp,
        time_exp=run(lambda s: s.Exp()),
        prepare_log=prepare_log,
        time_log=run(lambda s: s.Log()),
        notes=[
            "batched (torch, float64, 1 thread, no_grad)",
            "exp timed as sim3.Exp() (8-vector output; .matrix() not timed)",
            "log input: Sim3(t, q, s) with s = det(M)^(1/3), q from scipy's "
            "Rotation.from_matrix(M / s), t = w (not pp.mat2Sim3: see the findings); "
            "timed as Sim3.Log()",
        ],
    )


def libraries() -> tuple[list[Library], list[str]]:
    found, missing = [simlie_library(), scipy_library()], []
    for name, make in (("gtsam", gtsam_library), ("pypose", pypose_library)):
        lib = make()
        if lib is None:
            missing.append(name)
        else:
            found.append(lib)
    return found, missing


# ---------------------------------------------------------------------------
# (a) conventions


def _generic_tangents(n: int = 5, seed: int = 7) -> np.ndarray:
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
    theta = rng.uniform(0.3, 2.8, n)
    return np.concatenate(
        [rng.normal(size=(n, 3)), axis * theta[:, None], rng.uniform(-1, 1, (n, 1))], -1
    )


def _max_rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def _orderings() -> list[tuple[str, ...]]:
    return list(itertools.permutations(("u", "w", "lam")))


def _best_ordering(exp_matrix: Callable[[np.ndarray], np.ndarray], xis: np.ndarray) -> list:
    """(ordering, worst relative deviation from expm(simlie_hat(xi))) for all six orderings."""
    import scipy.linalg

    rows = []
    for order in _orderings():
        dev = 0.0
        for xi in xis:
            got = exp_matrix(reorder(xi, order))
            dev = max(dev, _max_rel(got, scipy.linalg.expm(simlie_hat(xi))))
        rows.append((order, dev))
    return sorted(rows, key=lambda r: r[1])


def check_conventions(libs: list[Library]) -> list[str]:
    """Lines of text: what each peer's convention is, and how close it matches expm."""
    import scipy.linalg

    xis = _generic_tangents()
    lines = []
    names = {lib.name for lib in libs}
    ours = simlie_library().exp_one
    expm_dev = max(_max_rel(ours(xi), scipy.linalg.expm(simlie_hat(xi))) for xi in xis)
    lines.append(
        f"simlie: exp(hat(u, w, lam)) = expm(hat(u, w, lam)) to {expm_dev:.2g} (relative, "
        f"Frobenius, worst of {len(xis)} generic inputs)."
    )
    if "gtsam" in names:
        lines += _gtsam_conventions(xis)
    if "pypose" in names:
        lines += _pypose_conventions(xis)
    return lines


CONVENTION_TOL = 1e-12


def _verdict(order: tuple[str, ...], dev: float, assumed: tuple[str, ...]) -> str:
    """Which tangent order matched expm, and whether it is the one the adapters assume."""
    if dev > CONVENTION_TOL:
        return (
            f"NO ordering makes exp equal expm(hat) within {CONVENTION_TOL:g} "
            f"(best {_fmt_order(order)})"
        )
    same = "as assumed here" if order == assumed else "NOT the order assumed here: invalid"
    return f"tangent order {_fmt_order(order)} matches within {CONVENTION_TOL:g} ({same})"


def _fmt_order(order: tuple[str, ...]) -> str:
    return "(" + ", ".join(order) + ")"


def _gtsam_conventions(xis: np.ndarray) -> list[str]:
    import gtsam
    import scipy.linalg

    sim3 = gtsam.Similarity3
    ranked = _best_ordering(lambda v: gtsam_to_simlie_matrix(sim3.Expmap(v).matrix()), xis)
    (order, dev), (order2, dev2) = ranked[0], ranked[1]
    own = max(
        _max_rel(sim3.Expmap(v).matrix(), scipy.linalg.expm(gtsam_hat(v)))
        for v in reorder(xis, GTSAM_ORDER)
    )
    hat_dev = max(
        float(np.max(np.abs(sim3.Hat(v) - gtsam_hat(v)))) for v in reorder(xis, GTSAM_ORDER)
    )
    g = sim3.Expmap(reorder(xis[0], GTSAM_ORDER))
    m = g.matrix()
    corner = abs(m[3, 3] * g.scale() - 1.0)
    trans = _max_rel(m[:3, 3], g.translation())
    rt = max(
        float(np.max(np.abs(sim3.Logmap(sim3.Expmap(v)) - v))) for v in reorder(xis, GTSAM_ORDER)
    )
    return [
        f"gtsam: {_verdict(order, dev, GTSAM_ORDER)}: Expmap(v).matrix() / its corner = "
        f"expm(simlie hat) to {dev:.2g}; next best ordering {_fmt_order(order2)} is off by "
        f"{dev2:.2g}.",
        f"gtsam: matrix() = [[R, t], [0, 1/s]] (corner * scale() - 1 = {corner:.2g}, "
        f"matrix()[:3, 3] = translation() to {trans:.2g}), i.e. simlie's matrix divided by s; "
        f"t = w / s.",
        f"gtsam: matrix() = expm(Hat(v)) with Hat(w, u, lam) = [[hat3(w), u], [0, -lam]] to "
        f"{own:.2g} (Hat itself matches that layout to {hat_dev:.2g}).",
        f"gtsam: Logmap(Expmap(v)) = v to {rt:.2g} (absolute).",
    ]


def _pypose_conventions(xis: np.ndarray) -> list[str]:
    import pypose as pp
    import scipy.linalg
    import torch

    def exp_matrix(v: np.ndarray) -> np.ndarray:
        return pp.sim3(torch.from_numpy(v)).Exp().matrix().numpy()

    ranked = _best_ordering(exp_matrix, xis)
    (order, dev), (order2, dev2) = ranked[0], ranked[1]
    store = 0.0
    for xi in xis:
        v = pp.sim3(torch.from_numpy(reorder(xi, PYPOSE_ORDER))).Exp().tensor().numpy()
        store = max(store, _max_rel(pypose_vector_to_matrix(v), scipy.linalg.expm(simlie_hat(xi))))
    rt = max(
        float(np.max(np.abs(pp.sim3(torch.from_numpy(xi)).Exp().Log().tensor().numpy() - xi)))
        for xi in xis
    )
    mats = np.stack([scipy.linalg.expm(simlie_hat(xi)) for xi in xis])
    ours = similarity_to_pypose_vector(mats)
    theirs = pp.mat2Sim3(torch.from_numpy(mats), check=False).tensor().numpy()
    flip = np.where(np.sum(ours[:, 3:7] * theirs[:, 3:7], axis=-1) < 0, -1.0, 1.0)
    theirs[:, 3:7] *= flip[:, None]  # q and -q are the same rotation
    conv = float(np.max(np.abs(ours - theirs)))
    return [
        f"pypose: {_verdict(order, dev, PYPOSE_ORDER)}: sim3(xi).Exp().matrix() = expm(simlie "
        f"hat) to {dev:.2g}; next best ordering {_fmt_order(order2)} is off by {dev2:.2g}.",
        f"pypose: Sim3 stores 8 numbers (t, q_x, q_y, q_z, q_w, s), quaternion scalar last; "
        f"[[s R(q), t], [0, 1]] = expm(simlie hat) to {store:.2g}; matrix() is simlie's matrix.",
        f"pypose: sim3(xi).Exp().Log() = xi to {rt:.2g} (absolute).",
        f"pypose: mat2Sim3(A) agrees with the conversion used here (s = det(M)^(1/3), scipy's "
        f"quaternion of M / s) to {conv:.2g} (absolute, up to the sign of q).",
    ]


# ---------------------------------------------------------------------------
# (b) accuracy


def _tests_on_path() -> None:
    tests = str(ROOT / "tests")
    if tests not in sys.path:
        sys.path.insert(0, tests)


def draw_samples(strategy: Any, n: int, seed_value: int) -> list[np.ndarray]:
    """``n`` examples of a hypothesis strategy, the same on every run (``@seed``, no DB)."""
    from hypothesis import HealthCheck, Phase, given, seed, settings

    out: list[np.ndarray] = []

    @seed(seed_value)
    @settings(
        max_examples=n,
        database=None,
        phases=[Phase.generate],
        deadline=None,
        suppress_health_check=list(HealthCheck),
    )
    @given(strategy)
    def collect(x: np.ndarray) -> None:
        out.append(np.array(x, dtype=np.float64, copy=True))

    collect()
    return out[:n]


@dataclass
class Cell:
    """Errors of one library on one regime (ulps), and its failures by kind."""

    errors: list[float] = field(default_factory=list)
    failures: dict[str, list[np.ndarray]] = field(default_factory=dict)
    flips_in_window: int = 0
    worst: np.ndarray | None = None

    def add(self, err: float, x: np.ndarray) -> None:
        if not self.errors or err > max(self.errors):
            self.worst = x
        self.errors.append(err)

    def fail(self, kind: str, x: np.ndarray) -> None:
        self.failures.setdefault(kind, []).append(x)

    def text(self) -> str:
        if self.errors:
            s = f"{_fmt(max(self.errors))} / {_fmt(statistics.median(self.errors))}"
        else:
            s = "-"
        nfail = sum(len(v) for v in self.failures.values())
        if nfail:
            kinds = ", ".join(f"{len(v)} {k}" for k, v in sorted(self.failures.items()))
            s += f" [{kinds}]"
        return s


def _fmt(v: float) -> str:
    if not math.isfinite(v):
        return "inf"
    if 0 < v < 0.01:
        return "<0.01"
    if v < 10:
        return f"{v:.2g}"
    if v < 1e4:
        return f"{v:.0f}"
    return f"{v:.1e}".replace("e+0", "e").replace("e+", "e")


def _error_ulps(approx: Any, ref: Any) -> float:
    import mpmath as mp
    from reference import DPS, fro, rel_err

    if not isinstance(approx, mp.matrix):
        return rel_err(approx, ref) / EPS
    with mp.workdps(DPS):
        diffs = [mp.fsub(approx[i, j], ref[i, j], exact=True) for i in range(4) for j in range(4)]
        return float(mp.sqrt(mp.fsum(d * d for d in diffs)) / fro(ref)) / EPS


def _is_finite(x: Any) -> bool:
    import mpmath as mp

    if isinstance(x, mp.matrix):
        return all(mp.isfinite(v) for v in x)
    return bool(np.all(np.isfinite(x)))


def _call(fn: Callable[[Any], Any], arg: Any) -> tuple[Any, str | None]:
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            out = fn(arg)
    except Exception as exc:
        return None, type(exc).__name__
    if not _is_finite(out):
        return None, "non-finite"
    return out, None


SMALL_BAND = (1e-12, 1e-2)


def small_band_params(n: int, seed_value: int) -> list[tuple[np.ndarray, np.ndarray, float, float]]:
    """(u, axis, theta, lam): theta and/or |lam| log-uniform in ``SMALL_BAND``, else generic.

    Not a simlie regime: it covers the peers' switch points (GTSAM switches to series at
    theta^2, lam^2 = 1e-9, pypose at theta, |lam| = 2^-52), which the regimes of
    ``tests/strategies.py`` (built around simlie's own switch radii) reach only by chance.
    """
    rng = np.random.default_rng(seed_value)
    lo, hi = np.log10(SMALL_BAND[0]), np.log10(SMALL_BAND[1])
    out = []
    for k in range(n):
        mode = k % 3  # theta small, lam small, both
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        theta = 10 ** rng.uniform(lo, hi) if mode != 1 else rng.uniform(0.0, 3.0)
        lam = 10 ** rng.uniform(lo, hi) if mode != 0 else rng.uniform(-3.0, 3.0)
        lam = -lam if rng.random() < 0.5 else lam
        out.append((rng.uniform(-2.0, 2.0, 3), axis, float(theta), float(lam)))
    return out


def exp_samples(regime: str, n: int, seed_value: int) -> list[np.ndarray]:
    from strategies import sim3_tangent

    if regime != "small_band":
        return draw_samples(sim3_tangent(regime, shape=()), n, seed_value)
    return [
        np.concatenate([u, theta * ax, [lam]])
        for u, ax, theta, lam in small_band_params(n, seed_value)
    ]


def log_samples(regime: str, n: int, seed_value: int) -> list[np.ndarray]:
    from strategies import group_matrix, sim3_group

    if regime != "small_band":
        return draw_samples(sim3_group(regime, shape=()), n, seed_value)
    out = []
    for u, ax, theta, lam in small_band_params(n, seed_value):
        qv = tuple(float(math.sin(theta / 2) * c) for c in ax)
        out.append(group_matrix(math.cos(theta / 2), qv, lam, tuple(float(c) for c in u)))
    return out


def exp_accuracy(libs: list[Library], samples: int) -> dict[str, dict[str, Cell]]:
    _tests_on_path()
    from reference import ref_exp_mp
    from strategies import ALGEBRA_REGIMES

    table: dict[str, dict[str, Cell]] = {}
    for k, regime in enumerate((*ALGEBRA_REGIMES, "small_band")):
        xis = exp_samples(regime, samples, 1000 + k)
        row = table[regime] = {lib.name: Cell() for lib in libs}
        for xi in xis:
            ref = ref_exp_mp(simlie_hat(xi))
            for lib in libs:
                out, failure = _call(lib.exp_one, xi)
                if failure:
                    row[lib.name].fail(failure, xi)
                else:
                    row[lib.name].add(_error_ulps(out, ref), xi)
    return table


def _omega(x: np.ndarray) -> np.ndarray:
    return np.array([x[2, 1] - x[1, 2], x[0, 2] - x[2, 0], x[1, 0] - x[0, 1]]) / 2


def log_accuracy(libs: list[Library], samples: int) -> dict[str, dict[str, Cell]]:
    _tests_on_path()
    import mpmath as mp
    from reference import AmbiguousLogError, ref_log_details
    from strategies import GROUP_REGIMES

    table: dict[str, dict[str, Cell]] = {}
    for k, regime in enumerate((*GROUP_REGIMES, "small_band")):
        mats = log_samples(regime, samples, 2000 + k)
        row = table[regime] = {lib.name: Cell() for lib in libs}
        for a in mats:
            try:
                shared = ref_log_details(a)
            except AmbiguousLogError:
                shared = None  # theta = pi to 50 digits: each result picks its own sign
            for lib in libs:
                cell = row[lib.name]
                out, failure = _call(lib.log_one, a)
                if failure:
                    cell.fail(failure, a)
                    continue
                ref = shared or ref_log_details(a, axis_hint=_omega(out))
                theta = float(ref.theta)
                om_ref = np.array([float(v) for v in ref.omega])
                if theta > 3.0 and float(np.dot(_omega(out), om_ref)) < 0:
                    # the other axis sign: a half-turn branch flip
                    delta = float(mp.pi - ref.theta)
                    if delta <= FLIP_WINDOW:
                        cell.flips_in_window += 1
                    cell.fail("flip", a)
                    continue
                cell.add(_error_ulps(out, ref.L), a)
    return table


# ---------------------------------------------------------------------------
# (c) speed

WORST_SHOWN = 64.0  # ulps: cells above it get their worst input printed
LOOP_BUDGET = 3.0  # seconds per timed run of a Python loop; longer loops run on a subset


def _best(fn: Callable[[Any], Any], arg: Any, repeat: int) -> float:
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn(arg)
        best = min(best, time.perf_counter() - t0)
    return best


@dataclass
class Timing:
    ns: float
    measured: int
    loop: bool


def _time_one(
    run: Callable[[Any], Any], prepare: Callable[[Any], Any], data: Any, loop: bool, repeat: int
) -> Timing:
    n = len(data)
    m = n
    if loop:  # estimate from 200 calls, then keep the run under LOOP_BUDGET
        probe = _best(run, prepare(data[:200]), 1) / 200
        m = min(n, max(1000, int(LOOP_BUDGET / max(probe, 1e-9))))
    prepared = prepare(data[:m])
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        t = _best(run, prepared, repeat)
    return Timing(t / m * 1e9, m, loop)


def speed(libs: list[Library], sizes: list[int], repeat: int) -> dict:
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from bench_sim3 import inputs  # the mixed inputs of the simlie benchmark

    import simlie

    out: dict = {}
    for n in sizes:
        x = inputs(n)
        xi = simlie.vee(x)
        a = simlie.exp(x)
        for lib in libs:
            out[("exp", n, lib.name)] = _time_one(
                lib.time_exp, lib.prepare_exp, xi, lib.exp_loop, repeat
            )
            out[("log", n, lib.name)] = _time_one(
                lib.time_log, lib.prepare_log, a, lib.log_loop, repeat
            )
    return out


# ---------------------------------------------------------------------------
# (d) output


def machine() -> dict[str, str]:
    cpu = "unknown CPU"
    cores = 0
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name") and cpu == "unknown CPU":
                cpu = line.split(":", 1)[1].strip()
            if line.startswith("processor"):
                cores += 1
    except OSError:
        pass
    load = " ".join(f"{v:.2f}" for v in os.getloadavg())
    return {"cpu": f"{cpu}, {cores} logical cores", "load": load, "os": platform.platform()}


def versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for dist in ("simlie", "numpy", "scipy", "mpmath", "hypothesis", "gtsam", "pypose", "torch"):
        out[dist] = _version(dist)
    return out


def _rows_table(header: list[str], rows: list[list[str]]) -> list[str]:
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    line = "  ".join("=" * w for w in widths)

    def fmt(r: list[str]) -> str:
        return "  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip()

    return [line, fmt(header), line, *(fmt(r) for r in rows), line]


def accuracy_rows(table: dict[str, dict[str, Cell]], names: list[str]) -> list[list[str]]:
    return [[regime, *(row[n].text() for n in names)] for regime, row in table.items()]


def speed_rows(times: dict, libs: list[Library], sizes: list[int]) -> list[list[str]]:
    rows = []
    for op in ("exp", "log"):
        for lib in libs:
            cells = [op, lib.name]
            for n in sizes:
                t = times[(op, n, lib.name)]
                c = f"{t.ns:.0f}"
                if t.measured < n:
                    c += f" (first {t.measured})"
                cells.append(c)
            loop = lib.exp_loop if op == "exp" else lib.log_loop
            cells.append("Python loop" if loop else "batched")
            rows.append(cells)
    return rows


def failure_examples(table: dict[str, dict[str, Cell]], what: str) -> list[str]:
    """One reproducer per (regime, library, kind): the first failing input, exactly."""
    lines = []
    for regime, row in table.items():
        for name, cell in row.items():
            for kind, inputs in sorted(cell.failures.items()):
                extra = ""
                if kind == "flip":
                    extra = f", {cell.flips_in_window} of them with pi - theta <= 32 * 2^-52"
                lines.append(
                    f"{what} {name} {regime}: {len(inputs)} {kind}{extra}; first input "
                    f"{np.asarray(inputs[0]).tolist()!r}"
                )
    return lines


def worst_examples(table: dict[str, dict[str, Cell]], what: str, threshold: float) -> list[str]:
    """The input with the largest error, for every cell whose max exceeds ``threshold``."""
    lines = []
    for regime, row in table.items():
        for name, cell in row.items():
            if cell.errors and max(cell.errors) > threshold and cell.worst is not None:
                lines.append(
                    f"{what} {name} {regime}: {_fmt(max(cell.errors))} ulps at "
                    f"{np.asarray(cell.worst).tolist()!r}"
                )
    return lines


def write_report(path: Path, ctx: dict) -> None:
    stamp = ctx["when"]
    v = ctx["versions"]
    mach = ctx["machine"]
    vers = ", ".join(f"{k} {val}" for k, val in v.items())
    out = [
        f".. Generated by benchmarks/bench_peers.py on {stamp}; do not edit by hand.",
        f".. Machine: {mach['cpu']}; {mach['os']}; load average before timing {ctx['load']}.",
        f".. Versions: {vers}.",
        ".. Regenerate with: make bench-peers",
        "",
        f"Measured on {stamp} on **{mach['cpu']}** ({mach['os']}), load average "
        f"{ctx['load']} (1, 5, 15 min) before the timing run; {vers}.",
        "",
    ]
    if ctx["missing"]:
        out += [f"Not installed when this was generated: {', '.join(ctx['missing'])}.", ""]
    out += ["Conventions found", "^^^^^^^^^^^^^^^^^", ""]
    out += [f"* {line}" for line in ctx["conventions"]] + [""]
    names = ctx["names"]
    for title, key in (("exp", "exp_table"), ("log", "log_table")):
        t = f"Accuracy of {title}: max / median error in units of 2^-52"
        out += [t, "^" * len(t), ""]
        out += [*_rows_table(["regime", *names], accuracy_rows(ctx[key], names)), ""]
    out += [
        f"{ctx['samples']} inputs per regime (fixed seeds).  In brackets: inputs that failed "
        "(an exception by its type, ``non-finite``, ``flip``: the log's rotation axis has the "
        "opposite sign to the reference at a half-turn); the statistics are over the rest.",
        "",
    ]
    fails = ctx["failures"]
    if fails:
        out += ["Failing inputs (first of each kind)::", ""]
        out += [f"    {line}" for line in fails] + [""]
    if ctx["worst"]:
        out += [f"Worst inputs where the max error exceeds {WORST_SHOWN:g} ulps::", ""]
        out += [f"    {line}" for line in ctx["worst"]] + [""]
    sizes = ctx["sizes"]
    t = "Per-element time (ns), best of {}".format(ctx["repeat"])
    out += [t, "^" * len(t), ""]
    header = ["op", "library", *(f"batch {n}" for n in sizes), "how"]
    out += [*_rows_table(header, speed_rows(ctx["times"], ctx["libs"], sizes)), ""]
    out += [
        "Inputs: the mixed batch of ``benchmarks/bench_sim3.py`` (``inputs(n)``: generic, small "
        "angles, small scales).  Conversions into each library's types are done before the "
        "clock starts.  A Python loop's time includes the per-call overhead of the binding; "
        "``(first m)``: the loop was timed on the first m elements only.",
        "",
        "Notes on how each library was called:",
        "",
    ]
    for lib in ctx["libs"]:
        out.append(f"* {lib.name} {lib.version}: {'; '.join(lib.notes)}.")
    out.append("")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(out))


def print_tables(ctx: dict) -> None:
    names = ctx["names"]
    for title, key in (("exp", "exp_table"), ("log", "log_table")):
        print(f"\nAccuracy of {title} (max / median, units of 2^-52)")
        print("\n".join(_rows_table(["regime", *names], accuracy_rows(ctx[key], names))))
    if ctx["failures"]:
        print("\nFailures:")
        print("\n".join(ctx["failures"]))
    if ctx["worst"]:
        print(f"\nWorst inputs (max > {WORST_SHOWN:g} ulps):")
        print("\n".join(ctx["worst"]))
    print(f"\nPer-element time (ns), best of {ctx['repeat']}; load before: {ctx['load']}")
    header = ["op", "library", *(f"batch {n}" for n in ctx["sizes"]), "how"]
    print("\n".join(_rows_table(header, speed_rows(ctx["times"], ctx["libs"], ctx["sizes"]))))


THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def _single_threaded() -> None:
    """Re-run this script with the BLAS on one thread, unless it already is.

    The variables only act before numpy is imported; on a shared 2-core machine a
    multithreaded BLAS under load made scipy's expm 300 times slower.
    """
    if all(os.environ.get(v) == "1" for v in THREAD_VARS):
        return
    env = {**os.environ, **dict.fromkeys(THREAD_VARS, "1")}
    os.execve(sys.executable, [sys.executable, *sys.argv], env)


def main() -> None:
    _single_threaded()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=60, help="inputs per regime")
    parser.add_argument("--sizes", type=int, nargs="+", default=[10_000, 100_000])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--output", type=Path, default=REPORT)
    parser.add_argument("--no-write", action="store_true", help="print only")
    args = parser.parse_args()
    libs, missing = libraries()
    names = [lib.name for lib in libs]
    print("Libraries:", ", ".join(f"{lib.name} {lib.version}" for lib in libs))
    if missing:
        print("Not installed (skipped):", ", ".join(missing))
    t0 = time.perf_counter()
    conventions = check_conventions(libs)
    print("\nConventions")
    print("\n".join(f"  {line}" for line in conventions))
    exp_table = exp_accuracy(libs, args.samples)
    log_table = log_accuracy(libs, args.samples)
    print(f"(accuracy: {time.perf_counter() - t0:.0f} s)")
    load = " ".join(f"{v:.2f}" for v in os.getloadavg())
    t1 = time.perf_counter()
    times = speed(libs, args.sizes, args.repeat)
    print(f"(timing: {time.perf_counter() - t1:.0f} s)")
    ctx = {
        "when": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "machine": machine(),
        "versions": versions(),
        "load": load,
        "missing": missing,
        "conventions": conventions,
        "names": names,
        "libs": libs,
        "exp_table": exp_table,
        "log_table": log_table,
        "failures": failure_examples(exp_table, "exp") + failure_examples(log_table, "log"),
        "worst": worst_examples(exp_table, "exp", WORST_SHOWN)
        + worst_examples(log_table, "log", WORST_SHOWN),
        "samples": args.samples,
        "sizes": args.sizes,
        "repeat": args.repeat,
        "times": times,
    }
    print_tables(ctx)
    if not args.no_write:
        write_report(args.output, ctx)
        print(f"\nwrote {args.output}")


if __name__ == "__main__":
    main()
