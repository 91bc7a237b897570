"""Per-element time of the standalone C99 kernel against simlie.exp / simlie.log.

Compiles ``src/simlie/_generated/c/simlie_sim3.c`` with the system compiler (``$CC`` or
cc; ``-O2 -ffp-contract=off``), calls the batch functions once per array through ctypes,
and times ``simlie.exp`` / ``simlie.log`` on the same arrays (best of a few repeats).

    python benchmarks/bench_c.py [--sizes 10000 100000 1000000]

The C kernel is not used by simlie itself; this only measures what it would gain.
"""

from __future__ import annotations

import argparse
import ctypes
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

import simlie

ROOT = Path(__file__).resolve().parent.parent
SOURCE = ROOT / "src" / "simlie" / "_generated" / "c" / "simlie_sim3.c"
FLAGS = ("-std=c99", "-O2", "-ffp-contract=off", "-fPIC", "-shared")
_P = ctypes.POINTER(ctypes.c_double)


def build(directory: Path) -> ctypes.CDLL:
    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    if cc is None:
        raise SystemExit("bench_c: no C compiler found (set CC)")
    lib = directory / "libsimlie_sim3.so"
    subprocess.run([cc, *FLAGS, str(SOURCE), "-o", str(lib), "-lm"], check=True)
    dll = ctypes.CDLL(str(lib))
    for name in ("simlie_sim3_exp_batch", "simlie_sim3_log_batch"):
        fn = getattr(dll, name)
        fn.argtypes = [ctypes.c_size_t, _P, _P, ctypes.c_double, ctypes.POINTER(ctypes.c_size_t)]
        fn.restype = ctypes.c_int
    return dll


def c_call(fn: Callable[..., int], x: np.ndarray) -> np.ndarray:
    out = np.empty_like(x)
    bad = ctypes.c_size_t()
    status = fn(len(x), x.ctypes.data_as(_P), out.ctypes.data_as(_P), 1e-6, ctypes.byref(bad))
    if status != 0:
        raise RuntimeError(f"C kernel: status {status} at element {bad.value}")
    return out


def best(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def inputs(n: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(0)
    xi = rng.normal(size=(n, 7))
    xi[:, 3:6] *= rng.uniform(0.0, 1.0, size=(n, 1))  # theta < pi: a principal log exists
    x = simlie.hat(xi)
    return np.ascontiguousarray(x), np.ascontiguousarray(simlie.exp(x))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[10_000, 100_000, 1_000_000])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        dll = build(Path(tmp))
        print(f"{'n':>9} {'op':>4} {'C ns/elt':>10} {'NumPy ns/elt':>13} {'speed-up':>9}")
        for n in args.sizes:
            x, a = inputs(n)
            for op, c_fn, np_fn, arg in (
                ("exp", dll.simlie_sim3_exp_batch, simlie.exp, x),
                ("log", dll.simlie_sim3_log_batch, simlie.log, a),
            ):
                t_c = best(lambda c_fn=c_fn, arg=arg: c_call(c_fn, arg), args.repeats)
                t_np = best(lambda np_fn=np_fn, arg=arg: np_fn(arg), args.repeats)
                print(
                    f"{n:>9} {op:>4} {1e9 * t_c / n:>10.1f} {1e9 * t_np / n:>13.1f} "
                    f"{t_np / t_c:>8.2f}x"
                )
    sys.stdout.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
