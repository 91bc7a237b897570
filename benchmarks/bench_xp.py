"""Per-element time of simlie.xp (NumPy, PyTorch eager, JAX under jit) against simlie's
NumPy path, for exp and log and for exp's value-and-gradient, at one batch size.

All runs in this process on the same inputs (float64, CPU); the best of ``--repeat`` runs
is kept, JAX's first (compiling) call excluded.  Ratios are against ``simlie.exp`` /
``simlie.log`` (the NumPy path, C backend off).

    python benchmarks/bench_xp.py [--size 100000] [--repeat 5]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import simlie
import simlie.xp

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import machine

RESULTS = Path(__file__).resolve().parent / "results" / "xp.json"


def best(fn: Callable[[], Any], repeat: int) -> float:
    """The best wall time of ``repeat`` calls (seconds)."""
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def inputs(n: int) -> tuple[np.ndarray, np.ndarray]:
    """n tangent vectors of mixed regimes and their exponentials."""
    rng = np.random.default_rng(0)
    xi = rng.normal(size=(n, 7))
    xi[: n // 10, 3:6] *= 1e-6  # series side
    xi[n // 10 : n // 5, 6] = 0.0
    return xi, simlie.exp(simlie.hat(xi))


def numpy_cases(xi: np.ndarray, a: np.ndarray) -> dict[str, Callable[[], Any]]:
    x = simlie.hat(xi)
    return {
        "simlie exp (numpy path)": lambda: simlie.exp(x),
        "simlie log (numpy path)": lambda: simlie.log(a),
        "simlie.xp exp (numpy)": lambda: simlie.xp.exp(xi),
        "simlie.xp log (numpy)": lambda: simlie.xp.log(a),
    }


def torch_cases(xi: np.ndarray, a: np.ndarray) -> dict[str, Callable[[], Any]]:
    import torch

    t, ta = torch.asarray(xi), torch.asarray(a)

    def exp_grad() -> Any:
        v = t.clone().requires_grad_(True)
        simlie.xp.exp(v).sum().backward()
        return v.grad

    return {
        "simlie.xp exp (torch)": lambda: simlie.xp.exp(t),
        "simlie.xp log (torch)": lambda: simlie.xp.log(ta),
        "simlie.xp exp + grad (torch)": exp_grad,
    }


def jax_cases(xi: np.ndarray, a: np.ndarray) -> dict[str, Callable[[], Any]]:
    import jax
    import jax.numpy as jnp

    jax.config.update("jax_enable_x64", True)
    j, ja = jnp.asarray(xi), jnp.asarray(a)
    exp_jit = jax.jit(simlie.xp.exp)
    log_jit = jax.jit(simlie.xp.log)
    grad_jit = jax.jit(jax.grad(lambda v: simlie.xp.exp(v).sum()))
    cases = {
        "simlie.xp exp (jax jit)": lambda: exp_jit(j).block_until_ready(),
        "simlie.xp log (jax jit)": lambda: log_jit(ja).block_until_ready(),
        "simlie.xp exp + grad (jax jit)": lambda: grad_jit(j).block_until_ready(),
    }
    for fn in cases.values():
        fn()  # compile
    return cases


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=100_000)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    xi, a = inputs(args.size)
    cases = {**numpy_cases(xi, a), **torch_cases(xi, a), **jax_cases(xi, a)}
    per = {name: best(fn, args.repeat) / args.size for name, fn in cases.items()}
    base = {"exp": per["simlie exp (numpy path)"], "log": per["simlie log (numpy path)"]}
    rows = {
        name: {
            "ns_per_element": round(t * 1e9, 1),
            "ratio_to_numpy_path": round(t / base["log" if " log " in name else "exp"], 3),
        }
        for name, t in per.items()
    }
    for name, row in rows.items():
        print(f"{name:<34} {row['ns_per_element']:>9.1f} ns  x{row['ratio_to_numpy_path']}")
    import jax
    import torch

    out = {
        "size": args.size,
        "repeat": args.repeat,
        "versions": {"torch": torch.__version__, "jax": jax.__version__},
        "machine": machine(),
        "results": rows,
    }
    RESULTS.write_text(json.dumps(out, indent=2) + "\n")
    print(f"wrote {RESULTS}")


if __name__ == "__main__":
    main()
