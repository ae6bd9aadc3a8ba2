"""docs/ matches the code: every topic, service, frame, message field, node parameter, output file, CLI flag and
timing constant the code names is documented; docs/cli.md is generated from the tools' --help; no page is left out
of the index; nothing users read points at notes they do not have."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / 'docs'
SRC = ROOT / 'catkin_ws' / 'src'


def doc(name: str) -> str:
    return (DOCS / name).read_text()


def test_every_topic_service_and_frame_of_the_contracts_is_in_topics_md():
    import navigation_strategies.core.contract as core
    import navstrat_sim.contract as sim

    text = doc('topics.md')
    names = [getattr(sim, n) for n in dir(sim) if n.endswith(('_TOPIC', '_SERVICE', '_FRAME'))]
    names += [getattr(core, n) for n in dir(core) if n.endswith('_TOPIC')] + list(core.CHANNEL_TOPICS)
    names += [sim.NODE_NAME, core.GATING_NODE, *core.GATING_TYPES, *core.PINNED_STATES]
    assert len(names) > 15
    missing = [n for n in names if f'`{n}`' not in text and f'`/{n}`' not in text]
    assert not missing, f'docs/topics.md lacks {missing}'


def test_every_message_and_service_field_is_in_topics_md():
    text = doc('topics.md')
    files = [*SRC.glob('*/msg/*.msg'), *SRC.glob('*/srv/*.srv')]
    assert len(files) >= 7
    missing = []
    for path in files:
        assert path.stem in text, path.stem
        for line in path.read_text().splitlines():
            line = line.split('#')[0].strip()
            if line and line != '---':
                kind, name = line.split()[:2]
                if not re.search(rf'^{re.escape(kind)}\s+{re.escape(name)}\b', text, re.MULTILINE):
                    missing.append(f'{path.name}: {kind} {name}')
    assert not missing, f'docs/topics.md lacks {missing}'


def test_every_private_parameter_a_node_reads_is_in_topics_md():
    from navigation_strategies.nodes.conversions import RUN_PARAMS

    text = doc('topics.md')
    sources = [SRC / 'navstrat_sim' / 'src' / 'navstrat_sim' / 'node.py',
               *(SRC / 'navigation_strategies' / 'src' / 'navigation_strategies' / 'nodes').glob('*.py')]
    params = {m for path in sources for m in re.findall(r"""param\(\s*f?['"]~(\w+)""", path.read_text())}
    params |= {m for path in sources for m in re.findall(r"""set_param\(\s*['"]~(\w+)""", path.read_text())}
    params |= set(RUN_PARAMS)
    assert len(params) > 20
    missing = sorted(p for p in params if f'`~{p}`' not in text)
    assert not missing, f'docs/topics.md lacks the params {missing}'


def test_every_output_file_and_header_is_in_outputs_md():
    from navigation_strategies.io.results_csv import TRIAL_DETAILS_HEADER
    from navigation_strategies.io import results_csv as results

    text = doc('outputs.md')
    for header in (results.TRIALS_HEADER, results.STATS_HEADER, results.BUMPS_HEADER, results.Q_VALUES_HEADER,
                   TRIAL_DETAILS_HEADER):
        assert f'`{",".join(header)}`' in text, header
    for pattern in ('<id>_Trials_<gating>_<p>.csv', '<id>_Stats_<gating>_<p>.csv', '<id>_Bumps_<gating>_<p>.csv',
                    '<id>_Q-values_nbTrials_<N>_<p>.csv', '<id>_TrialDetails_<gating>_<p>.csv', '<id>_<gating>.bag',
                    'sweep.csv', 'summary.csv', 'summary.md', 'boxplots.png', 'study/REPORT.md'):
        assert f'`{pattern}`' in text, pattern


def test_the_timing_constants_are_in_timing_md():
    from navigation_strategies.core.contract import TIMING_MODELS
    from navigation_strategies.engine.run import CONTACT_EPISODE_TICKS
    from navigation_strategies.engine.timing import P_LATE, P_OLD

    text = doc('timing.md')
    assert f'`P_LATE` = {P_LATE:g}' in text and f'`P_OLD` = {P_OLD:g}' in text
    assert f'{CONTACT_EPISODE_TICKS} or more consecutive ticks' in text
    for model in TIMING_MODELS:
        assert f'`{model}`' in text


def test_cli_md_is_generated_from_the_tools_help():
    result = subprocess.run([sys.executable, str(ROOT / 'tools' / 'generate_docs.py'), '--check'],
                            capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stderr


def test_every_name_of_import_navstrat_is_in_python_md():
    import navstrat

    text = doc('python.md')
    missing = [name for name in navstrat.__all__ if f'`{name}' not in text]
    assert not missing, f'docs/python.md lacks {missing}'
    assert all(hasattr(navstrat, name) for name in navstrat.__all__ if name != 'TutorialQLearning')


def test_every_page_of_docs_is_in_its_index_and_every_link_resolves():
    index = doc('README.md')
    pages = sorted(p.name for p in DOCS.glob('*.md') if p.name != 'README.md')
    assert {'topics.md', 'outputs.md', 'cli.md', 'timing.md'} <= set(pages)
    for page in pages:
        assert f']({page})' in index, f'docs/README.md does not link {page}'
    for target in re.findall(r'\]\(([^)#]+)\)', index):
        assert (DOCS / target).exists(), target


def _user_visible_files():
    for folder in ('catkin_ws/src', 'docs', 'bench', 'tests', 'tools', 'study', 'examples'):
        for path in (ROOT / folder).rglob('*'):
            if path.is_file() and path.suffix in {'.py', '.md', '.msg', '.srv', '.launch', '.xml', '.yaml', '.ipynb',
                                                  ''} \
                    and path != Path(__file__):
                yield path
    yield ROOT / 'README.md'
    yield ROOT / 'Makefile'
    yield ROOT / 'pyproject.toml'


@pytest.mark.parametrize('needle', ['DESIGN.md', '../shared', 'DESIGN section'])
def test_nothing_points_at_notes_users_do_not_have(needle):
    hits = [str(p.relative_to(ROOT)) for p in _user_visible_files() if needle in p.read_text(errors='replace')]
    assert not hits, f'{needle!r} in {hits}'
