# SPDX-License-Identifier: Apache-2.0
"""The live view through the Foxglove bridge.

`vbs up --foxglove` is served to a client that speaks the Foxglove WebSocket protocol alone
(vbs_ros.harness.foxglove_client: python websockets, schemas decoded by rosbags); clients
killed or asleep never change the trajectory.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from vbs_ros.config import VbsConfig
from vbs_ros.harness.domains import claim_domain
from vbs_ros.harness.system import VbsSystem
from vbs_ros.nodes.topics import TOPICS
from vbs_ros.sim.offline import run_offline

pytestmark = pytest.mark.ros  # real DDS: needs rclpy and the built interfaces

CLIENT = [sys.executable, '-m', 'vbs_ros.harness.foxglove_client']
DIVE = {'target_depth_m': 30.0, 'hover_duration_s': 20.0}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def test_a_protocol_client_starts_a_dive_and_watches_it_go_down(tmp_path):
    port = free_port()
    claim = claim_domain()  # vbs up runs on the environment's domain: give it one of its own
    env = {**os.environ, 'ROS_DOMAIN_ID': str(claim.domain_id)}
    up = subprocess.Popen(['vbs', 'up', '--foxglove', str(port), '--set',
                           'sim.real_time_factor=25'], env=env, stderr=subprocess.PIPE,
                          text=True)
    try:
        for line in up.stderr:
            if 'Foxglove: open' in line:
                break
        assert up.poll() is None, 'vbs up ended'
        done = subprocess.run([*CLIENT, f'ws://127.0.0.1:{port}', '--topics', '/vbs/depth',
                               '/vbs/sensors', '/vbs/state', '/diagnostics',
                               '--start-mission', '50',
                               '--seconds', '6'], capture_output=True, text=True, timeout=60)
    finally:
        up.send_signal(signal.SIGINT)
        up.wait(timeout=30)
        claim.release()
    events = [json.loads(line) for line in done.stdout.splitlines()]
    connected = events[0]
    assert connected['event'] == 'connected'
    assert set(connected['topics']) == {t.name for t in TOPICS}
    assert {'/vbs/start_mission', '/vbs/abort'} <= set(connected['services'])
    assert events[1] == {'event': 'start_mission', 'accepted': True,
                         'message': 'mission accepted: 50 m, hover 60 s'}
    messages = [e for e in events if e['event'] == 'message']
    depth = [(e['t_ns'], e['msg']['data']) for e in messages if e['topic'] == '/vbs/depth']
    readings = {e['t_ns']: e['msg'] for e in messages if e['topic'] == '/vbs/sensors'}
    states = {e['t_ns']: e['msg'] for e in messages if e['topic'] == '/vbs/state'}
    diagnostics = [e['msg'] for e in messages if e['topic'] == '/diagnostics']
    assert len(depth) > 20
    assert depth[-1][1] > depth[0][1] + 1.0  # it goes down
    paired = [(z, readings.get(t_ns), states[t_ns]) for t_ns, z in depth if t_ns in states]
    assert paired
    # Decoded with the advertised schemas. Ideal sensors (no /vbs/sensors): /vbs/depth is the
    # state's depth. Realistic: the pressure sensor's reading, within its bias, noise and
    # 0.1 s hold of the true depth.
    for z, reading, true_state in paired:
        if not readings:
            assert true_state['z_m'] == z
        elif reading is not None:
            assert reading['depth_m'] == z
            assert abs(true_state['z_m'] - z) < 0.1
    names = {s['name'] for d in diagnostics for s in d['status']}
    assert {'vbs/pump1', 'vbs/mission', 'vbs/lockstep'} <= names
    times = [e['t_ns'] for e in events if e['event'] == 'time']
    # The sim time goes out on the bridge's own timer: within a few s of sim time of the depth
    # (at tens of times real time a loaded machine lets it trail by more than one).
    assert times and times == sorted(times) and times[-1] >= depth[-1][0] - 10e9


def test_clients_killed_or_asleep_do_not_change_the_trajectory():
    config = VbsConfig()
    with VbsSystem(config, foxglove_port=0, log_level='error') as system:
        url = f'ws://127.0.0.1:{system.foxglove.port}'
        reader = subprocess.Popen([*CLIENT, url, '--seconds', '600'], stdout=subprocess.DEVNULL)
        sleeper = subprocess.Popen([*CLIENT, url, '--stall', '--seconds', '600'],
                                   stdout=subprocess.DEVNULL)
        try:
            deadline = time.monotonic() + 20.0
            while system.foxglove.bridged_topics() != {t.name for t in TOPICS}:
                assert time.monotonic() < deadline, system.foxglove.bridged_topics()
                system.spin_for(0.1)

            def kill_mid_dive(progress) -> None:
                if progress.sim_time_s > 20.0 and reader.poll() is None:
                    reader.kill()
            run = system.fly(progress=kill_mid_dive, progress_every_s=0.05, **DIVE)
            assert reader.poll() == -signal.SIGKILL  # killed while the dive went on
            forwarded = dict(system.foxglove.forwarded)
        finally:
            for client in (reader, sleeper):
                client.kill()
                client.wait()
    offline = run_offline(config, **DIVE)
    assert run.summary['completed']
    assert np.array_equal(run.trajectory['z_m'], offline.trajectory['z_m'])
    assert np.array_equal(run.trajectory['command1_rpm'], offline.trajectory['command1_rpm'])
    # The clients had the dive until the kill at 20 s (the server may then also drop the
    # sleeping client, whose queues are full; the bridge then unsubscribes).
    assert forwarded['/vbs/state'] >= 200
