"""The headless runner gives the very trials it gave before it could be driven a tick at a time.

``data/headless_reference/<timing>/`` holds the TrialDetails and Q-values CSVs that
``experiment --trials 5 --seeds 3 --timing <timing>`` wrote before the run loop was
split into ``start`` / ``tick`` / ``next_slot`` (the Gymnasium environments' steps),
regenerated that way when a run was meant to change (the default world drawn in pixels;
the strategies' rules made the original's, ``wall_rules`` / ``guidance_rules`` ``original``);
any other change of what a run gives shows up here; columns added to the files since
are not compared.
"""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from navigation_strategies.experiments.specs import RunSpec, run_spec

REFERENCE = Path(__file__).parent / 'data' / 'headless_reference'


@pytest.mark.parametrize('timing', ['ros', 'lockstep'])
@pytest.mark.parametrize('seed', [0, 1, 2])
def test_headless_run_gives_the_reference_trials(tmp_path, timing, seed):
    run_spec(RunSpec(gating='qlearning', seed=seed, timing=timing, trials=5), out_dir=tmp_path)
    expected = sorted((REFERENCE / timing).glob(f'qlearning*-s{seed}_*.csv'))
    assert len(expected) == 2  # TrialDetails, Q-values
    for path in expected:
        reference, produced = (list(csv.DictReader(p.open(newline=''))) for p in (path, tmp_path / path.name))
        columns = list(reference[0])  # the reference's (a column added to the file since is not a change of the run)
        assert [{c: row[c] for c in columns} for row in produced] == reference, path.name
