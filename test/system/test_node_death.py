# SPDX-License-Identifier: Apache-2.0
"""A node process killed mid-dive: noticed, said, and the vehicle brought up by the others.

Each of the four nodes is killed with SIGKILL in SINK, HOVER and SURFACE of a 30 m dive flown
through the real processes (the dive is rated for 40 m, + 5 m of margin, so the depth bound
means something at this depth). Whatever dies, the vehicle never goes beyond its rating plus
margin, and ends at the surface wherever an actuator can still bring it there (all but a dead
simulator, which takes the vehicle with it); the harness says which node died within 2 s of
wall time, and no process outlives the system.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from vbs_ros.config import load_config
from vbs_ros.harness.system import NODE_NAMES, VbsSystem

pytestmark = pytest.mark.ros  # real DDS: needs rclpy and the built interfaces

ROOT = Path(__file__).resolve().parents[2]
DIVE = ['mission.target_depth_m=30', 'mission.hover_duration_s=30',
        'mission.depth_rating_m=40', 'mission.depth_margin_m=5',
        'drop_weight.release_depth_m=50']
#: Where in each phase the node is killed (s of sim time after the phase began).
INTO_PHASE_S = {'SINK': 20.0, 'HOVER': 10.0, 'SURFACE': 20.0}


def gone(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    # a zombie is gone as a process that can act
    status = Path(f'/proc/{pid}/status')
    return status.exists() and 'zombie' in status.read_text()


def fly_and_kill(node: str, phase: str):
    config = load_config(ROOT / 'config' / 'de1.yaml', DIVE)
    said: list[tuple[float, str]] = []
    killed: dict[str, float] = {}
    entered: dict[str, float] = {}

    with VbsSystem(config, processes=True, log_level='warn',
                   report=lambda line: said.append((time.monotonic(), line))) as system:
        pids = dict(system.pids)

        def progress(p):
            entered.setdefault(p.phase, p.sim_time_s)
            if (not killed and p.phase == phase
                    and p.sim_time_s >= entered[phase] + INTO_PHASE_S[phase]):
                os.kill(pids[node], signal.SIGKILL)
                killed.update(wall=time.monotonic(), sim=p.sim_time_s, depth=p.depth_m)

        run = system.fly(progress=progress, progress_every_s=0.02)
    return config, run, said, killed, pids


@pytest.mark.parametrize('phase', ['SINK', 'HOVER', 'SURFACE'])
@pytest.mark.parametrize('node', NODE_NAMES)
def test_a_killed_node_is_said_and_the_vehicle_comes_up(node, phase):
    config, run, said, killed, pids = fly_and_kill(node, phase)
    s = run.summary
    assert killed, (f"the dive never reached {phase}: {s['phases']}, {s['reason']}, "
                    f"{s.get('node_failures')}")
    assert s['node_failures'] == [f'{node} killed by SIGKILL']
    assert len(said) == 1 and said[0][1].startswith(f'vbs: {node} killed by SIGKILL at ')
    assert said[0][0] - killed['wall'] <= 2.0
    assert s['max_depth_m'] <= config.mission.depth_rating_m + config.mission.depth_margin_m
    if node != 'sim_node':  # a dead simulator takes the vehicle with it
        assert s['surfaced'], s
    assert all(gone(pid) for pid in pids.values())


def test_vbs_mission_says_which_node_died_and_exits_3(tmp_path):
    """The whole front end: one line on standard error, the summary, exit code 3."""
    proc = subprocess.Popen(
        [sys.executable, '-m', 'vbs_ros', 'mission', '--processes', '--no-bag', '--json',
         '--config', str(ROOT / 'config' / 'de1.yaml'), *[f'--set={s}' for s in DIVE]],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    err = bytearray()

    def read_stderr() -> None:
        while chunk := os.read(proc.stderr.fileno(), 4096):
            err.extend(chunk)

    reader = threading.Thread(target=read_stderr)
    reader.start()
    try:
        node_pid = _wait_for_child(proc.pid, 'vbs_ros.nodes.controller_node')
        deadline = time.monotonic() + 120.0
        # The progress line shows the phase once a second of wall time: a short phase may
        # never show, so the kill comes with the first phase after the sink has begun.
        while not re.search(rb'COAST|HOVER', err) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert re.search(rb'COAST|HOVER', err), err.decode()
        os.kill(node_pid, signal.SIGKILL)
        out = proc.stdout.read()
        proc.wait(timeout=180)
    finally:
        proc.kill()
        reader.join()
    err = err.decode()
    assert proc.returncode == 3, err
    summary = json.loads(out)
    assert summary['node_failures'] == ['controller_node killed by SIGKILL']
    assert summary['surfaced']
    assert 'vbs: controller_node killed by SIGKILL at ' in err


def test_killing_the_harness_takes_its_nodes_down():
    up = subprocess.Popen([sys.executable, '-m', 'vbs_ros', 'up', '--processes',
                           '--config', str(ROOT / 'config' / 'de1.yaml')],
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        children = [_wait_for_child(up.pid, f'vbs_ros.nodes.{name}') for name in NODE_NAMES]
        # Killed while it runs, not while its nodes still import (a node that finds its
        # parent gone when it gets to run ends at once, but imports take seconds on a
        # loaded machine).
        said = []
        for line in up.stderr:  # stops reading at the 'nodes up' line
            said.append(line)
            if 'nodes up' in line:
                break
        else:
            raise AssertionError(f'vbs up ended before its nodes were up: {"".join(said)}')
        up.send_signal(signal.SIGKILL)
        up.wait(timeout=10)
        deadline = time.monotonic() + 10.0
        while not all(gone(pid) for pid in children) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert all(gone(pid) for pid in children)
    finally:
        up.kill()


def _wait_for_child(parent: int, module: str, timeout_s: float = 60.0) -> int:
    """The pid of the child of ``parent`` that runs ``python -m module``."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        for entry in Path('/proc').iterdir():
            if not entry.name.isdigit():
                continue
            try:
                stat = (entry / 'stat').read_text()
                cmdline = (entry / 'cmdline').read_bytes().split(b'\0')
            except OSError:
                continue
            ppid = int(stat.rsplit(')', 1)[1].split()[1])
            if ppid == parent and module.encode() in cmdline:
                return int(entry.name)
        time.sleep(0.1)
    msg = f'no child {module} of {parent} within {timeout_s} s'
    raise AssertionError(msg)
