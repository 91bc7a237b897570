"""simlie's C kernel against the paper's printed formulas in plain C, same flags.

Builds ``src/simlie/_generated/c/simlie_sim3.c`` (and, with ``--old``, an earlier version
of it) and ``benchmarks/baseline_c/paper_sim3.c`` (Eq. (20), Rodrigues (15), the log of
Section VI with a Cramer solve) with each set of flags, then times exp, log, V and V^-1
per element on the same random inputs (theta <= 3.5 rad, |lam| <= 2), the libraries
alternated ``--repeats`` times (min and median of the runs), next to simlie's NumPy
backend on the same inputs.  It also times the end-to-end ``simlie.exp`` / ``simlie.log``
with the C backend against the raw kernel call.  Results go to stdout and, with
``--json``, to a file.

    python benchmarks/bench_baseline_c.py [--sizes 1000 100000 1000000] [--json PATH]
        [--old OLD_simlie_sim3.c] [--flags backend O3-native ...]
"""

from __future__ import annotations

import argparse
import ctypes
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from _machine import machine
from bench_c import best

import simlie
from simlie import backend

ROOT = Path(__file__).resolve().parent.parent
SIMLIE_C = ROOT / "src" / "simlie" / "_generated" / "c" / "simlie_sim3.c"
BASELINE_C = ROOT / "benchmarks" / "baseline_c" / "paper_sim3.c"
#: The backend's flags (simlie.backend.CFLAGS without the shared-library ones) and the
#: alternatives measured to choose them.
FLAG_SETS = {
    "backend": tuple(f for f in backend.CFLAGS if f not in ("-fPIC", "-shared")),
    "O2": ("-std=c99", "-O2", "-ffp-contract=off"),
    "O2-native": ("-std=c99", "-O2", "-march=native", "-ffp-contract=off"),
    "O3": ("-std=c99", "-O3", "-ffp-contract=off"),
    "O3-native": ("-std=c99", "-O3", "-march=native", "-ffp-contract=off"),
    "O2-no-errno": ("-std=c99", "-O2", "-fno-math-errno", "-ffp-contract=off"),
    "O3-native-no-errno": (
        "-std=c99", "-O3", "-march=native", "-fno-math-errno", "-ffp-contract=off",
    ),
}  # fmt: skip
_P = ctypes.POINTER(ctypes.c_double)
_SIZE_P = ctypes.POINTER(ctypes.c_size_t)


def compile_library(source: Path, flags: tuple[str, ...], out: Path) -> ctypes.CDLL:
    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    if cc is None:
        raise SystemExit("bench_baseline_c: no C compiler found (set CC)")
    subprocess.run([cc, *flags, "-fPIC", "-shared", str(source), "-o", str(out), "-lm"], check=True)
    return ctypes.CDLL(str(out))


def inputs(n: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(0)
    xi = np.empty((n, 7))
    xi[:, :3] = rng.normal(size=(n, 3))
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    xi[:, 3:6] = axis * rng.uniform(0.0, 3.5, size=(n, 1))
    xi[:, 6] = rng.uniform(-2.0, 2.0, size=n)
    x = np.ascontiguousarray(simlie.hat(xi))
    w = np.ascontiguousarray(xi[:, 3:6])
    # log's inputs: a principal log exists (theta < pi).
    a = np.ascontiguousarray(simlie.exp(simlie.hat(xi * np.array([1, 1, 1, 0.85, 0.85, 0.85, 1]))))
    return {"x": x, "a": a, "w": w, "lam": np.ascontiguousarray(xi[:, 6])}


def simlie_calls(dll: ctypes.CDLL, data: dict[str, np.ndarray]) -> dict[str, object]:
    n = len(data["lam"])
    bad = ctypes.c_size_t()
    out16, out9 = np.empty((n, 4, 4)), np.empty((n, 3, 3))

    def check(status: int) -> None:
        if status != 0:
            raise RuntimeError(f"simlie C kernel: status {status} at element {bad.value}")

    def ptr(arr: np.ndarray) -> object:
        return arr.ctypes.data_as(_P)

    return {
        "exp": lambda: check(
            dll.simlie_sim3_exp_batch(
                n, ptr(data["x"]), ptr(out16), ctypes.c_double(1e-6), ctypes.byref(bad)
            )
        ),
        "log": lambda: check(
            dll.simlie_sim3_log_batch(
                n, ptr(data["a"]), ptr(out16), ctypes.c_double(1e-6), ctypes.byref(bad)
            )
        ),
        "V": lambda: check(
            dll.simlie_sim3_v_batch(
                n, ptr(data["w"]), ptr(data["lam"]), ptr(out9), ctypes.byref(bad)
            )
        ),
        "V^-1": lambda: check(
            dll.simlie_sim3_v_inv_batch(
                n, ptr(data["w"]), ptr(data["lam"]), ptr(out9), ctypes.byref(bad)
            )
        ),
    }


def baseline_calls(dll: ctypes.CDLL, data: dict[str, np.ndarray]) -> dict[str, object]:
    n = len(data["lam"])
    out16, out9 = np.empty((n, 4, 4)), np.empty((n, 3, 3))

    def ptr(arr: np.ndarray) -> object:
        return arr.ctypes.data_as(_P)

    return {
        "exp": lambda: dll.paper_sim3_exp_batch(n, ptr(data["x"]), ptr(out16)),
        "log": lambda: dll.paper_sim3_log_batch(n, ptr(data["a"]), ptr(out16)),
        "V": lambda: dll.paper_sim3_v_batch(n, ptr(data["w"]), ptr(data["lam"]), ptr(out9)),
        "V^-1": lambda: dll.paper_sim3_v_inv_batch(n, ptr(data["w"]), ptr(data["lam"]), ptr(out9)),
    }


def agreement(dll: ctypes.CDLL, data: dict[str, np.ndarray]) -> float:
    """Largest entrywise difference of the baseline's exp and log from simlie's (NumPy).

    A baseline that computes something else fast would make the ratios meaningless; on
    these inputs (no removable singularity nearby) the printed formulas agree to ~1e-14.
    """
    n = len(data["lam"])
    a, x = np.empty((n, 4, 4)), np.empty((n, 4, 4))
    dll.paper_sim3_exp_batch(n, data["x"].ctypes.data_as(_P), a.ctypes.data_as(_P))
    dll.paper_sim3_log_batch(n, data["a"].ctypes.data_as(_P), x.ctypes.data_as(_P))
    errors = [
        np.max(np.abs(a - simlie.exp(data["x"])) / (1.0 + np.abs(a))),
        np.max(np.abs(x - simlie.log(data["a"])) / (1.0 + np.abs(x))),
    ]
    return float(max(errors))


def alternate(calls: dict[str, object], repeats: int) -> dict[str, tuple[float, float]]:
    """(min, median) time of each callable, all run in turn ``repeats`` times."""
    times: dict[str, list[float]] = {name: [] for name in calls}
    for _ in range(repeats):
        for name, fn in calls.items():
            times[name].append(best(fn, 1))  # type: ignore[arg-type]
    return {name: (min(t), float(np.median(t))) for name, t in times.items()}


def numpy_calls(data: dict[str, np.ndarray]) -> dict[str, object]:
    """simlie's NumPy backend on the same inputs."""
    return {
        "exp": lambda: simlie.exp(data["x"]),
        "log": lambda: simlie.log(data["a"]),
        "V": lambda: simlie.v_matrix(data["w"], data["lam"]),
        "V^-1": lambda: simlie.v_inverse(data["w"], data["lam"]),
    }


def kernel_table(
    sizes: list[int], repeats: int, tmp: Path, flag_names: list[str], old: Path | None
) -> list[dict[str, object]]:
    rows = []
    for flag_name in flag_names:
        flags = FLAG_SETS[flag_name]
        libs = {"simlie": compile_library(SIMLIE_C, flags, tmp / f"simlie_{flag_name}.so")}
        if old is not None:
            libs["simlie_old"] = compile_library(old, flags, tmp / f"old_{flag_name}.so")
        lib_b = compile_library(BASELINE_C, flags, tmp / f"paper_{flag_name}.so")
        for n in sizes:
            data = inputs(n)
            gap = agreement(lib_b, data)
            if not gap < 1e-9:
                raise SystemExit(f"baseline disagrees with simlie by {gap:.3g} (n = {n})")
            calls = {name: simlie_calls(lib, data) for name, lib in libs.items()}
            calls["baseline"] = baseline_calls(lib_b, data)
            calls["numpy"] = numpy_calls(data)
            for op in calls["simlie"]:
                t = alternate({name: c[op] for name, c in calls.items()}, repeats)
                row: dict[str, object] = {"flags": flag_name, "n": n, "op": op}
                for name, (t_min, t_med) in t.items():
                    row[f"{name}_ns"] = [1e9 * t_min / n, 1e9 * t_med / n]
                row["ratio"] = [
                    t["simlie"][0] / t["baseline"][0],
                    t["simlie"][1] / t["baseline"][1],
                ]
                rows.append(row)
                print(
                    f"{flag_name:>18} {n:>8} {op:>5} "
                    + "  ".join(
                        f"{name} {1e9 * a / n:6.1f}-{1e9 * b / n:6.1f}"
                        for name, (a, b) in t.items()
                    )
                    + f"  ratio {t['simlie'][0] / t['baseline'][0]:5.2f}",
                    flush=True,
                )
    return rows


def end_to_end(n: int, repeats: int, tmp: Path) -> list[dict[str, object]]:
    """simlie.exp / simlie.log with the C backend against the raw kernel (backend flags)."""
    lib = compile_library(SIMLIE_C, FLAG_SETS["backend"], tmp / "simlie_e2e.so")
    data = inputs(n)
    raw = simlie_calls(lib, data)
    previous = backend.get_backend()
    backend.set_backend("c")
    rows = []
    try:
        for op, fn, arg in (("exp", simlie.exp, data["x"]), ("log", simlie.log, data["a"])):
            t = alternate({"python": lambda fn=fn, arg=arg: fn(arg), "raw": raw[op]}, repeats)
            rows.append(
                {
                    "n": n,
                    "op": op,
                    "python_ns": [1e9 * v / n for v in t["python"]],
                    "raw_ns": [1e9 * v / n for v in t["raw"]],
                    "ratio": [t["python"][0] / t["raw"][0], t["python"][1] / t["raw"][1]],
                }
            )
            print(
                f"end-to-end {n:>8} {op:>5} simlie.{op} {1e9 * t['python'][0] / n:8.1f} ns  "
                f"raw {1e9 * t['raw'][0] / n:8.1f} ns  ratio {t['python'][0] / t['raw'][0]:5.2f}"
                f" (median {t['python'][1] / t['raw'][1]:5.2f})",
                flush=True,
            )
    finally:
        backend.set_backend(previous)
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1_000, 100_000, 1_000_000])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", type=Path, default=None)
    parser.add_argument("--old", type=Path, default=None, help="an earlier simlie_sim3.c")
    parser.add_argument(
        "--flags", nargs="+", default=["backend", "O3-native"], choices=list(FLAG_SETS)
    )
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        kernels = kernel_table(args.sizes, args.repeats, Path(tmp), args.flags, args.old)
        e2e = end_to_end(100_000, args.repeats, Path(tmp))
    if args.json is not None:
        record = {
            "machine": machine(),
            "flags": {name: " ".join(FLAG_SETS[name]) for name in args.flags},
            "times": "per element, ns, [min, median] of the alternated runs",
            "kernels": kernels,
            "end_to_end": e2e,
        }
        args.json.write_text(json.dumps(record, indent=1) + "\n")
    sys.stdout.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
