"""The derivation-results cache: keyed by the sources, robust to corruption and to races."""

from __future__ import annotations

import multiprocessing
import pickle
from collections.abc import Callable
from pathlib import Path

import pytest

from derivations import _cache


@pytest.fixture
def sandbox(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A cache folder and a source tree of its own (the key hashes the tree)."""
    src = tmp_path / "src"
    src.mkdir()
    (src / "a.py").write_text("x = 1\n")
    monkeypatch.setattr(_cache, "ROOT", tmp_path)
    monkeypatch.setattr(_cache, "SOURCES", (src,))
    monkeypatch.setenv(_cache.ENV, str(tmp_path / "cache"))
    return src


def _counter() -> tuple[list[int], Callable[[], list[int]]]:
    """A computation that counts its calls and returns the count."""
    calls: list[int] = []

    def compute() -> list[int]:
        calls.append(1)
        return [len(calls)]

    return calls, compute


def test_a_result_is_computed_once_then_read(sandbox: Path) -> None:
    calls, compute = _counter()
    assert _cache.cached("entry", compute) == [1]
    assert _cache.cached("entry", compute) == [1]
    assert len(calls) == 1 and _cache.is_cached("entry")
    # fresh computes anyway and refreshes the entry.
    assert _cache.cached("entry", compute, fresh=True) == [2]
    assert _cache.cached("entry", compute) == [2] and len(calls) == 2


def test_any_source_change_gives_a_new_key(sandbox: Path) -> None:
    calls, compute = _counter()
    key = _cache.source_key()
    _cache.cached("entry", compute)
    (sandbox / "a.py").write_text("x = 2\n")
    assert _cache.source_key() != key
    assert not _cache.is_cached("entry")
    assert _cache.cached("entry", compute) == [2] and len(calls) == 2
    (sandbox / "sub").mkdir()
    (sandbox / "sub" / "new.c").write_text("")
    assert not _cache.is_cached("entry")
    # Byte-code caches are not sources.
    key = _cache.source_key()
    (sandbox / "__pycache__").mkdir()
    (sandbox / "__pycache__" / "a.cpython-311.pyc").write_bytes(b"\x00")
    assert _cache.source_key() == key


def test_a_tool_version_enters_the_key(sandbox: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    key = _cache.source_key()
    monkeypatch.setattr(_cache, "tool_version", lambda dist: "0" if dist == "sympy" else "1")
    assert _cache.source_key() != key


def test_the_backend_setting_enters_the_key(sandbox: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("SIMLIE_BACKEND", raising=False)
    key = _cache.source_key()
    monkeypatch.setenv("SIMLIE_PROFILE", "thorough")
    assert _cache.source_key() == key
    monkeypatch.setenv("SIMLIE_BACKEND", "c")
    assert _cache.source_key() != key


def test_a_corrupted_entry_is_recomputed(sandbox: Path) -> None:
    calls, compute = _counter()
    _cache.cached("entry", compute)
    path = _cache.cache_dir() / "entry.pkl"
    for damage in (b"", path.read_bytes()[:-3], b"not a pickle"):
        path.write_bytes(damage)
        assert not _cache.is_cached("entry")
        before = len(calls)
        assert _cache.cached("entry", compute) == [before + 1]
        assert pickle.loads(path.read_bytes()) == [before + 1]


def test_off_disables_reading_and_writing(sandbox: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(_cache.ENV, "off")
    calls, compute = _counter()
    assert _cache.cached("entry", compute) == [1]
    assert _cache.cached("entry", compute) == [2] and len(calls) == 2
    assert not _cache.is_cached("entry")


def _write_many(folder: str, sources: str, tag: int) -> None:
    import os

    os.environ[_cache.ENV] = folder
    _cache.ROOT = Path(sources).parent
    _cache.SOURCES = (Path(sources),)
    for i in range(40):
        _cache.cached("shared", lambda i=i: [tag, i] * 5000, fresh=True)


def test_concurrent_writers_leave_a_whole_entry(sandbox: Path) -> None:
    # Two processes overwrite one entry many times: it always reads back whole, and no
    # temporary file is left behind.
    folder = str(sandbox.parent / "cache")
    ctx = multiprocessing.get_context("spawn")
    procs = [ctx.Process(target=_write_many, args=(folder, str(sandbox), t)) for t in (1, 2)]
    for p in procs:
        p.start()
    for p in procs:
        p.join(120)
        assert p.exitcode == 0
    value = pickle.loads((_cache.cache_dir() / "shared.pkl").read_bytes())
    assert value[0] in (1, 2) and value[1] == 39 and len(value) == 10000
    assert not list(_cache.cache_dir().glob("*.tmp"))


def test_module_checks_match_a_direct_run() -> None:
    # The cheapest module: the cached records equal those of checks() itself.
    import importlib

    direct = importlib.import_module("derivations.integrals").checks()
    assert _cache.module_checks("integrals", fresh=True) == direct
    assert _cache.module_checks("integrals") == direct
