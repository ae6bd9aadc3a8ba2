"""The simulator's contract module: package folders found in a source / devel tree and in an install space; the
frames' quaternions and the colours."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from navstrat_sim import contract


def _package(folder: Path, name: str) -> Path:
    folder.mkdir(parents=True)
    (folder / 'package.xml').write_text(f'<?xml version="1.0"?>\n<package format="2"><name>{name}</name></package>\n')
    return folder


def test_the_source_tree_finds_worlds_and_launch_files_beside_its_package_xml():
    share = contract.share_dir()
    assert (share / 'worlds' / 'entonnoir.yaml').is_file()
    assert (share / 'launch' / 'sim.launch').is_file()


def test_a_module_inside_a_package_finds_the_nearest_package_xml_of_that_name(tmp_path, monkeypatch):
    monkeypatch.delenv('ROS_PACKAGE_PATH', raising=False)
    package = _package(tmp_path / 'ws' / 'src' / 'pkg_a', 'pkg_a')
    module = package / 'src' / 'pkg_a' / 'mod.py'
    module.parent.mkdir(parents=True)
    module.write_text('')
    assert contract.package_share('pkg_a', str(module)) == package.resolve()


def test_an_installed_module_finds_its_share_folder_on_the_ros_package_path(tmp_path, monkeypatch):
    install = tmp_path / 'install'
    module = install / 'lib' / 'python3' / 'dist-packages' / 'pkg_a' / 'mod.py'
    module.parent.mkdir(parents=True)
    module.write_text('')
    _package(install / 'share' / 'other', 'other')
    share = _package(install / 'share' / 'pkg_a', 'pkg_a')
    # ROS_PACKAGE_PATH lists share/ (catkin's install space) after an unrelated entry.
    monkeypatch.setenv('ROS_PACKAGE_PATH', f'{tmp_path / "nowhere"}:{install / "share"}')
    assert contract.package_share('pkg_a', str(module)) == share


def test_a_package_found_nowhere_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setenv('ROS_PACKAGE_PATH', str(tmp_path))
    with pytest.raises(FileNotFoundError, match='cannot find the data files of pkg_b'):
        contract.package_share('pkg_b', str(tmp_path / 'lib' / 'pkg_b' / 'mod.py'))


@pytest.mark.parametrize('theta', [0.0, 0.3, -1.2, math.pi / 2, 3.0, -3.0])
def test_yaw_quaternion_is_a_unit_rotation_about_z_and_quaternion_yaw_inverts_it(theta):
    x, y, z, w = contract.yaw_quaternion(theta)
    assert (x, y) == (0.0, 0.0)
    assert math.hypot(z, w) == pytest.approx(1.0)
    assert contract.quaternion_yaw(x, y, z, w) == pytest.approx(theta)


def test_rgba_reads_hex_colours():
    assert contract.rgba('#ff8000', 0.5) == pytest.approx((1.0, 128 / 255, 0.0, 0.5))
    assert contract.rgba(contract.WALL_COLOUR) == pytest.approx((89 / 255,) * 3 + (1.0,))
