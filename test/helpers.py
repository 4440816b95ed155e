# SPDX-License-Identifier: Apache-2.0
"""Checks and drivers the test modules share (``test/`` is on the path through conftest)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from mcap.reader import make_reader

from vbs_ros.drivers.base import DriverConditions

#: Pins a run to ideal sensors (the controller and the supervisor on the true state), whatever
#: the default of ``sensors.model``: for the tests whose figures are those of the true state (the
#: paper's, docs/control.md's). ``config.replace(**IDEAL_SENSORS)``, ``load_config(path,
#: IDEAL_SENSORS)``.
IDEAL_SENSORS = {'sensors.model': 'ideal'}

#: Where `make node-tools` puts @mcap/core (the MCAP reader in another language).
NODE_MODULES = Path(__file__).resolve().parents[1] / 'build' / 'node' / 'node_modules'
MCAP_JS = Path(__file__).parent / 'bag' / 'mcap_count.mjs'


def node_reader_available() -> bool:
    """Whether node and @mcap/core are there."""
    return shutil.which('node') is not None and (NODE_MODULES / '@mcap' / 'core').is_dir()


def read_with_node(mcap_file: Path) -> dict:
    """What @mcap/core reads of ``mcap_file``: chunk compressions, counts, first bytes."""
    done = subprocess.run(['node', str(MCAP_JS), str(mcap_file)], capture_output=True,
                          text=True, timeout=60, check=True,
                          env={**os.environ, 'MCAP_NODE_MODULES': str(NODE_MODULES)})
    return json.loads(done.stdout)


def chunk_compressions(mcap_file: Path) -> set[str]:
    """The compressions of an MCAP file's chunks, as its summary lists them."""
    with mcap_file.open('rb') as stream:
        return {c.compression for c in make_reader(stream).get_summary().chunk_indexes}


def fly_driver(driver, demands: Sequence[tuple[float, float]], depth: float,
               dw: tuple[float, float] = (0.0, 0.0), t0: float = 0.0):
    """Run a pump driver over a demand sequence, integrating the tank water as the plant does.

    Returns the reports of every step and the tank water (N) at the end.
    """
    dt = driver.step_s
    water = list(dw)
    reports = []
    for k, demand in enumerate(demands):
        r = driver.step(t0 + k * dt, demand, DriverConditions(depth, water[0], water[1]))
        water = [water[0] + r[0].flow_n_per_s * dt, water[1] + r[1].flow_n_per_s * dt]
        reports.append(r)
    return reports, water


def assert_control_limits(summary: Mapping[str, float]) -> None:
    """The control figures asked of a 400 m dive with a 600 s hover (README, Quick start)."""
    assert summary['overshoot_m'] <= 1.0
    assert summary['steady_state_error_m'] <= 0.1
    assert summary['max_abs_pitch_deg'] <= 20.0
    assert summary['time_to_target_s'] <= 2000.0


def assert_pump_commands_feasible(trajectory: Mapping[str, np.ndarray]) -> None:
    """Every speed sent to a pump is 0 or within 700 to 3000 rpm."""
    commands = np.abs(np.concatenate([trajectory['command1_rpm'], trajectory['command2_rpm']]))
    assert np.all((commands == 0.0) | ((commands >= 700.0) & (commands <= 3000.0)))
