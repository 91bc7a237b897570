"""The ``simlie`` command line (:mod:`simlie.cli`).

Run in-process (``main(argv)``) for speed; one subprocess test covers ``python -m simlie``.
``verify`` and ``generate`` run the derivations (about a minute each), so they are tested
with stand-in modules; one real ``simlie verify`` runs in the thorough profile
(``SIMLIE_PROFILE=thorough``, ``make test-thorough``).
"""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from cli_helpers import (
    FORMATS,
    feed_stdin,
    load,
    one_error_line,
    run,
    save,
    sim_n,
    xi_sample,
)

import simlie
from simlie import cli
from simlie._cli_output import write_atomic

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
