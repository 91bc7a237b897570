"""``simlie verify``, ``generate`` and ``figures`` (stand-in derivation modules; one real
``simlie verify`` in the thorough profile), and where the command line writes: each kind
of destination, signal handlers, pipes, a closed stderr, refused directories."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import stat
import sys
import threading
import time
import types
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from cli_helpers import (
    ROOT,
    one_error_line,
    run,
    save,
    shell,
)

import simlie
from simlie import cli
from simlie._cli_exits import CLIError, Terminated
from simlie._cli_output import destination, emit
from simlie._cli_signals import ignore_signal, signals_raise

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
