"""Hypothesis strategies that reach each numerical regime of sim(3)/SIM(3) on purpose.

Every strategy builds its float64 arrays with plain numpy/math (no simlie call), so
the inputs do not depend on the code under test. Scalars are drawn in Python floats
(no numpy warnings on underflow) and placed in arrays at the end.

Regimes (``ALGEBRA_REGIMES`` for ``sim3_algebra``/``sim3_tangent``; ``GROUP_REGIMES``
for ``sim3_group``):

* ``generic``: theta in [0, 3], lam in [-3, 3], translation ~ 1.
* ``tiny``: theta and/or lam log-uniform in [1e-300, 1e-3], exactly 0, or subnormal
  (the axis branch theta = 0 versus tiny theta is reached by both); translation
  ~ 1 or tiny as well.
* ``phi_below``/``phi_above``/``psi_below``/``psi_above``: |z| = hypot(lam, theta)
  (or |lam| alone, the real argument of phi/psi) within a few ulps or within 1e-6
  relative of ``simlie._generated.sim3.PHI_SERIES_RADIUS``/``PSI_SERIES_RADIUS``,
  read when the example is drawn; directions lam-dominated, theta-dominated, mixed.
* ``near_pi``: theta = pi - 10^-k (k = 1..16), float(pi) and its float neighbours.
* ``large_theta`` (algebra only): theta in (pi, 2 pi), near 2 pi k, up to 50.
* ``huge_theta`` (algebra only): theta log-uniform in [50, 1e300] and up to the largest
  float, along random or exact axes; float(2 pi k) on an exact axis (k log-uniform up to
  2^50: the reduced angle is tiny); theta at and beside the double-double reduction's
  switch point ``simlie._generated.angle.ANGLE_DD_LIMIT`` (read at draw time).
* ``large_lam`` (algebra) / ``large_scale`` (group): |lam| up to the float64 edge
  (exp: lam <= 709, e^lam finite with room for V u; group: s = e^lam in
  [1e-300, 1e300]).
* ``extreme_translation``: |u| (|w|) log-uniform in [1e-300, 1e300], zero or
  subnormal components.
* ``exact_pi`` (group only): quaternion scalar part exactly 0 (a half-turn).
* ``noisy`` (group only): generic, tiny or large_scale plus an additive,
  non-similarity perturbation of the 3x3 block of relative size 1e-14;
  ``noisy_near_pi``: the same on near_pi.

Axes are uniform on the sphere or exact (signed) coordinate axes.
"""

from __future__ import annotations

import importlib
import math

import numpy as np
from hypothesis import strategies as st

PI = math.pi
TWO_PI = 2.0 * math.pi
SMALLEST_SUBNORMAL = 5e-324
SMALLEST_NORMAL = 2.2250738585072014e-308

ALGEBRA_REGIMES = (
    "generic",
    "tiny",
    "phi_below",
    "phi_above",
    "psi_below",
    "psi_above",
    "near_pi",
    "large_theta",
    "huge_theta",
    "large_lam",
    "extreme_translation",
)

GROUP_REGIMES = (
    "generic",
    "tiny",
    "phi_below",
    "phi_above",
    "psi_below",
    "psi_above",
    "near_pi",
    "exact_pi",
    "large_scale",
    "extreme_translation",
    "noisy",
    "noisy_near_pi",
)

SWITCH_REGIMES = {
    "phi_below": ("PHI_SERIES_RADIUS", "below"),
    "phi_above": ("PHI_SERIES_RADIUS", "above"),
    "psi_below": ("PSI_SERIES_RADIUS", "below"),
    "psi_above": ("PSI_SERIES_RADIUS", "above"),
}


def series_radius(name: str) -> float:
    """Read a switch radius from the generated kernels (at draw time, not hard-coded)."""
    module = importlib.import_module("simlie._generated.sim3")
    return float(getattr(module, name))


# ---------------------------------------------------------------------------
# scalars


def _log_uniform(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(math.log10(lo), math.log10(hi)).map(lambda e: min(hi, max(lo, 10.0**e)))


def subnormals() -> st.SearchStrategy[float]:
    """Exact positive subnormal floats k * 2^-1074."""
    return st.integers(1, 2**52 - 1).map(lambda k: k * SMALLEST_SUBNORMAL)


def tiny_magnitudes() -> st.SearchStrategy[float]:
    """0, subnormal, the smallest normal, or log-uniform in [1e-300, 1e-3]."""
    return st.one_of(
        st.just(0.0),
        subnormals(),
        st.just(SMALLEST_NORMAL),
        _log_uniform(1e-300, 1e-3),
    )


def _signed(mag: st.SearchStrategy[float]) -> st.SearchStrategy[float]:
    return st.tuples(mag, st.booleans()).map(lambda t: -t[0] if t[1] else t[0])


def generic_theta() -> st.SearchStrategy[float]:
    return st.floats(0.0, 3.0)


def generic_lam() -> st.SearchStrategy[float]:
    return st.floats(-3.0, 3.0)


def near_pi_angles(max_theta: float = math.inf) -> st.SearchStrategy[float]:
    """pi - 10^-k (k = 1..16, rounded), float(pi) and its two float neighbours."""
    vals = [PI - 10.0**-k for k in range(1, 17)]
    vals += [PI, math.nextafter(PI, 0.0), math.nextafter(PI, 4.0)]
    return st.sampled_from([v for v in vals if v <= max_theta])


def pi_gaps() -> st.SearchStrategy[float]:
    """delta = pi - theta for group elements: 10^-k (k = 1..16) and pi - float(pi).

    The group element is built from the quaternion (sin(delta/2), cos(delta/2) n),
    so delta below the float spacing of theta near pi is represented.
    """
    vals = [10.0**-k for k in range(1, 17)] + [1.2246467991473532e-16]
    return st.sampled_from(vals)


def large_thetas() -> st.SearchStrategy[float]:
    near_multiples = [TWO_PI * k for k in range(1, 8)]
    near_two_pi = [TWO_PI + s * 10.0**-k for k in (1, 4, 8, 12, 15) for s in (-1.0, 1.0)]
    return st.one_of(
        st.floats(PI, TWO_PI, exclude_min=True),
        st.floats(TWO_PI, 50.0),
        st.sampled_from(near_multiples + near_two_pi + [50.0]),
    )


LARGEST_FLOAT = 1.7976931348623157e308


def angle_switch() -> float:
    """The double-double reduction's switch point, from the generated constants."""
    module = importlib.import_module("simlie._generated.angle")
    return float(module.ANGLE_DD_LIMIT)


@st.composite
def huge_angles(draw: st.DrawFn) -> tuple[float, tuple[float, float, float] | None]:
    """(theta, axis or None): theta for the huge_theta regime; an exact axis is returned
    where theta must be |omega| exactly (multiples of 2 pi, the switch point)."""
    kind = draw(st.sampled_from(["log_uniform", "multiple", "switch", "largest"]))
    exact = draw(st.sampled_from([(1.0, 0.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.0, 1.0)]))
    if kind == "log_uniform":
        return draw(_log_uniform(50.0, 1e300)), None
    if kind == "multiple":
        k = draw(st.one_of(st.integers(1, 2**50), _log_uniform(1.0, 2.0**50).map(round)))
        return TWO_PI * k, exact
    if kind == "switch":
        limit = angle_switch()
        steps = draw(st.integers(0, 3))
        theta = limit
        for _ in range(steps):
            theta = math.nextafter(theta, draw(st.sampled_from([0.0, math.inf])))
        return theta, exact
    return draw(st.sampled_from([LARGEST_FLOAT, math.nextafter(LARGEST_FLOAT, 0.0)])), exact


# ---------------------------------------------------------------------------
# vectors


@st.composite
def unit_axes(draw: st.DrawFn) -> tuple[float, float, float]:
    """Uniform on the sphere (Archimedes: z uniform, azimuth uniform), or +-e_i."""
    if draw(st.booleans()):
        i = draw(st.integers(0, 2))
        sign = draw(st.sampled_from([1.0, -1.0]))
        e = [0.0, 0.0, 0.0]
        e[i] = sign
        return (e[0], e[1], e[2])
    z = draw(st.floats(-1.0, 1.0))
    phi = draw(st.floats(0.0, TWO_PI, exclude_max=True))
    rho = math.sqrt(max(0.0, 1.0 - z * z))
    v = (rho * math.cos(phi), rho * math.sin(phi), z)
    n = math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2)
    return (v[0] / n, v[1] / n, v[2] / n)


@st.composite
def generic_translations(draw: st.DrawFn) -> tuple[float, float, float]:
    c = st.floats(-2.0, 2.0)
    return (draw(c), draw(c), draw(c))


@st.composite
def extreme_translations(draw: st.DrawFn) -> tuple[float, float, float]:
    """|t| log-uniform in [1e-300, 1e300] along a random axis; or zero/subnormal parts."""
    kind = draw(st.sampled_from(["scaled", "zero", "subnormal_parts", "mixed_scales"]))
    if kind == "zero":
        return (0.0, 0.0, 0.0)
    if kind == "subnormal_parts":
        sub = _signed(st.one_of(st.just(0.0), subnormals()))
        return (draw(sub), draw(sub), draw(sub))
    if kind == "mixed_scales":
        mag = _signed(st.one_of(st.just(0.0), _log_uniform(1e-300, 1e300)))
        return (draw(mag), draw(mag), draw(mag))
    r = draw(st.one_of(_log_uniform(1e-300, 1e300), st.sampled_from([1e-300, 1e300])))
    n = draw(unit_axes())
    return (r * n[0], r * n[1], r * n[2])


def tiny_or_generic_translations() -> st.SearchStrategy[tuple[float, float, float]]:
    tiny = tiny_magnitudes()
    return st.one_of(
        generic_translations(),
        st.tuples(tiny, unit_axes()).map(lambda t: tuple(t[0] * c for c in t[1])),
    )


# ---------------------------------------------------------------------------
# (lam, theta) pairs near a switch radius


def _nudge_to_side(lam: float, theta: float, radius: float, side: str, real: bool) -> tuple:
    """Scale (lam, theta) by one-ulp steps until |z| is on the requested side.

    ``|z|`` is hypot(lam, theta), or |lam| for the real argument; ``below`` means
    |z| <= radius (series side), ``above`` means |z| > radius.
    """
    for _ in range(64):
        r = abs(lam) if real else math.hypot(lam, theta)
        if (side == "below") == (r <= radius):
            return lam, theta
        f = math.nextafter(1.0, 0.0) if side == "below" else math.nextafter(1.0, 2.0)
        lam, theta = lam * f, (theta if real else theta * f)
    raise AssertionError("could not place |z| on the requested side of the radius")


@st.composite
def near_radius(draw: st.DrawFn, regime: str, max_theta: float) -> tuple[float, float]:
    """(lam, theta) with |z| just below or above a series radius (see module doc)."""
    name, side = SWITCH_REGIMES[regime]
    radius = series_radius(name)
    sgn = -1.0 if side == "below" else 1.0
    if draw(st.booleans()):
        k = draw(st.integers(0, 6))
        r = radius
        for _ in range(k):
            r = math.nextafter(r, 0.0 if side == "below" else math.inf)
    else:
        r = radius * (1.0 + sgn * draw(st.floats(1e-12, 1e-6)))
    direction = draw(st.sampled_from(["lam", "theta", "mixed", "real_lam"]))
    lam_sign = draw(st.sampled_from([1.0, -1.0]))
    if direction == "real_lam":
        theta = draw(generic_theta())
        lam = lam_sign * r
        return _nudge_to_side(lam, theta, radius, side, real=True)
    # the minor component as a fraction of r: exactly 0, tiny, or (mixed) anything
    minor = draw(st.one_of(st.just(0.0), _log_uniform(1e-300, 1e-3)))
    if direction == "mixed":
        minor = math.sin(draw(st.floats(0.0, PI / 2)))
    major = math.sqrt(1.0 - minor * minor)
    cos_part, sin_part = (major, minor) if direction != "theta" else (minor, major)
    if r * sin_part > max_theta:  # keep theta in the allowed range (group: <= 3)
        sin_part = max_theta / r
        cos_part = math.sqrt(1.0 - sin_part * sin_part)
    lam = lam_sign * r * cos_part
    theta = r * sin_part
    return _nudge_to_side(lam, theta, radius, side, real=False)


# ---------------------------------------------------------------------------
# sim(3) elements


@st.composite
def tangent_params(
    draw: st.DrawFn, regime: str, max_theta: float = math.inf
) -> tuple[tuple, tuple, float, float]:
    """(u, axis, theta, lam) for one sim(3) element of the given regime.

    ``max_theta`` (for round trips through the principal log) caps theta; it must be
    >= 3 except for ``near_pi``, where it removes the angles above it.
    """
    if regime in ("large_theta", "huge_theta") and max_theta <= PI:
        raise ValueError(f"{regime} has no angle below max_theta")
    u = draw(generic_translations())
    axis = draw(unit_axes())
    if regime == "generic":
        theta, lam = draw(generic_theta()), draw(generic_lam())
    elif regime == "tiny":
        mode = draw(st.sampled_from(["theta", "lam", "both"]))
        tiny = tiny_magnitudes()
        theta = draw(tiny) if mode != "lam" else draw(generic_theta())
        lam = draw(_signed(tiny)) if mode != "theta" else draw(generic_lam())
        u = draw(tiny_or_generic_translations())
    elif regime in SWITCH_REGIMES:
        lam, theta = draw(near_radius(regime, max_theta=min(50.0, max_theta)))
    elif regime == "near_pi":
        theta = draw(near_pi_angles(max_theta))
        lam = draw(st.one_of(st.just(0.0), generic_lam(), _signed(tiny_magnitudes())))
    elif regime == "large_theta":
        theta = draw(large_thetas())
        lam = draw(st.one_of(st.just(0.0), generic_lam(), _signed(tiny_magnitudes())))
    elif regime == "huge_theta":
        theta, exact_axis = draw(huge_angles())
        axis = exact_axis or axis
        lam = draw(st.one_of(st.just(0.0), generic_lam(), _signed(tiny_magnitudes())))
    elif regime == "large_lam":
        lam = draw(
            st.one_of(
                st.floats(-700.0, 709.0),
                _signed(_log_uniform(10.0, 700.0)),
                st.sampled_from([709.0, 708.5, 700.0, -700.0, -708.0, -740.0]),
            )
        )
        thetas = st.one_of(generic_theta(), large_thetas())
        theta = draw(generic_theta() if max_theta < 50 else thetas)
    elif regime == "extreme_translation":
        theta, lam = draw(generic_theta()), draw(generic_lam())
        u = draw(extreme_translations())
    else:
        raise ValueError(f"unknown algebra regime {regime!r}")
    return u, axis, theta, lam


def tangent_vector(u: tuple, axis: tuple, theta: float, lam: float) -> np.ndarray:
    """xi = (u, omega, lam) in Sophus order, omega = theta * axis."""
    return np.array([u[0], u[1], u[2], theta * axis[0], theta * axis[1], theta * axis[2], lam])


def hat_np(xi: np.ndarray) -> np.ndarray:
    """Independent hat: (..., 7) -> (..., 4, 4), [[lam I + hat3(w), u], [0, 0]]."""
    xi = np.asarray(xi, dtype=np.float64)
    x = np.zeros((*xi.shape[:-1], 4, 4))
    u, w, lam = xi[..., 0:3], xi[..., 3:6], xi[..., 6]
    for i in range(3):
        x[..., i, i] = lam
        x[..., i, 3] = u[..., i]
    x[..., 0, 1], x[..., 0, 2] = -w[..., 2], w[..., 1]
    x[..., 1, 0], x[..., 1, 2] = w[..., 2], -w[..., 0]
    x[..., 2, 0], x[..., 2, 1] = -w[..., 1], w[..., 0]
    return x


def batch_shapes() -> st.SearchStrategy[tuple[int, ...]]:
    """(), (1,), (3, 1, 2) and a few random small shapes (at most 8 elements)."""
    return st.one_of(
        st.sampled_from([(), (1,), (3, 1, 2)]),
        st.lists(st.integers(1, 2), max_size=3).map(tuple),
        st.tuples(st.integers(1, 4)),
    )


@st.composite
def sim3_tangent(
    draw: st.DrawFn, regime: str = "generic", shape=None, max_theta: float = math.inf
) -> np.ndarray:
    """Tangent vectors xi (*shape, 7) of one regime (shape drawn if not given)."""
    if shape is None:
        shape = draw(batch_shapes())
    out = np.empty((*shape, 7))
    for idx in np.ndindex(*shape):
        out[idx] = tangent_vector(*draw(tangent_params(regime, max_theta)))
    return out


@st.composite
def sim3_algebra(draw: st.DrawFn, regime: str = "generic", shape=None) -> np.ndarray:
    """sim(3) matrices X (*shape, 4, 4) of one regime (shape drawn if not given)."""
    return hat_np(draw(sim3_tangent(regime, shape)))


# ---------------------------------------------------------------------------
# SIM(3) elements


def rotation_from_quaternion(q0: float, qv: tuple[float, float, float]) -> np.ndarray:
    """Float rotation matrix of the (normalised) quaternion (q0, qv)."""
    n = math.sqrt(q0 * q0 + qv[0] ** 2 + qv[1] ** 2 + qv[2] ** 2)
    w, x, y, z = q0 / n, qv[0] / n, qv[1] / n, qv[2] / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def group_matrix(q0: float, qv: tuple, lam: float, w: tuple) -> np.ndarray:
    """[[e^lam R(q), w], [0, 1]] in float64."""
    a = np.eye(4)
    a[:3, :3] = math.exp(lam) * rotation_from_quaternion(q0, qv)
    a[:3, 3] = w
    return a


@st.composite
def group_params(draw: st.DrawFn, regime: str) -> dict:
    """Quaternion, lam, translation (and noise) for one SIM(3) element."""
    axis = draw(unit_axes())
    w = draw(generic_translations())
    delta = None  # pi - theta, when the angle is specified through it
    if regime == "generic":
        theta, lam = draw(generic_theta()), draw(generic_lam())
    elif regime == "tiny":
        mode = draw(st.sampled_from(["theta", "lam", "both"]))
        tiny = tiny_magnitudes()
        theta = draw(tiny) if mode != "lam" else draw(generic_theta())
        lam = draw(_signed(tiny)) if mode != "theta" else draw(generic_lam())
        w = draw(tiny_or_generic_translations())
    elif regime in SWITCH_REGIMES:
        lam, theta = draw(near_radius(regime, max_theta=3.0))
    elif regime in ("near_pi", "exact_pi"):
        delta = draw(pi_gaps()) if regime == "near_pi" else 0.0
        theta = PI - delta
        lam = draw(st.one_of(st.just(0.0), generic_lam(), _signed(tiny_magnitudes())))
    elif regime == "large_scale":
        lam = draw(
            st.one_of(
                _signed(_log_uniform(1.0, 690.0)),
                st.sampled_from([690.7, -690.7, 690.0, -690.0]),
            )
        )
        theta = draw(generic_theta())
    elif regime == "extreme_translation":
        theta, lam = draw(generic_theta()), draw(generic_lam())
        w = draw(extreme_translations())
    elif regime in ("noisy", "noisy_near_pi"):
        bases = ["near_pi"] if regime == "noisy_near_pi" else ["generic", "tiny", "large_scale"]
        base = draw(st.sampled_from(bases))
        params = draw(group_params(base))
        params["noise"] = [draw(st.floats(-1.0, 1.0)) for _ in range(9)]
        params["base"] = base
        return params
    else:
        raise ValueError(f"unknown group regime {regime!r}")
    if delta is not None:
        q0, sv = math.sin(delta / 2), math.cos(delta / 2)
    else:
        q0, sv = math.cos(theta / 2), math.sin(theta / 2)
    qv = (sv * axis[0], sv * axis[1], sv * axis[2])
    return {"q0": q0, "qv": qv, "lam": lam, "w": w, "theta": theta, "noise": None}


def group_element(params: dict) -> np.ndarray:
    """The float 4x4 matrix of ``group_params`` (noise: 1e-14 * max|M| * g_ij added)."""
    a = group_matrix(params["q0"], params["qv"], params["lam"], params["w"])
    if params["noise"] is not None:
        m = a[:3, :3]
        a[:3, :3] = m + 1e-14 * np.max(np.abs(m)) * np.reshape(params["noise"], (3, 3))
    return a


@st.composite
def sim3_group(draw: st.DrawFn, regime: str = "generic", shape=None) -> np.ndarray:
    """SIM(3) matrices A (*shape, 4, 4) of one regime (shape drawn if not given)."""
    if shape is None:
        shape = draw(batch_shapes())
    out = np.empty((*shape, 4, 4))
    for idx in np.ndindex(*shape):
        out[idx] = group_element(draw(group_params(regime)))
    return out


#: The largest finite float's natural log: e^lam of a finite scale is at most this.
LOG_MAX_FLOAT = math.log(1.7976931348623157e308)


@st.composite
def arbitrary_scales(draw: st.DrawFn, min_exponent: int = -1020) -> float:
    """alpha, an arbitrary float64 (exponent and all 52 mantissa bits drawn), ln alpha in
    [-707, 709.78]; also the largest float and its neighbours (the overflow edge) and
    |lam| on both sides of the log's lam_lo switch (2)."""
    edge = draw(st.integers(0, 7))
    if edge == 0:
        top = 1.7976931348623157e308
        return float(np.nextafter(top, 0.0)) if draw(st.booleans()) else top
    if edge == 1:  # alpha in [2^-4, 2^-2) or [4, 16): |lam| in [1.39, 2.77]
        e = draw(st.sampled_from([-4, -3, 2, 3]))
        return math.ldexp(1 + draw(st.integers(0, 2**52 - 1)) / 2**52, e)
    mantissa = 1 + draw(st.integers(0, 2**52 - 1)) / 2**52
    return math.ldexp(mantissa, draw(st.integers(min_exponent, 1023)))


@st.composite
def arbitrary_scale_group(draw: st.DrawFn) -> np.ndarray:
    """A SIM(3) element fl(alpha R) with an arbitrary float alpha (:func:`arbitrary_scales`)
    and |w| chosen so that |u| = |V^-1 w| is 1e2..1e6 times |lam| (as far as |w| stays
    finite): the translation dominates ||log A||_F, so the normwise bound sees u's error.

    The matrix holds alpha exactly only up to the rounding of alpha R; the reference takes
    ln of the nearest similarity's scale of the float matrix itself (never a float lam).
    """
    alpha = draw(arbitrary_scales())
    lam = math.log(alpha)
    q0 = draw(st.floats(-1.0, 1.0))
    qv = tuple(draw(st.floats(-1.0, 1.0)) for _ in range(3))
    if abs(q0) + sum(abs(v) for v in qv) < 1e-3:
        q0 = 1.0  # a quaternion too short to normalise accurately
    a = np.eye(4)
    r = rotation_from_quaternion(q0, qv)
    # Entries may round to 1 + 2^-52: scaled below 1 (the scale is alpha's), so that
    # alpha = DBL_MAX does not overflow.
    a[:3, :3] = alpha * (r / max(1.0, float(np.abs(r).max())))
    # log10 |psi(lam)| ~ log10 |lam| - lam / ln 10 (lam >> 1), log10 |lam| (lam << -1).
    log_psi = math.log10(max(abs(lam), 1.0)) - (max(lam, 0.0) / math.log(10))
    k = draw(st.floats(2.0, 6.0))
    log_w = min(k + math.log10(max(abs(lam), 1.0)) - log_psi, 306.0)
    axis = draw(unit_axes())
    a[:3, 3] = [10**log_w * c for c in axis]
    return a
