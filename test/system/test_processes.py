# SPDX-License-Identifier: Apache-2.0
"""The system as separate processes (`vbs up --processes`) and a client of its contract."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import rclpy

from vbs_ros.nodes.topics import TOPICS

pytestmark = pytest.mark.ros  # real DDS: needs rclpy and the built interfaces

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
NODES = ('sim_node', 'controller_node', 'pump_driver_node', 'supervisor_node')


def test_a_plain_client_starts_a_dive_on_a_multi_process_system():
    up = subprocess.Popen([sys.executable, '-m', 'vbs_ros', 'up', '--processes', '--config',
                           str(ROOT / 'config' / 'de1.yaml'),
                           # Not 40: five processes on two cores with realistic sensors
                           # may stall there (docs/sensors.md section 6).
                           '--set', 'sim.real_time_factor=10'],
                          stderr=subprocess.PIPE, text=True)
    said = []
    try:
        for line in up.stderr:  # the client comes once vbs up says its nodes are up
            said.append(line)
            if 'nodes up' in line:
                break
        assert said and 'nodes up' in said[-1], f'vbs up ended: {"".join(said)}'
        client = subprocess.run([sys.executable, str(HERE / 'contract_client.py'), '100', '15'],
                                capture_output=True, text=True, timeout=180)
        assert client.stdout.strip(), client.stderr
        seen = json.loads(client.stdout.strip().splitlines()[-1])
    finally:
        up.send_signal(signal.SIGTERM)
        _, rest = up.communicate(timeout=30)
    stderr = ''.join(said) + rest
    assert seen.get('accepted'), seen
    assert seen['message'] == 'mission accepted: 100 m, hover 5 s'
    assert seen['max_depth_m'] >= 15.0
    assert seen['phases'][:2] == ['IDLE', 'SINK']
    assert 'nodes up (processes)' in stderr
    assert up.returncode == 0, stderr


def test_each_node_executable_starts_alone_with_the_parameter_file(ros_context):
    executables = ROOT / 'install' / 'vbs_ros' / 'lib' / 'vbs_ros'
    procs = {name: subprocess.Popen(
        [str(executables / name), '--ros-args', '--params-file',
         str(ROOT / 'config' / 'de1.yaml')], stderr=subprocess.PIPE, text=True)
        for name in NODES}
    watcher = rclpy.create_node('watcher', context=ros_context)
    try:
        # Up means through the constructor: every node in the graph, every topic published.
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline:
            up = {name for name, _ in watcher.get_node_names_and_namespaces()}
            published = all(watcher.count_publishers(t.name) for t in TOPICS)
            if (set(NODES) <= up and published) or any(p.poll() is not None
                                                       for p in procs.values()):
                break
            time.sleep(0.2)
        exited = {name: proc.stderr.read() for name, proc in procs.items()
                  if proc.poll() is not None}
        assert not exited, f'nodes that did not keep running: {exited}'
        assert set(NODES) <= up
    finally:  # both signals end a node cleanly (exit 0, after destroy_node)
        for i, proc in enumerate(procs.values()):
            proc.send_signal(signal.SIGTERM if i % 2 else signal.SIGINT)
        for name, proc in procs.items():
            assert proc.wait(timeout=15) == 0, f'{name}: {proc.stderr.read()}'
        watcher.destroy_node()


@pytest.mark.parametrize(('sig', 'group'), [(signal.SIGINT, True), (signal.SIGTERM, False)])
def test_an_interrupted_recording_mission_ends_at_once_with_a_closed_readable_bag(
        tmp_path, sig, group):
    """Ctrl-C (to the whole process group, as a terminal sends it) or a SIGTERM to the harness.

    Either ends the run within a few seconds, with exit code 130, one line, no publish trace
    from a node whose context went away under it, and a bag that is closed and readable.
    """
    from vbs_ros.bag.reader import recorded_counts
    bag = tmp_path / 'interrupted'
    proc = subprocess.Popen([sys.executable, '-m', 'vbs_ros', 'mission', '--bag', str(bag),
                             '--set', 'mission.target_depth_m=100', '--quiet'],
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    mcap = bag / f'{bag.name}.mcap'
    deadline = time.monotonic() + 120.0
    while time.monotonic() < deadline and not (mcap.exists() and mcap.stat().st_size > 200_000):
        time.sleep(0.2)  # until the bag holds the first steps of the dive
    sent = time.monotonic()
    if group:
        os.killpg(proc.pid, sig)
    else:
        proc.send_signal(sig)
    _, stderr = proc.communicate(timeout=60)
    assert time.monotonic() - sent < 10.0
    assert proc.returncode == 130, stderr
    assert stderr.rstrip().endswith('vbs mission: interrupted')
    assert 'Traceback' not in stderr and 'Failed to publish' not in stderr, stderr
    assert (bag / f'{bag.name}.mcap').read_bytes()[-8:] == b'\x89MCAP0\r\n'  # closed
    assert sum(recorded_counts(bag).values()) > 1000


def test_a_recorder_killed_while_sim_time_stands_still_keeps_what_it_took(ros_context, tmp_path):
    """The recorder hands its batches on by wall time: with no /clock, nothing waits in it."""
    from std_msgs.msg import Float64

    from vbs_ros.bag.reader import topic_counts
    from vbs_ros.nodes.recorder_node import FLUSH_PERIOD_S
    from vbs_ros.nodes.runner import make_executor, spin_until
    from vbs_ros.nodes.topics import qos_for
    bag = tmp_path / 'killed'
    recorder = subprocess.Popen(
        [str(ROOT / 'install' / 'vbs_ros' / 'lib' / 'vbs_ros' / 'recorder_node'), '--ros-args',
         '-p', 'use_sim_time:=true', '-p', f'bag_path:={bag}'], stderr=subprocess.PIPE,
        text=True)
    node = rclpy.create_node('depth_source', context=ros_context)
    executor = make_executor(ros_context)
    executor.add_node(node)
    depth = node.create_publisher(Float64, '/vbs/depth',
                                  qos_for(next(t for t in TOPICS if t.name == '/vbs/depth')))
    try:
        assert spin_until(executor, lambda: depth.get_subscription_count() > 0, timeout_s=30.0)
        for k in range(5):
            depth.publish(Float64(data=float(k)))
        # A few of the recorder's wall-clock flush periods, with no /clock: nothing may wait.
        spin_until(executor, lambda: False, timeout_s=5 * FLUSH_PERIOD_S)
        recorder.send_signal(signal.SIGKILL)
        recorder.wait(timeout=10)
        # The writer process sees the pipe close and closes the bag with all it got.
        deadline = time.monotonic() + 20.0
        while (not (bag / 'metadata.yaml').exists() or not (bag / f'{bag.name}.mcap')
               .read_bytes().endswith(b'\x89MCAP0\r\n')) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert topic_counts(bag).get('/vbs/depth') == 5
    finally:
        if recorder.poll() is None:
            recorder.kill()
        executor.shutdown()
        node.destroy_node()
