"""The command line never loses data (issue 15's second table, one test per row), run as
``python -m simlie`` in subprocesses: special outputs written in place, one-line
failures, signals, bounded memory, missing optional dependencies."""

from __future__ import annotations

import io
import json
import os
import signal
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from cli_helpers import (
    default_signals,
    device_copy,
    is_device,
    keyframes,
    leftovers,
    no_traceback,
    one_error_line,
    run,
    save,
    shell,
    sim_n,
    simlie_proc,
    without,
)

import simlie

# -- the command line never loses data -------------------------------------------------
#
# Issue 15's second table, one test per row: outputs that are not regular files (device
# nodes, FIFOs, /dev/stdout, pipes) are written in place, never replaced; every failure is
# one line on stderr and a non-zero exit; signals remove the temporary file; large outputs
# stream. Device nodes are copies made with mknod in tmp_path, never the real /dev entries.


@pytest.mark.parametrize("via_symlink", [False, True])
def test_fifo_output_is_written_in_place(via_symlink: bool, tmp_path: Path, capsys: Any) -> None:
    src = save(tmp_path / "in.json", sim_n(3))
    fifo = tmp_path / "node"
    os.mkfifo(fifo)
    target = fifo
    if via_symlink:
        target = tmp_path / "link"
        target.symlink_to(fifo)
    # The reader holds a dummy writer open so that it blocks until the CLI's data arrives,
    # and sees end-of-file only once the test closes it (even if the CLI never writes).
    reader = os.open(fifo, os.O_RDONLY | os.O_NONBLOCK)
    dummy = os.open(fifo, os.O_WRONLY | os.O_NONBLOCK)
    os.set_blocking(reader, True)
    received: list[bytes] = []

    def read_all() -> None:
        while chunk := os.read(reader, 65536):
            received.append(chunk)

    thread = threading.Thread(target=read_all, daemon=True)
    thread.start()
    try:
        code, out, err = run(["exp", str(src), "-o", str(target), "--format", "json"], capsys)
    finally:
        os.close(dummy)
        thread.join(timeout=30)
        os.close(reader)
    assert (code, out, err) == (0, "", "")
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    np.testing.assert_array_equal(np.array(json.loads(b"".join(received))), simlie.exp(sim_n(3)))
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize("via_symlink", [False, True])
def test_device_output_is_written_in_place(via_symlink: bool, tmp_path: Path, capsys: Any) -> None:
    src = save(tmp_path / "in.json", sim_n(3))
    null = device_copy(tmp_path / "null", 3)
    target = null
    if via_symlink:
        target = tmp_path / "link"
        target.symlink_to(null)
    assert run(["exp", str(src), "-o", str(target), "--format", "json"], capsys) == (0, "", "")
    assert is_device(null, 3)
    assert leftovers(tmp_path) == []


def test_full_device_output_is_one_line(tmp_path: Path, capsys: Any) -> None:
    src = save(tmp_path / "in.json", sim_n(3))
    full = device_copy(tmp_path / "full", 7)
    code, out, err = run(["exp", str(src), "-o", str(full), "--format", "json"], capsys)
    assert code == 1 and out == ""
    one_error_line(err, "simlie exp: error:", str(full), "No space left on device")
    assert is_device(full, 7)
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize("buffered", [True, False])
@pytest.mark.parametrize(
    ("args", "prefix"),
    [(["exp", "in.json"], "simlie exp: error:"), (["--help"], "simlie: error:"),
     (["interpolate", "--help"], "simlie: error:")],
)  # fmt: skip
def test_stdout_on_a_full_device_is_one_line(
    args: list[str], prefix: str, buffered: bool, tmp_path: Path
) -> None:
    save(tmp_path / "in.json", sim_n(3))
    full = device_copy(tmp_path / "full", 7)
    env = {"PYTHONUNBUFFERED": "" if buffered else "1"}
    with full.open("wb") as stdout:
        proc = simlie_proc(args, env=env, stdout=stdout, cwd=tmp_path)
    err = proc.stderr.decode()
    assert proc.returncode == 1, err
    no_traceback(err)
    one_error_line(err, prefix, "stdout", "No space left on device")


def test_closed_stdout_is_one_line(tmp_path: Path) -> None:
    save(tmp_path / "in.json", sim_n(3))
    proc = shell('"$PY" -m simlie exp in.json >&-', tmp_path)
    assert proc.returncode == 1, proc.stderr
    no_traceback(proc.stderr)
    one_error_line(proc.stderr, "simlie exp: error:", "stdout is closed", "-o")


@pytest.mark.parametrize("output", [None, "-", "/dev/stdout", "/dev/fd/1", "/proc/self/fd/1"])
def test_stdout_redirection_appends(output: str | None, tmp_path: Path) -> None:
    if output and not Path(output).parent.is_dir():
        pytest.skip(f"no {Path(output).parent} on this system")
    x = sim_n(3)
    save(tmp_path / "in.json", x)
    (tmp_path / "f.json").write_text("previous\n")
    dash_o = f"-o {output}" if output else ""
    proc = shell(f'"$PY" -m simlie exp in.json {dash_o} --format json >> f.json', tmp_path)
    assert proc.returncode == 0 and proc.stderr == ""
    text = (tmp_path / "f.json").read_text()
    assert text.startswith("previous\n")
    np.testing.assert_array_equal(np.array(json.loads(text[len("previous\n") :])), simlie.exp(x))
    proc = shell(f'"$PY" -m simlie exp in.json {dash_o} --format json >> f.json', tmp_path)
    assert (tmp_path / "f.json").read_text() == text + text[len("previous\n") :]
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize("fmt", [["--format", "json"], []])  # default: the input's, as stdout
def test_dev_stdout_into_a_pipe(fmt: list[str], tmp_path: Path) -> None:
    x = sim_n(3)
    src = save(tmp_path / "in.json", x)
    proc = simlie_proc(["exp", str(src), "-o", "/dev/stdout", *fmt])
    assert proc.returncode == 0 and proc.stderr == b""
    np.testing.assert_array_equal(np.array(json.loads(proc.stdout)), simlie.exp(x))


@pytest.mark.parametrize("where", ["under a file", "a directory"])
def test_unwritable_output_is_one_line(where: str, tmp_path: Path, capsys: Any) -> None:
    src = save(tmp_path / "in.json", sim_n(3))
    (tmp_path / "afile").write_text("keep")
    (tmp_path / "adir").mkdir()
    target = tmp_path / ("afile/x.json" if where == "under a file" else "adir")
    code, out, err = run(["exp", str(src), "-o", str(target), "--format", "json"], capsys)
    assert code == 1 and out == ""
    one_error_line(err, "simlie exp: error:", str(target), "cannot write")
    assert (tmp_path / "afile").read_text() == "keep" and (tmp_path / "adir").is_dir()
    assert leftovers(tmp_path) == leftovers(tmp_path / "adir") == []


def test_out_of_memory_is_one_line(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: Any
) -> None:
    def exhausted(*args: Any, **kwargs: Any) -> Any:
        raise MemoryError("Unable to allocate 12.8 GiB for an array")

    src = save(tmp_path / "in.json", sim_n(3))
    monkeypatch.setattr(simlie, "exp", exhausted)
    code, out, err = run(["exp", str(src), "-o", str(tmp_path / "out.json")], capsys)
    assert code == 1 and out == ""
    one_error_line(err, "simlie exp: error:", "out of memory", "12.8 GiB", "smaller")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.json"]


# The child limits its own address space to what it uses after start-up plus HEADROOM, so
# the check does not depend on the machine's baseline.
LIMITED = """
import re, resource, sys
from simlie import cli
status = open("/proc/self/status").read()
used = int(re.search(r"VmSize:\\s+(\\d+) kB", status).group(1)) * 1024
resource.setrlimit(resource.RLIMIT_AS, (used + {headroom}, used + {headroom}))
sys.exit(cli.main(sys.argv[1:]))
"""


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs Linux /proc")
def test_interpolate_streams_in_bounded_memory(tmp_path: Path) -> None:
    headroom = 96 * 2**20
    samples = 10**6
    assert samples * 16 * 8 > headroom  # the frames alone would not fit: only streaming works
    src = save(tmp_path / "keys.npy", keyframes(4))
    code = LIMITED.format(headroom=headroom)
    args = ["interpolate", str(src), "--samples", str(samples), "--format", "npy", "-o", "-"]
    proc = subprocess.run(
        [sys.executable, "-c", code, *args],
        capture_output=True,
        check=False,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr.decode()[-2000:]
    frames = np.load(io.BytesIO(proc.stdout))
    assert frames.shape == (samples, 4, 4)
    spline = simlie.SimSpline(keyframes(4))
    t = np.linspace(0, 3, samples)
    picks = np.array([0, 1, 4095, 4096, 123457, samples - 2, samples - 1])
    np.testing.assert_array_equal(frames[picks], spline(t[picks]))


# SIGHUP: a closed terminal or a dropped ssh session (its default action left the
# temporary file, tens of MB, behind).
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT, signal.SIGHUP])
def test_signal_mid_write_removes_the_temporary_file(signum: int, tmp_path: Path) -> None:
    src = save(tmp_path / "keys.npy", keyframes(4))
    target = tmp_path / "out.npy"
    target.write_bytes(b"old")
    args = [sys.executable, "-m", "simlie", "interpolate", str(src), "--samples", "3000000"]
    proc = subprocess.Popen(
        [*args, "-o", str(target)], stderr=subprocess.PIPE, preexec_fn=default_signals
    )
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            temps = list(tmp_path.glob(".out.npy.*.tmp"))
            if temps and temps[0].stat().st_size > 2**20:
                break
            time.sleep(0.005)
        assert proc.poll() is None, "the write finished before the signal could be sent"
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 128 + signum, err
    no_traceback(err.decode())
    name = signal.Signals(signum).name
    one_error_line(err.decode(), "simlie interpolate:", name, "no output written")
    assert leftovers(tmp_path) == []
    assert target.read_bytes() == b"old"


def test_the_import_blocker_works(tmp_path: Path) -> None:
    env = {**os.environ, **without("scipy", tmp_path)}
    code = "import scipy"
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, check=False)
    assert proc.returncode == 1 and b"No module named 'scipy'" in proc.stderr


def test_log_without_scipy_names_the_simn_extra(tmp_path: Path) -> None:
    # A half-turn pair takes the real Schur form (scipy); generic SIM(4) elements need none.
    half_turn = np.eye(5)
    half_turn[0, 0] = half_turn[1, 1] = -1.0
    src = save(tmp_path / "x.json", np.concatenate([simlie.exp(sim_n(4)), half_turn[None]]))
    out = tmp_path / "out.json"
    proc = simlie_proc(["log", str(src), "-o", str(out)], env=without("scipy", tmp_path))
    err = proc.stderr.decode()
    assert proc.returncode != 0 and proc.stdout == b""
    no_traceback(err)
    one_error_line(err, "simlie log: error:", "scipy", "pip install 'simlie[simn]'")
    assert not out.exists()


def test_figures_without_matplotlib_names_the_docs_extra(tmp_path: Path) -> None:
    figs = tmp_path / "paper_figures"
    figs.mkdir()
    for name in ("plot_a.py", "plot_b.py"):
        (figs / name).write_text("import matplotlib\n")
    proc = simlie_proc(["figures", "--dir", str(figs)], env=without("matplotlib", tmp_path))
    err = proc.stderr.decode()
    assert proc.returncode != 0
    no_traceback(err)
    one_error_line(err, "simlie figures: error:", "matplotlib", "pip install 'simlie[docs]'")


@pytest.mark.parametrize(
    ("command", "content", "hint"),
    [
        ("exp", json.dumps(np.zeros((2, 7)).tolist()), "pass --vectors"),
        ("exp", json.dumps([0.0] * 7), "pass --vectors"),
        ("exp", "1,2,3,4,5,6,7\n", "pass --vectors"),
        ("interpolate", json.dumps(np.zeros((3, 7)).tolist()), "pass --vectors"),
        ("log", json.dumps(np.zeros((2, 7)).tolist()), "simlie exp --vectors"),
    ],
)
def test_a_bare_7_vector_suggests_vectors(
    command: str, content: str, hint: str, tmp_path: Path, capsys: Any
) -> None:
    src = tmp_path / ("xi.csv" if content.endswith("\n") else "xi.json")
    src.write_text(content)
    extra = ["--samples", "3"] if command == "interpolate" else []
    code, out, err = run([command, str(src), *extra], capsys)
    assert code == 2 and out == ""
    one_error_line(err, f"simlie {command}: error:", src.name, "7", hint)


def test_closed_stdin_is_one_line(tmp_path: Path) -> None:
    proc = shell('"$PY" -m simlie exp <&-', tmp_path)
    assert proc.returncode == 1 and proc.stdout == ""
    no_traceback(proc.stderr)
    one_error_line(proc.stderr, "simlie exp: error:", "stdin is closed")
