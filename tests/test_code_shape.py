"""The code keeps the shape issue 11 gave it: short functions, named slots.

* no function over 150 lines anywhere in the tree (the composed kernels are
  generated into the kernel cache, outside it);
* no bare slot index into the kernel's ``fpar``/``ipar``/``acc`` arrays
  (``acc[17]``): every slot has a name in :mod:`oval_core.kernels.slots`;
* the slot table itself: names unique per array and inside its size.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from oval_core.kernels import slots

REPO = Path(__file__).resolve().parents[1]
FOLDERS = ("oval_core", "oval_plugins", "plugins.d", "samples", "benchmarks", "docs", "tests")
LONGEST = 150
BARE_SLOT = re.compile(r"\b(?:acc|fpar|ipar)\[\s*-?\d")


def python_files():
    for folder in FOLDERS:
        yield from sorted((REPO / folder).rglob("*.py"))


def long_functions(source: str, name: str = "<source>") -> list[str]:
    """'file:line name (N lines)' of each function longer than LONGEST lines."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            length = node.end_lineno - node.lineno + 1
            if length > LONGEST:
                found.append(f"{name}:{node.lineno} {node.name} ({length} lines)")
    return found


def bare_slots(source: str, name: str = "<source>") -> list[str]:
    """'file:line text' of each bare numeric index into a slot array."""
    return [f"{name}:{number} {line.strip()}"
            for number, line in enumerate(source.splitlines(), start=1)
            if BARE_SLOT.search(line.split("#")[0])]  # fmt: skip


def test_no_function_is_longer_than_150_lines():
    found = []
    for path in python_files():
        found += long_functions(path.read_text(encoding="utf-8"), str(path.relative_to(REPO)))
    assert not found, "functions over 150 lines:\n" + "\n".join(found)


def test_no_bare_slot_index():
    found = []
    for path in python_files():
        if path == Path(__file__).resolve():
            continue  # this file's own examples
        found += bare_slots(path.read_text(encoding="utf-8"), str(path.relative_to(REPO)))
    assert not found, "use the names of oval_core/kernels/slots.py:\n" + "\n".join(found)


def test_the_checks_catch_what_they_look_for():
    body = "\n".join(f"    x = {i}" for i in range(LONGEST))
    assert long_functions(f"def long():\n{body}\n") == ["<source>:1 long (151 lines)"]
    assert long_functions("def short():\n    return 1\n") == []
    assert bare_slots("total = run.acc[17]\nrun.ipar[ 5] = -1\n") == [
        "<source>:1 total = run.acc[17]",
        "<source>:2 run.ipar[ 5] = -1",
    ]
    assert bare_slots("total = run.acc[A_OVERLAP]  # was acc[17]\n") == []


@pytest.mark.parametrize("prefix, size", [("F_", slots.F_SIZE), ("I_", slots.I_SIZE),
                                          ("A_", slots.A_SIZE)])  # fmt: skip
def test_slot_table_is_unique_and_in_range(prefix, size):
    table = {name: value for name, value in vars(slots).items()
             if name.startswith(prefix) and name != f"{prefix}SIZE"}  # fmt: skip
    taken = {}
    for name, value in table.items():
        width = 9 if name == "A_PENDING" else 1  # a 3×3 block
        for slot in range(value, value + width):
            assert slot not in taken, f"{name} and {taken.get(slot)} share slot {slot}"
            assert 0 <= slot < size, f"{name} = {slot} is outside the array of {size}"
            taken[slot] = name
