"""Helpers shared by the command-line tests (``test_cli*.py``): running ``main`` in
process or ``python -m simlie`` in a subprocess, sample inputs in each format, and the
checks of a one-line error."""

from __future__ import annotations

import io
import json
import os
import signal
import stat
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from blocking import SITECUSTOMIZE

import simlie
from simlie import cli

ROOT = Path(__file__).resolve().parent.parent
FORMATS = ("npy", "json", "csv")


def run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = cli.main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def feed_stdin(monkeypatch: pytest.MonkeyPatch, data: bytes) -> None:
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(data)))


def xi_sample(count: int = 5, seed: int = 0) -> np.ndarray:
    """7-vectors with rotation angle < pi (so that log(exp(xi)) = xi)."""
    xi = np.random.default_rng(seed).normal(size=(count, 7))
    xi[:, 3:6] *= 0.5
    return xi


def sim_n(n: int, count: int = 4, seed: int = 1) -> np.ndarray:
    """``count`` elements of sim(n) (small rotation angles)."""
    rng = np.random.default_rng(seed)
    x = np.zeros((count, n + 1, n + 1))
    skew = rng.normal(size=(count, n, n)) * 0.3
    x[:, :n, :n] = skew - np.swapaxes(skew, -1, -2) + rng.normal(size=(count, 1, 1)) * np.eye(n)
    x[:, :n, n] = rng.normal(size=(count, n))
    return x


def save(path: Path, arr: np.ndarray, per_row: int | None = None) -> Path:
    fmt = path.suffix[1:]
    if fmt == "npy":
        np.save(path, arr)
    elif fmt == "json":
        path.write_text(json.dumps(arr.tolist()))
    else:
        rows = arr.reshape(-1, per_row or arr.shape[-1] ** 2)
        path.write_text("".join(",".join(repr(float(v)) for v in r) + "\n" for r in rows))
    return path


def load(path: Path, per_row_shape: tuple[int, ...]) -> np.ndarray:
    fmt = path.suffix[1:]
    if fmt == "npy":
        return np.load(path)
    if fmt == "json":
        return np.array(json.loads(path.read_text()))
    return np.loadtxt(path, delimiter=",", ndmin=2).reshape(-1, *per_row_shape)


def one_error_line(err: str, *parts: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    for part in parts:
        assert part in lines[0], (part, lines[0])


def keyframes(count: int = 5) -> np.ndarray:
    return simlie.exp(simlie.hat(xi_sample(count, seed=3)))


def simlie_proc(
    args: list[str], env: dict[str, str] | None = None, **kwargs: Any
) -> subprocess.CompletedProcess[bytes]:
    """``python -m simlie ARGS`` in a subprocess (stdout/stderr captured unless given)."""
    kwargs.setdefault("stdout", subprocess.PIPE)
    kwargs.setdefault("stderr", subprocess.PIPE)
    full_env = {**os.environ, **(env or {})}
    return subprocess.run(
        [sys.executable, "-m", "simlie", *args], env=full_env, check=False, timeout=120, **kwargs
    )


def shell(command: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    """``command`` run by /bin/sh in ``cwd``, with ``$PY`` the test's Python."""
    return subprocess.run(
        ["/bin/sh", "-c", command],
        cwd=cwd,
        env={**os.environ, "PY": sys.executable},
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
    )


def no_traceback(err: str) -> None:
    assert "Traceback" not in err and "Exception ignored" not in err, err


def device_copy(path: Path, minor: int) -> Path:
    """A character device (1, minor) at ``path``: 3 is null, 7 is full (as /dev/null, /dev/full)."""
    try:
        os.mknod(path, stat.S_IFCHR | 0o666, os.makedev(1, minor))
    except (PermissionError, AttributeError) as exc:  # needs root (CAP_MKNOD) on Linux
        pytest.skip(f"cannot make a device node here ({exc})")
    return path


def is_device(path: Path, minor: int) -> bool:
    st = os.lstat(path)
    return stat.S_ISCHR(st.st_mode) and st.st_rdev == os.makedev(1, minor)


def leftovers(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.iterdir() if p.name.endswith(".tmp"))


def default_signals() -> None:
    """In the child: SIGINT, SIGTERM and SIGHUP at their default actions.

    Even where this run ignores them (a shell's background job ignores SIGINT, nohup
    SIGHUP), so that the CLI's own handling is what is tested.
    """
    for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(signum, signal.SIG_DFL)


def without(modules: str, tmp_path: Path) -> dict[str, str]:
    """Environment in which ``modules`` (comma-separated) cannot be imported, children too."""
    shim = tmp_path / "shim"
    shim.mkdir(exist_ok=True)
    (shim / "sitecustomize.py").write_text(SITECUSTOMIZE)
    path = os.pathsep.join([str(shim), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return {"PYTHONPATH": path, "SIMLIE_TEST_BLOCK": modules}
