"""The "c2" fit's time in two installs of simlie (e.g. main and a branch), alternated.

Each round runs one fresh interpreter per install (``--python`` names them, in order),
each timing the best of ``--repeat`` fits of bench_interpolate.py's motion after one
untimed fit; the rounds alternate the installs so that both see the same phases of this
machine's load.  Figures taken under load are noisy: compare the best of the rounds.

    python benchmarks/bench_spline_fit_time.py --python A/bin/python B/bin/python \
        [--sizes 10000] [--rounds 3] [--repeat 5] [--save]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _machine import machine

HERE = os.path.dirname(os.path.abspath(__file__))
RESULTS = os.path.join(HERE, "results", "spline_fit_time.json")
CHILD = """
import sys, time
sys.path.insert(0, {here!r})
import numpy as np
import simlie
from bench_interpolate import keyframes
from simlie.interpolate import SimSpline
m, repeat = {m}, {repeat}
keys = keyframes(m)
t = np.arange(m + 1.0)
SimSpline(keys, t)
best = float("inf")
for _ in range(repeat):
    t0 = time.perf_counter()
    SimSpline(keys, t)
    best = min(best, time.perf_counter() - t0)
print(simlie.__file__, best)
"""


def run(python: str, m: int, repeat: int) -> tuple[str, float]:
    code = CHILD.format(here=HERE, m=m, repeat=repeat)
    out = subprocess.run([python, "-c", code], capture_output=True, text=True, check=True)
    where, best = out.stdout.split()
    return where, float(best)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--python", nargs=2, required=True, help="the two interpreters")
    ap.add_argument("--sizes", type=int, nargs="+", default=[10_000])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--save", action="store_true", help=f"write {RESULTS}")
    args = ap.parse_args()
    info = machine()
    rows = []
    for m in args.sizes:
        times: dict[str, list[float]] = {}
        for _ in range(args.rounds):
            for python in args.python:
                where, best = run(python, m, args.repeat)
                times.setdefault(where, []).append(best)
        row = {"m": m, "repeat": args.repeat, "fit_s_per_round": times,
               "best_s": {k: min(v) for k, v in times.items()}}  # fmt: skip
        rows.append(row)
        print(m, json.dumps(row["best_s"]), flush=True)
    if args.save:
        info["load_average_end"] = machine()["load_average"]
        with open(RESULTS, "w", encoding="utf-8") as f:
            json.dump({"machine": info, "rows": rows}, f, indent=1)
            f.write("\n")


if __name__ == "__main__":
    main()
