"""Benchmark: the pip distribution without ROS (docs/python.md), measured in one run.

* The wheel: build time (sdist, then the wheel from it) and size.
* A venv made without system site packages from ``--python`` (default the machine's ``/usr/bin/python3``):
  the install time of the wheel, then of its ``[gym,notebook]`` extras (pip's index and cache as ``make setup``'s;
  requirements.txt's pins as constraints unless ``--latest``).
* In that venv: the whole ``navstrat experiment --trials 30`` process against the whole
  ``python -m navigation_strategies.cli.experiment --trials 30`` process (the same run: the ratio is what the
  ``navstrat`` entry point costs; target: within 1.05x), and its simulated seconds per wall second (the
  process target of docs/timing.md: >= 450).
* The notebook ``examples/practical.ipynb`` executed top to bottom there (target: under 180 s on 2 cores), as the
  ratio of its wall time to the 180 s budget. The CPU seconds of each step are printed beside the wall seconds:
  on a shared machine the wall clock says how busy it was.

Usage: ``bench/bench_pip.py [--python PYTHON] [--latest] [--keep DIR] [--no-notebook]``
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
NOTEBOOK_BUDGET = 180.0  # s on 2 cores
ENTRY_POINT_BOUND = 1.05
PROCESS_TARGET = 450.0  # simulated s per wall s of a whole 30-trial process


def clean_env(venv: Path, home: Path) -> dict:
    drop = ('PYTHONPATH', 'ROS_', 'CMAKE_PREFIX_PATH', 'PKG_CONFIG_PATH', 'LD_LIBRARY_PATH', 'VIRTUAL_ENV', 'CATKIN')
    env = {k: v for k, v in os.environ.items() if not k.startswith(drop) and k != 'DASK_SCHEDULER_ADDRESS'}
    env.update(PATH=f'{venv / "bin"}:/usr/bin:/bin', HOME=str(home), MPLBACKEND='Agg')
    return env


def timed(command, **kwargs) -> tuple[float, float, subprocess.CompletedProcess]:
    """(wall s, CPU s of the process and its children, the result) of a command that must succeed."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run([str(c) for c in command], capture_output=True, text=True, **kwargs)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        sys.exit(f'bench_pip: {" ".join(map(str, command))} failed:\n{done.stdout[-2000:]}{done.stderr[-2000:]}')
    return wall, after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime, done


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--python', default='/usr/bin/python3', help='the interpreter of the venv (default %(default)s)')
    parser.add_argument('--latest', action='store_true', help="no constraints: the newest releases the ranges allow")
    parser.add_argument('--keep', type=Path, default=None, help='work in DIR and keep it (default: a temporary one)')
    parser.add_argument('--no-notebook', action='store_true')
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as scratch:
        work = args.keep or Path(scratch)
        work.mkdir(parents=True, exist_ok=True)
        dist, venv, home, run = work / 'dist', work / 'venv', work / 'home', work / 'run'
        for folder in (home, run):
            folder.mkdir(exist_ok=True)
        wall, cpu, _ = timed([sys.executable, '-m', 'build', '--no-isolation', '--outdir', dist, REPO])
        (wheel,) = dist.glob('*.whl')
        print(f'wheel {wheel.name}: {wheel.stat().st_size / 1024:.0f} KiB, built (sdist, then wheel) in {wall:.1f} s '
              f'({cpu:.1f} s CPU)')
        timed([args.python, '-m', 'venv', '--clear', venv])
        version = subprocess.run([venv / 'bin' / 'python', '-c', 'import sys; print(sys.version.split()[0])'],
                                 capture_output=True, text=True, check=True).stdout.strip()
        env = clean_env(venv, home)
        pip = [venv / 'bin' / 'python', '-m', 'pip', 'install', '-q', '--disable-pip-version-check']
        if not args.latest:
            constraints = work / 'constraints.txt'
            constraints.write_text('\n'.join(re.sub(r'\[.*?\]', '', line) for line in
                                             (REPO / 'requirements.txt').read_text().splitlines()
                                             if line.strip() and not line.startswith('#')) + '\n')
            pip += ['-c', constraints]
        core_wall, core_cpu, _ = timed([*pip, wheel], env=env)
        extras_wall, extras_cpu, _ = timed([*pip, f'{wheel}[gym,notebook]'], env=env)
        size = sum(p.stat().st_size for p in venv.rglob('*') if p.is_file()) / 2**20
        print(f'Python {version}, venv without system site packages: install {core_wall:.0f} s ({core_cpu:.0f} s CPU), '
              f'extras [gym,notebook] {extras_wall:.0f} s ({extras_cpu:.0f} s CPU); the venv holds {size:.0f} MiB')

        command = ['experiment', '--trials', '30', '--seed', '0', '--quiet']
        results = {}
        for name, prefix in (('navstrat', [venv / 'bin' / 'navstrat']),
                             ('python -m', [venv / 'bin' / 'python', '-m', 'navigation_strategies.cli.experiment'])):
            argv = [*prefix, *(command if name == 'navstrat' else command[1:]), '--out', run / name.replace(' ', '')]
            results[name] = timed(argv, env=env, cwd=run)[:2]
        sim = sum(float(row.split(',')[1]) for row in next((run / 'navstrat').glob('*_Trials_*.csv')).read_text()
                  .splitlines()[1:])
        ratio = results['navstrat'][0] / results['python -m'][0]
        print(f'whole experiment --trials 30 process: navstrat {results["navstrat"][0]:.2f} s '
              f'({results["navstrat"][1]:.2f} s CPU), python -m {results["python -m"][0]:.2f} s: ratio {ratio:.3f} '
              f'(bound {ENTRY_POINT_BOUND}); {sim / results["navstrat"][0]:.0f} simulated s per wall s, '
              f'{sim / results["navstrat"][1]:.0f} per CPU s (target {PROCESS_TARGET:.0f})')
        if not args.no_notebook:
            script = ('import sys, nbformat\nfrom nbclient import NotebookClient\n'
                      'nb = nbformat.read(sys.argv[1], as_version=4)\n'
                      "NotebookClient(nb, timeout=900, kernel_name='python3').execute()\n")
            wall, cpu, _ = timed([venv / 'bin' / 'python', '-c', script, REPO / 'examples' / 'practical.ipynb'],
                                 env=env, cwd=run)
            print(f'examples/practical.ipynb top to bottom: {wall:.0f} s ({cpu:.0f} s CPU), '
                  f'{wall / NOTEBOOK_BUDGET:.2f}x the {NOTEBOOK_BUDGET:.0f} s budget')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
