"""A read-only scan's features are kept between decisions (the headless far scan comes back tick after tick): the
decisions on it are those on a fresh copy, whatever came before."""

import numpy as np
import pytest

from navigation_strategies.core.gating import state_string
from navigation_strategies.core.strategies import Perception, WallFollower


def _scans(rng, count):
    """Scans near and far from walls: each beam a wall at 5 to 60 or nothing (the max range)."""
    for _ in range(count):
        scan = np.where(rng.random(200) < rng.uniform(0.0, 1.0), rng.uniform(5.0, 60.0, 200), 3000.0)
        yield scan


@pytest.mark.parametrize('rules', ['original', 'nearest_side'])
@pytest.mark.parametrize('variant', ['original', 'fixed'])
def test_a_read_only_scan_decides_as_a_fresh_copy_of_it(variant, rules):
    rng = np.random.default_rng(3)
    kept, fresh = WallFollower(variant, rules=rules), WallFollower(variant, rules=rules)
    frozen = []
    for scan in _scans(rng, 60):
        scan.setflags(write=False)
        frozen.append(scan)
    for k in range(600):
        scan = frozen[int(rng.integers(0, 4))] if k % 3 else frozen[int(rng.integers(0, len(frozen)))]
        bumpers = rng.random(2) < 0.1
        radar = int(rng.integers(0, 8))
        speeds = kept.command(Perception(scan, radar, *bumpers))
        assert speeds == fresh.command(Perception(scan.copy(), radar, *bumpers))
        assert (kept.last_side, kept.last_situation) == (fresh.last_side, fresh.last_situation)
        assert state_string(scan, radar) == state_string(scan.copy(), radar)


def test_a_writeable_scan_is_read_afresh():
    """A scan that may change is never kept: changed in place, it decides as its new values say."""
    follower = WallFollower()
    scan = np.full(200, 3000.0)
    assert follower.command(Perception(scan, 0)) == WallFollower().command(Perception(scan.copy(), 0))
    assert state_string(scan, 0) == '0000'
    scan[95:105] = 10.0  # a wall ahead
    assert follower.command(Perception(scan, 0)) == WallFollower().command(Perception(scan.copy(), 0))
    assert follower.last_situation == 'front_obstacle'
    assert state_string(scan, 0) == '0100'
