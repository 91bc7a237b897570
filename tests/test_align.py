"""simlie.align against an independent 50-digit reference, in every regime, and its refusals.

The reference (:func:`ref_align`) solves the same problem from the exact float64 input
with mpmath at 50 digits by Horn's quaternion method (the largest eigenvector of a 4x4
symmetric matrix), not by the SVD that simlie uses.  Each result is held to the bound
that ``derivations/align.py`` and ``simlie.align`` derive, in terms of the problem's
conditioning ``kappa = sigma_p sigma_q / g`` (``g = sigma_2 + d sigma_3``, half the top
eigengap of Horn's matrix):

* rotation angle <= sqrt(2) eta_N kappa + 16 eps, ``eta_N = (3 ceil(log2 N) + 70) eps``;
* scale, relatively, <= (3 kappa + 2) eta_N + 2 eps;
* translation and residual: the propagation of those through ``t = mu_q - s R mu_p``
  and the centred residuals (:func:`bounds`).

A naive implementation (mean, subtract, SVD) is run through the same bound on the
regimes where it loses digits, and must fail it: the bound can fail.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import mpmath as mp
import numpy as np
import pytest
from reference import DPS, EPS

import simlie
import simlie.alignment as align_module
from derivations import align as derivation

RNG = np.random.default_rng(20261217)


def eta(n: int) -> float:
    """The rounding level of the computed cross-covariance (derivations/align.py)."""
    return (3 * max(1, math.ceil(math.log2(n))) + 70) * EPS


# --- the reference ------------------------------------------------------------------------


@dataclass
class Ref:
    sr: mp.matrix  # s R
    r: mp.matrix
    s: Any
    t: mp.matrix
    residual: Any
    g: Any  # sigma_2 + d sigma_3
    size: Any  # sigma_p sigma_q
    mu_p: Any  # |mu_p|
    mu_q: Any
    rms_p: Any  # sigma_p / sqrt(W)
    rms_q: Any


def _horn(m: mp.matrix) -> mp.matrix:
    """Horn's N for S = sum w p' q'^T (S[a, b] = sum w p'_a q'_b)."""
    sxx, sxy, sxz = m[0, 0], m[0, 1], m[0, 2]
    syx, syy, syz = m[1, 0], m[1, 1], m[1, 2]
    szx, szy, szz = m[2, 0], m[2, 1], m[2, 2]
    return mp.matrix(
        [
            [sxx + syy + szz, syz - szy, szx - sxz, sxy - syx],
            [syz - szy, sxx - syy - szz, sxy + syx, szx + sxz],
            [szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy],
            [sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz],
        ]
    )


def _quat_rotation(q: list[Any]) -> mp.matrix:
    w, x, y, z = q
    return mp.matrix(
        [
            [w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z],
        ]
    )


def ref_align(p: np.ndarray, q: np.ndarray, w: np.ndarray | None, scale: bool) -> Ref:
    """The exact fit of one problem (N, 3), at 50 digits, by Horn's quaternion method."""
    with mp.workdps(DPS):
        n = p.shape[0]
        ws = [mp.mpf(1)] * n if w is None else [mp.mpf(float(x)) for x in w]
        pm = [[mp.mpf(float(x)) for x in row] for row in p]
        qm = [[mp.mpf(float(x)) for x in row] for row in q]
        tw = mp.fsum(ws)
        mu_p = [mp.fsum(ws[i] * pm[i][a] for i in range(n)) / tw for a in range(3)]
        mu_q = [mp.fsum(ws[i] * qm[i][a] for i in range(n)) / tw for a in range(3)]
        cp = [[pm[i][a] - mu_p[a] for a in range(3)] for i in range(n)]
        cq = [[qm[i][a] - mu_q[a] for a in range(3)] for i in range(n)]
        s_pq = mp.matrix(3, 3)
        for a in range(3):
            for b in range(3):
                s_pq[a, b] = mp.fsum(ws[i] * cp[i][a] * cq[i][b] for i in range(n))
        sp2 = mp.fsum(ws[i] * cp[i][a] ** 2 for i in range(n) for a in range(3))
        sq2 = mp.fsum(ws[i] * cq[i][a] ** 2 for i in range(n) for a in range(3))
        evals, evecs = mp.eigsy(_horn(s_pq))
        order = sorted(range(4), key=lambda k: evals[k])
        top = order[-1]
        quat = [evecs[k, top] for k in range(4)]
        r = _quat_rotation(quat)
        s = evals[top] / sp2 if scale else mp.mpf(1)
        mp_p, mp_q = mp.matrix(mu_p), mp.matrix(mu_q)
        t = mp_q - s * r * mp_p
        res2 = mp.mpf(0)
        for i in range(n):
            e = mp.matrix(cq[i]) - s * r * mp.matrix(cp[i])
            res2 += ws[i] * sum(e[a] ** 2 for a in range(3))
        return Ref(
            sr=s * r,
            r=r,
            s=s,
            t=t,
            residual=mp.sqrt(res2 / tw),
            g=(evals[top] - evals[order[-2]]) / 2,
            size=mp.sqrt(sp2 * sq2),
            mu_p=mp.norm(mp_p),
            mu_q=mp.norm(mp_q),
            rms_p=mp.sqrt(sp2 / tw),
            rms_q=mp.sqrt(sq2 / tw),
        )


# --- the bound ----------------------------------------------------------------------------


def bounds(ref: Ref, n: int, scale: bool) -> dict[str, float]:
    """The derived error bounds of angle, relative scale, translation and residual."""
    e = eta(n)
    kappa = float(ref.size / ref.g)
    angle = math.sqrt(2) * e * kappa + 16 * EPS
    rel_s = (3 * kappa + 2) * e + 2 * EPS if scale else 0.0
    s = float(ref.s)
    turn = angle + rel_s + 4 * EPS  # |delta(s R)| / s
    t = (e + 3 * EPS) * float(ref.mu_q + ref.rms_q) + s * (e + turn) * float(ref.mu_p + ref.rms_p)
    residual = (e + 2 * EPS) * float(ref.rms_q + s * ref.rms_p) + s * turn * float(ref.rms_p)
    return {"angle": angle, "scale": rel_s, "translation": t, "residual": residual}


def errors(transform: np.ndarray, residual: float, ref: Ref) -> dict[str, float]:
    """Measured errors of one result against the reference, in mpmath."""
    with mp.workdps(DPS):
        a = mp.matrix(transform[:3, :3].tolist())
        s_hat = mp.cbrt(mp.det(a))
        r_hat = a / s_hat
        rel = r_hat.T * ref.r
        cos = max(min((rel[0, 0] + rel[1, 1] + rel[2, 2] - 1) / 2, 1), -1)
        skew = mp.sqrt(
            (rel[2, 1] - rel[1, 2]) ** 2
            + (rel[0, 2] - rel[2, 0]) ** 2
            + (rel[1, 0] - rel[0, 1]) ** 2
        )
        angle = mp.atan2(skew / 2, cos)
        t_err = mp.norm(mp.matrix(transform[:3, 3].tolist()) - ref.t)
        return {
            "angle": float(angle),
            "scale": float(abs(s_hat - ref.s) / ref.s),
            "translation": float(t_err),
            "residual": float(abs(mp.mpf(float(residual)) - ref.residual)),
        }


def assert_within(
    p: np.ndarray,
    q: np.ndarray,
    w: np.ndarray | None,
    transform: np.ndarray,
    residual: float,
    scale: bool = True,
) -> dict[str, float]:
    """The result of one problem is within the derived bound; returns err / bound."""
    ref = ref_align(p, q, w, scale)
    bound = bounds(ref, p.shape[0], scale)
    err = errors(transform, residual, ref)
    ratios = {k: err[k] / bound[k] for k in err if bound[k] > 0}
    assert all(r <= 1 for r in ratios.values()), (err, bound)
    return ratios


# --- problems -------------------------------------------------------------------------------


def similarity(rng: np.random.Generator, log_s: float = 0.0, t_scale: float = 1.0) -> np.ndarray:
    axis = rng.normal(size=3)
    return simlie.from_parts(
        rotation_vector=axis / np.linalg.norm(axis) * rng.uniform(0.1, 3.0),
        translation=rng.normal(size=3) * t_scale,
        log_scale=log_s,
    )


def problem(
    n: int = 12,
    *,
    spread: tuple[float, float, float] = (1.0, 1.0, 1.0),
    offset: float = 0.0,
    log_s: float = 0.0,
    noise: float = 1e-3,
    t_scale: float = 1.0,
    rng: np.random.Generator = RNG,
) -> tuple[np.ndarray, np.ndarray]:
    """P (n, 3) an ellipsoidal cloud of the given spreads around ``offset``, Q = A P +
    noise (relative to Q's spread)."""
    basis = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    p = (rng.normal(size=(n, 3)) * np.asarray(spread)) @ basis.T + offset * rng.normal(size=3)
    a = similarity(rng, log_s, t_scale)
    with np.errstate(all="raise"):
        q = p @ a[:3, :3].T + a[:3, 3]
    q = q + noise * math.exp(log_s) * max(spread) * rng.normal(size=q.shape)
    return p, q


# --- accuracy in every regime ---------------------------------------------------------------

REGIMES = {
    "generic": {},
    "exact fit": {"noise": 0.0},
    "offset 1e8": {"offset": 1e8},
    "offset 1e15": {"offset": 1e15, "noise": 1e-2},
    "offset 1e300": {"offset": 1e300, "spread": (1e290, 1e290, 1e290), "t_scale": 1e299},
    "tiny 1e-300": {"spread": (1e-300, 1e-300, 1e-300), "t_scale": 1e-300},
    "scale 1e-150 -> 1e150": {"spread": (1e-150,) * 3, "log_s": 690.0, "t_scale": 1e150},
    "scale 1e150 -> 1e-150": {"spread": (1e150,) * 3, "log_s": -690.0, "t_scale": 1e-150},
    "nearly coplanar 1e-8": {"spread": (1.0, 0.7, 1e-8), "noise": 1e-10},
    "coplanar 1e-14": {"spread": (1.0, 0.5, 1e-14), "noise": 0.0},
    "nearly collinear 1e-5": {"spread": (1.0, 1e-5, 1e-5), "noise": 1e-9},
    "noisy": {"noise": 0.3},
    "many points": {"n": 2000},
}


@pytest.mark.parametrize("scale", [True, False])
@pytest.mark.parametrize("regime", sorted(REGIMES))
def test_within_derived_bound(regime: str, scale: bool) -> None:
    opts = dict(REGIMES[regime])
    if not scale:  # a rigid fit of a rigid motion, in the clouds' own units
        opts["log_s"] = 0.0
        opts["t_scale"] = max(opts.get("spread", (1.0,)))
    rng = np.random.default_rng(abs(hash(regime)) % 2**32)
    for _ in range(3):
        p, q = problem(rng=rng, **opts)
        fit = simlie.align(p, q, scale=scale)
        assert_within(p, q, None, fit.transform, float(fit.residual), scale)
        assert fit.condition >= 1


def test_forced_reflection_is_fitted_by_the_best_rotation() -> None:
    # Q a mirror image of an anisotropic P: det H < 0, the rotation flips the thin axis.
    rng = np.random.default_rng(3)
    p = rng.normal(size=(20, 3)) * [3.0, 2.0, 0.5]
    q = p * [1.0, 1.0, -1.0] + 0.01 * rng.normal(size=p.shape)
    fit = simlie.align(p, q)
    ref = ref_align(p, q, None, True)
    assert float(mp.det(ref.r)) > 0 and np.linalg.det(fit.transform[:3, :3]) > 0
    assert_within(p, q, None, fit.transform, float(fit.residual))


def test_weights_and_broadcasting() -> None:
    rng = np.random.default_rng(5)
    n = 9
    p = rng.normal(size=(3, 1, n, 3))
    a = similarity(rng, 0.3)
    q = p @ a[:3, :3].T + a[:3, 3] + 0.05 * rng.normal(size=(3, 2, n, 3))
    w = rng.uniform(0.0, 2.0, size=(2, n))
    w[1, :2] = 0.0  # zero-weight points are ignored
    q[:, 1, 0] = 1e6  # ... even when far away
    fit = simlie.align(p, q, w)
    assert fit.transform.shape == (3, 2, 4, 4) and fit.residual.shape == (3, 2)
    for i in range(3):
        for j in range(2):
            assert_within(p[i, 0], q[i, j], w[j], fit.transform[i, j], float(fit.residual[i, j]))
    # A weight scaled by any power of two gives the same fit (weights are relative).
    again = simlie.align(p, q, w * 2.0**-900)
    assert np.array_equal(again.transform, fit.transform)


def test_shapes_empty_and_unbatched() -> None:
    p, q = problem()
    one = simlie.align(p, q)
    assert one.transform.shape == (4, 4) and np.ndim(one.residual) == 0
    batched = simlie.align(p[None], q[None])
    assert batched.transform.shape == (1, 4, 4)
    assert np.array_equal(batched.transform[0], one.transform)
    empty = simlie.align(np.zeros((0, 5, 3)), np.zeros((0, 5, 3)))
    assert empty.transform.shape == (0, 4, 4) and empty.residual.shape == (0,)


def test_result_is_a_similarity_and_residual_recomputes() -> None:
    """The transform is in SIM(3) (simlie's own membership test) and the residual is the
    RMS of Q - A P recomputed at 50 digits from the returned A (to the bound)."""
    p, q = problem(40, noise=0.1)
    fit = simlie.align(p, q)
    simlie.log(fit.transform)  # raises NotInGroupError if not a similarity
    ref = ref_align(p, q, None, True)
    b = bounds(ref, 40, True)
    with mp.workdps(DPS):
        a = mp.matrix(fit.transform.tolist())
        total = mp.mpf(0)
        for pi, qi in zip(p, q, strict=True):
            image = a * mp.matrix([*map(float, pi), 1.0])
            total += sum((mp.mpf(float(qi[k])) - image[k]) ** 2 for k in range(3))
        recomputed = mp.sqrt(total / 40)
    assert abs(float(recomputed) - float(fit.residual)) <= 2 * b["residual"]


def test_naive_formula_fails_the_bound() -> None:
    """Mean-then-subtract without a representative point loses ~log10(offset / spread)
    digits: the same bound rejects it (the check can fail)."""

    def naive(p: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, float]:
        mp_, mq_ = p.mean(axis=0), q.mean(axis=0)
        cp, cq = p - mp_, q - mq_
        u, sv, vt = np.linalg.svd(cq.T @ cp)
        d = np.sign(np.linalg.det(u) * np.linalg.det(vt))
        r = u @ np.diag([1, 1, d]) @ vt
        s = (sv[0] + sv[1] + d * sv[2]) / (cp**2).sum()
        out = np.eye(4)
        out[:3, :3], out[:3, 3] = s * r, mq_ - s * r @ mp_
        return out, float(np.sqrt(((cq - s * cp @ r.T) ** 2).sum() / len(p)))

    rng = np.random.default_rng(11)
    p, q = problem(50, offset=1e9, noise=1e-6, rng=rng)
    with pytest.raises(AssertionError):
        assert_within(p, q, None, *naive(p, q))
    fit = simlie.align(p, q)
    assert_within(p, q, None, fit.transform, float(fit.residual))


def test_svd_backward_error_assumption() -> None:
    """eta_N takes LAPACK's 3x3 SVD backward error as <= 64 eps |H|_2 (an assumption, not
    derived): measured here on matrices with singular values spread over 30 decades and
    columns scaled over 26 (the largest seen is about 49 eps), and U, V orthogonal to
    16 eps (about 8.5 eps seen)."""
    rng = np.random.default_rng(2)
    qa = np.linalg.qr(rng.normal(size=(4000, 3, 3)))[0]
    qb = np.linalg.qr(rng.normal(size=(4000, 3, 3)))[0]
    sv = np.exp(-rng.uniform(0.0, 69.0, size=(4000, 3)))
    sv[:, 0] = 1.0
    cols = rng.normal(size=(4000, 3, 3)) * np.exp(rng.uniform(-30, 30, size=(4000, 1, 3)))
    for h in ((qa * sv[:, None, :]) @ qb, cols):
        u, s, vt = np.linalg.svd(h)
        with mp.workdps(40):  # the product U S V^T exactly enough, to see the SVD's error
            back = max(
                float(
                    mp.norm(
                        mp.matrix(u[i].tolist())
                        * mp.diag(s[i].tolist())
                        * mp.matrix(vt[i].tolist())
                        - mp.matrix(h[i].tolist())
                    )
                )
                / s[i, 0]
                for i in np.argsort(
                    -np.linalg.norm((u * s[:, None, :]) @ vt - h, axis=(1, 2)) / s[:, 0]
                )[:20]
            )
        assert back <= 64 * EPS, back / EPS
        for m in (u, vt):
            assert np.abs(np.swapaxes(m, 1, 2) @ m - np.eye(3)).max() <= 16 * EPS


# --- refusals ---------------------------------------------------------------------------------


def _line(n: int, direction: tuple[float, ...] = (1.0, 0.0, 0.0)) -> np.ndarray:
    return np.outer(np.arange(n, dtype=float) - 2.0, direction)


def test_degenerate_configurations_name_the_element_and_why() -> None:
    p, q = problem(8)
    cases = {
        "equal P": (np.broadcast_to(p[0], p.shape), q, "all points of P"),
        "equal Q": (p, np.broadcast_to(q[0], q.shape), "all points of Q"),
        "collinear P": (_line(8), q, "collinear"),
        "collinear Q": (p, _line(8), "collinear"),
        # Q = -P (point reflection) of an isotropic cloud: det H < 0, sigma_2 = sigma_3.
        "forced reflection": (
            np.vstack([np.eye(3), -np.eye(3)]),
            -np.vstack([np.eye(3), -np.eye(3)]),
            "reflection",
        ),
    }
    for name, (pc, qc, why) in cases.items():
        n = pc.shape[0]
        pb = np.broadcast_to(p[:n], (2, 3, n, 3)).copy()
        qb = np.broadcast_to(q[:n], (2, 3, n, 3)).copy()
        pb[1, 2], qb[1, 2] = pc, qc
        with pytest.raises(simlie.DegenerateAlignmentError, match=why) as info:
            simlie.align(pb, qb)
        assert "(1, 2)" in str(info.value), (name, str(info.value))
        assert isinstance(info.value, simlie.SimlieError)


def test_too_few_points_and_weights() -> None:
    p, q = problem(6)
    with pytest.raises(simlie.DegenerateAlignmentError, match="at least 3"):
        simlie.align(p[:2], q[:2])
    w = np.ones((2, 6))
    w[1, 2:] = 0.0
    with pytest.raises(simlie.DegenerateAlignmentError, match=r"\(1,\).*only 2 points"):
        simlie.align(p, q, w)
    with pytest.raises(simlie.DegenerateAlignmentError, match="only 0 points"):
        simlie.align(p, q, np.zeros(6))
    # Three points of positive weight, not collinear: fine (and exact).
    w3 = np.zeros(6)
    w3[:3] = 1.0
    fit = simlie.align(p, q, w3)
    assert_within(p, q, w3, fit.transform, float(fit.residual))


@pytest.mark.parametrize("scale", [True, False])
def test_threshold_both_sides(scale: bool) -> None:
    """Thickness h of a cloud along a line: g / (sigma_p sigma_q) ~ h^2.  Refused where
    the reference g is far below 2 eta sigma_p sigma_q; accepted, and within the bound,
    where it is above 4 eta (the computed g then exceeds 2 eta for certain)."""
    rng = np.random.default_rng(8)
    base = rng.normal(size=(10, 3))
    a = similarity(rng)
    level = eta(10)
    for h, accept in ((1e-12, False), (1e-9, False), (3e-7, True), (1e-5, True)):
        p = base * [1.0, h, h]
        q = p @ a[:3, :3].T + a[:3, 3]
        ref = ref_align(p, q, None, scale)
        g_rel = float(ref.g / ref.size)
        if accept:
            assert g_rel > 4 * level
            fit = simlie.align(p, q, scale=scale)
            assert_within(p, q, None, fit.transform, float(fit.residual), scale)
        else:
            assert g_rel < 1e-3 * level  # far below: rounding cannot lift it over 2 eta
            with pytest.raises(simlie.DegenerateAlignmentError, match="collinear"):
                simlie.align(p, q, scale=scale)


def test_bad_input() -> None:
    p, q = problem(5)
    with pytest.raises(simlie.ShapeError, match=r"\(\.\.\., N, 3\)"):
        simlie.align(p[:, :2], q[:, :2])
    with pytest.raises(simlie.ShapeError, match="5 points and Q has 4"):
        simlie.align(p, q[:4])
    with pytest.raises(simlie.ShapeError, match="weights"):
        simlie.align(p, q, np.ones(4))
    with pytest.raises(simlie.ShapeError, match="do not broadcast"):
        simlie.align(np.stack([p, p]), np.stack([q, q, q]))
    bad = np.stack([p, p, p])
    bad[2, 1, 0] = np.nan
    with pytest.raises(simlie.NonFiniteError, match=r"\(2,\)"):
        simlie.align(bad, np.stack([q, q, q]))
    with pytest.raises(simlie.NonFiniteError):
        simlie.align(p, q, [1, 1, np.inf, 1, 1])
    with pytest.raises(simlie.ParameterError, match=r"\(1,\).*negative"):
        simlie.align(p, q, [[1, 1, 1, 1, 1], [1, -1, 1, 1, 1]])
    with pytest.raises(simlie.ParameterError, match="scale"):
        simlie.align(p, q, scale="yes")


def test_unrepresentable_results() -> None:
    rng = np.random.default_rng(4)
    x = rng.normal(size=(10, 3))
    r = similarity(rng)[:3, :3]
    # s = 1e600, 1e-600 (below the normal range of s R), and a translation of ~1e310.
    with pytest.raises(simlie.ResultOverflowError, match=r"scale"):
        simlie.align(1e-300 * x, 1e300 * x @ r.T)
    with pytest.raises(simlie.ResultOverflowError, match=r"scale"):
        simlie.align(1e300 * x, 1e-300 * x @ r.T)
    with pytest.raises(simlie.ResultOverflowError, match="translation"):
        simlie.align(x + 1e10, 1e300 * x @ r.T)
    # Just inside: s = 1e300 with a small offset is representable and accurate.
    p, q = x + 1.0, 1e300 * x @ r.T
    fit = simlie.align(p, q)
    assert_within(p, q, None, fit.transform, float(fit.residual))


def test_self_check_fails_on_a_reflection(monkeypatch: pytest.MonkeyPatch) -> None:
    """The self-check refuses an SVD whose sign bookkeeping yields no rotation."""
    p, q = problem(10)
    simlie.align(p, q)  # passes unmutated
    real = np.linalg.det

    def det_sign_lost(x: Any) -> Any:
        return np.abs(real(x))  # d = +1 always: a reflection where det H < 0

    monkeypatch.setattr(align_module.np.linalg, "det", det_sign_lost)
    pm = p * [1.0, 1.0, -1.0]
    with pytest.raises(RuntimeError, match="self-check"):
        simlie.align(pm, q)


# --- evo ------------------------------------------------------------------------------------


def test_agrees_with_evo_umeyama() -> None:
    try:
        from evo.core.geometry import umeyama_alignment
    except ImportError as exc:  # evo is a bench-only peer
        pytest.skip(f"evo is not installed ({exc}); pip install --no-deps evo to compare")
    rng = np.random.default_rng(13)
    worst = 0.0
    for _ in range(20):
        p, q = problem(30, noise=0.05, log_s=rng.uniform(-2, 2), rng=rng)
        for scale in (True, False):
            r, t, c = umeyama_alignment(p.T, q.T, with_scale=scale)
            ours = simlie.align(p, q, scale=scale).transform
            theirs = np.eye(4)
            theirs[:3, :3], theirs[:3, 3] = c * r, t
            worst = max(worst, float(np.abs(ours - theirs).max() / np.abs(theirs).max()))
    print(f"largest relative difference to evo: {worst:.2e}")
    assert worst <= 1e-13


# --- the derivation can fail ------------------------------------------------------------------


def test_align_derivation_fails_when_mutated(monkeypatch: pytest.MonkeyPatch) -> None:
    real_moments, real_horn = derivation._moments, derivation.horn_matrix
    real_omega = derivation.perturbed_rotation_generator

    def wrong_sigma(*args: Any) -> Any:
        w, mu_p, mu_q, sp2, sq2, h = real_moments(*args)
        return w, mu_p, mu_q, 2 * sp2, sq2, h

    def wrong_horn(h: Any) -> Any:
        n = real_horn(h)
        n[1, 1] = -n[1, 1]
        return n

    def wrong_examples() -> Any:
        name, diag, unique = derivation.EXAMPLES[3]
        return (*derivation.EXAMPLES[:3], (name, diag, not unique), *derivation.EXAMPLES[4:])

    mutations = {
        "check_translation_scale": ("_moments", wrong_sigma),
        "check_horn_form": ("horn_matrix", wrong_horn),
        "check_uniqueness": ("horn_matrix", wrong_horn),
        "check_perturbation": ("perturbed_rotation_generator", lambda: real_omega().T),
        "check_examples": ("EXAMPLES", wrong_examples()),
    }
    for check, (name, value) in mutations.items():
        getattr(derivation, check)()  # holds unmutated
        with monkeypatch.context() as m:
            m.setattr(derivation, name, value)
            with pytest.raises(AssertionError):
                getattr(derivation, check)()


def test_guide_examples_run() -> None:
    """docs/guide.rst's examples, run as a doctest (outputs compared)."""
    import doctest
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "docs" / "guide.rst"
    test = doctest.DocTestParser().get_doctest(path.read_text(), {}, "guide", str(path), 0)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    runner.run(test)
    assert runner.failures == 0 and runner.tries >= 10, runner.summarize()
