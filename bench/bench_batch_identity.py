"""Benchmark (a check, tens of minutes): runs in a batch give byte-identical CSVs to the same runs alone.

For every gating type and both timing models, ``--seeds`` seeds (default 20) x ``--trials`` trials (default 10) run
as one batch (:func:`~navigation_strategies.experiments.specs.run_specs`: the seeds advancing together, so they end
at different ticks) and each alone (:func:`~navigation_strategies.experiments.specs.run_spec`, what
``experiment --seed k`` runs); then every variant's other value on ``--variant-seeds`` seeds (default 4), the batch
mixing both timing models. Every run's CSVs (Trials, Stats, Bumps, Q-values, TrialDetails) must be byte-identical;
the first difference is printed and the exit status is 1. Also prints the batch's cost against the runs alone.

Usage: ``bench/bench_batch_identity.py [--seeds N] [--trials T] [--variant-seeds M] [--max-trial-duration S]``
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from navigation_strategies.core.contract import GATING_TYPES, RUN_DEFAULTS, TIMING_MODELS, VARIANTS
from navigation_strategies.experiments.specs import RunSpec, run_spec, run_specs, write_outputs


def files(directory: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(directory.iterdir())}


def check(label: str, specs: list[RunSpec], out: Path) -> tuple[bool, float, float]:
    """Runs ``specs`` as one batch and each alone; True if every run's CSVs are identical; the two CPU times."""
    start = time.process_time()
    batched = run_specs(specs)
    batch_cpu = time.process_time() - start
    alone_cpu = 0.0
    same = True
    for index, (spec, result) in enumerate(zip(specs, batched)):
        write_outputs(out / label / f'batch{index}', result)
        start = time.process_time()
        run_spec(spec, out_dir=out / label / f'alone{index}')
        alone_cpu += time.process_time() - start
        a, b = files(out / label / f'batch{index}'), files(out / label / f'alone{index}')
        if a != b:
            name = next((n for n in sorted(set(a) | set(b)) if a.get(n) != b.get(n)), '?')
            print(f'  {label}: {spec.run_id} ({spec.timing}) differs from the run alone in {name}')
            same = False
    ticks = sorted(r.ticks for r in batched)
    print(f'  {label}: {len(specs)} runs, {sum(len(r.trials) for r in batched)} trials, '
          f'{"identical" if same else "DIFFERENT"}; runs ended after {ticks[0]} .. {ticks[-1]} ticks; '
          f'CPU {batch_cpu:.1f} s in the batch, {alone_cpu:.1f} s alone ({alone_cpu / max(batch_cpu, 1e-9):.2f}x)',
          flush=True)
    return same, batch_cpu, alone_cpu


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--seeds', type=int, default=20)
    parser.add_argument('--trials', type=int, default=10)
    parser.add_argument('--variant-seeds', type=int, default=4)
    parser.add_argument('--max-trial-duration', type=float, default=RUN_DEFAULTS.max_trial_duration)
    args = parser.parse_args(argv)
    common = {'trials': args.trials, 'max_trial_duration': args.max_trial_duration}
    cases: dict[str, list[RunSpec]] = {}
    for gating in GATING_TYPES:
        for timing in TIMING_MODELS:
            cases[f'{gating} {timing}'] = [RunSpec(gating=gating, timing=timing, seed=s, **common)
                                           for s in range(args.seeds)]
    for variant, values in VARIANTS.items():
        for value in values:
            if value != getattr(RUN_DEFAULTS, variant):
                cases[f'{variant}={value}'] = [RunSpec(timing=TIMING_MODELS[s % len(TIMING_MODELS)], seed=s,
                                                       **{variant: value}, **common)
                                               for s in range(args.variant_seeds)]
    print(f'batched runs against the same runs alone ({args.seeds} seeds x {args.trials} trials per gating type and '
          f'timing model, {args.variant_seeds} seeds per variant):', flush=True)
    all_same, batch_cpu, alone_cpu = True, 0.0, 0.0
    with tempfile.TemporaryDirectory() as out:
        for label, specs in cases.items():
            same, b, a = check(label, specs, Path(out))
            all_same &= same
            batch_cpu += b
            alone_cpu += a
    print(f'{"every run identical" if all_same else "SOME RUNS DIFFER"}; CPU {batch_cpu:.0f} s batched, '
          f'{alone_cpu:.0f} s alone ({alone_cpu / max(batch_cpu, 1e-9):.2f}x)')
    return 0 if all_same else 1


if __name__ == '__main__':
    sys.exit(main())
