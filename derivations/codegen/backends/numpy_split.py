"""A long NumPy kernel printed as a chain of part functions, with the same statements.

The NumPy backend hands over a kernel body as *units*: an assignment, or a whole branch
(whose sides define values conditionally, so it is never cut).  The units are cut into
consecutive stretches of at most ``budget`` formatted lines, each cut where the fewest
values cross it; each stretch becomes a private function ``_<kernel>_part<k>(live)`` that
reads the values it needs from the dictionary ``live`` (the kernel's arguments and what
earlier parts stored there), runs its statements unchanged, and stores the values later
parts read.  The statements, their order and every operand are those of the unsplit body,
so each result is the same bit for bit (a dictionary only passes references); the entry
point keeps the kernel's name and signature.
"""

from __future__ import annotations

import ast
import math
import textwrap
from dataclasses import dataclass

from derivations.codegen.ir import Kernel

#: ruff's line length (pyproject.toml); a longer statement is wrapped, about this many
#: characters a line (a sum of products, ``- _x40 * numpy.imag(v29_1)`` a line).
LINE_LENGTH = 100
WRAPPED_CHARACTERS = 30


def _unit_cost(unit: list[str]) -> int:
    """The formatted length of a unit's lines, estimated."""
    return sum(
        1 if len(line) <= LINE_LENGTH else math.ceil(len(line) / WRAPPED_CHARACTERS)
        for line in unit
    )


def estimated_lines(units: list[list[str]], values: list[str]) -> int:
    """The formatted length of a body of ``units`` returning ``values``, estimated."""
    return sum(map(_unit_cost, units)) + _unit_cost(["    return (" + ", ".join(values) + ",)"])


@dataclass(frozen=True)
class _Names:
    """The local names a unit stores and those it loads before storing them."""

    stores: frozenset[str]
    loads: frozenset[str]


def _names(unit: list[str]) -> _Names:
    tree = ast.parse(textwrap.dedent("\n".join(unit)))
    stores: set[str] = set()
    loads: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Name):
            (stores if isinstance(node.ctx, ast.Store) else loads).add(node.id)
    return _Names(frozenset(stores), frozenset(loads - stores))


def _crossing(names: list[_Names], inputs: set[str]) -> list[int]:
    """crossing[b]: how many values stored before unit b (or arguments) unit b or a later
    one loads; the cost of a cut before unit b."""
    first_store: dict[str, int] = dict.fromkeys(inputs, 0)
    last_load: dict[str, int] = {}
    for i, unit in enumerate(names):
        for name in unit.stores:
            first_store.setdefault(name, i + 1)
        for name in unit.loads:
            last_load[name] = i
    delta = [0] * (len(names) + 2)
    for name, start in first_store.items():
        end = last_load.get(name, -1)
        if end >= start:  # live across the boundaries start .. end
            delta[start] += 1
            delta[end + 1] -= 1
    out, running = [], 0
    for d in delta[: len(names) + 1]:
        running += d
        out.append(running)
    return out


def _partition(costs: list[int], crossing: list[int], budget: int) -> list[range]:
    """Consecutive stretches of units, each costing at most ``budget`` (or one unit), cut
    in the second half of each stretch where the fewest values cross."""
    parts, start, n = [], 0, len(costs)
    while start < n:
        total, end, candidates = 0, start, []
        while end < n and (total + costs[end] <= budget or end == start):
            total += costs[end]
            end += 1
            if total >= budget // 2:
                candidates.append(end)
        if end == n:
            parts.append(range(start, n))
            break
        cut = min(candidates or [end], key=lambda b: (crossing[b], -b))
        parts.append(range(start, cut))
        start = cut
    return parts


def _part_function(
    name: str, k: int, count: int, units: list[list[str]], reads: list[str], writes: list[str]
) -> str:
    last = k == count
    lines = [
        f"def _{name}_part{k}(_live: dict[str, Any]) -> {'Any' if last else 'None'}:",
        f'    """Statements of ``{name}``, part {k} of {count}: the values it reads and '
        'stores are in ``_live``, by name."""',
        *(f'    {r} = _live["{r}"]' for r in reads),
        *(line for unit in units for line in unit),
        *(f'    _live["{w}"] = {w}' for w in writes),
    ]
    return "\n".join(lines) + "\n"


def emit_split(
    kernel: Kernel,
    signature: list[str],
    prologue: list[str],
    record: list[str],
    units: list[list[str]],
    values: list[str],
    budget: int,
) -> str:
    """The part functions and the entry point of ``kernel``, whose body is ``units`` then
    ``return values`` (``prologue`` and ``record``: the dtype record's statements, kept in
    the entry point)."""
    outs = [f"_out{k}" for k in range(len(values))]
    units = [*units, *([f"    {o} = {v}"] for o, v in zip(outs, values, strict=True))]
    joined = ", ".join(outs)
    units.append([f"    return {joined}" if len(outs) == 1 else f"    return ({joined},)"])
    inputs = [s.name for s in kernel.inputs] + (["_known", "_dtypes"] if prologue else [])
    names = [_names(u) for u in units]
    parts = _partition([_unit_cost(u) for u in units], _crossing(names, set(inputs)), budget)
    defined: set[str] = set(inputs)
    texts = []
    for k, part in enumerate(parts, start=1):
        local: set[str] = set()
        reads: list[str] = []
        for i in part:
            reads += sorted((names[i].loads - local - set(reads)) & defined)
            local |= names[i].stores
        later = set().union(*(names[i].loads for i in range(part.stop, len(units))))
        writes = sorted(local & later)
        defined |= local
        body = [units[i] for i in part]
        texts.append(_part_function(kernel.name, k, len(parts), body, reads, writes))
    entry = [*signature, *prologue]
    entry.append("    _live = {" + ", ".join(f'"{n}": {n}' for n in inputs) + "}")
    entry += [f"    _{kernel.name}_part{k}(_live)" for k in range(1, len(parts))]
    entry.append(f"    _out = _{kernel.name}_part{len(parts)}(_live)")
    entry += [*record, "    return _out"]
    return "\n\n".join([*texts, "\n".join(entry) + "\n"])
