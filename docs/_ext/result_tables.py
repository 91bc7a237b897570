"""Tables and figures generated from the derivations' numbers and the accuracy script.

``.. simlie-switch-table::``
    ``derivations.paper_series.switch_table()``: series orders and switch radii of the
    coefficient functions of the paper's forms.
``.. simlie-kernel-branches::``
    ``derivations.kernel_series.phi_branch()/psi_branch()``: the kernels' series branches.
``.. simlie-accuracy::``
    The tables and the figure written by ``docs/accuracy.py``.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from derivation_data import ACCURACY, artifact_dir
from docutils import nodes
from rst_blocks import GeneratedDirective, rst_escape, table
from rst_blocks import number as _g


class SwitchTableDirective(GeneratedDirective):
    def run(self) -> list[nodes.Node]:
        from derivations import _cache

        self.depend_on_derivations()
        rows = []
        for e in _cache.switch_table():
            rows.append(
                [
                    f"``{e['function']}``",
                    rst_escape(e["singularity"]),
                    _g(e["terms"], "d") if e["terms"] is not None else "none works",
                    _g(e["order"], "d") if e["order"] is not None else "n/a",
                    _g(e["radius"]),
                    _g(e["kappa"], ".3f"),
                    rst_escape(e["note"]) or "",
                ]
            )
        header = [
            "function",
            "singular point",
            "terms N",
            "remainder order",
            "switch radius r*",
            "kappa(r*)",
            "note",
        ]
        return self.parse_lines(table(header, rows, "6 14 8 8 10 8 46"))


class KernelBranchesDirective(GeneratedDirective):
    def run(self) -> list[nodes.Node]:
        from derivations import _cache, kernel_series

        self.depend_on_derivations()
        rows = []
        for b in _cache.kernel_branches():
            rows.append(
                [
                    f"``{b.name}``",
                    str(b.order),
                    f"``{b.radius!r}``",
                    _g(b.rho),
                    _g(b.kappa_at_radius, ".3g"),
                    _g(b.remainder_at_radius, ".2e"),
                ]
            )
        header = [
            "function",
            "series terms N",
            "switch radius (float64, used by the kernels)",
            "closed form loses more than the allowed bits below |z| =",
            "closed-form cancellation at the switch",
            "series remainder at the switch (relative)",
        ]
        header = [rst_escape(h) for h in header]
        extra = [
            "",
            f"Allowed loss of the closed form: ``LOSS_BITS = {kernel_series.LOSS_BITS}`` bits "
            "(the only chosen number); the remainder bound must stay below half an ulp, "
            f"2\\ :sup:`-54` = {float(kernel_series.HALF_ULP):.3e}.",
            "",
        ]
        return self.parse_lines(table(header, rows) + extra)


def _accuracy_tables(acc: dict[str, Any]) -> list[str]:
    """What was measured, then one table of regimes per function."""
    meta = acc["meta"]
    lines = [
        f"Measured by ``docs/accuracy.py`` in {meta['seconds']:.0f} s: "
        f"seed {meta['seed']}, NumPy {meta['numpy']}, mpmath {meta['mpmath']}, "
        f"reference at {meta['dps']} digits (``tests/reference.py``). Errors are "
        "normwise, :math:`\\|\\hat A - A\\|_F / \\|A\\|_F`, in units of "
        ":math:`2^{-52}`.",
        "",
    ]
    for fn in ("exp", "log"):
        rows = [
            [
                f"``{regime}``",
                rst_escape(r["description"]),
                str(r["n"]),
                f"{r['max']:.3g}",
                f"{r['median']:.3g}",
            ]
            for regime, r in acc[fn].items()
        ]
        title = f"``simlie.{fn}``"
        lines += [title, "-" * len(title), ""]
        header = ["regime", "inputs", "n", "max", "median"]
        lines += table(header, rows, "12 58 6 10 10")
    return lines


def _accuracy_figure(sweep: dict[str, Any], rel: str) -> list[str]:
    """The sweep across the switch points, with its caption."""
    return [
        "Across the series switch points",
        "-------------------------------",
        "",
        f".. figure:: {rel}",
        "   :alt: error of exp and log against theta and lambda, log-log",
        "   :width: 100%",
        "",
        f"   Left: error against :math:`\\theta` at :math:`\\lambda = {sweep['lam_fixed']}`."
        f" Right: error against :math:`|\\lambda|` at :math:`\\theta = "
        f"{sweep['theta_fixed']}`. Dashed: the kernels' switch radii "
        f"(:math:`|z| = {sweep['phi_radius']:.6g}` for exp, "
        f":math:`{sweep['psi_radius']:.6g}` for log). Grey: exp by the paper's printed "
        "formulas, Rodrigues (15) and Eq. (20), in float64 on the same inputs (at "
        ":math:`\\lambda = 0` with the paper's convention :math:`(e^\\lambda - 1)/\\lambda "
        f"= 1`): what the series branches buy. {sweep['zeros']} of "
        f"{sweep['points']} errors were exactly zero and are drawn at "
        f":math:`{sweep['floor']:g}`.",
        "",
    ]


class AccuracyDirective(GeneratedDirective):
    """Tables and figure from the accuracy script's JSON and PNG."""

    def run(self) -> list[nodes.Node]:
        out = artifact_dir(self.env.app)
        self.env.note_dependency(str(out / "accuracy.json"))
        fig = out / ACCURACY["figure"]["file"]
        rel = os.path.relpath(fig, Path(self.env.doc2path(self.env.docname)).parent)
        lines = _accuracy_tables(ACCURACY) + _accuracy_figure(ACCURACY["figure"], rel)
        return self.parse_lines(lines)
