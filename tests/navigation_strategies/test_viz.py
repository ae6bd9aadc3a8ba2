"""Integration: the viz node on a live graph and on a replayed bag; RViz and pybullet's window under Xvfb.

Real roslaunch processes on free ports, a real X server (Xvfb) on a free display; every process is ended.
"""

from __future__ import annotations

import json
import os
import re
import select
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from navstrat_sim.world import load_world
from navigation_strategies.analysis import scene
from navigation_strategies.core.contract import GUIDANCE
from navigation_strategies.core.records import RunInfo

from .run_bags import trial_records, write_run_bag

pytestmark = pytest.mark.ros

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
RVIZ_CONFIG = REPO / 'catkin_ws/src/navigation_strategies/config/navstrat.rviz'
HEADLESS_LINE = 'rviz: no display ($DISPLAY is not set): not opening RViz; the run goes on headless'


def probe(launch, python, seconds: float, until: str | None = None) -> dict:
    """Runs viz_probe.py against the launch's master; what the viz node published."""
    args = [python, str(HERE / 'viz_probe.py'), str(seconds)] + (['--until', until] if until else [])
    done = launch.run(*args, timeout=seconds + 60)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def trail_was_cleared(lengths: list[int]) -> bool:
    """A long trail, then a deletion or a much shorter trail: cleared at a teleport."""
    longest = 0
    for n in lengths:
        if longest >= 10 and (n == -1 or n < longest / 3):
            return True
        longest = max(longest, n)
    return False


def test_live_run_publishes_the_view_and_rviz_without_a_display_goes_on_headless(roslaunch, tmp_path, python,
                                                                                 monkeypatch):
    monkeypatch.delenv('DISPLAY', raising=False)
    launch = roslaunch('navigation_strategies', 'randomPersist.launch', 'rviz:=true', 'record:=false', 'nb_trials:=2',
                       'max_trial_duration:=8', 'real_time_factor:=2', f'output_dir:={tmp_path}/r')
    seen = probe(launch, python, 60, until='run finished')
    assert launch.wait(60) == 0, launch.log()  # the run went on and ended by itself
    log = launch.log()
    assert log.count(HEADLESS_LINE) == 1 and 'Traceback' not in log
    world = load_world()
    assert seen['field']['namespaces'] == ['floor', 'goal', 'start', 'walls']
    assert len(seen['field']['walls']) == len(world.walls)
    assert seen['field']['goal'] == [[*world.goal, 2 * world.goal_radius]]
    assert seen['frames'] == ['odom']
    assert len(seen['robot']) > 20
    assert trail_was_cleared(seen['trail']), seen['trail']
    statuses = seen['status']
    assert any(s.startswith('trial 1/2   t ') for s in statuses)
    assert any(s.startswith('trial 2/2   t ') and 'last: trial 1 timed out in 8.0 s' in s for s in statuses)
    assert statuses[-1].startswith('run finished: 2 trials')
    assert len(statuses) > 10  # the trial time moves on
    # the robot takes the colour of the strategy the gating chose: orange or blue
    colours = {tuple(round(c, 2) for c in r[2:]) for r in seen['robot']}
    assert colours & {(1.0, 0.5, 0.05), (0.12, 0.47, 0.71)}, colours


def test_a_replayed_bag_drives_the_view_and_a_missing_world_falls_back_with_a_warning(roslaunch, tmp_path, python,
                                                                                     monkeypatch):
    monkeypatch.delenv('DISPLAY', raising=False)
    bag = tmp_path / 'run.bag'
    info = RunInfo('replayed', 'qlearning', nb_trials=3, world=str(tmp_path / 'gone.yaml'))
    write_run_bag(bag, info, trial_records([4.0, 4.0, 3.0], [1, 2, 0], timed_out={1}))
    launch = roslaunch('navigation_strategies', 'view.launch', f'bag:={bag}', 'rate:=2')
    seen = probe(launch, python, 60, until='run finished')
    log = launch.log()
    assert 'play_bag: replaying' in log and 'Traceback' not in log
    assert launch.wait_for(r"viz: the run's world cannot be read \(.*gone\.yaml.*\); drawing the default world "
                            r'entonnoir\.yaml', 5), log
    assert len(seen['field']['walls']) == len(load_world().walls)
    assert trail_was_cleared(seen['trail']), seen['trail']
    statuses = seen['status']
    assert any(s.startswith('trial 2/3') and 'last: trial 1 timed out in 4.0 s, 1 bumps' in s for s in statuses)
    assert any('state 0000' in s or 'state 1110' in s for s in statuses)  # the choices' states and Q-values
    assert statuses[-1].startswith('run finished: 3 trials')
    assert HEADLESS_LINE in log


def test_view_of_a_missing_bag_is_a_clear_error(roslaunch, tmp_path, monkeypatch):
    monkeypatch.delenv('DISPLAY', raising=False)
    launch = roslaunch('navigation_strategies', 'view.launch', f'bag:={tmp_path}/missing.bag')
    assert launch.wait(60) is not None, 'view.launch did not end'
    log = launch.log()
    assert f'play_bag: error: no such bag file: {tmp_path}/missing.bag' in log
    assert 'Traceback' not in log


# --------------------------------------------------------------------------- under Xvfb


@pytest.fixture
def xvfb(monkeypatch):
    """A virtual X display (Xvfb) as $DISPLAY, ended at teardown. Xvfb picks a free display number itself and
    writes it on a pipe (-displayfd): two suites or xdist workers starting one at once cannot pick the same."""
    read_end, write_end = os.pipe()
    server = subprocess.Popen(['Xvfb', '-displayfd', str(write_end), '-screen', '0', '1280x1024x24', '-nolisten',
                               'tcp'], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
                              pass_fds=(write_end,))
    os.close(write_end)
    try:
        with os.fdopen(read_end) as numbers:  # one line once the display is ready; EOF if Xvfb ended first
            number = numbers.readline().strip() if select.select([numbers], [], [], 60)[0] else ''
        if not number.isdigit():
            pytest.fail(f'Xvfb did not start (exit status {server.poll()})')
        monkeypatch.setenv('DISPLAY', f':{number}')
        yield f':{number}'
    finally:
        server.terminate()
        try:
            server.wait(timeout=10)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()


def screenshot(display: str, path: Path) -> np.ndarray:
    from PIL import Image

    subprocess.run(['import', '-display', display, '-window', 'root', str(path)], check=True, timeout=60)
    return np.asarray(Image.open(path).convert('RGB'), dtype=int)


def keep_screenshot(path: Path) -> None:
    """With NAVSTRAT_SCREENSHOTS=DIR, the test's screenshots are copied there (to look at them)."""
    if os.environ.get('NAVSTRAT_SCREENSHOTS'):
        shutil.copy(path, Path(os.environ['NAVSTRAT_SCREENSHOTS']) / path.name)


def windows(display: str) -> str:
    return subprocess.run(['xwininfo', '-display', display, '-root', '-tree'], capture_output=True, text=True,
                          timeout=30).stdout


def rgb(colour: scene.Colour) -> tuple[int, int, int]:
    """A view's colour as the screenshot's 8-bit RGB."""
    return tuple(round(255 * c) for c in colour[:3])


def near(image: np.ndarray, rgb: tuple[int, int, int], tolerance: int = 4) -> int:
    return int((np.abs(image - np.array(rgb)).max(axis=2) <= tolerance).sum())


def wall_area() -> float:
    """The default world's walls' area (shoelace on each outline), world units squared."""
    def area(outline):
        return abs(sum(x1 * y2 - x2 * y1 for (x1, y1), (x2, y2) in zip(outline, outline[1:] + outline[:1]))) / 2

    return sum(area(tuple(w.outline())) for w in load_world().walls)


def wait_for_pixels(display: str, path: Path, rgb: tuple[int, int, int], count: int, timeout: float) -> np.ndarray:
    deadline = time.monotonic() + timeout
    while True:
        image = screenshot(display, path)
        if near(image, rgb) >= count or time.monotonic() > deadline:
            return image
        time.sleep(1.0)


def test_rviz_shows_the_field_during_a_run_and_the_gating_logs_its_progress(roslaunch, tmp_path, xvfb):
    launch = roslaunch('navigation_strategies', 'qlearning.launch', 'rviz:=true', 'record:=false', 'nb_trials:=1',
                       'max_trial_duration:=45', 'real_time_factor:=4', f'output_dir:={tmp_path}/r')
    scale = float(re.search(r'\n\s+Scale: ([0-9.]+)', RVIZ_CONFIG.read_text())[1])  # pixels per world unit
    expected_walls = wall_area() * scale ** 2
    wall_grey = rgb(scene.WALL_COLOUR)  # lit from straight above
    image = wait_for_pixels(xvfb, tmp_path / 'rviz.png', wall_grey, int(0.6 * expected_walls), timeout=90)
    keep_screenshot(tmp_path / 'rviz.png')
    assert 'RViz' in windows(xvfb), launch.log()
    walls = near(image, wall_grey)
    assert 0.6 * expected_walls < walls < 1.4 * expected_walls, (walls, expected_walls)
    floor = near(image, rgb(scene.FLOOR_COLOUR), tolerance=1)  # (Qt's panels are 239)
    field = (600 * scale) ** 2
    assert 0.6 * field < floor < 1.1 * field, (floor, field)
    assert HEADLESS_LINE not in launch.log()
    # inside a 45 s trial: a progress line at 30 s of sim time
    assert launch.wait_for(r'strategy_gating: trial 1/1: 30 s, \d+ bumps, (wall follower|guidance)', 60), launch.log()


def test_the_pybullet_window_shows_the_field_goal_and_a_coloured_trail(roslaunch, tmp_path, xvfb):
    launch = roslaunch('navigation_strategies', 'guidance.launch', 'gui:=true', 'record:=false', 'nb_trials:=1',
                       'max_trial_duration:=60', 'real_time_factor:=2', f'output_dir:={tmp_path}/r')
    guidance_blue = rgb(scene.strategy_colour(GUIDANCE))  # the trail, coloured through the viz node
    image = wait_for_pixels(xvfb, tmp_path / 'pybullet.png', guidance_blue, 50, timeout=90)
    keep_screenshot(tmp_path / 'pybullet.png')
    assert 'Bullet Physics' in windows(xvfb), launch.log()
    floor = near(image, (216, 216, 216))  # the floor, lit from above
    assert floor > 0.25 * image.shape[0] * image.shape[1]  # the camera frames the field: it fills the window
    grey = (np.abs(image - image[..., :1]).max(axis=2) <= 2) & (image[..., 0] >= 40) & (image[..., 0] <= 100)
    assert grey.sum() > 0.5 * wall_area()  # the walls
    gold = (image[..., 0] > 200) & (image[..., 1] > 170) & (image[..., 2] < 150)
    assert gold.sum() > 500  # the goal disc
    assert near(image, guidance_blue, 30) >= 50
    assert 'Traceback' not in launch.log()
