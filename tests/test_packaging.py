"""The ``navstrat`` distribution as a user without ROS gets it: the wheel's file list, and the wheel installed into a
venv made without system site packages (no rospy, no Debian ROS), where the command, the Python API, the
Gymnasium envs and the notebook run, with the same CSVs as ``rosrun navigation_strategies experiment``.

The wheel (built from its sdist, as ``pip install`` of a checkout would) and the venv are made once per session;
the venv is installed first without extras (what a missing extra says is recorded then), then with
``[gym,notebook]``. pip uses the index ``make setup`` uses, with requirements.txt's pins as constraints.
"""

from __future__ import annotations

import ast
import os
import re
import shutil
import subprocess
import sys
import time
import tomllib
import zipfile
from pathlib import Path
from typing import NamedTuple

import pytest

import navigation_strategies
from navigation_strategies.core.contract import DISTRIBUTION, EXTRAS, GATING_ENV_ID, WHEELS_ENV_ID

REPO = Path(__file__).resolve().parents[1]
SRC = REPO / 'catkin_ws' / 'src'
PYTHON = str(REPO / '.venv' / 'bin' / 'python') if (REPO / '.venv' / 'bin' / 'python').exists() else sys.executable
#: The Python the user has: the machine's own, without ROS's packages.
USER_PYTHON = '/usr/bin/python3'
#: The modules that may import ROS (each program among them says "needs ROS" without it).
ROS_MODULES = re.compile(r'^(navigation_strategies/nodes/.*|navstrat_sim/(node|rosutil|lockstep))\.py$')
ROS_IMPORTS = {'rospy', 'rosgraph', 'genpy', 'rosbag', 'roslib', 'rospkg'}
#: Installing numpy, scipy, matplotlib and pybullet takes a while on a busy machine.
pytestmark = pytest.mark.timeout(1800)


class Dists(NamedTuple):
    wheel: Path
    sdist: Path


class Venv(NamedTuple):
    root: Path
    env: dict
    without_extras: dict  # what ran before the extras were installed: name -> CompletedProcess
    seconds: dict  # install durations

    @property
    def bin(self) -> Path:
        return self.root / 'bin'

    def run(self, *args, cwd: Path, timeout: float = 600, **kwargs) -> subprocess.CompletedProcess:
        return subprocess.run([str(a) for a in args], cwd=cwd, env=self.env, capture_output=True, text=True,
                              timeout=timeout, **kwargs)


@pytest.fixture(scope='session')
def dists(tmp_path_factory) -> Dists:
    out = tmp_path_factory.mktemp('dist')
    done = subprocess.run([PYTHON, '-m', 'build', '--no-isolation', '--outdir', str(out), str(REPO)],
                          capture_output=True, text=True, timeout=900, env=_without_ros(os.environ))
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    (wheel,) = out.glob('*.whl')
    (sdist,) = out.glob('*.tar.gz')
    return Dists(wheel, sdist)


def _without_ros(environ) -> dict:
    """The environment minus ROS's (sourced setup.bash) and anything that puts our sources on the path."""
    drop = ('PYTHONPATH', 'ROS_', 'CMAKE_PREFIX_PATH', 'PKG_CONFIG_PATH', 'LD_LIBRARY_PATH', 'VIRTUAL_ENV', 'CATKIN')
    return {k: v for k, v in environ.items() if not k.startswith(drop)}


def _constraints(path: Path) -> Path:
    """requirements.txt's pins as a constraints file (constraints take no extras)."""
    lines = [re.sub(r'\[.*?\]', '', line) for line in (REPO / 'requirements.txt').read_text().splitlines()
             if line.strip() and not line.startswith('#')]
    path.write_text('\n'.join(lines) + '\n')
    return path


@pytest.fixture(scope='session')
def venv(dists, tmp_path_factory) -> Venv:
    root = tmp_path_factory.mktemp('user') / 'venv'
    subprocess.run([USER_PYTHON, '-m', 'venv', str(root)], check=True, timeout=300)
    home = root.parent / 'home'
    home.mkdir()
    env = _without_ros(os.environ)
    env.update(PATH=f'{root / "bin"}:/usr/bin:/bin', HOME=str(home), MPLBACKEND='Agg', COLUMNS='100')
    env.pop('DASK_SCHEDULER_ADDRESS', None)
    constraints = _constraints(root.parent / 'constraints.txt')
    pip = [str(root / 'bin' / 'python'), '-m', 'pip', 'install', '--no-compile', '--disable-pip-version-check', '-q',
           '-c', str(constraints)]
    seconds = {}
    start = time.monotonic()
    done = subprocess.run([*pip, str(dists.wheel)], env=env, capture_output=True, text=True, timeout=1500)
    seconds['core'] = time.monotonic() - start
    assert done.returncode == 0, done.stderr[-3000:]
    probe = root.parent / 'probe'
    probe.mkdir()
    partial = Venv(root, env, {}, seconds)
    without = {
        'rospy': partial.run('python', '-c', 'import rospy', cwd=probe),
        'scheduler': partial.run('navstrat', 'experiment', '--trials', '1', '--scheduler', 'tcp://127.0.0.1:9',
                                 '--out', 'out', cwd=probe),
        'make_env': partial.run('python', '-c', f'import navstrat; navstrat.make_env({GATING_ENV_ID!r})', cwd=probe),
        'envs': partial.run('python', '-c', 'import navigation_strategies.envs', cwd=probe),
        'import': partial.run('python', '-c', 'import navstrat, sys; print("gymnasium" in sys.modules)', cwd=probe),
    }
    start = time.monotonic()
    done = subprocess.run([*pip, f'{dists.wheel}[gym,notebook]'], env=env, capture_output=True, text=True,
                          timeout=1500)
    seconds['extras'] = time.monotonic() - start
    assert done.returncode == 0, done.stderr[-3000:]
    print(f'\nvenv without system site packages: core install {seconds["core"]:.0f} s, '
          f'[gym,notebook] {seconds["extras"]:.0f} s; wheel {dists.wheel.stat().st_size / 1024:.0f} KiB')
    return Venv(root, env, without, seconds)


# --------------------------------------------------------------------------- the file list


def _source_modules() -> set[str]:
    """Every module of the packages' src/ folders, as its path in the wheel."""
    names = set()
    for root in (SRC / 'navigation_strategies' / 'src', SRC / 'navstrat_sim' / 'src'):
        names |= {str(p.relative_to(root)) for p in root.rglob('*.py') if '__pycache__' not in p.parts}
    return names


def test_the_wheel_holds_every_module_and_data_file_and_nothing_else(dists):
    names = set(zipfile.ZipFile(dists.wheel).namelist())
    code = {n for n in names if n.endswith('.py')}
    assert code == _source_modules()  # every module of the src/ folders, no copy, no test, no bench
    assert not any(n.startswith(('tests/', 'bench/', 'tools/', 'examples/')) or '/scripts/' in n for n in names)
    worlds = {f'navstrat_sim/share/worlds/{p.name}' for p in (SRC / 'navstrat_sim' / 'worlds').iterdir()}
    messages = {f'navigation_strategies/share/msg/{p.name}' for p in (SRC / 'navigation_strategies' / 'msg').glob('*.msg')}
    assert len(worlds) >= 2 and len(messages) == 5
    data = {n for n in names if not n.endswith('.py') and '.dist-info/' not in n}
    assert data == worlds | messages


def test_every_ros_module_in_the_wheel_starts_its_programs_with_the_ros_check(dists):
    wheel = zipfile.ZipFile(dists.wheel)
    guarded = 0
    for name in sorted(n for n in wheel.namelist() if n.endswith('.py')):
        tree = ast.parse(wheel.read(name).decode(), name)
        imported = {alias.name.split('.')[0] for node in ast.walk(tree) if isinstance(node, ast.Import)
                    for alias in node.names}
        imported |= {(node.module or '').split('.')[0] for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)}
        messages = {node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)  # generated by catkin
                    and (node.module or '').endswith(('.msg', '.srv')) and not node.module.startswith('rosbags.')}
        if imported & ROS_IMPORTS or messages:
            assert ROS_MODULES.match(name), f'{name} imports ROS ({sorted(imported & ROS_IMPORTS)} {sorted(messages)})'
        if not ROS_MODULES.match(name):
            continue
        for function in (n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name.startswith('main')):
            first = function.body[0]
            called = first.value.func.id if isinstance(first, ast.Expr) and isinstance(first.value, ast.Call) \
                and isinstance(first.value.func, ast.Name) else None
            assert called in ('require_ros', 'init_node_or_exit'), f'{name}: {function.name} does not check for ROS first'
            guarded += 1
    assert guarded >= 8  # the simulator, the gating, both strategies, recorder, viz, play_bag, open_rviz


def test_the_version_is_defined_once(dists):
    version = navigation_strategies.__version__
    assert dists.wheel.name == f'{DISTRIBUTION}-{version}-py3-none-any.whl'
    for manifest in SRC.glob('*/package.xml'):
        assert f'<version>{version}</version>' in manifest.read_text(), manifest


def test_the_extras_and_the_ranges_of_pyproject(dists):
    project = tomllib.loads((REPO / 'pyproject.toml').read_text())['project']
    assert project['name'] == DISTRIBUTION
    assert set(project['optional-dependencies']) == set(EXTRAS)
    for extra, module in EXTRAS.items():  # the module a missing-extra message names comes with that extra
        wanted = {'gymnasium': 'gymnasium', 'distributed': 'dask[distributed]', 'nbclient': 'nbclient'}[module]
        assert any(d.startswith(wanted) for d in project['optional-dependencies'][extra]), extra
    for requirement in project['dependencies'] + sum(project['optional-dependencies'].values(), []):
        assert '==' not in requirement and '>=' in requirement, requirement
    sdist = subprocess.run(['tar', 'tzf', str(dists.sdist)], capture_output=True, text=True, check=True).stdout
    assert f'{DISTRIBUTION}-{navigation_strategies.__version__}/pyproject.toml' in sdist
    assert '/tests/' not in sdist and '/bench/' not in sdist


# --------------------------------------------------------------------------- installed, without ROS


def test_the_venv_has_no_ros_and_imports_the_installed_packages(venv, tmp_path):
    assert venv.without_extras['rospy'].returncode != 0
    assert "No module named 'rospy'" in venv.without_extras['rospy'].stderr
    done = venv.run('python', '-c', 'import navstrat, navigation_strategies, navstrat_sim, sys; '
                    'print(navstrat.__file__, navstrat_sim.__file__, navstrat.__version__, sys.flags.no_site)',
                    cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    facade, simulator, version, _ = done.stdout.split()
    site = str(venv.root / 'lib')
    assert facade.startswith(site) and simulator.startswith(site), done.stdout
    assert version == navigation_strategies.__version__
    assert venv.run('navstrat', '--version', cwd=tmp_path).stdout == f'navstrat {version}\n'


def test_a_missing_extra_names_what_to_install(venv):
    done = venv.without_extras['scheduler']
    assert done.returncode == 2
    assert done.stderr.splitlines() == [f"navstrat experiment: error: a Dask scheduler (tcp://127.0.0.1:9) needs Dask: "
                                        f"pip install '{DISTRIBUTION}[dask]'"]
    for probe in ('make_env', 'envs'):
        done = venv.without_extras[probe]
        assert done.returncode == 1
        assert done.stderr.splitlines()[-1].endswith(f"gymnasium: pip install '{DISTRIBUTION}[gym]'"), done.stderr
    assert venv.without_extras['import'].stdout == 'False\n'  # `import navstrat` works without gymnasium


@pytest.mark.skipif(shutil.which('rosrun') is None, reason='needs the sourced catkin workspace (make test)')
def test_navstrat_experiment_writes_the_csvs_of_rosrun_experiment(venv, tmp_path):
    args = ['--trials', '4', '--seeds', '2', '--seed', '5', '--max-trial-duration', '120', '--quiet']
    ros = subprocess.run(['rosrun', 'navigation_strategies', 'experiment', *args, '--out', str(tmp_path / 'ros')],
                         capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert ros.returncode == 0, ros.stderr
    done = venv.run('navstrat', 'experiment', *args, '--out', tmp_path / 'pip', cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    names = sorted(p.name for p in (tmp_path / 'ros').iterdir())
    assert len(names) == 2 * 5 and names == sorted(p.name for p in (tmp_path / 'pip').iterdir())
    for name in names:
        assert (tmp_path / 'pip' / name).read_bytes() == (tmp_path / 'ros' / name).read_bytes(), name


def test_a_bag_of_navstrat_experiment_gives_the_runs_csvs_to_analyze_bag(venv, tmp_path):
    done = venv.run('navstrat', 'experiment', '--trials', '3', '--seed', '1', '--bag', '--quiet', '--out', 'run',
                    cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    (bag,) = (tmp_path / 'run').glob('*.bag')
    done = venv.run('navstrat', 'analyze-bag', bag, '--out', 'analysis', '--trajectories', '2', cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert 'run qlearning-s1: qlearning a_0.4_b_8.0_g_0.9 seed 1, 3 trial(s) of 3 planned' in done.stdout
    csvs = sorted(p.name for p in (tmp_path / 'analysis').glob('*.csv'))
    assert len(csvs) == 4  # Trials, Stats, Bumps, Q-values
    for name in csvs:
        assert (tmp_path / 'analysis' / name).read_bytes() == (tmp_path / 'run' / name).read_bytes(), name
    assert (tmp_path / 'analysis' / 'qlearning-s1_Trajectory_2_qlearning_a_0.4_b_8.0_g_0.9.png').stat().st_size > 1000


def test_both_envs_pass_gymnasiums_env_checker(venv, tmp_path):
    script = ('import gymnasium, navstrat\n'
              'from gymnasium.utils.env_checker import check_env\n'
              f'for env_id in ({GATING_ENV_ID!r}, {WHEELS_ENV_ID!r}):\n'
              '    env = gymnasium.make(env_id, max_trial_duration=20)\n'
              '    check_env(env.unwrapped)\n'
              '    env.close()\n'
              '    print(env_id, "ok")\n')
    done = venv.run('python', '-c', script, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines() == [f'{GATING_ENV_ID} ok', f'{WHEELS_ENV_ID} ok']


def _documented_help() -> dict[str, str]:
    """docs/cli.md's help block of each ``navstrat`` (sub)command."""
    text = (REPO / 'docs' / 'cli.md').read_text()
    return {m['name'].strip(): m['help'] for m in re.finditer(r'^## `(?P<name>navstrat[^`]*)`\n.*?```\n(?P<help>.*?)```',
                                                                text, re.MULTILINE | re.DOTALL)}


def _documented_bad_values() -> list[tuple[list[str], int, str]]:
    text = (REPO / 'docs' / 'cli.md').read_text()
    return [(m['command'].split()[1:], int(m['status']), m['line'])
            for m in re.finditer(r'^\| `(?P<command>navstrat[^`]*)` \| (?P<status>\d+) \| `(?P<line>.*)` \|$', text,
                                 re.MULTILINE)]


def test_every_subcommand_gives_its_documented_help_and_one_line_for_a_bad_value(venv, tmp_path):
    helps = _documented_help()
    assert len(helps) == 7  # navstrat and its six subcommands
    for name, expected in helps.items():
        done = venv.run(*name.split(), '--help', cwd=tmp_path)
        assert (done.returncode, done.stdout, done.stderr) == (0, expected, ''), name
    bad = _documented_bad_values()
    assert {argv[0] for argv, _, _ in bad} >= {name.split()[1] for name in helps if ' ' in name}
    for argv, status, line in bad:
        done = venv.run('navstrat', *argv, cwd=tmp_path)
        assert (done.returncode, done.stderr.splitlines()) == (status, [line]), argv
    alone = venv.run('navstrat', cwd=tmp_path)
    assert (alone.returncode, alone.stdout, alone.stderr) == (2, '', helps['navstrat'])
    assert list(tmp_path.iterdir()) == []  # nothing refused wrote anything


def test_the_ros_programs_say_they_need_ros_in_one_line(venv, tmp_path):
    shims = sorted(p for p in SRC.glob('*/scripts/*') if re.search(r'\.nodes\.|navstrat_sim\.node ', p.read_text()))
    assert len(shims) == 9
    for shim in shims:
        done = venv.run('python', shim, cwd=tmp_path)
        assert done.returncode == 2, (shim.name, done.stderr)
        # (the simulator's module loads pybullet, whose C code prints its build time on stderr first)
        (line,) = [line for line in done.stderr.splitlines() if not line.startswith('pybullet build time')]
        assert ': needs ROS 1 (' in line and 'Traceback' not in done.stdout, line


# The notebook's sizes for the suite, injected after its "parameters" cell as papermill does (-p NAME VALUE): every
# cell runs, on fewer and shorter trials (TRIALS more than 10: only then do the tables give the first and the last
# 10); the tutorial's sizes run in bench/bench_pip.py.
QUICK_NOTEBOOK = {'TRIALS': 12, 'SWEEP_SEEDS': 1, 'SWEEP_TRIALS': 5, 'SWEEP_MAX_TRIAL_DURATION': 30.0}


@pytest.mark.timeout(3600)
def test_the_notebook_runs_top_to_bottom_without_an_error(venv, tmp_path):
    notebook = REPO / 'examples' / 'practical.ipynb'
    script = ('import sys, nbformat\n'
              'from nbclient import NotebookClient\n'
              'nb = nbformat.read(sys.argv[1], as_version=4)\n'
              "at = next(i for i, c in enumerate(nb.cells) if 'parameters' in c.metadata.get('tags', []))\n"
              "injected = nbformat.v4.new_code_cell(sys.argv[2], metadata={'tags': ['injected-parameters']})\n"
              'nb.cells.insert(at + 1, injected)\n'
              "NotebookClient(nb, timeout=1800, kernel_name='python3').execute()\n"
              "nbformat.write(nb, 'executed.ipynb')\n")
    parameters = '\n'.join(f'{name} = {value!r}' for name, value in QUICK_NOTEBOOK.items())
    # ~40 s on an idle 2-core machine with 20 trials and the sweep's trials up to 300 s; the bounds are for a shared one
    done = venv.run('python', '-c', script, notebook, parameters, cwd=tmp_path, timeout=3000)
    assert done.returncode == 0, done.stderr[-3000:]
    import nbformat  # noqa: PLC0415

    executed = nbformat.read(tmp_path / 'executed.ipynb', as_version=4)
    code = [c for c in executed.cells if c.cell_type == 'code']
    assert len(code) == len([c for c in nbformat.read(notebook, as_version=4).cells if c.cell_type == 'code']) + 1
    assert all(c.execution_count is not None for c in code)  # every cell ran, the injected one too
    outputs = [o for c in code for o in c.outputs]
    assert not [o for o in outputs if o.output_type == 'error']
    assert sum(o.output_type == 'display_data' and 'image/png' in o.get('data', {}) for o in outputs) >= 4
    assert sum('image/gif' in o.get('data', {}) for o in outputs) == 1  # the animation
    trials = QUICK_NOTEBOOK['TRIALS']
    assert (tmp_path / 'practical-results' / f'qlearning-s0_Q-values_nbTrials_{trials}_a_0.4_b_8.0_g_0.9.csv').exists()
    runs = tmp_path / 'practical-results' / 'sweep' / 'runs'
    sweep_runs = runs.glob(f'qlearning-s*-n{QUICK_NOTEBOOK["SWEEP_TRIALS"]}-*')
    # 3 parameters at 2 values, one of each the default: 4 combinations (the default one run once) per seed
    assert len(list(sweep_runs)) == 4 * QUICK_NOTEBOOK['SWEEP_SEEDS']


def test_the_notebook_is_stored_without_outputs():
    import nbformat  # noqa: PLC0415

    notebook = nbformat.read(REPO / 'examples' / 'practical.ipynb', as_version=4)
    nbformat.validate(notebook)
    code = [c for c in notebook.cells if c.cell_type == 'code']
    assert len(code) >= 9
    assert all(c.outputs == [] and c.execution_count is None for c in code)
    # one "parameters" cell (papermill's tag), and it assigns every name the quick run overrides
    (parameters,) = [c for c in code if 'parameters' in c.metadata.get('tags', [])]
    assigned = {target.id for statement in ast.parse(parameters.source).body if isinstance(statement, ast.Assign)
                for target in statement.targets}
    assert set(QUICK_NOTEBOOK) <= assigned
