"""The layers: every import of the packages' code (module level or inside a function) runs downward, never in a cycle.

navigation_strategies' folders are its layers (the README's layout): ``core`` at the bottom, then ``io`` and the
tick ``engine`` (side by side: neither imports the other), ``analysis``, then ``experiments``, ``envs`` and
``nodes`` (side by side), and ``cli`` on top. A node module imports no other node module (only the shared
``conversions``). navstrat_sim never imports navigation_strategies; only the nodes import its ROS modules.
Above everything, the ``navstrat`` facade (``import navstrat``) re-exports the ROS-free layers: nothing imports it,
and it imports no node and no ROS module.
"""

from __future__ import annotations

import ast
import functools
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import NamedTuple

import pytest

SRC = Path(__file__).resolve().parents[1] / 'catkin_ws' / 'src'
ROOTS = (SRC / 'navigation_strategies' / 'src', SRC / 'navstrat_sim' / 'src')

#: navigation_strategies: each layer and the layers below it that it may import (besides itself).
BELOW = {
    'core': set(),
    'io': {'core'},
    'engine': {'core'},
    'analysis': {'core', 'io'},
    'experiments': {'core', 'io', 'engine', 'analysis'},
    'envs': {'core', 'engine', 'analysis'},
    'nodes': {'core', 'io', 'analysis'},
    'cli': {'core', 'io', 'engine', 'analysis', 'experiments'},
}
#: navstrat_sim's modules that need no ROS: what any layer may use of the simulator package.
SIM_PURE = {'navstrat_sim', 'navstrat_sim.contract', 'navstrat_sim.world', 'navstrat_sim.simulator', 'navstrat_sim.export_world'}
#: navstrat_sim: each module (or subpackage) and what of its own package it may import.
SIM_BELOW = {
    'navstrat_sim': {'navstrat_sim.contract'},
    'navstrat_sim.contract': set(),
    'navstrat_sim.world': {'navstrat_sim', 'navstrat_sim.contract'},
    'navstrat_sim.simulator': {'navstrat_sim', 'navstrat_sim.contract', 'navstrat_sim.world'},
    'navstrat_sim.export_world': {'navstrat_sim.world'},
    'navstrat_sim.tick_barrier': {'navstrat_sim', 'navstrat_sim.contract'},
    'navstrat_sim.rosutil': {'navstrat_sim', 'navstrat_sim.contract', 'navstrat_sim.msg'},
    'navstrat_sim.lockstep': {'navstrat_sim', 'navstrat_sim.contract', 'navstrat_sim.msg', 'navstrat_sim.rosutil'},
}
#: The world package's own order (no module imports one on its right): model <- pbm <- the formats <- loader.
WORLD_ORDER = ('model', 'pbm', 'yaml_format', 'fastsim_xml', 'loader', '__init__')
SHARED_NODE_MODULES = {'navigation_strategies.nodes.conversions'}
#: The facade (catkin_ws/src/navigation_strategies/src/navstrat): the top of the layers.
FACADE = 'navstrat'
#: What the facade may not import: the ROS graph.
FACADE_NEVER = {'nodes'}


class Import(NamedTuple):
    module: str  # the importing module, dotted
    imported: str  # what it imports, dotted (a module, or a package with the names taken from it)
    where: str  # file:line


def module_name(root: Path, path: Path) -> str:
    parts = path.relative_to(root).with_suffix('').parts
    return '.'.join(parts[:-1] if parts[-1] == '__init__' else parts)


@functools.cache
def _import_statements(source: str) -> tuple[tuple[int, int | None, str, tuple[str, ...]], ...]:
    """(line, level, module, names) of every import statement of ``source``; level None for ``import a.b``.

    Cached by source text: the planted-import tests scan copies of the tree in which one file differs."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom):
            found.append((node.lineno, node.level, node.module or '', tuple(alias.name for alias in node.names)))
        elif isinstance(node, ast.Import):
            found.append((node.lineno, None, '', tuple(alias.name for alias in node.names)))
    return tuple(found)


def imports(roots=ROOTS) -> Iterator[Import]:
    """Every import of our two packages in the code under ``roots`` (absolute and relative, at any depth)."""
    for root in roots:
        for path in sorted(root.rglob('*.py')):
            module = module_name(root, path)
            package = module if path.name == '__init__.py' else module.rpartition('.')[0]
            for line, level, base, aliases in _import_statements(path.read_text()):
                if level is None:
                    names = list(aliases)
                else:
                    if level:
                        anchor = package.split('.')
                        anchor = anchor[:len(anchor) - level + 1]
                        base = '.'.join([*anchor, base] if base else anchor)
                    # `from package import name`: the module package.name if there is one, else package
                    names = [f'{base}.{alias}' for alias in aliases]
                for name in names:
                    if name.split('.')[0] in ('navigation_strategies', 'navstrat_sim', FACADE):
                        yield Import(module, name, f'{path}:{line}')


def _existing(name: str, modules: set[str]) -> str | None:
    """The longest prefix of ``name`` that is one of ``modules`` (`from pkg import func` names a function)."""
    while name and name not in modules:
        name = name.rpartition('.')[0]
    return name or None


def _layer(name: str) -> str | None:
    parts = name.split('.')
    return parts[1] if parts[0] == 'navigation_strategies' and len(parts) > 1 else None


def _sim_unit(name: str) -> str:
    """navstrat_sim's unit of a module: the world package as one, msg/srv as theirs."""
    parts = name.split('.')
    return '.'.join(parts[:2])


def violations(roots=ROOTS) -> list[str]:
    """Every import that runs up or sideways, and every import cycle between modules."""
    found = list(imports(roots))
    modules = {i.module for i in found} | {module_name(root, p) for root in roots for p in root.rglob('*.py')}
    out = []
    graph: dict[str, set[str]] = {}
    seen = set()
    for imp in found:
        target = _existing(imp.imported, modules) or imp.imported
        if target == imp.module or (imp.module, target, imp.where) in seen:
            continue
        seen.add((imp.module, target, imp.where))
        graph.setdefault(imp.module, set()).add(target)
        source_top, target_top = imp.module.split('.')[0], target.split('.')[0]
        if target_top == FACADE and source_top != FACADE:
            out.append(f'{imp.where}: {imp.module} imports {target} (nothing imports the {FACADE} facade: it sits '
                       'above cli/)')
            continue
        if source_top == FACADE:
            if target_top == FACADE:
                continue
            if _layer(target) in FACADE_NEVER or (target_top == 'navstrat_sim' and _sim_unit(target) not in SIM_PURE):
                out.append(f'{imp.where}: {imp.module} imports {target} (the {FACADE} facade imports no node and no '
                           'ROS module)')
            continue
        if source_top == 'navstrat_sim':
            if target_top != 'navstrat_sim':
                out.append(f'{imp.where}: {imp.module} imports {target} (navstrat_sim never imports navigation_strategies)')
                continue
            unit, target_unit = _sim_unit(imp.module), _sim_unit(target)
            if unit == target_unit:
                if unit == 'navstrat_sim.world':
                    mine, theirs = imp.module.split('.')[-1], target.split('.')[-1]
                    if imp.module == 'navstrat_sim.world':
                        mine = '__init__'
                    if target == 'navstrat_sim.world':
                        theirs = '__init__'
                    if WORLD_ORDER.index(theirs) >= WORLD_ORDER.index(mine):
                        out.append(f'{imp.where}: {imp.module} imports {target} (the world package runs '
                                   f'{" <- ".join(WORLD_ORDER)})')
                continue
            allowed = SIM_BELOW.get(unit)
            if allowed is not None and target_unit not in allowed:
                out.append(f'{imp.where}: {imp.module} imports {target} ({unit} may import {sorted(allowed)})')
            continue
        layer = _layer(imp.module)
        if target_top == 'navstrat_sim':
            if layer != 'nodes' and _sim_unit(target) not in SIM_PURE:
                out.append(f'{imp.where}: {imp.module} imports {target} (only the nodes use navstrat_sim\'s ROS modules)')
            continue
        target_layer = _layer(target)
        if layer is None or target_layer is None:
            continue  # the package's own __init__
        if layer == target_layer:
            if layer == 'nodes' and target not in SHARED_NODE_MODULES:
                out.append(f'{imp.where}: {imp.module} imports {target} (a node imports no other node)')
            continue
        if layer not in BELOW:
            out.append(f'{imp.where}: {imp.module}: {layer}/ is no known layer (add it to BELOW)')
        elif target_layer not in BELOW[layer]:
            out.append(f'{imp.where}: {imp.module} imports {target} ({layer} may import {sorted(BELOW[layer])})')
    out += [f'import cycle: {" -> ".join(cycle)}' for cycle in _cycles(graph)]
    return out


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle per strongly connected group of modules (Tarjan), a package's __init__ and its modules aside."""
    def is_parent(a: str, b: str) -> bool:
        return b.startswith(a + '.')

    edges = {m: {t for t in ts if not is_parent(t, m) and not is_parent(m, t)} for m, ts in graph.items()}
    index, low, stack, on_stack, out = {}, {}, [], set(), []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for nxt in edges.get(node, ()):
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in on_stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            group = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                group.append(member)
                if member == node:
                    break
            if len(group) > 1:
                out.append(sorted(group) + [sorted(group)[0]])

    for node in sorted(edges):
        if node not in index:
            visit(node)
    return out


def test_every_import_runs_down_the_layers():
    assert violations() == []


def test_the_scan_sees_the_imports_it_checks():
    found = {(i.module, i.imported.rpartition('.')[0]) for i in imports()}
    assert ('navigation_strategies.engine.run', 'navigation_strategies.engine.timing') in found
    assert ('navigation_strategies.engine.run', 'navstrat_sim.world') in found  # inside a function
    assert ('navigation_strategies.nodes.gating_node', 'navigation_strategies.nodes.conversions') in found
    assert ('navstrat', 'navigation_strategies.experiments.specs') in found


@pytest.fixture
def tree(tmp_path):
    roots = []
    for root in ROOTS:
        copy = tmp_path / root.parent.name
        shutil.copytree(root, copy / 'src', ignore=shutil.ignore_patterns('__pycache__'))
        roots.append(copy / 'src')
    return roots


@pytest.mark.parametrize(('module', 'line', 'expected'), [
    ('navigation_strategies/core/planted.py', 'from navigation_strategies.experiments.sweep import run_sweep',
     'core may import []'),
    ('navigation_strategies/engine/planted.py', 'from navigation_strategies.io import results_csv', "engine may import ['core']"),
    ('navigation_strategies/io/planted.py', 'from ..engine.run import HeadlessRun', "io may import ['core']"),
    ('navigation_strategies/envs/planted.py', 'import navigation_strategies.nodes.gating_node', 'envs may import'),
    ('navigation_strategies/nodes/planted.py', 'from navigation_strategies.nodes import viz_node', 'a node imports no other'),
    ('navigation_strategies/analysis/planted.py', 'from navstrat_sim import rosutil', "only the nodes use navstrat_sim's ROS"),
    ('navstrat_sim/world/pbm.py', 'from navstrat_sim.world.loader import load_world', 'the world package runs'),
    ('navstrat_sim/simulator.py', 'from navigation_strategies.core import contract', 'never imports navigation_strategies'),
    ('navigation_strategies/cli/planted.py', 'import navstrat', 'nothing imports the navstrat facade'),
    ('navigation_strategies/core/planted.py', 'from navstrat import run_experiment', 'nothing imports the navstrat facade'),
    ('navstrat/planted.py', 'from navigation_strategies.nodes import gating_node', 'the navstrat facade imports no node'),
    ('navstrat/planted.py', 'from navstrat_sim.rosutil import param', 'the navstrat facade imports no node'),
])
def test_a_planted_wrong_way_import_is_found(tree, module, line, expected):
    root = tree[1] if module.startswith('navstrat_sim/') else tree[0]
    path = root / module
    path.write_text((path.read_text() if path.exists() else '') + f'\n\ndef planted():\n    {line}\n')
    found = violations(tree)
    # (an import back up the world package also closes a cycle: a second finding)
    assert found and expected in found[0] and all(f.startswith('import cycle') for f in found[1:]), found


def test_a_planted_cycle_is_found(tree):
    # sideways within one layer: a cycle, whatever the layers allow
    (tree[0] / 'navigation_strategies' / 'core' / 'a.py').write_text('from navigation_strategies.core import b\n')
    (tree[0] / 'navigation_strategies' / 'core' / 'b.py').write_text('def f():\n    from navigation_strategies.core.a import x\n')
    found = violations(tree)
    assert found == ['import cycle: navigation_strategies.core.a -> navigation_strategies.core.b -> '
                     'navigation_strategies.core.a'], found
