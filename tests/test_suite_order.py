"""The suite's order: the costly test files first, each file's tests together (what pytest-xdist's ``loadfile``
hands out, in that order, under ``make test``)."""

from __future__ import annotations

from tests.helpers import COST_CLASS, REPO, cost_class


def test_the_files_run_costliest_first_each_in_one_stretch(request):
    files = [item.path for item in request.session.items]
    stretches = [path for k, path in enumerate(files) if k == 0 or files[k - 1] != path]
    assert len(stretches) == len(set(stretches))  # no file's tests split up
    classes = [cost_class(path) for path in stretches]
    assert classes == sorted(classes, reverse=True), list(zip(classes, (p.name for p in stretches)))


def test_every_file_the_cost_classes_name_is_a_test_file():
    names = {path.name for path in (REPO / 'tests').rglob('test_*.py')}
    assert set(COST_CLASS) <= names
    assert sorted(set(COST_CLASS.values())) == [1, 2, 3]
