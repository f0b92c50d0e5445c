"""No import cycles between the modules of ocgp, those inside functions included.

import-linter's `acyclic_siblings` contract (pyproject.toml) forbids cycles between sibling
packages and modules, but not one that runs through a package's own `__init__` (for example
`ocgp.sim` -> `ocgp.sim.env` -> `ocgp.sim.render` -> `ocgp.sim`): a package's `__init__` is
the parent of its modules, not their sibling. This test closes that gap: it builds grimp's
graph of every import in `ocgp` (module level, inside functions and under TYPE_CHECKING, as
lint-imports sees them) and fails on any strongly connected component of more than one
module, naming its modules and the imports (with line numbers) that join them.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import grimp
import pytest


def import_cycles(graph: grimp.ImportGraph) -> list[list[str]]:
    """The strongly connected components of more than one module, each sorted, in name order.

    Tarjan's algorithm, written iteratively (a deep import chain must not hit Python's
    recursion limit); a module that imports only itself is not a cycle here.
    """
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    components: list[list[str]] = []
    for root in sorted(graph.modules):
        if root in index:
            continue
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        work = [(root, iter(sorted(graph.find_modules_directly_imported_by(root))))]
        while work:
            module, imported = work[-1]
            for other in imported:
                if other not in index:
                    index[other] = low[other] = len(index)
                    stack.append(other)
                    on_stack.add(other)
                    work.append(
                        (other, iter(sorted(graph.find_modules_directly_imported_by(other)))))
                    break
                if other in on_stack:
                    low[module] = min(low[module], index[other])
            else:
                work.pop()
                if work:
                    parent = work[-1][0]
                    low[parent] = min(low[parent], low[module])
                if low[module] == index[module]:
                    component = []
                    while True:
                        member = stack.pop()
                        on_stack.discard(member)
                        component.append(member)
                        if member == module:
                            break
                    if len(component) > 1:
                        components.append(sorted(component))
    return sorted(components)


def describe(graph: grimp.ImportGraph, component: list[str]) -> str:
    """One cycle: its modules, then each import between two of them with its line."""
    members = set(component)
    lines = [" <-> ".join(component)]
    for importer in component:
        for imported in sorted(graph.find_modules_directly_imported_by(importer) & members):
            for detail in graph.get_import_details(importer=importer, imported=imported):
                lines.append(f"    {importer}:{detail['line_number']}: "
                             f"{detail['line_contents']}")
    return "\n".join(lines)


def test_ocgp_has_no_import_cycles() -> None:
    graph = grimp.build_graph("ocgp", cache_dir=None)
    cycles = import_cycles(graph)
    assert not cycles, "import cycles in ocgp:\n" + "\n".join(
        describe(graph, component) for component in cycles)


def write_package(root: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text))


def test_a_cycle_hidden_in_a_function_and_through_an_init_is_found(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # The shapes of the cycles the check was written against: one closed by an import inside
    # a function, one through a package's __init__; and a chain that is not a cycle.
    write_package(tmp_path, {
        "cyc/__init__.py": "",
        "cyc/a.py": "from cyc.b import f\n",
        "cyc/b.py": """
            def f():
                from cyc.a import f as g
                return g
            """,
        "cyc/sub/__init__.py": "FLAG = 1\nfrom cyc.sub.env import Env\n",
        "cyc/sub/env.py": """
            def render():
                from cyc.sub.render import draw
                return draw
            class Env: ...
            """,
        "cyc/sub/render.py": "def draw():\n    from cyc.sub import FLAG\n    return FLAG\n",
        "cyc/chain.py": "from cyc.leaf import x\n",
        "cyc/leaf.py": "x = 1\n",
    })
    monkeypatch.syspath_prepend(str(tmp_path))
    graph = grimp.build_graph("cyc", cache_dir=None)
    cycles = import_cycles(graph)
    assert cycles == [["cyc.a", "cyc.b"], ["cyc.sub", "cyc.sub.env", "cyc.sub.render"]]
    assert describe(graph, cycles[0]).splitlines() == [
        "cyc.a <-> cyc.b",
        "    cyc.a:1: from cyc.b import f",
        "    cyc.b:3: from cyc.a import f as g",
    ]
