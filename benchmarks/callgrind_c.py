"""Instruction counts per element of simlie's C kernel and the printed-formula baseline.

Wall time on a shared machine is noisy; the instructions a batch function executes are
not.  This builds ``benchmarks/baseline_c/count_main.c`` with ``src/simlie/_generated/c/
simlie_sim3.c`` (and, with ``--old``, an earlier version of it) and ``benchmarks/baseline_c/
paper_sim3.c``, with each set of flags, and runs it under ``valgrind --tool=callgrind``
once per batch function (``--toggle-collect``: only that function and what it calls are
counted), on the same inputs as ``bench_baseline_c.py``'s distribution (theta <= 3.5,
|lam| <= 2; count_main.c draws them from a fixed seed).  Counts are not times (a division
or a mispredicted branch costs more than an addition); they say where the work is.

    python benchmarks/callgrind_c.py [--n 20000] [--old OLD_simlie_sim3.c]
        [--flags backend O3-native] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

from _machine import machine
from bench_baseline_c import FLAG_SETS

ROOT = Path(__file__).resolve().parent.parent
C_DIR = ROOT / "src" / "simlie" / "_generated" / "c"
DRIVER = ROOT / "benchmarks" / "baseline_c" / "count_main.c"
BASELINE_C = ROOT / "benchmarks" / "baseline_c" / "paper_sim3.c"
#: (name in the table, simlie's batch function, the baseline's).
FUNCTIONS = (
    ("exp", "simlie_sim3_exp_batch", "paper_sim3_exp_batch"),
    ("log", "simlie_sim3_log_batch", "paper_sim3_log_batch"),
    ("V", "simlie_sim3_v_batch", "paper_sim3_v_batch"),
    ("V^-1", "simlie_sim3_v_inv_batch", "paper_sim3_v_inv_batch"),
)


def build(source: Path, flags: tuple[str, ...], out: Path) -> Path:
    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    if cc is None:
        raise SystemExit("callgrind_c: no C compiler found (set CC)")
    cmd = [cc, *flags, f"-I{C_DIR}", str(DRIVER), str(source), str(BASELINE_C), "-o", str(out)]
    subprocess.run([*cmd, "-lm"], check=True)
    return out


def count(binary: Path, function: str, n: int, tmp: Path) -> int:
    """Instructions executed inside ``function`` (and its callees) for ``n`` elements."""
    out = tmp / f"callgrind.{function}"
    subprocess.run(
        [
            "valgrind",
            "--tool=callgrind",
            f"--callgrind-out-file={out}",
            f"--toggle-collect={function}",
            str(binary),
            str(n),
        ],
        check=True,
        capture_output=True,
    )
    text = out.read_text()
    match = re.search(r"^summary:\s+(\d+)", text, re.MULTILINE) or re.search(
        r"^totals:\s+(\d+)", text, re.MULTILINE
    )
    if match is None:
        raise SystemExit(f"callgrind_c: no total in {out}")
    return int(match.group(1))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--n", type=int, default=20_000)
    parser.add_argument("--old", type=Path, default=None, help="an earlier simlie_sim3.c")
    parser.add_argument("--flags", nargs="+", default=["backend"], choices=list(FLAG_SETS))
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args(argv)
    if shutil.which("valgrind") is None:
        raise SystemExit("callgrind_c: valgrind not found")
    rows = []
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        for flag_name in args.flags:
            flags = FLAG_SETS[flag_name]
            sources = {"simlie": C_DIR / "simlie_sim3.c"}
            if args.old is not None:
                sources["simlie_old"] = args.old
            binaries = {
                name: build(src, flags, tmp / f"count_{name}_{flag_name}")
                for name, src in sources.items()
            }
            for op, simlie_fn, paper_fn in FUNCTIONS:
                row: dict[str, object] = {"flags": flag_name, "n": args.n, "op": op}
                for name, binary in binaries.items():
                    row[f"{name}_per_element"] = count(binary, simlie_fn, args.n, tmp) / args.n
                baseline = count(binaries["simlie"], paper_fn, args.n, tmp) / args.n
                row["baseline_per_element"] = baseline
                row["ratio"] = float(row["simlie_per_element"]) / baseline  # type: ignore[arg-type]
                if args.old is not None:
                    row["old_ratio"] = float(row["simlie_old_per_element"]) / baseline  # type: ignore[arg-type]
                rows.append(row)
                print(
                    f"{flag_name:>10} {op:>5} "
                    + "  ".join(
                        f"{k.removesuffix('_per_element')} {v:7.0f}"
                        for k, v in row.items()
                        if k.endswith("_per_element")
                    )
                    + f"  ratio {row['ratio']:.2f}",
                    flush=True,
                )
    if args.json is not None:
        record = {
            "machine": machine(),
            "tool": "valgrind --tool=callgrind, instructions (Ir) per element",
            "flags": {name: " ".join(FLAG_SETS[name]) for name in args.flags},
            "counts": rows,
        }
        args.json.write_text(json.dumps(record, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
