"""The built wheel, installed into a fresh venv outside the checkout, runs the README's commands.

The wheel is built from a copy of the sources (``pip wheel --no-build-isolation``: no
download, nothing written into the checkout) and installed without its dependencies into a
new venv in a temporary folder; the venv sees the dependencies (NumPy, SymPy, mpmath, ruff,
matplotlib) through a ``.pth`` line naming this environment's site-packages, whose own
``.pth`` files (an editable simlie) are not run, so ``simlie`` and ``derivations`` are the
wheel's.  Every command runs from a working folder outside the checkout.

The commands that do not run the derivations (``--help``, the shipped kernels without the
derive extra, ``exp``/``log``/``interpolate``, one figure) run in the default profile; the
ones that do (``verify``, the regeneration of both targets, ``generate --check``: minutes
of SymPy) in the thorough one (``SIMLIE_PROFILE=thorough``).
"""

from __future__ import annotations

import email.parser
import json
import os
import shutil
import site
import subprocess
import sys
import sysconfig
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from blocking import SITECUSTOMIZE

import simlie

ROOT = Path(__file__).resolve().parent.parent
GENERATED = ROOT / "src" / "simlie" / "_generated"
THOROUGH = os.environ.get("SIMLIE_PROFILE") == "thorough"
#: Source folders the wheel must carry in full, and where: repository folder -> wheel path.
CARRIED = {"src/simlie": "simlie", "derivations": "derivations", "paper_figures": "simlie/_figures"}


@dataclass(frozen=True)
class Installed:
    """A fresh venv holding the wheel, and a working folder outside the checkout."""

    wheel: Path
    venv: Path
    work: Path

    @property
    def python(self) -> Path:
        return self.venv / "bin" / "python"

    def run(
        self, *args: str, block: str = "", cwd: Path | None = None
    ) -> subprocess.CompletedProcess[str]:
        """``simlie ARGS`` (the venv's console script); ``block``: modules made missing."""
        env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
        env["SIMLIE_DERIVATION_CACHE"] = str(self.work / "cache")  # not the user's ~/.cache
        if block:
            shim = self.work / "shim"
            shim.mkdir(exist_ok=True)
            (shim / "sitecustomize.py").write_text(SITECUSTOMIZE)
            env |= {"PYTHONPATH": str(shim), "SIMLIE_TEST_BLOCK": block}
        return subprocess.run(
            [str(self.venv / "bin" / "simlie"), *args],
            cwd=cwd or self.work,
            env=env,
            capture_output=True,
            text=True,
            check=False,
            timeout=1800,
        )


def _copy_sources(dest: Path) -> Path:
    """The sources without caches, venvs, builds and outputs (a clean tree to build)."""
    ignore = shutil.ignore_patterns(
        ".*", "__pycache__", "*.egg-info", "build", "dist", "_build", "output"
    )
    shutil.copytree(ROOT, dest, ignore=ignore)
    return dest


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Installed:
    base = tmp_path_factory.mktemp("install")
    src = _copy_sources(base / "src")
    dist = base / "dist"
    build = [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation"]
    proc = subprocess.run(
        [*build, "--no-index", "-q", "-w", str(dist), str(src)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    (wheel,) = dist.glob("simlie-*.whl")
    venv = base / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    pip = [sys.executable, "-m", "pip", "--python", str(venv / "bin" / "python")]
    proc = subprocess.run(
        [*pip, "install", "-q", "--no-deps", "--no-index", str(wheel)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    where = "import sysconfig; print(sysconfig.get_path('purelib'))"
    purelib = subprocess.run(
        [str(venv / "bin" / "python"), "-c", where], capture_output=True, text=True, check=True
    ).stdout.strip()
    ours = [*site.getsitepackages(), sysconfig.get_path("purelib")]
    (Path(purelib) / "simlie_test_dependencies.pth").write_text("\n".join(dict.fromkeys(ours)))
    work = base / "work"
    work.mkdir()
    return Installed(wheel, venv, work)


def _files(folder: Path, suffixes: tuple[str, ...]) -> dict[str, str]:
    return {p.name: p.read_text() for p in sorted(folder.iterdir()) if p.suffix in suffixes}


def test_the_wheel_carries_the_sources_the_license_and_the_metadata(
    installed: Installed,
) -> None:
    names = set(zipfile.ZipFile(installed.wheel).namelist())
    for folder, inside in CARRIED.items():
        for path in (ROOT / folder).rglob("*"):
            if path.is_file() and "__pycache__" not in path.parts and path.suffix != ".pyc":
                if path.parent.name == "output":  # figures written by the scripts
                    continue
                name = f"{inside}/{path.relative_to(ROOT / folder).as_posix()}"
                assert name in names, f"{folder}/{path.relative_to(ROOT / folder)} not in wheel"
    info = f"simlie-{simlie.__version__}.dist-info"
    assert f"{info}/licenses/LICENSE" in names
    with zipfile.ZipFile(installed.wheel) as whl:
        license_text = whl.read(f"{info}/licenses/LICENSE").decode()
        metadata = email.parser.Parser().parsestr(whl.read(f"{info}/METADATA").decode())
    assert license_text == (ROOT / "LICENSE").read_text()
    assert metadata["License-Expression"] == "BSD-3-Clause"
    assert metadata["License-File"] == "LICENSE"
    assert metadata["Version"] == simlie.__version__
    extras = metadata.get_all("Provides-Extra") or []
    assert {"derive", "docs", "simn"} <= set(extras)


def test_the_installed_package_is_the_wheel(installed: Installed) -> None:
    code = "import simlie, derivations, sys; print(simlie.__file__); print(derivations.__file__)"
    proc = subprocess.run(
        [str(installed.python), "-c", code],
        cwd=installed.work,
        capture_output=True,
        text=True,
        check=True,
    )
    for line in proc.stdout.splitlines():
        assert Path(line).is_relative_to(installed.venv), line


def test_the_installed_derivations_use_the_installed_package(installed: Installed) -> None:
    # What they check and where they cache: the installed simlie, the user's cache folder.
    code = (
        "import derivations, simlie; from derivations import _cache, generate\n"
        "print(derivations.CHECKOUT)\n"
        "print(generate.OUT_DIR == __import__('pathlib').Path(simlie.__file__).parent / "
        "'_generated')\n"
        "print(_cache.default_base())\n"
    )
    env = {**os.environ, "XDG_CACHE_HOME": str(installed.work / "xdg")}
    proc = subprocess.run(
        [str(installed.python), "-c", code],
        cwd=installed.work,
        capture_output=True,
        text=True,
        check=False,
        env=env,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines() == [
        "False",
        "True",
        str(installed.work / "xdg/simlie/derivations"),
    ]


def test_every_readme_command_is_run_here() -> None:
    readme = (ROOT / "README.md").read_text()
    block = readme.split("## Install, command line and C", 1)[1].split("```sh\n", 1)[1]
    commands = {line.split()[1] for line in block.split("```", 1)[0].splitlines()}
    commands.discard("install")  # the pip line
    assert commands == {"verify", "generate", "exp", "log", "interpolate", "figures"}


def test_help_lists_every_command(installed: Installed) -> None:
    proc = installed.run("--help")
    assert proc.returncode == 0, proc.stderr
    for command in ("verify", "exp", "log", "interpolate", "generate", "figures"):
        assert command in proc.stdout


@pytest.mark.parametrize(("target", "suffixes"), [("c", (".h", ".c")), ("numpy", (".py",))])
def test_generate_without_the_derive_extra_writes_the_shipped_kernels(
    installed: Installed, target: str, suffixes: tuple[str, ...]
) -> None:
    out = installed.work / f"shipped-{target}"
    proc = installed.run("generate", "--target", target, "--out", str(out), block="sympy")
    assert proc.returncode == 0, proc.stderr
    shipped = _files(GENERATED / ("c" if target == "c" else ""), suffixes)
    assert _files(out, suffixes) == shipped and shipped
    assert f"shipped with simlie {simlie.__version__} (not regenerated)" in proc.stderr
    assert "pip install 'simlie[derive]'" in proc.stderr
    for name in shipped:
        assert f"wrote {out / name}" in proc.stdout
    if target == "c":  # version-stamped
        for name in ("simlie_sim3.h", "simlie_sim3.c"):
            assert f" * simlie {simlie.__version__}." in (out / name).read_text()


def test_generate_without_the_derive_extra_cannot_check(installed: Installed) -> None:
    proc = installed.run("generate", "--target", "c", "--check", "--out", "x", block="sympy")
    assert proc.returncode == 2 and proc.stdout == ""
    assert "needs sympy" in proc.stderr and "pip install 'simlie[derive]'" in proc.stderr


def test_generate_does_not_rewrite_the_installed_package(installed: Installed) -> None:
    before = _files(installed_generated(installed), (".py",))
    proc = installed.run("generate")
    assert proc.returncode == 2
    assert "not a source checkout" in proc.stderr and "--out DIR" in proc.stderr
    assert _files(installed_generated(installed), (".py",)) == before


def installed_generated(installed: Installed) -> Path:
    (init,) = installed.venv.glob("lib/python*/site-packages/simlie/_generated/__init__.py")
    return init.parent


def test_exp_log_interpolate(installed: Installed) -> None:
    xi = np.random.default_rng(7).normal(size=(4, 7))
    (installed.work / "xi.json").write_text(json.dumps(xi.tolist()))
    steps = [
        ("exp", "xi.json", "--vectors", "-o", "A.json"),
        ("log", "A.json", "--vectors", "-o", "xi2.json"),
        ("interpolate", "A.json", "--samples", "7", "-o", "motion.json"),
    ]
    for args in steps:
        proc = installed.run(*args)
        assert proc.returncode == 0, proc.stderr
    read = lambda name: np.array(json.loads((installed.work / name).read_text()))  # noqa: E731
    np.testing.assert_array_equal(read("A.json"), simlie.exp(simlie.hat(xi)))
    np.testing.assert_array_equal(read("xi2.json"), simlie.vee(simlie.log(read("A.json"))))
    expected = simlie.SimSpline(read("A.json"))(np.linspace(0, 3, 7))
    np.testing.assert_array_equal(read("motion.json"), expected)


def test_figures(installed: Installed, tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    script = "plot_branch_choice"
    proc = installed.run("figures", script, "--out", "figs")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert f"ok       {script}.py" in proc.stdout
    env = {**os.environ, "MPLBACKEND": "Agg"}
    here = [sys.executable, str(ROOT / "paper_figures" / f"{script}.py"), "--out", str(tmp_path)]
    subprocess.run(here, check=True, env=env, capture_output=True, cwd=ROOT)
    made = installed.work / "figs" / "branch_choice.png"
    assert made.read_bytes() == (tmp_path / "branch_choice.png").read_bytes()


@pytest.mark.slow
@pytest.mark.skipif(not THOROUGH, reason="runs every derivation: thorough profile only")
def test_verify_and_regenerate_from_the_wheel(installed: Installed) -> None:
    proc = installed.run("verify")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr
    assert "generated code: up to date" in proc.stdout
    for target, sub, suffixes in (("c", "c", (".h", ".c")), ("numpy", "", (".py",))):
        out = installed.work / f"fresh-{target}"
        proc = installed.run("generate", "--target", target, "--out", str(out))
        assert proc.returncode == 0, proc.stderr
        assert "not regenerated" not in proc.stderr
        assert _files(out, suffixes) == _files(GENERATED / sub, suffixes)
        proc = installed.run("generate", "--target", target, "--check", "--out", str(out))
        assert proc.returncode == 0 and "up to date" in proc.stdout, proc.stdout + proc.stderr
    proc = installed.run("generate", "--check")  # the installed package's own copy
    assert proc.returncode == 0 and "up to date" in proc.stdout, proc.stdout + proc.stderr
