"""The ``simlie`` command line (:mod:`simlie.cli`).

Run in-process (``main(argv)``) for speed; one subprocess test covers ``python -m simlie``.
``verify`` and ``generate`` run the derivations (about a minute each), so they are tested
with stand-in modules; one real ``simlie verify`` runs in the thorough profile
(``SIMLIE_PROFILE=thorough``, ``make test-thorough``).
"""

from __future__ import annotations

import contextlib
import io
import itertools
import json
import os
import signal
import stat
import subprocess
import sys
import threading
import time
import types
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from blocking import SITECUSTOMIZE

import simlie
from simlie import cli
from simlie._cli_encode import Chunks, encode, encode_cells, encode_motion
from simlie._cli_exits import CLIError, Terminated
from simlie._cli_output import destination, emit, write_atomic
from simlie._cli_signals import ignore_signal, signals_raise

ROOT = Path(__file__).resolve().parent.parent
FORMATS = ("npy", "json", "csv")


# -- helpers ---------------------------------------------------------------------------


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


# -- help, usage -----------------------------------------------------------------------

COMMANDS = ("verify", "exp", "log", "interpolate", "generate", "figures")


@pytest.mark.parametrize("command", COMMANDS)
def test_help_of_each_subcommand(command: str, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run([command, "--help"], capsys)
    assert code == 0
    assert out.startswith(f"usage: simlie {command}")


def test_top_level_help_lists_every_command(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(["--help"], capsys)
    assert code == 0
    assert all(c in out for c in COMMANDS)
    assert run(["--version"], capsys)[1].strip() == f"simlie {simlie.__version__}"


@pytest.mark.parametrize(
    "argv",
    [[], ["frobnicate"], ["exp", "--format", "xml"], ["interpolate", "k.json"],
     ["interpolate", "k.json", "--samples", "3", "--at", "t.json"]],
)  # fmt: skip
def test_usage_errors_exit_2(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(argv, capsys)
    assert code == 2 and out == "" and "error:" in err


def test_console_entry_point_subprocess(tmp_path: Path) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "simlie", "--help"], capture_output=True, text=True, check=False
    )
    assert proc.returncode == 0 and "usage: simlie" in proc.stdout
    bad = tmp_path / "bad.csv"
    bad.write_text("1,0,0,0\n1,0,0\n")
    proc = subprocess.run(
        [sys.executable, "-m", "simlie", "log", str(bad)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2 and proc.stdout == ""
    one_error_line(proc.stderr, str(bad), "row 2")


# -- exp / log: formats and round trips ------------------------------------------------


@pytest.mark.parametrize("fmt", FORMATS)
def test_vectors_round_trip_exp_log(
    fmt: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    xi = xi_sample()
    src = save(tmp_path / f"xi.{fmt}", xi, per_row=7)
    mats, back = tmp_path / f"A.{fmt}", tmp_path / f"back.{fmt}"
    assert run(["exp", "--vectors", str(src), "-o", str(mats)], capsys) == (0, "", "")
    np.testing.assert_array_equal(load(mats, (4, 4)), simlie.exp(simlie.hat(xi)))
    assert run(["log", "--vectors", str(mats), "-o", str(back)], capsys)[0] == 0
    np.testing.assert_allclose(load(back, (7,)), xi, rtol=0, atol=1e-13)


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("n", [1, 2, 3])
def test_matrices_round_trip_exp_log(
    fmt: str, n: int, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    x = sim_n(n)
    src = save(tmp_path / f"x.{fmt}", x)
    mats, back = tmp_path / f"A.{fmt}", tmp_path / f"back.{fmt}"
    assert run(["exp", str(src), "-o", str(mats)], capsys)[0] == 0
    np.testing.assert_array_equal(load(mats, (n + 1, n + 1)), simlie.exp(x))
    assert run(["log", str(mats), "-o", str(back)], capsys)[0] == 0
    np.testing.assert_allclose(load(back, (n + 1, n + 1)), x, rtol=0, atol=1e-13)


def test_json_keeps_batch_shape_and_single_matrix(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    x = sim_n(3, count=6).reshape(2, 3, 4, 4)
    src = save(tmp_path / "x.json", x)
    code, out, _ = run(["exp", str(src)], capsys)
    assert code == 0
    np.testing.assert_array_equal(np.array(json.loads(out)), simlie.exp(x))
    single = save(tmp_path / "one.json", x[0, 0])
    code, out, _ = run(["exp", str(single)], capsys)
    assert np.array(json.loads(out)).shape == (4, 4)


def test_stdin_json_to_stdout(monkeypatch: pytest.MonkeyPatch, capsys: Any) -> None:
    xi = xi_sample()
    feed_stdin(monkeypatch, json.dumps(xi.tolist()).encode())
    code, out, _ = run(["exp", "--vectors"], capsys)  # stdin omitted: JSON by default
    assert code == 0
    mats = np.array(json.loads(out))
    feed_stdin(monkeypatch, out.encode())
    code, out, _ = run(["log", "--vectors", "-"], capsys)
    assert code == 0
    np.testing.assert_array_equal(mats, simlie.exp(simlie.hat(xi)))
    np.testing.assert_allclose(np.array(json.loads(out)), xi, rtol=0, atol=1e-13)


def test_stdin_csv_and_output_format(monkeypatch: pytest.MonkeyPatch, capsys: Any) -> None:
    xi = xi_sample(3)
    feed_stdin(monkeypatch, "".join(",".join(map(repr, r)) + "\n" for r in xi.tolist()).encode())
    code, out, _ = run(["exp", "--vectors", "--format", "csv"], capsys)
    assert code == 0
    rows = np.loadtxt(io.StringIO(out), delimiter=",", ndmin=2)
    np.testing.assert_array_equal(rows.reshape(-1, 4, 4), simlie.exp(simlie.hat(xi)))
    feed_stdin(monkeypatch, out.encode())
    code, out, _ = run(["log", "--format", "csv", "--output-format", "json", "--vectors"], capsys)
    np.testing.assert_allclose(np.array(json.loads(out)), xi, rtol=0, atol=1e-13)


def test_stdout_defaults_to_the_input_format(tmp_path: Path, capsys: Any) -> None:
    src = save(tmp_path / "x.csv", sim_n(2))
    code, out, _ = run(["exp", str(src)], capsys)
    assert code == 0 and len(out.splitlines()) == 4 and out.count(",") == 4 * 8


def test_npy_stdin_stdout(
    monkeypatch: pytest.MonkeyPatch, capsysbinary: pytest.CaptureFixture[bytes]
) -> None:
    x = sim_n(3)
    buf = io.BytesIO()
    np.save(buf, x)
    feed_stdin(monkeypatch, buf.getvalue())
    assert cli.main(["exp", "--format", "npy"]) == 0
    out = capsysbinary.readouterr().out
    np.testing.assert_array_equal(np.load(io.BytesIO(out)), simlie.exp(x))


def test_cross_format_and_csv_comments(tmp_path: Path, capsys: Any) -> None:
    xi = xi_sample(2)
    src = tmp_path / "xi.csv"
    src.write_text("# u0,u1,u2,w0,w1,w2,lam\n\n" + "\n".join(",".join(map(str, r)) for r in xi))
    dst = tmp_path / "A.npy"
    assert run(["exp", "--vectors", str(src), "-o", str(dst)], capsys)[0] == 0
    np.testing.assert_array_equal(np.load(dst), simlie.exp(simlie.hat(xi)))


def test_unknown_extension_with_format(tmp_path: Path, capsys: Any) -> None:
    src = tmp_path / "x.txt"
    src.write_text(json.dumps(sim_n(3).tolist()))
    dst = tmp_path / "out.dat"
    assert run(["exp", str(src), "--format", "json", "-o", str(dst)], capsys)[0] == 0
    assert np.array(json.loads(dst.read_text())).shape == (4, 4, 4)


# -- bad input: one line, naming the file, the row/element, the problem; exit 2 ---------

IDENTITY_ROW = ",".join(["1", "0", "0", "0", "0", "1", "0", "0", "0", "0", "1", "0"] + ["0"] * 3)
IDENTITY_ROW += ",1"
SHEAR_ROW = IDENTITY_ROW.replace("1,0,0,0,0,1", "1,0.5,0,0,0,1", 1)


def _json_batch(bad: Any) -> str:
    return json.dumps([np.eye(4).tolist(), np.eye(4).tolist(), bad])


BAD_FILES = {
    # name: (filename, content, command, pieces expected in the one-line error)
    "unknown format": ("x.xml", "<x/>", "log", ["x.xml", "unknown input format", ".xml"]),
    "no extension": ("x", "[]", "log", ["unknown input format", "no extension"]),
    "csv not square": ("x.csv", "1,2,3\n", "log", ["x.csv", "row 1", "3 values"]),
    "csv ragged": ("x.csv", f"{IDENTITY_ROW}\n1,0,0\n", "log", ["row 2", "3 values"]),
    "csv not a number": (
        "x.csv",
        f"{IDENTITY_ROW}\n{IDENTITY_ROW.replace('0', 'zero', 1)}\n",
        "log",
        ["row 2", "column 2", "not a number", "'zero'"],
    ),
    "csv non-finite": (
        "x.csv",
        f"#h\n{IDENTITY_ROW}\n{IDENTITY_ROW.replace('1', 'nan', 1)}\n",
        "log",
        ["row 2 (line 3)", "NaN or infinity"],
    ),
    "csv non-similarity": (
        "x.csv",
        f"{IDENTITY_ROW}\n{IDENTITY_ROW}\n{SHEAR_ROW}\n",
        "log",
        ["x.csv", "row 3", "not in SIM(3)"],
    ),
    "csv vectors wrong width": (
        "x.csv",
        "1,2,3,4,5,6\n",
        "exp --vectors",
        ["row 1", "6 values", "7"],
    ),
    "json invalid": ("x.json", "[[1, 0], [0, 1]", "log", ["x.json", "invalid JSON", "line 1"]),
    "json ragged": ("x.json", "[[1, 0], [0]]", "log", ["element [1]", "ragged"]),
    "json not a number": ("x.json", '[[1, 0], [0, "1"]]', "log", ["element [1][1]", '"1"']),
    "json boolean": ("x.json", "[[1, 0], [0, true]]", "log", ["element [1][1]", "true"]),
    "json wrong shape": ("x.json", "[[1, 0, 0], [0, 1, 0]]", "log", ["x.json", "(2, 3)"]),
    "json non-finite": (
        "x.json",
        _json_batch([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, float("inf"), 0], [0, 0, 0, 1]]),
        "log",
        ["element [2]", "NaN or infinity"],
    ),
    "json non-similarity": (
        "x.json",
        _json_batch([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, -1, 0], [0, 0, 0, 1]]),
        "log",
        ["x.json", "element [2]", "not in SIM(3)"],
    ),
    "json not in the algebra": (
        "x.json",
        json.dumps([np.zeros((3, 3)).tolist(), [[1, 0, 0], [0, 2, 0], [0, 0, 0]]]),
        "exp",
        ["element [1]", "not in sim(2)"],
    ),
    "json empty": ("x.json", "[]", "log", ["x.json", "empty list"]),
    "npy garbage": ("x.npy", "not numpy", "log", ["x.npy", "not a .npy file"]),
}


@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_bad_files(case: str, tmp_path: Path, capsys: Any) -> None:
    filename, content, command, pieces = BAD_FILES[case]
    path = tmp_path / filename
    path.write_text(content)
    out_file = tmp_path / "out.json"
    name, *flags = command.split()
    code, out, err = run([name, *flags, str(path), "-o", str(out_file)], capsys)
    assert code == 2 and out == ""
    one_error_line(err, f"simlie {name}: error:", *pieces)
    assert not out_file.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == [filename]


@pytest.mark.parametrize(
    ("arr", "pieces"),
    [
        (np.zeros((5, 3, 4)), ["(5, 3, 4)", "n+1, n+1"]),
        (np.array([[1.0 + 1j, 0], [0, 1]]), ["real numbers", "complex"]),
        (np.array([[True, False], [False, True]]), ["real numbers", "bool"]),
        (np.stack([np.eye(3)] * 4).reshape(2, 2, 3, 3) * [[[[1]]], [[[-1]]]], ["(1, 0)"]),
    ],
)
def test_bad_npy(arr: np.ndarray, pieces: list[str], tmp_path: Path, capsys: Any) -> None:
    path = tmp_path / "x.npy"
    np.save(path, arr)
    code, _, err = run(["log", str(path)], capsys)
    assert code == 2
    one_error_line(err, "x.npy", *pieces)


def test_npy_non_finite_names_element(tmp_path: Path, capsys: Any) -> None:
    x = np.zeros((2, 3, 4, 4))
    x[1, 2, 0, 3] = np.inf
    path = tmp_path / "x.npy"
    np.save(path, x)
    code, _, err = run(["exp", str(path)], capsys)
    assert code == 2
    one_error_line(err, "x.npy: element (1, 2): holds NaN or infinity")


def test_bad_stdin_and_missing_file(monkeypatch: pytest.MonkeyPatch, capsys: Any) -> None:
    feed_stdin(monkeypatch, b"[[1, 0], [0, NaN]]")
    code, _, err = run(["log"], capsys)
    assert code == 2
    one_error_line(err, "<stdin>", "NaN or infinity")
    code, _, err = run(["log", "/nonexistent/x.json"], capsys)
    assert code == 2
    one_error_line(err, "/nonexistent/x.json", "cannot read")


def test_log_vectors_needs_sim3(tmp_path: Path, capsys: Any) -> None:
    path = save(tmp_path / "x.json", np.eye(3))
    code, _, err = run(["log", "--vectors", str(path)], capsys)
    assert code == 2
    one_error_line(err, "4x4", "3x3")


def test_output_format_conflict(tmp_path: Path, capsys: Any) -> None:
    src = save(tmp_path / "x.json", np.eye(4))
    argv = ["log", str(src), "-o", str(tmp_path / "y.csv"), "--output-format", "npy"]
    code, _, err = run(argv, capsys)
    assert code == 2
    one_error_line(err, "y.csv", "csv", "npy")
    code, _, err = run(["log", str(src), "-o", str(tmp_path / "y.bin")], capsys)
    assert code == 2
    one_error_line(err, "y.bin", "unknown output format")


# -- atomic writes ---------------------------------------------------------------------


def test_failure_mid_write_leaves_nothing(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: Any
) -> None:
    src = save(tmp_path / "x.json", sim_n(3))
    real_encode = cli.encode

    def failing(*args: Any) -> Iterator[bytes]:
        chunks = real_encode(*args)
        yield next(chunks)
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(cli, "encode", failing)
    target = tmp_path / "A.csv"
    code, out, err = run(["exp", str(src), "-o", str(target)], capsys)
    assert code == 1 and out == ""
    one_error_line(err, "A.csv", "cannot write", "No space left")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.json"]

    # An existing output survives intact.
    target.write_text("previous\n")
    assert run(["exp", str(src), "-o", str(target)], capsys)[0] == 1
    assert target.read_text() == "previous\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["A.csv", "x.json"]


def test_failure_before_rename_leaves_nothing(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    def fail(fd: int) -> None:
        raise OSError(5, "Input/output error")

    monkeypatch.setattr(os, "fsync", fail)
    target = tmp_path / "out.json"
    with pytest.raises(OSError, match="Input/output"):
        write_atomic(target, [b"[1, 2", b", 3]"])
    assert list(tmp_path.iterdir()) == []


def test_interrupt_mid_write_leaves_nothing(tmp_path: Path) -> None:
    def chunks() -> Iterator[bytes]:
        yield b"partial"
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_atomic(tmp_path / "out.npy", chunks())
    assert list(tmp_path.iterdir()) == []


def test_atomic_write_replaces_and_keeps_mode(tmp_path: Path) -> None:
    target = tmp_path / "out.json"
    target.write_text("old")
    target.chmod(0o640)
    write_atomic(target, [b"new"])
    assert target.read_text() == "new" and (target.stat().st_mode & 0o777) == 0o640
    assert list(tmp_path.iterdir()) == [target]


# -- interpolate -----------------------------------------------------------------------


@pytest.mark.parametrize("method", ["c2", "paper", "principal"])
def test_interpolate_samples(method: str, tmp_path: Path, capsys: Any) -> None:
    keys = keyframes()
    src = save(tmp_path / "keys.npy", keys)
    out = tmp_path / "motion.npy"
    argv = ["interpolate", str(src), "--method", method, "--samples", "9", "-o", str(out)]
    assert run(argv, capsys) == (0, "", "")
    frames = np.load(out)
    spline = simlie.SimSpline(keys, method=method)
    np.testing.assert_array_equal(frames, spline(np.linspace(0, 4, 9)))
    np.testing.assert_allclose(frames[::2], keys, rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    ("at", "keyframe_times"), [("--at", "--keyframe-times"), ("--times", "--knots")]
)
def test_interpolate_times_knots_and_csv_pipe(
    at: str, keyframe_times: str, tmp_path: Path, capsys: Any
) -> None:
    """SciPy's names (RotationSpline(times, rotations)): --keyframe-times for the
    keyframes' times, --at for the sample times; the old --knots and --times still work
    and say on stderr that they are deprecated."""
    keys = keyframes(3)
    src = save(tmp_path / "keys.csv", keys)
    (tmp_path / "knots.json").write_text("[0, 0.5, 2]")
    (tmp_path / "t.csv").write_text("0\n0.25\n1.5\n2\n")
    argv = ["interpolate", str(src), at, str(tmp_path / "t.csv")]
    code, out, err = run([*argv, keyframe_times, str(tmp_path / "knots.json")], capsys)
    assert code == 0  # stdout in the keyframes' format (CSV), readable by `simlie log`
    if at == "--at":
        assert err == ""
    else:
        assert err.splitlines() == [
            "simlie: warning: --times is deprecated, use --at (same meaning)",
            "simlie: warning: --knots is deprecated, use --keyframe-times (same meaning)",
        ]
    frames = np.loadtxt(io.StringIO(out), delimiter=",").reshape(-1, 4, 4)
    spline = simlie.SimSpline(keys, [0, 0.5, 2])
    np.testing.assert_array_equal(frames, spline([0, 0.25, 1.5, 2]))


@pytest.mark.parametrize(
    "pair", [("--keyframe-times", "--knots"), ("--at", "--times"), ("--samples", "--times")]
)
def test_an_option_and_its_old_name_conflict(
    pair: tuple[str, str], tmp_path: Path, capsys: Any
) -> None:
    """Given both the new and the deprecated name, the command refuses (before, the
    last of --keyframe-times and --knots silently won)."""
    src = save(tmp_path / "keys.json", keyframes(3))
    (tmp_path / "k.json").write_text("[0, 1, 2]")
    values = {"--samples": "3"}
    argv = ["interpolate", str(src)]
    for option in pair:
        argv += [option, values.get(option, str(tmp_path / "k.json"))]
    if pair[0] == "--keyframe-times":
        argv += ["--samples", "3"]
    code, out, err = run(argv, capsys)
    assert code == 2 and out == ""
    assert "not allowed with argument" in err


@pytest.mark.parametrize("fmt", FORMATS)
def test_interpolate_velocities(fmt: str, tmp_path: Path, capsys: Any) -> None:
    keys = keyframes(4)
    src = save(tmp_path / "keys.json", keys)
    out = tmp_path / f"motion.{fmt}"
    argv = ["interpolate", str(src), "--samples", "7", "--velocities", "-o", str(out)]
    assert run(argv, capsys)[0] == 0
    spline = simlie.SimSpline(keys)
    t = np.linspace(0, 3, 7)
    if fmt == "npy":
        rec = np.load(out)
        got_t, got_f, got_v = rec["t"], rec["frame"], rec["velocity"]
    elif fmt == "json":
        data = json.loads(out.read_text())
        got_t, got_f, got_v = (np.array(data[k]) for k in ("times", "frames", "velocities"))
    else:
        assert out.read_text().startswith("# t,a00,")
        table = np.loadtxt(out, delimiter=",")
        got_t, got_f, got_v = table[:, 0], table[:, 1:17].reshape(-1, 4, 4), table[:, 17:]
    np.testing.assert_array_equal(got_t, t)
    np.testing.assert_array_equal(got_f, spline(t))
    np.testing.assert_array_equal(got_v, spline.velocity(t))


def test_interpolate_vectors_and_progress(tmp_path: Path, capsys: Any) -> None:
    xi = xi_sample(3, seed=3)
    src = save(tmp_path / "xi.json", xi)
    n = cli.CHUNK + 10
    argv = ["interpolate", str(src), "--vectors", "--samples", str(n), "--format", "npy"]
    code, _, err = run([*argv, "-o", str(tmp_path / "m.npy"), "--progress"], capsys)
    assert code == 0
    assert "\r" in err and "100% (4106/4106" in err and err.endswith("\n")
    assert np.load(tmp_path / "m.npy").shape == (n, 4, 4)
    code, _, err = run([*argv, "-o", str(tmp_path / "m.npy")], capsys)
    assert code == 0 and err == ""  # stderr is not a terminal: no progress


def test_interpolate_half_turn_warning(tmp_path: Path, capsys: Any) -> None:
    keys = simlie.exp(simlie.hat([[0.0] * 7, [0, 0, 0, 0, 0, np.pi, 0]]))
    src = save(tmp_path / "k.json", keys)
    code, out, err = run(["interpolate", str(src), "--samples", "3"], capsys)
    assert code == 0 and np.array(json.loads(out)).shape == (3, 4, 4)
    one_error_line(err, "simlie interpolate: warning:", "exactly pi")


def test_output_through_symlink(tmp_path: Path, capsys: Any) -> None:
    src = save(tmp_path / "x.json", np.eye(4))
    real = tmp_path / "real.json"
    real.write_text("old")
    (tmp_path / "link.json").symlink_to(real)
    assert run(["log", str(src), "-o", str(tmp_path / "link.json")], capsys)[0] == 0
    assert (tmp_path / "link.json").is_symlink()
    np.testing.assert_array_equal(np.array(json.loads(real.read_text())), np.zeros((4, 4)))


@pytest.mark.parametrize(
    ("files", "extra", "pieces"),
    [
        ({"k.json": "one"}, [], ["k.json", "at least two", "(1, 4, 4)"]),
        ({"k.json": "shear"}, [], ["k.json", "element [1]", "not in SIM(3)"]),
        ({"t.json": "[0, 1, 9]"}, ["--at", "t.json"], ["t.json", "element [2]", "outside"]),
        ({"t.json": "[0, NaN]"}, ["--at", "t.json"], ["t.json", "element [1]", "NaN"]),
        (
            {"n.json": "[0, 2, 1]"},
            ["--keyframe-times", "n.json"],
            ["n.json", "element [2]", "increasing"],
        ),
        ({"n.json": "[0, 1]"}, ["--keyframe-times", "n.json"], ["n.json", "2 knot times for 3"]),
        ({}, ["--samples", "0"], ["--samples must be between 1 and"]),
    ],
)
def test_interpolate_bad_input(
    files: dict[str, str],
    extra: list[str],
    pieces: list[str],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: Any,
) -> None:
    monkeypatch.chdir(tmp_path)
    keys = keyframes(3)
    save(tmp_path / "k.json", keys)
    for name, content in files.items():
        if content == "one":
            save(tmp_path / name, keys[:1])
        elif content == "shear":
            bad = keys.copy()
            bad[1, 0, 1] += 0.3
            save(tmp_path / name, bad)
        else:
            (tmp_path / name).write_text(content)
    if "--samples" not in extra and "--at" not in extra:
        extra = [*extra, "--samples", "5"]
    code, out, err = run(["interpolate", "k.json", *extra, "-o", "out.json"], capsys)
    assert code == 2 and out == ""
    one_error_line(err, "simlie interpolate: error:", *pieces)
    assert not (tmp_path / "out.json").exists()


# -- verify, generate, figures (repository tools) --------------------------------------


def _stub(name: str, **attrs: Any) -> types.ModuleType:
    module = types.ModuleType(name)
    for key, value in attrs.items():
        setattr(module, key, value)
    return module


@pytest.mark.parametrize("status", [0, 1])
def test_verify_runs_the_report(status: int, monkeypatch: pytest.MonkeyPatch, capsys: Any) -> None:
    seen = []

    def fake_main(argv: list[str]) -> int:
        assert argv == []  # not sys.argv, which holds "verify"
        print("simlie derivation report")
        return status

    def fake_import(module: str) -> types.ModuleType:
        seen.append(module)
        return _stub(module, main=fake_main)

    monkeypatch.setattr(cli, "import_derivations", fake_import)
    code, out, _ = run(["verify"], capsys)
    assert (code, seen) == (status, ["derivations.__main__"])
    assert "derivation report" in out


def test_derivations_not_importable(monkeypatch: pytest.MonkeyPatch, capsys: Any) -> None:
    # Submodules imported by earlier tests would still be found: drop them too.
    for name in [m for m in sys.modules if m.startswith("derivations.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "derivations", None)  # import fails
    for command in (["verify"], ["generate", "--check"]):
        code, out, err = run(command, capsys)
        assert code == 2 and out == ""
        one_error_line(err, "installation is incomplete", "pip install 'simlie[derive]'")


def test_derivations_are_installed_not_searched(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    # As for the console script: the checkout root is not on sys.path, cwd is elsewhere;
    # the derivations come from the installation (here the editable one), sys.path as it was.
    for name in [m for m in sys.modules if m == "derivations" or m.startswith("derivations.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setattr(sys, "path", [p for p in sys.path if Path(p or ".").resolve() != ROOT])
    monkeypatch.chdir(tmp_path)
    path = list(sys.path)
    module = cli.import_derivations("derivations")
    assert Path(module.__file__ or "").resolve() == ROOT / "derivations" / "__init__.py"
    assert sys.path == path


def test_missing_derive_dependency(monkeypatch: pytest.MonkeyPatch, capsys: Any) -> None:
    def fake_import(module: str) -> Any:
        raise ModuleNotFoundError("No module named 'sympy'", name="sympy")

    monkeypatch.setattr(cli.importlib, "import_module", fake_import)
    code, _, err = run(["verify"], capsys)
    assert code == 2
    one_error_line(err, "'sympy'", "simlie[derive]")


@pytest.mark.slow
@pytest.mark.skipif(
    os.environ.get("SIMLIE_PROFILE") != "thorough",
    reason="runs every derivation (about a minute): thorough profile only",
)
def test_verify_real(capsys: Any) -> None:
    code, out, _ = run(["verify"], capsys)
    assert code == 0, out
    assert "generated code: up to date" in out


@pytest.mark.parametrize("check", [False, True])
def test_generate_delegates(check: bool, monkeypatch: pytest.MonkeyPatch, capsys: Any) -> None:
    calls = []
    stub = _stub("derivations.generate", CHECKOUT=True, main=lambda argv: calls.append(argv) or 0)
    monkeypatch.setattr(cli, "import_derivations", lambda module: stub)
    assert run(["generate", *(["--check"] if check else [])], capsys)[0] == 0
    assert calls == [["--check"] if check else []]


def test_generate_numpy_out_dir(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: Any
) -> None:
    files = {"__init__.py": '"""init"""\n', "sim3.py": "def exp(): ...\n"}
    stub = _stub(
        "derivations.generate",
        target_files=lambda target=None: files,
        diff_against=lambda out, target=None: "" if (out / "sim3.py").exists() else "--- x\n",
    )
    monkeypatch.setattr(cli, "import_derivations", lambda module: stub)
    out = tmp_path / "gen" / "numpy"
    code, _, _ = run(["generate", "--check", "--out", str(out)], capsys)
    assert code == 1  # not written yet: stale
    code, stdout, _ = run(["generate", "--target", "numpy", "--out", str(out)], capsys)
    assert code == 0 and "sim3.py" in stdout
    assert {p.name: p.read_text() for p in out.iterdir()} == files
    assert run(["generate", "--check", "--out", str(out)], capsys)[0] == 0


def test_figures(tmp_path: Path, capsys: Any) -> None:
    figs = tmp_path / "paper_figures"
    png = ["--out", str(tmp_path / "png")]
    code, _, err = run(["figures", "--dir", str(figs), *png], capsys)
    assert code == 2
    one_error_line(err, "paper_figures", "no such directory")
    figs.mkdir()
    code, _, err = run(["figures", "--dir", str(figs), *png], capsys)
    assert code == 2
    one_error_line(err, "no plot_*.py scripts")
    (figs / "plot_ok.py").write_text(  # given --out DIR
        "import os, pathlib, sys\n"
        "out = pathlib.Path(sys.argv[sys.argv.index('--out') + 1])\n"
        "out.mkdir(exist_ok=True)\n"
        "(out / 'ok.png').write_text(os.environ['MPLBACKEND'])\n"
    )
    assert run(["figures", "--dir", str(figs), *png], capsys)[0] == 0
    assert (tmp_path / "png" / "ok.png").read_text() == "Agg"
    (figs / "plot_bad.py").write_text("raise SystemExit(3)\n")
    code, out, err = run(["figures", "--dir", str(figs), *png], capsys)
    assert code == 1 and "FAILED (exit 3) plot_bad.py" in out and "plot_bad.py" in err
    assert run(["figures", "--dir", str(figs), "plot_ok", *png], capsys)[0] == 0
    code, _, err = run(["figures", "--dir", str(figs), "plot_nope", *png], capsys)
    assert code == 2 and "plot_nope" in err


# -- the command line never loses data -------------------------------------------------
#
# Issue 15's second table, one test per row: outputs that are not regular files (device
# nodes, FIFOs, /dev/stdout, pipes) are written in place, never replaced; every failure is
# one line on stderr and a non-zero exit; signals remove the temporary file; large outputs
# stream. Device nodes are copies made with mknod in tmp_path, never the real /dev entries.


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


def default_signals() -> None:
    """In the child: SIGINT, SIGTERM and SIGHUP at their default actions.

    Even where this run ignores them (a shell's background job ignores SIGINT, nohup
    SIGHUP), so that the CLI's own handling is what is tested.
    """
    for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(signum, signal.SIG_DFL)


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


def without(modules: str, tmp_path: Path) -> dict[str, str]:
    """Environment in which ``modules`` (comma-separated) cannot be imported, children too."""
    shim = tmp_path / "shim"
    shim.mkdir(exist_ok=True)
    (shim / "sitecustomize.py").write_text(SITECUSTOMIZE)
    path = os.pathsep.join([str(shim), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return {"PYTHONPATH": path, "SIMLIE_TEST_BLOCK": modules}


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


# -- streaming encoders: the same bytes as encoding the whole array ----------------------


def json_reference(arr: np.ndarray) -> bytes:
    """The JSON layout: items of the first axis one per line, nested lists within."""
    if arr.shape[0] == 0:
        return b"[]\n"
    items = [json.dumps(np.asarray(item).tolist()) for item in arr]
    return ("[" + ",\n ".join(items) + "]\n").encode()


def csv_reference(arr: np.ndarray, width: int) -> bytes:
    rows = arr.reshape(-1, width)
    return "".join(",".join(repr(float(v)) for v in row) + "\n" for row in rows).encode()


def npy_reference(arr: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, arr, allow_pickle=False)
    return buf.getvalue()


def in_chunks(flat: np.ndarray, sizes: list[int]) -> Iterator[np.ndarray]:
    """``flat`` cut into chunks of the given sizes, repeated (the last one short)."""
    start, k = 0, 0
    while start < flat.shape[0]:
        yield flat[start : start + sizes[k % len(sizes)]]
        start += sizes[k % len(sizes)]
        k += 1


@pytest.mark.parametrize(
    "shape", [(5, 4, 4), (2, 3, 4, 4), (4, 4), (3, 3), (6, 7), (2, 2, 7), (7,), (0, 4, 4)]
)
@pytest.mark.parametrize("fmt", FORMATS)
def test_chunked_encoding_matches_the_whole_array(shape: tuple[int, ...], fmt: str) -> None:
    arr = (
        np.random.default_rng(5).normal(size=shape)
        * 10.0 ** np.arange(-3, 3).repeat(3)[: shape[-1]]
    )
    cell_ndim = 1 if shape[-1] == 7 else 2
    cell = shape[len(shape) - cell_ndim :]
    width = int(np.prod(cell))
    expected = {
        "npy": npy_reference(arr),
        "json": json_reference(arr),
        "csv": csv_reference(arr, width),
    }[fmt]
    assert b"".join(encode(arr, fmt, cell_ndim)) == expected
    flat = arr.reshape(-1, *cell)
    chunks = in_chunks(flat, [2, 1, 3])
    assert b"".join(encode_cells(shape, cell_ndim, chunks, fmt)) == expected


@pytest.mark.parametrize("fmt", FORMATS)
def test_chunked_motion_records_match_the_whole_arrays(fmt: str) -> None:
    rng = np.random.default_rng(6)
    t, f, v = rng.normal(size=9), rng.normal(size=(9, 4, 4)), rng.normal(size=(9, 7))

    def chunked(arr: np.ndarray) -> Chunks:
        return lambda: in_chunks(arr, [4])

    got = b"".join(encode_motion((9,), chunked(t), chunked(f), chunked(v), fmt))
    if fmt == "npy":
        rec = np.zeros(9, dtype=[("t", "f8"), ("frame", "f8", (4, 4)), ("velocity", "f8", (7,))])
        rec["t"], rec["frame"], rec["velocity"] = t, f, v
        assert got == npy_reference(rec)
    elif fmt == "json":
        parts = [json.dumps(a.tolist()) for a in (t, f, v)]
        expected = '{"times": ' + parts[0] + ',\n "frames": ' + parts[1]
        expected += ',\n "velocities": ' + parts[2] + "}\n"
        assert got == expected.encode()
    else:
        lines = got.decode().splitlines()
        assert lines[0].startswith("# t,a00,a01,") and lines[0].endswith(",v_w2,v_lam")
        table = np.concatenate([t[:, None], f.reshape(9, 16), v], axis=1)
        assert got.decode().split("\n", 1)[1].encode() == csv_reference(table, 24)


@pytest.mark.parametrize(
    ("lo", "hi", "num"),
    [(0.0, 4.0, 1), (0.0, 4.0, 2), (0.0, 3.0, 7), (-1.5, 2.0, 4097), (0.1, 0.7, 10_003),
     (0.1, 1.0, 11), (-0.0, 1.0, 5), (0.0, 1.5e-323, 100), (1e300, 1.7e308, 33)],
)  # fmt: skip
def test_linspace_in_parts_is_linspace(lo: float, hi: float, num: int) -> None:
    whole = np.linspace(lo, hi, num)
    cuts = [0, *range(1, num, 1000), num - 1, num] if num > 1 else [0, 1]
    cuts = sorted(set(cuts))
    parts = [cli.linspace_part(lo, hi, num, a, b) for a, b in itertools.pairwise(cuts)]
    joined = np.concatenate(parts)
    np.testing.assert_array_equal(joined, whole)
    assert np.array_equal(np.signbit(joined), np.signbit(whole))


def test_interpolate_times_of_any_shape(tmp_path: Path, capsys: Any) -> None:
    keys = keyframes(4)
    src = save(tmp_path / "keys.json", keys)
    t = np.array([[0.0, 0.5, 1.25], [2.0, 2.5, 3.0]])
    (tmp_path / "t.json").write_text(json.dumps(t.tolist()))
    spline = simlie.SimSpline(keys)
    for fmt in ("json", "npy"):
        out = tmp_path / f"m.{fmt}"
        argv = ["interpolate", str(src), "--at", str(tmp_path / "t.json"), "-o", str(out)]
        assert run(argv, capsys) == (0, "", "")
        frames = np.load(out) if fmt == "npy" else np.array(json.loads(out.read_text()))
        assert frames.shape == (2, 3, 4, 4)
        np.testing.assert_array_equal(frames, spline(t))


# -- destinations ------------------------------------------------------------------------


def test_destination_of_each_kind(tmp_path: Path) -> None:
    regular = tmp_path / "r.json"
    regular.write_text("x")
    (tmp_path / "link").symlink_to(regular)
    (tmp_path / "chain").symlink_to(tmp_path / "link")
    os.mkfifo(tmp_path / "fifo")
    (tmp_path / "fifo-link").symlink_to("fifo")  # relative
    (tmp_path / "sub").mkdir()
    dest = destination
    assert dest(None).kind == dest("-").kind == "stdout"
    assert (dest(str(regular)).kind, dest(str(regular)).target) == ("file", str(regular))
    assert dest(str(tmp_path / "chain")).target == str(regular)  # the file, not the link
    assert dest(str(tmp_path / "new.json")).kind == "file"
    assert dest(str(tmp_path / "sub" / ".." / "r.json")).target == str(regular)
    for fifo in ("fifo", "fifo-link"):
        found = dest(str(tmp_path / fifo))
        assert (found.kind, found.target) == ("in place", str(tmp_path / "fifo"))
    if Path("/proc/self/fd").is_dir():
        (tmp_path / "to-stdout.json").symlink_to("/dev/stdout")
        for path in ("/dev/stdout", "/dev/fd/1", "/proc/self/fd/1", f"/proc/{os.getpid()}/fd/1",
                     str(tmp_path / "to-stdout.json")):  # fmt: skip
            assert dest(path).kind == "stdout", path
        with regular.open("ab") as handle:
            own = dest(f"/dev/fd/{handle.fileno()}")
            assert (own.kind, own.fd) == ("descriptor", handle.fileno())
        parent = dest(f"/proc/{os.getppid()}/fd/0")  # another process's descriptor
        assert (parent.kind, parent.append) == ("in place", True)
    with pytest.raises(CLIError, match="it is a directory"):
        dest(str(tmp_path / "sub"))
    with contextlib.suppress(PermissionError):  # a block device node (classified, not opened)
        os.mknod(tmp_path / "blk", stat.S_IFBLK | 0o600, os.makedev(7, 250))
        assert dest(str(tmp_path / "blk")).kind == "in place"


def test_sigterm_handler_is_installed_only_over_the_default() -> None:
    before = signal.getsignal(signal.SIGTERM)
    try:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        with signals_raise():
            assert signal.getsignal(signal.SIGTERM) not in (signal.SIG_DFL, signal.SIG_IGN)
            with pytest.raises(Terminated):
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(1)  # the handler runs at the next bytecode
            # the first stop signal makes further ones ignored, so the cleanup completes
            assert signal.getsignal(signal.SIGTERM) is ignore_signal
        assert signal.getsignal(signal.SIGTERM) is signal.SIG_IGN  # the command is exiting
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        with signals_raise():
            pass
        assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # no signal: restored
        signal.signal(signal.SIGTERM, signal.SIG_IGN)  # e.g. started under nohup-like rules
        with signals_raise():
            assert signal.getsignal(signal.SIGTERM) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGTERM, before)


def test_non_blocking_pipe_is_waited_on() -> None:
    read_end, write_end = os.pipe()
    os.set_blocking(write_end, False)
    data = bytes(range(256)) * 2048  # 512 kB: several times a pipe's buffer
    received = bytearray()

    def drain() -> None:
        time.sleep(0.2)  # let the writer fill the pipe and meet EAGAIN first
        while chunk := os.read(read_end, 65536):
            received.extend(chunk)

    thread = threading.Thread(target=drain, daemon=True)
    thread.start()
    try:
        emit([data[:100_000], data[100_000:]], f"/dev/fd/{write_end}", "json")
    finally:
        os.close(write_end)
        thread.join(timeout=30)
        os.close(read_end)
    assert bytes(received) == data


def test_closed_stderr_keeps_errors_off_stdout(tmp_path: Path) -> None:
    proc = shell('"$PY" -m simlie exp missing.json 2>&-', tmp_path)
    assert proc.returncode == 2 and proc.stdout == ""


def test_closed_stderr_keeps_warnings_and_progress_off_stdout(tmp_path: Path) -> None:
    keys = simlie.exp(simlie.hat([[0.0] * 7, [0, 0, 0, 0, 0, np.pi, 0]]))  # warns: a half-turn
    save(tmp_path / "k.json", keys)
    proc = shell('"$PY" -m simlie interpolate k.json --samples 3 --progress 2>&-', tmp_path)
    assert proc.returncode == 0
    assert np.array(json.loads(proc.stdout)).shape == (3, 4, 4)


@pytest.mark.parametrize(
    "argv",
    [
        ["generate", "--target", "c", "--out", ""],
        ["figures", "--out", ""],
        ["figures", "--dir", ""],
    ],
)
def test_an_empty_directory_is_refused(
    argv: list[str], tmp_path: Path, capsys: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``--out ''`` wrote the kernel into the current directory; now refused up front."""
    monkeypatch.chdir(tmp_path)
    code, out, err = run(argv, capsys)
    assert code == 2 and out == "" and "the directory is empty" in err
    assert list(tmp_path.iterdir()) == []


def test_figures_refuse_a_file_as_their_directory(tmp_path: Path, capsys: Any) -> None:
    """--out naming a file: refused before any plotting (each script failed on it with a
    traceback, after plotting); the file is untouched."""
    target = tmp_path / "mine.png"
    target.write_bytes(b"not a figure")
    code, out, err = run(["figures", "plot_branch_choice", "--out", str(target)], capsys)
    assert code == 2 and out == "" and "exists and is not a directory" in err
    assert target.read_bytes() == b"not a figure"
