"""The README's accuracy and speed headline, written from the committed benchmark results.

    python benchmarks/headline.py          # rewrite the block in README.md
    python benchmarks/headline.py --check  # exit 1 if the block differs from the results

The figures come from ``benchmarks/results/*.json``, which the benchmarks write
(``make results``): ``sim3.json`` (``bench_sim3.py --save``), ``accuracy.json``
(``docs/accuracy.py``, the same script as the docs' accuracy page) and, when present,
``interpolate.json`` (``bench_interpolate.py --save``).  Nothing in the block is typed.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
README = ROOT / "README.md"
START = "<!-- headline: written by benchmarks/headline.py from benchmarks/results -->"
END = "<!-- headline end -->"


def _load(name: str) -> dict[str, Any] | None:
    path = RESULTS / name
    return json.loads(path.read_text()) if path.exists() else None


def _machine_line(info: dict[str, Any]) -> str:
    load = ", ".join(f"{x:g}" for x in info["load_average"])
    return (
        f"{info['cpu']}, {info['cores']} cores (load average {load} at the start), "
        f"Python {info['python']}, NumPy {info['numpy']}, {info['date']}"
    )


def _accuracy(acc: dict[str, Any]) -> list[str]:
    lines = [
        "Normwise relative error ‖Â − A‖_F / ‖A‖_F against the 50-digit mpmath reference, in "
        f"units of 2⁻⁵² (`docs/accuracy.py`, fixed seed {acc['meta']['seed']}, the script "
        "of the docs' accuracy page; the test suite asserts ≤ 4 in every regime):",
        "",
        "| | regimes | inputs | max | worst regime | median of the regimes' medians |",
        "|---|---|---|---|---|---|",
    ]
    for op in ("exp", "log"):
        table = acc[op]
        worst = max(table, key=lambda k: table[k]["max"])
        medians = sorted(v["median"] for v in table.values())
        mid = medians[len(medians) // 2]
        count = sum(v["n"] for v in table.values())
        lines.append(
            f"| {op} | {len(table)} | {count} | {table[worst]['max']:.2f} | {worst} | {mid:.2f} |"
        )
    return lines


def _speed(res: dict[str, Any]) -> list[str]:
    rows = {(r["op"], r["batch"]): r for r in res["rows"]}
    batches = sorted({b for _, b in rows})
    lines = [
        "Per-element time (`benchmarks/bench_sim3.py`, best of "
        f"{res['repeat']}; the baseline is the paper's formula (20) in plain NumPy with only "
        "its exact-zero cases, run in the same process on the same inputs; ratio < 1: simlie "
        "faster; ratio* is against the baseline run in simlie's passes of "
        f'{res["chunk"]} elements; the C backend is `simlie.backend.set_backend("c")`):',
        "",
        "| batch | exp ns | ratio | ratio* | exp ns, C backend | log ns | ratio | ratio* "
        "| log ns, C backend |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for b in batches:
        cells = []
        for op in ("exp", "log"):
            r = rows[(op, b)]
            c_ns = r.get("simlie_c_backend_ns")
            cells += [
                f"{r['simlie_ns']:.0f}",
                f"{r['simlie_ns'] / r['baseline_ns']:.2f}",
                f"{r['simlie_ns'] / r['baseline_in_passes_ns']:.2f}",
                "–" if c_ns is None else f"{c_ns:.0f}",
            ]
        lines.append(f"| {b:.0e} | " + " | ".join(cells) + " |")
    lines += ["", f"Measured on {_machine_line(res['machine'])}."]
    return lines


def _interpolation(res: dict[str, Any]) -> list[str]:
    lines = [
        "SimSpline against SciPy's RotationSpline (rotation part only) on the same keyframes "
        "and samples (`benchmarks/bench_interpolate.py`: the two timed in alternation in one "
        f"process, best of {res['repeat']} each, fits of 10^5 keyframes once; ratio < 1: "
        "simlie faster):",
        "",
        "| keyframes m | method | fit s | ratio | eval s | ratio |",
        "|---|---|---|---|---|---|",
    ]
    for r in res["rows"]:
        lines.append(
            f"| {r['m']} | {r['method']} | {r['fit_s']:.3g} | {r['fit_s'] / r['fit_scipy_s']:.2f} "
            f"| {r['eval_s']:.3g} | {r['eval_s'] / r['eval_scipy_s']:.2f} |"
        )
    lines += ["", f"{res['samples']:.0e} samples; measured on {_machine_line(res['machine'])}."]
    return lines


def render() -> str:
    """The block, markers included."""
    parts = [START, ""]
    acc, speed, interp = _load("accuracy.json"), _load("sim3.json"), _load("interpolate.json")
    if acc:
        parts += [*_accuracy(acc), ""]
    if speed:
        parts += [*_speed(speed), ""]
    if interp:
        parts += [*_interpolation(interp), ""]
    parts.append(END)
    return "\n".join(parts)


def _split(text: str) -> tuple[str, str, str]:
    try:
        head, rest = text.split(START, 1)
        _, tail = rest.split(END, 1)
    except ValueError:
        raise SystemExit(f"{README}: the headline markers are missing") from None
    return head, START + rest.split(END, 1)[0] + END, tail


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="fail if README.md is stale")
    args = parser.parse_args(argv)
    text = README.read_text(encoding="utf-8")
    head, block, tail = _split(text)
    new = render()
    if args.check:
        if block != new:
            print("README.md headline is stale: run python benchmarks/headline.py", file=sys.stderr)
            return 1
        return 0
    README.write_text(head + new + tail, encoding="utf-8")
    print("README.md headline rewritten")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
