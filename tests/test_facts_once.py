"""Every fact once: a header, a default, a colour, a formula of the project's code is written in one module and
imported everywhere else (what `git grep` would show). Each check reads the code's string constants and source,
docstrings and comments left out, so a fact typed again in a second module fails here."""

from __future__ import annotations

import ast
import re
from collections import Counter
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / 'catkin_ws' / 'src'
CODE = sorted([*SRC.glob('*/src/**/*.py'), *(ROOT / 'tools').glob('*.py')])


def relative(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def _docstrings(tree: ast.AST) -> set[int]:
    """ids of the docstring nodes of the module, its classes and functions."""
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
                found.add(id(first.value))
    return found


def _strings(tree: ast.AST) -> list[str]:
    """The string constants of the code, docstrings left out (f-strings contribute their literal parts)."""
    skip = _docstrings(tree)
    return [n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)
            and id(n) not in skip]


def _code_text(path: Path) -> str:
    """The source without comments and docstrings."""
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        body = getattr(node, 'body', None)
        if isinstance(body, list) and body and isinstance(body[0], ast.Expr) and \
                isinstance(body[0].value, ast.Constant) and isinstance(body[0].value.value, str):
            body[0].value.value = ''
    return ast.unparse(tree)


PARSED = {relative(path): ast.parse(path.read_text()) for path in CODE}
STRINGS = {name: _strings(tree) for name, tree in PARSED.items()}
TEXT = {relative(path): _code_text(path) for path in CODE}


def modules_with_string(value: str) -> list[str]:
    return [name for name, strings in STRINGS.items() if value in strings]


def modules_matching(pattern: str) -> list[str]:
    return [name for name, text in TEXT.items() if re.search(pattern, text)]


def test_the_modules_are_read():
    assert len(CODE) > 60 and 'catkin_ws/src/navstrat_sim/src/navstrat_sim/simulator.py' in TEXT


@pytest.mark.parametrize(('value', 'home'), [
    ('Number of bumps into walls', 'navigation_strategies/io/results_csv.py'),  # TRIALS_HEADER
    ('results', 'navigation_strategies/core/contract.py'),  # OUTPUT_DIR
    ('entonnoir.yaml', 'navstrat_sim/world/loader.py'),  # DEFAULT_WORLD
])
def test_a_fact_typed_as_a_string_is_in_one_module(value, home):
    found = modules_with_string(value)
    assert len(found) == 1 and found[0].endswith(home), found


def test_every_colour_is_written_once():
    """The field's and the strategies' colours (``#rrggbb``), and no view of its own grey for the walls."""
    hexes = Counter(s.lower() for strings in STRINGS.values() for s in strings if re.fullmatch(r'#[0-9a-fA-F]{6}', s))
    assert hexes and [c for c, n in hexes.items() if n > 1] == []
    assert modules_matching(r'0\.35, 0\.35|\b89, 89, 89\b') == []


@pytest.mark.parametrize(('pattern', 'what'), [
    (r'atan2\(2\.0 \*', 'the heading of a quaternion'),
    (r'math\.sin\(\w+ / 2\)', 'the quaternion of a heading'),
    (r'\[50, 25, 75\]', "the tutorial's quartiles"),
    (r'os\.dup2\(', "silencing C code's output"),
    (r'for i in range\(1, n - 1\)', 'a prism mesh (a convex outline fanned)'),
])
def test_a_formula_is_written_in_one_module(pattern, what):
    found = modules_matching(pattern)
    assert len(found) == 1, f'{what}: {found}'


def test_the_odometry_uses_the_wheel_base_by_name():
    node = PARSED['catkin_ws/src/navstrat_sim/src/navstrat_sim/node.py']
    assert not [n.lineno for n in ast.walk(node) if isinstance(n, ast.Constant) and n.value == 20.0]


def test_the_study_report_derives_the_numbers_it_quotes():
    """The run defaults and the tutorial's figures come from the contract and the reference module."""
    report = ' '.join(STRINGS[f'{SRC.relative_to(ROOT)}/navigation_strategies/src/navigation_strategies/'
                              'experiments/study/report.py'])
    quoted = [text for text in ('alpha 0.4', 'beta 8', 'gamma 0.9', 'goal radius 30', '600 s', '39 %', '9 %',
                                '4.2 -> 0.4', '5.4 -> 0.5', '47.26', '56.28', '0.4 / 8 / 0.9', 'p 0.4', '50 trials')
              if text in report]
    assert quoted == []


def test_the_study_plans_description_names_its_sizes_and_values_without_restating_them():
    """plan.py's module docstring points at MAIN_TRIALS, PARAMETER_GRID, ... : no number of the plan is typed in it."""
    plan = PARSED[f'{SRC.relative_to(ROOT)}/navigation_strategies/src/navigation_strategies/experiments/study/plan.py']
    assert re.findall(r'\d+(?:\.\d+)?', ast.get_docstring(plan)) == []
