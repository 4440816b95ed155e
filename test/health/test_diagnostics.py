# SPDX-License-Identifier: Apache-2.0
"""The health entries of /diagnostics through the offline core.

Every fault kind of config/faults/ shows on the right entry, at WARN or ERROR, within 2 s of
sim time on the true state and within 8 s on measured data (the filter's leak estimate, the
force's 10 s mean); a healthy mission shows no ERROR and nothing the model does not explain.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from vbs_ros.config import VbsConfig
from vbs_ros.faults import FaultKind, load_faults
from vbs_ros.health.diagnostics import (
    BATTERY_WARN_RESERVES,
    MEASURED_FORCE_WARN_N,
    HealthMonitor,
    Level,
    LockstepHealth,
    SupervisorHealth,
)
from vbs_ros.mission.phases import MissionLogic
from vbs_ros.sim.offline import run_offline

FAULT_FILES = sorted((Path(__file__).resolve().parents[2] / 'config' / 'faults').glob('*.yaml'))
STABLE_NAMES = {'vbs/pump1', 'vbs/pump2', 'vbs/valves1', 'vbs/valves2', 'vbs/tank1',
                'vbs/tank2', 'vbs/depth_sensor', 'vbs/buoyancy', 'vbs/battery', 'vbs/mission'}


def entry_for(fault) -> str:
    """The entry a fault must show on (a new kind without one fails here)."""
    return {FaultKind.PUMP_STUCK: lambda f: f'vbs/pump{f.pump}',
            FaultKind.VALVE_STUCK: lambda f: f'vbs/valves{f.tank}',
            FaultKind.LEAK: lambda f: f'vbs/tank{f.tank}',
            FaultKind.DEPTH_SENSOR_DROPOUT: lambda f: 'vbs/depth_sensor',
            FaultKind.DENSITY_STEP: lambda f: 'vbs/buoyancy',
            FaultKind.EXTERNAL_FORCE: lambda f: 'vbs/buoyancy'}[fault.kind](fault)


#: How soon a fault must show, by sensor model (s of sim time).
SHOWS_WITHIN_S = {'ideal': 2.0, 'realistic': 8.0}


def fly(faults=(), model='ideal'):
    """The DE1 mission offline with ``faults`` on ``model`` sensors, and its health entries."""
    config = VbsConfig().replace(**{'sensors.model': model})
    monitor = HealthMonitor(config)
    run = run_offline(config, faults=faults, health=monitor)
    return run, monitor.history


@pytest.fixture(scope='module')
def healthy():
    return fly()


@pytest.fixture(scope='module')
def healthy_measured():
    return fly(model='realistic')


def levels(history, name):
    return [(t, e) for t, entries in history for e in entries if e.name == name]


def test_every_fault_kind_has_a_file():
    kinds = {fault.kind for path in FAULT_FILES for fault in load_faults(path)}
    assert kinds == set(FaultKind)


@pytest.mark.parametrize('model', sorted(SHOWS_WITHIN_S))
@pytest.mark.parametrize('path', FAULT_FILES, ids=lambda p: p.stem)
def test_each_fault_shows_on_its_entry_in_time(path, model, healthy):
    (fault,) = load_faults(path)
    name = entry_for(fault)
    _, history = fly((fault,), model)
    entries = levels(history, name)
    before = [e for t, e in entries if fault.at_s - 10.0 <= t < fault.at_s]
    assert before and all(e.level is Level.OK for e in before), before
    seen_from = fault.at_s
    if fault.kind is FaultKind.VALVE_STUCK:
        # Stuck valves show when they are sent somewhere: the first move the fault-free run
        # makes after the fault.
        run, _ = healthy
        t, valve = run.trajectory['t_s'], run.trajectory[f'valve{fault.tank}']
        at = int(np.searchsorted(t, fault.at_s))
        seen_from = float(t[at + int(np.argmax(valve[at:] != valve[at]))])
    flagged = [(t, e) for t, e in entries if t >= fault.at_s and e.level >= Level.WARN]
    assert flagged, f'{name} never showed {fault.kind.value}'
    t, e = flagged[0]
    assert t <= seen_from + SHOWS_WITHIN_S[model], (t, e)
    assert e.level in (Level.WARN, Level.ERROR)


def test_a_healthy_mission_has_no_error_and_nothing_unexplained(healthy):
    run, history = healthy
    assert run.summary['completed']
    assert [t for t, _ in history] == [float(k) for k in range(len(history))]  # 1 Hz
    for t, entries in history:
        assert {e.name for e in entries} == STABLE_NAMES
        assert all(e.level is not Level.ERROR for e in entries), (t, entries)
        for e in entries:
            assert all(key == key.lower() and ' ' not in key for key, _ in e.values)
    for name in ('vbs/valves1', 'vbs/valves2', 'vbs/depth_sensor', 'vbs/mission'):
        assert all(e.level is Level.OK for _, e in levels(history, name)), name
    forces = [float(e.value('unexplained_force_n')) for _, e in levels(history, 'vbs/buoyancy')]
    flows = [float(e.value('unexplained_flow_kg_per_s')) for _, e in levels(history, 'vbs/tank1')]
    assert math.isnan(forces[0]) and max(abs(f) for f in forces[1:]) < 1e-6
    assert max(abs(f) for f in flows[1:]) < 1e-9
    hover = [e for t, e in levels(history, 'vbs/tank1') if 1000.0 <= t <= 1200.0]
    assert all(e.level is Level.OK for e in hover)  # mid-fill in the hover: not near a limit
    sink = [e for t, e in levels(history, 'vbs/tank1') if 100.0 <= t <= 800.0]
    assert all(e.level is Level.WARN and 'near its limit' in e.message for e in sink)


def test_a_healthy_mission_on_measured_data_shows_nothing_unexplained(healthy_measured):
    run, history = healthy_measured
    assert run.summary['completed']
    for t, entries in history:
        assert all(e.level is not Level.ERROR for e in entries), (t, entries)
    buoyancy = levels(history, 'vbs/buoyancy')
    settling = [t for t, e in buoyancy if e.level is Level.STALE]
    assert settling == [float(k) for k in range(len(settling))] and 3 <= len(settling) <= 10
    judged = [e for t, e in buoyancy if t > settling[-1]]
    assert all(e.level is Level.OK for e in judged), [e for e in judged if e.level]
    forces = [abs(float(e.value('unexplained_force_n'))) for e in judged]
    assert max(forces) < MEASURED_FORCE_WARN_N and float(judged[0].value('window_s')) == 10.0
    for name in ('vbs/tank1', 'vbs/tank2'):
        tank = [e for _, e in levels(history, name)]
        assert not [e for e in tank if 'without the pump' in e.message], name
        # No leak detector fired: the filter's unexplained flows stayed 0, and known to be.
        assert {(e.value('unexplained_flow_kg_per_s'), e.value('unexplained_flow_sd_kg_per_s'))
                for e in tank} == {('0', '0')}, name


def test_battery_levels_against_the_reserve():
    config = VbsConfig()
    health = SupervisorHealth(config)
    logic = MissionLogic.from_config(config)
    capacity, reserve = config.mission.battery_energy_wh, config.mission.energy_reserve_wh
    health.observe(0, (0.0,) * 6, True, False, None)

    def battery(used_wh):
        return next(e for e in health.entries(logic, used_wh) if e.name == 'vbs/battery')
    assert battery(0.0).level is Level.OK
    warn = battery(capacity - BATTERY_WARN_RESERVES * reserve + 1.0)
    assert warn.level is Level.WARN
    assert float(warn.value('energy_left_wh')) == pytest.approx(2 * reserve - 1.0)
    assert battery(capacity - reserve).level is Level.ERROR


def test_lockstep_levels():
    lockstep = LockstepHealth(VbsConfig())
    assert lockstep.entry(0.0, 100.0, 'lockstep', 0).level is Level.OK
    ok = lockstep.entry(1.0, 100.01, 'lockstep', 0)
    assert ok.level is Level.OK and float(ok.value('real_time_factor')) == pytest.approx(100.0)
    late = lockstep.entry(2.0, 100.02, 'lockstep', 3)
    assert late.level is Level.WARN and late.value('steps_without_report_period') == '3'
    assert lockstep.entry(3.0, 100.03, 'free_run', 13).level is Level.ERROR
    paced = LockstepHealth(VbsConfig().replace(**{'sim.real_time_factor': 1.0}))
    paced.entry(0.0, 0.0, 'paced', 0)
    slow = paced.entry(1.0, 2.0, 'paced', 0)
    assert slow.level is Level.WARN and float(slow.value('real_time_factor')) == 0.5
