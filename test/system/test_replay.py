# SPDX-License-Identifier: Apache-2.0
"""Replaying a recorded dive: timing, /clock, and a controller run against the recording."""

from __future__ import annotations

import json
import math
import random
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
from mcap.reader import make_reader
from rclpy.parameter import Parameter

from vbs_ros.bag.analysis import read_mission
from vbs_ros.bag.damage import BagDamaged
from vbs_ros.bag.replay import replay_items
from vbs_ros.config import VbsConfig, load_config
from vbs_ros.errors import BagError, ConfigError
from vbs_ros.harness.system import VbsSystem
from vbs_ros.nodes.controller_node import ControllerNode
from vbs_ros.nodes.replay_node import ReplayNode
from vbs_ros.nodes.runner import make_executor, spin_until
from vbs_ros.nodes.topics import SUBSCRIPTIONS, subscribe

pytestmark = pytest.mark.ros  # real DDS: needs rclpy and the built interfaces


@pytest.fixture(scope='module')
def short_dive(tmp_path_factory):
    """A 30 m dive with a 20 s hover, recorded (about 3 s through the nodes)."""
    config = load_config(None, ['mission.target_depth_m=30', 'mission.hover_duration_s=20'])
    bag = tmp_path_factory.mktemp('replay') / 'dive'
    # Uncompressed chunks: the damage tests overwrite bytes inside a chunk and read around
    # them (a damaged compressed chunk is lost whole; docs/bags.md).
    with VbsSystem(config, bag=bag, compression='none', log_level='warn') as system:
        run = system.fly()
    return config, run


def test_schedule_keeps_the_recorded_timing_and_regenerates_the_clock(short_dive):
    _, run = short_dive
    items = list(replay_items(run.bag, rate=2.0, topics=['/vbs/depth']))
    depths = [i for i in items if i.topic == '/vbs/depth']
    clocks = [i for i in items if i.topic == '/clock']
    assert len(depths) == run.messages_published['/vbs/depth']
    assert len(clocks) == len(depths)  # one regenerated /clock per recorded instant
    step = run.trajectory['t_s'][1] - run.trajectory['t_s'][0]
    assert depths[10].due_s - depths[0].due_s == pytest.approx(10 * step / 2.0, abs=1e-9)
    with pytest.raises(BagError, match=r'no topic /nope in the bag'):
        list(replay_items(run.bag, topics=['/nope']))
    for rate in (-1, 1e-300, math.nan, 1e9):
        with pytest.raises(ConfigError, match=rf'rate {rate!r}: give 0 \(as fast as possible\)'):
            list(replay_items(run.bag, rate=rate))


@pytest.fixture(scope='module', params=['ideal', 'realistic'])
def dive_of_each_sensor_model(request, tmp_path_factory):
    """The short dive, and the same on the other sensor model (about 3 s more)."""
    model = request.param
    if VbsConfig().sensors.model == model:
        return request.getfixturevalue('short_dive')
    config = load_config(None, ['mission.target_depth_m=30', 'mission.hover_duration_s=20',
                                f'sensors.model={model}'])
    bag = tmp_path_factory.mktemp(f'replay_{model}') / 'dive'
    with VbsSystem(config, bag=bag, log_level='warn') as system:
        return config, system.fly()


def test_a_controller_run_against_the_recording_gives_the_recorded_demands(
        dive_of_each_sensor_model, ros_context):
    config, run = dive_of_each_sensor_model
    executor = make_executor(ros_context)
    replay = ReplayNode(context=ros_context, parameter_overrides=[
        Parameter('bag_path', value=str(run.bag)), Parameter('rate', value=0.0),
        # What the controller takes: the state or the estimate (the other one it ignores).
        Parameter('topics', value=list(SUBSCRIPTIONS['controller_node']))])
    controller = ControllerNode(context=ros_context, parameter_overrides=[
        Parameter('use_sim_time', value=True),
        Parameter('sensors.model', value=config.sensors.model)])
    listener = rclpy.create_node('demand_listener', context=ros_context)
    demands = {}
    subscribe(listener, '/vbs/pump_demand',
              lambda msg: demands.__setitem__(msg.step, tuple(msg.demand_rpm)))
    for node in (replay, controller, listener):
        executor.add_node(node)
    try:
        assert spin_until(executor, lambda: all(
            n >= 1 for n in replay.subscription_counts().values()) and
            listener.count_publishers('/vbs/pump_demand') >= 1, timeout_s=10.0)
        replay.start()
        steps = len(run.trajectory['t_s'])
        assert spin_until(executor, lambda: replay.finished.is_set() and len(demands) >= steps,
                          timeout_s=60.0)
    finally:
        executor.shutdown()
        for node in (replay, controller, listener):
            node.destroy_node()
    assert replay.error is None
    recorded = np.column_stack([run.trajectory['demand1_rpm'], run.trajectory['demand2_rpm']])
    replayed = np.array([demands[k] for k in range(steps)])
    assert np.array_equal(replayed, recorded)


def test_vbs_replay_and_analyze_refuse_what_is_not_a_bag(tmp_path):
    (tmp_path / 'notes.txt').write_text('not a bag')
    for command in (['replay', str(tmp_path / 'missing')], ['analyze', str(tmp_path / 'missing')],
                    ['analyze', str(tmp_path / 'notes.txt')]):
        result = subprocess.run([sys.executable, '-m', 'vbs_ros', *command],
                                capture_output=True, text=True)
        assert result.returncode == 2, result.stderr
        assert 'Traceback' not in result.stderr
        assert result.stderr.count('\n') == 1
    result = subprocess.run([sys.executable, '-m', 'vbs_ros', 'analyze', str(tmp_path / 'x')],
                            capture_output=True, text=True)
    assert result.stderr == f'vbs analyze: error: {tmp_path / "x"}: no such bag\n'


@pytest.mark.parametrize('fraction', [0.33, 0.5, 0.77])
def test_a_truncated_bag_is_refused_or_read_as_it_stands(short_dive, tmp_path, fraction):
    _, run = short_dive
    broken = tmp_path / run.bag.name  # the same bag, its file cut somewhere
    broken.mkdir()
    data = (run.bag / f'{run.bag.name}.mcap').read_bytes()
    (broken / f'{run.bag.name}.mcap').write_bytes(data[: int(len(data) * fraction)])
    (broken / 'metadata.yaml').write_text((run.bag / 'metadata.yaml').read_text())
    before = snapshot(broken)
    with pytest.raises(BagDamaged, match=r'damaged: \d+ messages missing'):
        read_mission(broken)
    # What is complete in it is read, in memory: the file stays as it is.
    mission = read_mission(broken, allow_damaged=True)
    assert snapshot(broken) == before
    assert 0 < len(mission.trajectory['t_s']) < len(run.trajectory['t_s'])
    assert np.array_equal(mission.trajectory['z_m'],
                          run.trajectory['z_m'][:len(mission.trajectory['z_m'])])
    recorded = sum(run.messages_recorded.values())
    assert mission.damage.messages_missing == recorded - sum(mission.messages.values())
    assert mission.damage.counts_known  # the closed bag's metadata.yaml has the counts


def snapshot(folder: Path) -> dict[str, tuple[bytes, int]]:
    """Every file of a folder, its bytes and mtime; and the folder's own mtime."""
    files = {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in sorted(folder.iterdir())}
    return {**files, '.': (b'', folder.stat().st_mtime_ns)}


def vbs(*args: str | Path, timeout: float = 120.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, '-m', 'vbs_ros', *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)


#: Bytes of noise a damaged copy gets: with realistic sensors a step records about 23
#: messages, and 4 kB lost once only 21, none of them a state.
NOISE_BYTES = 16384


def overwritten_copy(bag: Path, target: Path, fraction: float, *, footer: bool) -> Path:
    """The bag with :data:`NOISE_BYTES` of noise in the messages from ``fraction`` of its file on.

    The noise goes into the first chunk that has that much of messages after that point
    (between chunks are only their indexes). The footer is cut off if not ``footer``.
    """
    shutil.copytree(bag, target)
    file = target / f'{bag.name}.mcap'
    data = bytearray(file.read_bytes())
    with file.open('rb') as stream:
        chunks = make_reader(stream).get_summary().chunk_indexes
    point = int(len(data) * fraction)
    at = min(max(point, c.chunk_start_offset + 100) for c in chunks
             if c.chunk_start_offset + c.chunk_length - NOISE_BYTES
             > max(point, c.chunk_start_offset))
    data[at:at + NOISE_BYTES] = random.Random(7).randbytes(NOISE_BYTES)
    file.write_bytes(bytes(data if footer else data[:-40]))
    return target


def test_analyze_and_replay_report_a_damaged_dive_and_change_nothing(short_dive, tmp_path):
    _, run = short_dive
    bag = overwritten_copy(run.bag, tmp_path / 'damaged', 0.5, footer=True)
    before = snapshot(bag)
    refused = vbs('analyze', bag)
    assert refused.returncode == 3, refused.stderr
    assert refused.stdout == ''
    # Where the noise falls decides whether one step or a run of them is lost.
    assert re.fullmatch(r'vbs analyze: damaged: .*: \d+ messages missing; \d+ lockstep steps? '
                        r'missing \(\d+(\.\.\d+)?\); 1 damaged region \(unreadable records t '
                        r'[\d.]+\.\.[\d.]+ s\); --allow-damaged analyses what is there; '
                        r'--repair DIR writes a repaired copy\n', refused.stderr)
    allowed = vbs('analyze', bag, '--allow-damaged', '--json')
    assert allowed.returncode == 0, allowed.stderr
    result = json.loads(allowed.stdout)
    damage = result['damage']
    assert damage['damaged'] and damage['closed'] and not damage['messages_missing_is_lower_bound']
    recorded = sum(run.messages_recorded.values())
    assert damage['messages_missing'] == recorded - sum(result['messages'].values()) > 0
    # One state per step: the states missing are the steps missing.
    assert damage['steps_missing'] == damage['missing_by_topic']['/vbs/state'] > 0
    (region,) = damage['regions']
    first, last = damage['step_gaps'][0]
    step_s = run.trajectory['t_s'][1] - run.trajectory['t_s'][0]
    assert region['t_start_s'] <= first * step_s + 1e-9 and last * step_s <= region['t_end_s']
    replay = vbs('replay', bag, '--rate', '0', '--wait-s', '0')
    assert replay.returncode == 3 and replay.stdout == '', replay.stderr
    assert replay.stderr.startswith('vbs replay: damaged: ')
    allowed = vbs('replay', bag, '--rate', '0', '--wait-s', '0', '--allow-damaged', '--json',
                  '--topics', '/vbs/state')
    assert allowed.returncode == 0, allowed.stderr
    replayed = json.loads(allowed.stdout)
    assert replayed['published']['/vbs/state'] == result['messages']['/vbs/state']
    assert replayed['damage']['steps_missing'] == damage['steps_missing']
    assert snapshot(bag) == before


def test_analyze_reads_past_the_damage_and_repairs_into_a_copy(short_dive, tmp_path):
    _, run = short_dive
    bag = overwritten_copy(run.bag, tmp_path / 'damaged', 0.1, footer=False)
    before = snapshot(bag)
    repaired = tmp_path / 'repaired'
    result = vbs('analyze', bag, '--repair', repaired, '--allow-damaged', '--json')
    assert result.returncode == 0, result.stderr
    analysis = json.loads(result.stdout)
    assert snapshot(bag) == before  # the file keeps its size, its bytes and its mtime
    # Every step after the damaged 4 kB is there: the mission reads to its end.
    assert analysis['completed'] and analysis['final_depth_m'] == pytest.approx(
        run.summary['final_depth_m'])
    assert 0 < analysis['damage']['steps_missing'] < 20
    assert analysis['repaired']['messages'] == analysis['messages']
    # The copy is closed and consistent; the steps it lacks still show.
    copy = vbs('analyze', repaired, '--json')
    assert copy.returncode == 3
    assert json.loads(copy.stdout)['bags'][0]['damage']['steps_missing'] == \
        analysis['damage']['steps_missing']


def test_bad_command_lines_are_refused_with_one_line_before_any_work(short_dive, tmp_path):
    _, run = short_dive
    (tmp_path / 'file').write_text('')
    cases = [
        (['replay', run.bag, '--rate', '1e-300'], 'rate 1e-300: give 0'),
        (['replay', run.bag, '--rate', 'nan'], 'rate nan: give 0'),
        (['replay', run.bag, '--wait-s', 'nan'], 'wait nan s: give 0 to 600 s'),
        (['replay', run.bag, '--wait-s', '-1'], 'wait -1.0 s: give 0 to 600 s'),
        (['analyze', run.bag, '--out', tmp_path / 'file'], 'is a file; give a folder'),
        (['analyze', run.bag, '--out', '/proc/vbs'], 'on a pseudo file system'),
        (['analyze', run.bag, '--out', run.bag / 'figures'], 'inside the bag'),
        (['analyze', run.bag, '--repair', tmp_path], 'exists already; give a new folder'),
        (['analyze', run.bag, run.bag, '--repair', tmp_path / 'new'], 'takes one bag'),
    ]
    before = snapshot(run.bag)
    for args, reason in cases:
        started = time.monotonic()
        result = vbs(*args)
        assert result.returncode == 2, (args, result.stderr)
        assert result.stderr.count('\n') == 1 and reason in result.stderr, result.stderr
        assert 'Traceback' not in result.stderr
        assert time.monotonic() - started < 30.0  # refused before any bag is read
    assert snapshot(run.bag) == before


def test_analyze_refuses_a_bag_being_recorded_and_the_recording_keeps_every_message(tmp_path):
    bag = tmp_path / 'live'
    mission = subprocess.Popen(
        [sys.executable, '-m', 'vbs_ros', 'mission', '--bag', str(bag), '--json',
         '--set', 'mission.target_depth_m=100', '--set', 'mission.hover_duration_s=300'],
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        deadline = time.monotonic() + 120.0
        while time.monotonic() < deadline and mission.poll() is None and not (
                (bag / f'{bag.name}.mcap').exists()
                and (bag / f'{bag.name}.mcap').stat().st_size > 1_000_000):
            time.sleep(0.2)
        assert mission.poll() is None, 'the mission ended before it could be analysed'
        refused = vbs('analyze', bag)
        assert refused.returncode == 2
        assert re.fullmatch(rf'vbs analyze: error: {re.escape(str(bag))}: being recorded '
                            rf'\(process \d+ holds {re.escape(str(bag))}/writer\.lock\); read '
                            r'it when the recording has ended\n', refused.stderr)
        assert mission.poll() is None
        out, _ = mission.communicate(timeout=300)
    finally:
        if mission.poll() is None:
            mission.kill()
    assert mission.returncode == 0
    recorded = json.loads(out)['messages_recorded']
    with (bag / f'{bag.name}.mcap').open('rb') as stream:  # counted by the mcap package
        summary = make_reader(stream).get_summary()
    held = {summary.channels[c].topic: n
            for c, n in summary.statistics.channel_message_counts.items()}
    assert held == recorded


def test_replay_node_refuses_a_damaged_bag_unless_allowed(short_dive, tmp_path, ros_context):
    _, run = short_dive
    bag = overwritten_copy(run.bag, tmp_path / 'damaged', 0.5, footer=True)
    before = snapshot(bag)
    with pytest.raises(BagDamaged, match=r'damaged: \d+ messages missing'):
        ReplayNode(context=ros_context, parameter_overrides=[
            Parameter('bag_path', value=str(bag))])
    with pytest.raises(ConfigError, match='rate 1e-09'):
        ReplayNode(context=ros_context, parameter_overrides=[
            Parameter('bag_path', value=str(run.bag)), Parameter('rate', value=1e-9)])
    executor = make_executor(ros_context)
    replay = ReplayNode(context=ros_context, parameter_overrides=[
        Parameter('bag_path', value=str(bag)), Parameter('rate', value=0.0),
        Parameter('topics', value=['/vbs/state']), Parameter('allow_damaged', value=True)])
    executor.add_node(replay)
    try:
        replay.start()
        assert spin_until(executor, replay.finished.is_set, timeout_s=60.0)
    finally:
        executor.shutdown()
        replay.destroy_node()
    assert replay.error is None
    missing = read_mission(bag, allow_damaged=True).damage.missing['/vbs/state']
    assert replay.published['/vbs/state'] == run.messages_recorded['/vbs/state'] - missing
    assert snapshot(bag) == before
