"""``simlie interpolate`` (:mod:`simlie.cli`): samples, times, velocities, bad input, and the
streaming encoders, whose chunks give the same bytes as encoding the whole array."""

from __future__ import annotations

import io
import itertools
import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from cli_helpers import (
    FORMATS,
    keyframes,
    one_error_line,
    run,
    save,
    xi_sample,
)

import simlie
from simlie import cli
from simlie._cli_encode import Chunks, encode, encode_cells, encode_motion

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
