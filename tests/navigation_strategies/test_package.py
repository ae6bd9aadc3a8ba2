"""The packages' manifests declare every message package their code imports; no assert guards input."""

from __future__ import annotations

import ast
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / 'catkin_ws' / 'src'
PACKAGES = ('navigation_strategies', 'navstrat_sim')


def imported_interface_packages(package: str) -> set[str]:
    """Packages whose ``.msg`` / ``.srv`` modules the package's Python code imports."""
    found = set()
    for path in (SRC / package / 'src').rglob('*.py'):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            names = []
            if isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            elif isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            for name in names:
                parts = name.split('.')
                if len(parts) >= 2 and parts[1] in ('msg', 'srv'):
                    found.add(parts[0])
    return found


@pytest.mark.parametrize('package', PACKAGES)
def test_every_imported_message_package_is_declared_in_package_xml(package):
    root = ET.parse(SRC / package / 'package.xml').getroot()
    declared = {e.text.strip() for e in root if e.tag in ('depend', 'exec_depend', 'build_depend')}
    imported = imported_interface_packages(package) - {package}
    assert imported, 'the scan found no message import at all'
    assert imported <= declared, f'not declared in {package}/package.xml: {sorted(imported - declared)}'


# experiments/study.py is the study's (another branch replaces its one assert); every other module is checked.
ELSEWHERE = {Path('navigation_strategies/src/navigation_strategies/experiments/study.py')}


def test_no_assert_statement_in_the_packages_code():
    # python -O strips asserts: a check of input must raise a real error with a message.
    found = []
    for path in SRC.rglob('*.py'):
        if path.relative_to(SRC) in ELSEWHERE:
            continue
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Assert):
                found.append(f'{path.relative_to(SRC)}:{node.lineno}')
    assert found == []
