"""The API page (``.. simlie-api::``): ``simlie.__all__`` in sections, in the order users
reach for them (``api_sections.py``), each public submodule's own names in the section of
its topic; and the cross-reference fixes that go with it (a re-exported name resolves to
its top-level entry; a constant does not inherit its type's docstring).
"""

from __future__ import annotations

import importlib
import pkgutil
from typing import Any

from api_sections import API_PLACED, API_SECTIONS, OTHER, SECTION_ORDER
from docutils import nodes
from rst_blocks import GeneratedDirective
from sphinx.application import Sphinx


def _home(name: str) -> str:
    """The section of a name of ``simlie.__all__``."""
    import simlie

    if name in API_PLACED:
        return API_PLACED[name]
    module = getattr(getattr(simlie, name), "__module__", None)
    if _kind("simlie", name) == "data":
        module = "simlie.sim3"
    return dict(API_SECTIONS).get(module or "", OTHER)


def api_sections() -> list[tuple[str, list[str]]]:
    """(title, names of ``simlie.__all__``) per section of the API page, in page order; a
    section without names is kept when a public submodule's names go there."""
    import simlie

    topics = {dict(API_SECTIONS).get(m) for m in public_submodules()}
    out: list[tuple[str, list[str]]] = []
    for title, first in SECTION_ORDER:
        mine = [n for n in simlie.__all__ if _home(n) == title]
        lead = [n for n in first if n in mine]
        names = lead + sorted((n for n in mine if n not in lead), key=str.lower)
        if names or (title in topics and title != OTHER):
            out.append((title, names))
    return out


def _section_lines(
    title: str, names: list[str], mods: list[str], own: dict[str, list[str]]
) -> list[str]:
    """One section: its names, and the own names of the public submodules ``mods``."""
    lines = [title, "-" * len(title), ""]
    # A topic of one module opens with its docstring (the errors' hierarchy, ...); the
    # exp/log section with exp, its modules' own names after it.
    lead, tail = (mods, []) if len(mods) == 1 else ([], mods)
    lines += [x for m in lead for x in _submodule_intro(m)]
    for name in names:
        lines += _api_entry("simlie", name)
    for module in lead:
        lines += _submodule_members(module, own[module])
    for module in tail:
        lines += _submodule_intro(module) + _submodule_members(module, own[module])
    return lines


class ApiDirective(GeneratedDirective):
    """``simlie.__all__`` in sections (:data:`api_sections.SECTION_ORDER`); each public
    submodule's own names in the section of its topic."""

    def run(self) -> list[nodes.Node]:
        import simlie

        own = public_submodules()
        topic = dict(API_SECTIONS)
        lines = [".. py:module:: simlie", ""]
        done: set[str] = set()
        for title, names in api_sections():
            mods = [m for m in own if topic.get(m) == title]
            done |= set(mods)
            lines += _section_lines(title, names, mods, own)
        rest = [m for m in own if m not in done]
        if rest:
            title = "Other modules"
            lines += [title, "-" * len(title), ""]
            for module in rest:
                lines += _submodule_intro(module) + _submodule_members(module, own[module])
        assert simlie.__all__
        return self.parse_lines(lines)


def _api_entry(module: str, name: str) -> list[str]:
    kind = _kind(module, name)
    if kind == "data":
        # autodoc finds "#:" comments only in the defining module: take them there.
        return [f".. autodata:: {module}.{name}", "", *_data_doc(name), ""]
    return [f".. auto{kind}:: {module}.{name}", ""]


def _submodule_intro(module: str) -> list[str]:
    title = f"``{module}``"
    return [title, "~" * len(title), "", f".. automodule:: {module}", "   :no-members:", ""]


def _submodule_members(module: str, members: list[str]) -> list[str]:
    return [x for m in members for x in (f".. auto{_kind(module, m)}:: {module}.{m}", "")]


def public_submodules() -> dict[str, list[str]]:
    """Public submodule -> names of its ``__all__`` that ``simlie`` does not re-export."""
    import simlie

    out = {}
    for info in pkgutil.iter_modules(simlie.__path__):
        if info.name.startswith("_"):
            continue
        mod = importlib.import_module(f"simlie.{info.name}")
        own = [
            n
            for n in getattr(mod, "__all__", [])
            if getattr(simlie, n, None) is not getattr(mod, n)
        ]
        out[mod.__name__] = own
    return out


def _data_doc(name: str) -> list[str]:
    """The ``#:`` comment of a re-exported constant, from the submodule defining it."""
    from sphinx.pycode import ModuleAnalyzer

    for module in public_submodules():
        mod = importlib.import_module(module)
        if name in getattr(mod, "__all__", []):
            docs = ModuleAnalyzer.for_module(module).find_attr_docs().get(("", name))
            if docs:
                return [f"   {line}" for line in docs] + [f"   (Defined in ``{module}``.)"]
    return []


def _kind(module: str, name: str) -> str:
    obj = getattr(importlib.import_module(module), name)
    if isinstance(obj, type):
        return "exception" if issubclass(obj, BaseException) else "class"
    return "function" if callable(obj) else "data"


def _resolve_reexport(app: Sphinx, env: Any, node: Any, contnode: Any) -> Any:
    """``simlie.sub.name`` -> ``simlie.name`` when both are the same object (re-export)."""
    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget", "").lstrip("~.")
    parts = target.split(".")
    domain = env.get_domain("py")
    if len(parts) == 1:
        # A bare name from a submodule's docstring: the one documented simlie object of
        # that name, if there is exactly one.
        found = [n for n in domain.objects if n.startswith("simlie.") and n.endswith(f".{target}")]
        # simlie.chunked.hat beside simlie.hat: the package's own name is meant.
        found = [f"simlie.{target}"] if f"simlie.{target}" in found else found
        if len(found) != 1:
            return None
        return domain.resolve_xref(
            env, node["refdoc"], app.builder, node["reftype"], found[0], node, contnode
        )
    if len(parts) < 3 or parts[0] != "simlie":
        return None
    import simlie

    try:
        obj = getattr(importlib.import_module(".".join(parts[:-1])), parts[-1])
    except (ImportError, AttributeError):
        return None
    if getattr(simlie, parts[-1], None) is not obj:
        return None
    public = f"simlie.{parts[-1]}"
    return domain.resolve_xref(
        env, node["refdoc"], app.builder, node["reftype"], public, node, contnode
    )


def _drop_type_docstring(
    app: Sphinx, what: str, name: str, obj: Any, options: Any, lines: list[str]
) -> None:
    """A constant's docstring is its type's ("Convert a string or number to a float..."):
    not documentation of the constant."""
    if what == "data" and lines and "\n".join(lines).strip() == (type(obj).__doc__ or "").strip():
        lines.clear()


def setup_api(app: Sphinx) -> None:
    """Register the directive and the two hooks."""
    app.add_directive("simlie-api", ApiDirective)
    app.connect("missing-reference", _resolve_reexport)
    app.connect("autodoc-process-docstring", _drop_type_docstring)
