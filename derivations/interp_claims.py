"""Measured continuity of full interpolating splines (Section VI, eq. (43)), as errata data.

``paper_claims`` measures the C^2 claim on one junction and the length claim on one
segment; this module measures whole splines built by :class:`simlie.SimSpline`: the paper's
method (junctions created by rotations crossing pi), its principal-log strawman, and the
default C^2 method, with :func:`simlie.interpolate.diagnostics` (exact one-sided body
velocities and accelerations at every knot).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import sympy as sp

from derivations._report import Check, Erratum
from simlie import exp, hat
from simlie.interpolate import SimSpline, diagnostics

EPS = float(np.finfo(np.float64).eps)


def junction_keyframes() -> Any:
    """Rotations about a tilted axis by angles crossing pi (mod 2 pi) twice, with moving
    translation and scale: the paper's rule splits this sequence into subsequences."""
    axis = np.array([0.3, -0.2, 1.0]) / np.linalg.norm([0.3, -0.2, 1.0])
    angles = [0.2, 1.4, 2.5, 3.6, 4.7, 5.6, 6.9, 8.0, 9.4, 10.2]
    xi = np.zeros((len(angles), 7))
    xi[:, 3:6] = np.outer(angles, axis)
    xi[:, :3] = np.outer(np.arange(len(angles)), [0.5, -0.3, 0.2])
    xi[:, 6] = 0.1 * np.sin(np.arange(len(angles)))
    return exp(hat(xi))


def spline_figures(paper: str = "paper") -> dict[str, dict[str, Any]]:
    """Per method: junctions, worst relative velocity/acceleration jump at junction knots and
    at the other knots, worst keyframe error.  ``paper`` is the SimSpline method measured
    as the paper's (a hook for the mutation tests)."""
    keys = junction_keyframes()
    out: dict[str, dict[str, Any]] = {}
    for method in ("paper", "principal", "c2"):
        s = SimSpline(keys, method=paper if method == "paper" else method)  # type: ignore[arg-type]
        d = diagnostics(s)
        interior = np.arange(1, len(keys) - 1)
        at = np.isin(interior, s.junctions)
        vj = d.velocity_jump / d.velocity_scale
        aj = d.acceleration_jump / d.acceleration_scale
        out[method] = {
            "junctions": s.junctions.tolist(),
            "v_junction": float(vj[at].max(initial=0.0)),
            "a_junction": float(aj[at].max(initial=0.0)),
            "v_other": float(vj[~at].max(initial=0.0)),
            "a_other": float(aj[~at].max(initial=0.0)),
            "keyframe_error": float(d.keyframe_error.max()),
        }
    return out


def check_spline_c2(paper: str = "paper") -> Check:
    f = spline_figures(paper)
    p, c = f["paper"], f["c2"]
    detail = (
        f"junctions {p['junctions']}; paper's method: relative body-velocity jump "
        f"{p['v_junction']:.3g}, acceleration jump {p['a_junction']:.3g} at junctions "
        f"({p['v_other']:.2g}, {p['a_other']:.2g} elsewhere); default c2 method: "
        f"{c['v_other']:.2g}, {c['a_other']:.2g} at every knot; keyframe errors "
        f"{p['keyframe_error']:.2g} (paper), {c['keyframe_error']:.2g} (c2)"
    )
    refuted = p["v_junction"] > 1e3 * EPS and c["a_other"] < 1e3 * EPS
    erratum = Erratum(
        key="c2-full-spline",
        location="Sec. VI, eq. (43) and the paragraph before it",
        paper_claim="the spliced log-space splines give C^2 continuous interpolating "
        "splines in SIM(3)",
        derived="measured on a full spline (simlie.SimSpline, method='paper'): " + detail,
        check="derivations.interp_claims.check_spline_c2",
    )
    return Check(
        key="c2-full-spline",
        title="Full splines: body velocity/acceleration jumps per method (Sec. VI)",
        status="erratum" if refuted else "verified",
        detail=detail,
        erratum=erratum if refuted else None,
        latex=_spline_latex(f),
    )


def _spline_latex(f: dict[str, dict[str, Any]]) -> dict[str, str]:
    """The claim (jumps of the body velocity and acceleration vanish) and the measurements."""
    tk = sp.Symbol("t_k")
    dv, da = (
        sp.Function(r"\Delta")(sp.Function(name)(tk)) / sp.Function(name)(tk) for name in ("v", "a")
    )
    dv, da = (sp.Abs(sp.numer(x)) / sp.Abs(sp.denom(x)) for x in (dv, da))
    worst = sp.Function(r"\max")

    def measured(v: float, a: float) -> str:
        return str(
            sp.latex(sp.Eq(worst(dv), sp.Float(v, 3), evaluate=False))
            + r",\quad "
            + sp.latex(sp.Eq(worst(da), sp.Float(a, 3), evaluate=False))
        )

    p, c = f["paper"], f["c2"]
    return {
        "paper (Sec. VI, (43)): C^2 at every knot t_k": sp.latex(sp.Eq(dv, 0))
        + r",\quad "
        + sp.latex(sp.Eq(da, 0)),
        f"paper's method, at its junctions {p['junctions']}": measured(
            p["v_junction"], p["a_junction"]
        ),
        "paper's method, at the other knots": measured(p["v_other"], p["a_other"]),
        "default c2 method, at every knot": measured(c["v_other"], c["a_other"]),
    }


def checks() -> list[Check]:
    return [check_spline_c2()]
