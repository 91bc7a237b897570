"""The ``simlie`` command line under hostile use: inputs, paths, streams and signals.

Each test is a case that once gave a traceback, a misleading message, a lost output, a
leftover temporary file or a silently wrong result.  Device nodes, FIFOs and mounts are
never the real ones: everything lives in ``tmp_path``.
"""

from __future__ import annotations

import io
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from cli_helpers import default_signals

import simlie
from simlie import cli
from simlie._cli_signals import signals_raise

SIMLIE = [sys.executable, "-m", "simlie"]


def run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = cli.main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def one_error_line(err: str, *parts: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    for part in parts:
        assert part in lines[0], (part, lines[0])


def leftovers(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.iterdir() if p.name.endswith(".tmp"))


def sim3(count: int = 3, seed: int = 0) -> np.ndarray:
    xi = np.random.default_rng(seed).normal(size=(count, 7))
    xi[:, 3:6] *= 0.5
    return simlie.hat(xi)


def keyframes(count: int = 4) -> np.ndarray:
    xi = np.random.default_rng(3).normal(size=(count, 7)) * 0.5
    return simlie.exp(simlie.hat(xi))


# -- malformed input: one line naming the problem, never a traceback --------------------


@pytest.mark.parametrize("depth", [65, 200, 985])
def test_json_nested_deeper_than_an_array_can_be(depth: int, tmp_path: Path, capsys: Any) -> None:
    # json.loads accepts these (up to about the recursion limit); NumPy has 64 dimensions.
    src = tmp_path / "deep.json"
    src.write_text("[" * depth + "1" + "]" * depth)
    code, out, err = run(["exp", str(src)], capsys)
    assert code == 2 and out == ""
    # Past about 980 levels json.loads itself gives up (RecursionError), which is one line too.
    one_error_line(err, "simlie exp: error:", "deep.json", "nested")


def test_json_nesting_of_64_levels_is_read(tmp_path: Path, capsys: Any) -> None:
    src = tmp_path / "deep.json"
    src.write_text("[" * 62 + "[[0, 0], [0, 0]]" + "]" * 62)
    code, out, err = run(["exp", str(src)], capsys)
    assert (code, err) == (0, "")
    assert np.array(json.loads(out)).shape == (1,) * 62 + (2, 2)


@pytest.mark.parametrize(
    ("text", "shown"),
    [("1" * 5000, "1111"), ("1" * 400, "1111"), ("1e400", "1e400"), ("-2.5e999", "-2.5e999")],
)
def test_json_number_beyond_float64(text: str, shown: str, tmp_path: Path, capsys: Any) -> None:
    # 5000 digits exceed Python's int-conversion limit (4300): a ValueError, once a traceback.
    src = tmp_path / "big.json"
    src.write_text(f"[[{text}, 0], [0, 0]]")
    code, out, err = run(["exp", str(src)], capsys)
    assert code == 2 and out == ""
    one_error_line(err, "big.json", shown, "overflows float64")


def test_json_nan_literal_is_still_named_as_such(tmp_path: Path, capsys: Any) -> None:
    src = tmp_path / "nan.json"
    src.write_text("[[[0, 0], [0, 0]], [[NaN, 0], [0, 0]]]")
    code, _, err = run(["exp", str(src)], capsys)
    assert code == 2
    one_error_line(err, "nan.json: element [1]", "NaN or infinity")


def test_csv_number_beyond_float64(tmp_path: Path, capsys: Any) -> None:
    src = tmp_path / "big.csv"
    src.write_text("0,0,0,0\n0,1e400,0,0\n")
    code, _, err = run(["exp", str(src)], capsys)
    assert code == 2
    one_error_line(err, "big.csv: row 2: column 2: 1e400 overflows float64")
    src.write_text("0,0,0,0\n0,-inf,0,0\n")  # a literal infinity is what it says
    code, _, err = run(["exp", str(src)], capsys)
    assert code == 2
    one_error_line(err, "big.csv: row 2: holds NaN or infinity")


WIDE_LONG_DOUBLE = np.finfo(np.longdouble).max > np.finfo(np.float64).max


@pytest.mark.skipif(not WIDE_LONG_DOUBLE, reason="long double is float64 here")
def test_long_double_beyond_float64(tmp_path: Path, capsys: Any) -> None:
    # The cast used to print NumPy's RuntimeWarning and then call the value "infinity".
    arr = np.zeros((2, 2, 2), dtype=np.longdouble)
    arr[1, 0, 1] = np.longdouble("1e4000")
    np.save(tmp_path / "ld.npy", arr)
    code, _, err = run(["exp", str(tmp_path / "ld.npy")], capsys)
    assert code == 2
    one_error_line(err, "ld.npy: element (1, 0, 1): 1e+4000 overflows float64")


def npy_with_header(shape: tuple[int, ...], data: bytes, descr: str = "<f8") -> bytes:
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": descr, "fortran_order": False, "shape": shape}
    )
    return header.getvalue() + data


@pytest.mark.parametrize("rows", [10**11, 10**6, 3])
def test_npy_header_declaring_more_than_the_file_holds(
    rows: int, tmp_path: Path, capsys: Any
) -> None:
    # np.load allocates the declared shape first: 10**11 rows was "out of memory".
    src = tmp_path / "t.npy"
    src.write_bytes(npy_with_header((rows, 4, 4), bytes(128)))
    code, out, err = run(["exp", str(src)], capsys)
    assert code == 2 and out == ""
    one_error_line(err, "t.npy: truncated .npy file", f"({rows}, 4, 4)", "only 128 bytes")


def test_npy_of_python_objects(tmp_path: Path, capsys: Any) -> None:
    np.save(tmp_path / "o.npy", np.array([1, "a", None], dtype=object), allow_pickle=True)
    code, _, err = run(["exp", str(tmp_path / "o.npy")], capsys)
    assert code == 2
    one_error_line(err, "o.npy: holds Python objects", "numbers only")


@pytest.mark.parametrize("shape", [(0, 4, 4), (3, 0, 4, 4), (0, 3, 3)])
@pytest.mark.parametrize("command", ["exp", "log"])
def test_empty_batch(shape: tuple[int, ...], command: str, tmp_path: Path, capsys: Any) -> None:
    # The finiteness check reshaped the empty batch with -1: a ValueError traceback.
    np.save(tmp_path / "e.npy", np.zeros(shape))
    out = tmp_path / "out.npy"
    assert run([command, str(tmp_path / "e.npy"), "-o", str(out)], capsys) == (0, "", "")
    assert np.load(out).shape == shape
    code, text, _ = run([command, str(tmp_path / "e.npy"), "--format", "json"], capsys)
    assert code == 0 and json.loads(text) == np.zeros(shape).tolist()


def test_empty_batch_of_vectors_and_of_times(tmp_path: Path, capsys: Any) -> None:
    np.save(tmp_path / "v.npy", np.zeros((0, 7)))
    out = tmp_path / "m.npy"
    assert run(["exp", str(tmp_path / "v.npy"), "--vectors", "-o", str(out)], capsys)[0] == 0
    assert np.load(out).shape == (0, 4, 4)
    np.save(tmp_path / "k.npy", keyframes())
    np.save(tmp_path / "t.npy", np.zeros(0))
    argv = ["interpolate", str(tmp_path / "k.npy"), "--at", str(tmp_path / "t.npy")]
    assert run([*argv, "-o", str(out)], capsys) == (0, "", "")
    assert np.load(out).shape == (0, 4, 4)


# -- output paths ------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["a" * 250 + ".json", "é" * 125 + ".json"])
def test_output_name_of_nearly_name_max_bytes(name: str, tmp_path: Path, capsys: Any) -> None:
    # A legal name (<= 255 bytes) failed with "File name too long": the temporary file
    # beside it adds about 14 bytes.
    assert len(os.fsencode(name)) <= 255
    src = tmp_path / "in.json"
    src.write_text(json.dumps(sim3().tolist()))
    target = tmp_path / name
    target.write_text("old")
    assert run(["exp", str(src), "-o", str(target)], capsys) == (0, "", "")
    np.testing.assert_array_equal(np.array(json.loads(target.read_text())), simlie.exp(sim3()))
    assert leftovers(tmp_path) == []


def test_output_in_a_deleted_working_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: Any
) -> None:
    # os.getcwd() raised inside destination(): an UnboundLocalError traceback.
    src = tmp_path / "in.json"
    src.write_text(json.dumps(sim3().tolist()))
    gone = tmp_path / "gone"
    gone.mkdir()
    monkeypatch.chdir(gone)
    gone.rmdir()
    code, out, err = run(["exp", str(src), "-o", "out.json"], capsys)
    assert code == 1 and out == ""
    one_error_line(err, "out.json: cannot write", "current directory no longer exists")
    monkeypatch.chdir(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.json"]


@pytest.mark.parametrize("existing", [False, True])
def test_output_path_ending_in_a_slash(existing: bool, tmp_path: Path, capsys: Any) -> None:
    # "out.json/" created (or replaced) the file out.json; the shell says "Not a directory".
    src = tmp_path / "in.json"
    src.write_text(json.dumps(sim3().tolist()))
    if existing:
        (tmp_path / "out.json").write_text("keep")
    code, out, err = run(["exp", str(src), "-o", f"{tmp_path}/out.json/"], capsys)
    assert code == 1 and out == ""
    one_error_line(err, "out.json/: cannot write", "names a directory")
    assert (tmp_path / "out.json").exists() == existing
    if existing:
        assert (tmp_path / "out.json").read_text() == "keep"


def test_empty_output_path(tmp_path: Path, capsys: Any) -> None:
    src = tmp_path / "in.json"
    src.write_text(json.dumps(sim3().tolist()))
    code, _, err = run(["exp", str(src), "-o", ""], capsys)
    assert code == 2
    one_error_line(err, "simlie exp: error: the output path is empty")


def test_unwritable_directory_is_named(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: Any
) -> None:
    # A writable file in a read-only directory: "out.json: Permission denied" sent the user
    # to the file's permissions; the directory (for the temporary file) is what matters.
    src = tmp_path / "in.json"
    src.write_text(json.dumps(sim3().tolist()))
    target = tmp_path / "out.json"
    target.write_text("keep")

    def refused(*args: Any, **kwargs: Any) -> Any:
        raise PermissionError(13, "Permission denied", str(tmp_path / ".out.json.x.tmp"))

    monkeypatch.setattr(tempfile, "mkstemp", refused)
    code, _, err = run(["exp", str(src), "-o", str(target)], capsys)
    assert code == 1
    one_error_line(
        err, "out.json: cannot write", f"temporary file in {tmp_path}", "Permission denied"
    )
    assert target.read_text() == "keep"


SETPRIV = shutil.which("setpriv")


@pytest.mark.skipif(os.geteuid() != 0 or SETPRIV is None, reason="needs root and setpriv")
def test_read_only_directory_as_another_user(tmp_path: Path) -> None:
    # The real case of the test above: uid 65534 owns nothing here, out.json is mode 666.
    assert SETPRIV is not None
    work = tmp_path / "work"
    work.mkdir()
    (work / "in.json").write_text(json.dumps(sim3().tolist()))
    (work / "out.json").write_text("keep")
    os.chmod(work / "out.json", 0o666)
    os.chmod(work, 0o555)
    parents = [p for p in tmp_path.parents if p != Path("/")]
    modes = {p: p.stat().st_mode for p in [tmp_path, *parents]}
    nobody = [SETPRIV, "--reuid=65534", "--regid=65534", "--clear-groups"]
    try:
        for p in modes:  # let the other user reach work/
            os.chmod(p, modes[p] | 0o001)
        proc = subprocess.run(
            [*nobody, sys.executable, "-m", "simlie", "exp", "in.json", "-o", "out.json"],
            cwd=work,
            capture_output=True,
            text=True,
            check=False,
            timeout=120,
        )
    finally:
        for p in modes:
            os.chmod(p, modes[p])
        os.chmod(work, 0o755)
    if "in.json" in proc.stderr or "No module named" in proc.stderr:
        pytest.skip(f"the other user cannot run simlie here: {proc.stderr[-200:]}")
    assert proc.returncode == 1, proc.stderr
    one_error_line(proc.stderr, "out.json: cannot write", f"temporary file in {work}")
    assert (work / "out.json").read_text() == "keep"


# -- streams --------------------------------------------------------------------------------


def test_broken_stderr_does_not_lose_the_output(tmp_path: Path) -> None:
    # A warning written to a stderr pipe whose reader left raised BrokenPipeError, and the
    # command exited 1 without writing its output.
    keys = simlie.exp(simlie.hat([[0.0] * 7, [0, 0, 0, 0, 0, np.pi, 0]]))  # warns: half turn
    (tmp_path / "k.json").write_text(json.dumps(keys.tolist()))
    out = tmp_path / "out.json"
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        proc = subprocess.run(
            [*SIMLIE, "interpolate", "k.json", "--samples", "3", "-o", str(out), "--progress"],
            cwd=tmp_path,
            stderr=write_end,
            check=False,
            timeout=120,
        )
    finally:
        os.close(write_end)
    assert proc.returncode == 0
    assert np.array(json.loads(out.read_text())).shape == (3, 4, 4)


def test_broken_stderr_keeps_the_error_status(tmp_path: Path) -> None:
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        proc = subprocess.run(
            [sys.executable, "-m", "simlie", "exp", "missing.json"],
            cwd=tmp_path,
            stderr=write_end,
            stdout=subprocess.PIPE,
            check=False,
            timeout=120,
        )
    finally:
        os.close(write_end)
    assert proc.returncode == 2 and proc.stdout == b""


# -- signals ------------------------------------------------------------------------------


def test_a_burst_of_signals_still_cleans_up(tmp_path: Path) -> None:
    # A second signal (Ctrl-C twice, kill twice) interrupted the cleanup of the first:
    # in 6 trials of 4 signals each, 2 left the temporary file and 3 ended in a traceback.
    np.save(tmp_path / "keys.npy", keyframes())
    target = tmp_path / "out.npy"
    args = [*SIMLIE, "interpolate", "keys.npy", "--samples", "3000000", "-o", str(target)]
    for trial in range(4):
        target.write_bytes(b"old")
        proc = subprocess.Popen(
            args, cwd=tmp_path, stderr=subprocess.PIPE, preexec_fn=default_signals
        )
        deadline = time.monotonic() + 120
        try:
            while time.monotonic() < deadline and proc.poll() is None:
                temps = list(tmp_path.glob(".out.npy.*.tmp"))
                if temps and temps[0].stat().st_size > (trial + 1) * 2**20:
                    break
                time.sleep(0.002)
            assert proc.poll() is None, "the write finished before the signals could be sent"
            for signum in (signal.SIGTERM, signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
                proc.send_signal(signum)
                time.sleep(0.0005)  # each one lands in the cleanup the previous one began
            _, err = proc.communicate(timeout=60)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        # Python runs pending handlers in signal-number order: any of them may be first.
        assert proc.returncode in [128 + s for s in (1, 2, 15)], err
        one_error_line(err.decode(), "simlie interpolate:", "no output written")
        assert leftovers(tmp_path) == []
        assert target.read_bytes() == b"old"


def test_sighup_ignored_by_the_caller_stays_ignored() -> None:
    # The test process's own disposition may be either (nohup, xdist workers): set each.
    previous = signal.getsignal(signal.SIGHUP)
    try:
        signal.signal(signal.SIGHUP, signal.SIG_IGN)
        with signals_raise():
            assert signal.getsignal(signal.SIGHUP) is signal.SIG_IGN
        signal.signal(signal.SIGHUP, signal.SIG_DFL)
        with signals_raise():
            assert signal.getsignal(signal.SIGHUP) is not signal.SIG_DFL
        assert signal.getsignal(signal.SIGHUP) is signal.SIG_DFL
    finally:
        signal.signal(signal.SIGHUP, previous)


BLOCKED_IN_FIFO_OPEN = ("wait_for_partner", "fifo_open")  # Linux's /proc/PID/wchan


def test_interrupt_before_a_fifo_reader_claims_no_output(tmp_path: Path) -> None:
    # Blocked opening a FIFO nobody reads, SIGINT said "part of the output was written".
    src = tmp_path / "in.json"
    src.write_text(json.dumps(sim3().tolist()))
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    proc = subprocess.Popen(
        [sys.executable, "-m", "simlie", "exp", str(src), "-o", str(fifo), "--format", "json"],
        stderr=subprocess.PIPE,
        preexec_fn=default_signals,
    )
    try:
        wchan = Path(f"/proc/{proc.pid}/wchan")
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and proc.poll() is None:
            state = wchan.read_text() if wchan.exists() else ""
            if state in BLOCKED_IN_FIFO_OPEN:
                break
            time.sleep(0.01)
        if state not in BLOCKED_IN_FIFO_OPEN:
            pytest.skip(f"cannot see the child block in open() (wchan {state!r})")
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        assert proc.stderr is not None
        proc.stderr.close()
    assert proc.returncode == 130
    one_error_line(err.decode(), "interrupted (SIGINT)", "no output written")


# -- interpolate at the edges of the float range -------------------------------------------


def test_knot_range_wider_than_the_largest_float(tmp_path: Path, capsys: Any) -> None:
    # hi - lo = inf made every sample time NaN (with NumPy's RuntimeWarning on stderr).
    np.save(tmp_path / "k.npy", keyframes())
    (tmp_path / "knots.json").write_text(json.dumps([-1.7e308, 0.0, 1e308, 1.7e308]))
    argv = [
        "interpolate",
        str(tmp_path / "k.npy"),
        "--keyframe-times",
        str(tmp_path / "knots.json"),
    ]
    code, out, err = run([*argv, "--samples", "3", "--format", "json"], capsys)
    assert code != 0 and out == ""
    assert "NaN" not in err
    assert len(err.strip().splitlines()) == 1, err


def test_knot_steps_that_overflow_a_difference(tmp_path: Path, capsys: Any) -> None:
    # np.diff of [-1e308, 1e308] overflows: a RuntimeWarning before any check.
    np.save(tmp_path / "k.npy", keyframes(2))
    (tmp_path / "knots.json").write_text(json.dumps([1e308, -1e308]))
    argv = [
        "interpolate",
        str(tmp_path / "k.npy"),
        "--keyframe-times",
        str(tmp_path / "knots.json"),
    ]
    code, _, err = run([*argv, "--samples", "3"], capsys)
    assert code == 2
    one_error_line(err, "knots.json: element [1]: knot times must be strictly increasing")


def test_a_fit_that_overflows_is_refused(tmp_path: Path, capsys: Any) -> None:
    # Knots up to 1.7e308: the fit overflowed (RuntimeWarnings, shown as "warning:") and the
    # spline returned keyframe 0 for t = 0.85e308, inside segment [0, 1e308]; exit 0.  The
    # spline now refuses such spacings (KnotError), a usage error.
    np.save(tmp_path / "k.npy", keyframes())
    (tmp_path / "knots.json").write_text(json.dumps([0.0, 1e308, 1.5e308, 1.7e308]))
    argv = [
        "interpolate",
        str(tmp_path / "k.npy"),
        "--keyframe-times",
        str(tmp_path / "knots.json"),
    ]
    code, out, err = run([*argv, "--samples", "3", "--format", "json"], capsys)
    assert code == 2 and out == ""
    one_error_line(err, "k.npy: the knot spacing", "rescale the times")


@pytest.mark.parametrize("output", ["stdout", "file"])
def test_an_extrapolated_time_that_overflows_is_named(
    output: str, tmp_path: Path, capsys: Any
) -> None:
    # The error blamed the keyframe file ("keys.npy: exp(X) overflows"), after the .npy
    # header had gone to stdout.
    np.save(tmp_path / "keys.npy", keyframes())
    (tmp_path / "t.json").write_text(json.dumps([0.5, 2.0, 1e20, 1.0]))
    argv = ["interpolate", str(tmp_path / "keys.npy"), "--at", str(tmp_path / "t.json")]
    argv += ["--extrapolate", "--format", "npy"]
    target = tmp_path / "out.npy"
    if output == "file":
        argv += ["-o", str(target)]
    code, out, err = run(argv, capsys)
    assert code == 2 and out == ""
    one_error_line(err, "t.json: element [2]: at time 1e+20:", "overflows")
    assert not target.exists() and leftovers(tmp_path) == []


def test_a_failure_after_output_began_says_so(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: Any
) -> None:
    # A failure in a later chunk, with part of the output already on stdout: the message
    # must not leave the reader to think stdout holds a whole result.
    np.save(tmp_path / "keys.npy", keyframes())
    n = cli.CHUNK * 3
    t = np.linspace(0.0, 3.0, n)
    t[2 * cli.CHUNK + 5] = 1e20  # neither the earliest nor the latest time: in the stream
    t[-1] = 3.0
    np.save(tmp_path / "t.npy", t)
    spline = simlie.SimSpline(keyframes(), extrapolate=True)
    monkeypatch.setattr(cli, "_check_extremes", lambda *args: None)
    argv = ["interpolate", str(tmp_path / "keys.npy"), "--at", str(tmp_path / "t.npy")]
    code, out, err = run([*argv, "--extrapolate", "--format", "csv"], capsys)
    assert code == 2
    one_error_line(
        err,
        f"t.npy: element ({2 * cli.CHUNK + 5},): at time 1e+20",
        "part of the output was already written to <stdout>",
    )
    rows = np.loadtxt(io.StringIO(out), delimiter=",", ndmin=2)
    assert rows.shape[0] == 2 * cli.CHUNK  # the chunks before the failing one, whole
    np.testing.assert_array_equal(rows[:3].reshape(-1, 4, 4), spline(t[:3]))


def test_a_runtime_warning_in_exp_is_an_error_at_its_element(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: Any
) -> None:
    # A NumPy overflow inside the library means a result that may be wrong: before, it was
    # a two-line RuntimeWarning on stderr and the result was written anyway.
    real_exp = simlie.exp

    def overflowing_exp(x: np.ndarray, **kwargs: Any) -> np.ndarray:
        np.asarray(x)[..., 0, 0] * 1e308  # overflows where X[0, 0] is huge
        return real_exp(x, **kwargs)

    x = np.zeros((3, 4, 4))
    x[2, 0, 0] = x[2, 1, 1] = x[2, 2, 2] = 700.0
    (tmp_path / "x.json").write_text(json.dumps(x.tolist()))
    monkeypatch.setattr(simlie, "exp", overflowing_exp)
    out = tmp_path / "out.json"
    code, _, err = run(["exp", str(tmp_path / "x.json"), "-o", str(out)], capsys)
    assert code == 1
    one_error_line(err, "x.json: element [2]: numerical failure (overflow", "may be wrong")
    assert not out.exists()


@pytest.mark.parametrize("samples", [0, -3, 2**53 + 1, 10**19, 2**64 + 1])
def test_sample_counts_out_of_range(samples: int, tmp_path: Path, capsys: Any) -> None:
    # 1e19 wrapped the int64 sample count to a negative: exit 0 and a 128-byte .npy whose
    # header claimed 1e19 frames; 2^64 + 1 was an OverflowError traceback.
    np.save(tmp_path / "k.npy", keyframes())
    out = tmp_path / "out.npy"
    argv = ["interpolate", str(tmp_path / "k.npy"), "--samples", str(samples), "-o", str(out)]
    code, _, err = run(argv, capsys)
    assert code == 2
    one_error_line(err, "--samples must be between 1 and 2^53", str(samples))
    assert not out.exists()


@pytest.mark.skipif(os.geteuid() != 0, reason="only root can give a file to another user")
def test_replacing_keeps_the_owner(tmp_path: Path, capsys: Any) -> None:
    # As root the replacement belonged to root: with mode 0640 the owner could no longer
    # read their own file.
    src = tmp_path / "in.json"
    src.write_text(json.dumps(sim3().tolist()))
    target = tmp_path / "out.json"
    target.write_text("old")
    os.chown(target, 65534, 65534)
    os.chmod(target, 0o640)
    assert run(["exp", str(src), "-o", str(target)], capsys) == (0, "", "")
    st = target.stat()
    assert (st.st_uid, st.st_gid, st.st_mode & 0o7777) == (65534, 65534, 0o640)
    np.testing.assert_array_equal(np.array(json.loads(target.read_text())), simlie.exp(sim3()))


@pytest.mark.skipif(not Path("/dev/fd").is_dir(), reason="no /dev/fd here")
def test_a_write_that_fails_at_once_claims_no_output(tmp_path: Path, capsys: Any) -> None:
    # -o /dev/fd/N for a closed N: the first write fails (EBADF); nothing reached it.
    src = tmp_path / "in.json"
    src.write_text(json.dumps(sim3().tolist()))
    fd = os.open(os.devnull, os.O_RDONLY)
    os.close(fd)  # a descriptor number that is not open
    code, _, err = run(["exp", str(src), "-o", f"/dev/fd/{fd}", "--format", "json"], capsys)
    assert code == 1
    one_error_line(err, f"/dev/fd/{fd}: cannot write: Bad file descriptor")
    assert "part of the output" not in err


@pytest.mark.parametrize("other", [["--at", "-"], ["--keyframe-times", "-", "--samples", "3"]])
def test_stdin_named_twice(other: list[str], monkeypatch: pytest.MonkeyPatch, capsys: Any) -> None:
    # The keyframes consumed stdin; the second '-' read nothing: "<stdin>: invalid JSON at
    # line 1 column 1", which sent the user to check a file that was fine.
    monkeypatch.setattr(
        sys, "stdin", io.TextIOWrapper(io.BytesIO(json.dumps(keyframes().tolist()).encode()))
    )
    code, out, err = run(["interpolate", "-", *other], capsys)
    assert code == 2 and out == ""
    one_error_line(err, f"KEYFRAMES and {other[0]} are both '-'", "read only once")
