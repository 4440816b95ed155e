# SPDX-License-Identifier: Apache-2.0
"""Each fault kind flown offline ends as docs/faults.md says: a 100 m dive of DE1.

The dive: SINK from 0 s, COAST from 33.1 s, HOVER from 200.4 s (target held from 317.8 s),
SURFACE from 377.8 s, DONE at 634.2 s. Faults at 20 s are in SINK, at 100 s in COAST (both
tanks full), at 330 s in the held hover.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from helpers import IDEAL_SENSORS

from vbs_ros.config import load_config
from vbs_ros.faults import (
    DensityStep,
    DepthSensorDropout,
    ExternalForce,
    Leak,
    PumpStuck,
    ValveStuck,
)
from vbs_ros.sim.offline import run_offline

CONFIG = load_config(Path(__file__).resolve().parents[2] / 'config' / 'de1.yaml')
#: The vehicle without its drop weight: what the pumps alone can do.
NO_WEIGHT = CONFIG.replace(**{'drop_weight.mass_kg': 0.0})
#: The same on ideal sensors: the water a tank is left with is the true state's to 0.01 N.
NO_WEIGHT_IDEAL = NO_WEIGHT.replace(**IDEAL_SENSORS)
NOMINAL: dict[str, object] = {}


def fly(faults, config=CONFIG, max_duration_s=1500.0, target_depth_m=100.0):
    return run_offline(config, target_depth_m=target_depth_m, hover_duration_s=60.0,
                       faults=faults, max_duration_s=max_duration_s)


def nominal():
    if 'run' not in NOMINAL:
        NOMINAL['run'] = fly(())
    return NOMINAL['run']


def events(run):
    return [e['event'] for e in run.summary['events']]


def test_the_nominal_dive_and_a_fault_that_never_starts_fly_the_same():
    plain = nominal()
    late = fly([PumpStuck(1e5, 1), Leak(1e5, 2, 1.0), DepthSensorDropout(1e5, 5.0)])
    assert plain.summary['completed'] and plain.summary['surfaced']
    assert plain.summary['failsafe'] == '' and plain.summary['faults'] == []
    for name, column in plain.trajectory.items():
        assert np.array_equal(column, late.trajectory[name]), name
    assert late.summary['faults'][0] == {'kind': 'pump_stuck', 'at_s': 1e5, 'pump': 1}


def test_a_pump_lost_in_the_held_hover_goes_on_and_surfaces_on_the_other_tank():
    run = fly([PumpStuck(330.0, 1)])
    s = run.summary
    assert s['completed'] and s['surfaced'] and s['failsafe'] == ''
    assert [p['phase'] for p in s['phases']] == ['SINK', 'COAST', 'HOVER', 'SURFACE', 'DONE']
    assert events(run)[3].startswith('going on: pump 1 lost: holding the target on tank 2')
    hover = run.trajectory['phase'] == 'HOVER'
    late = hover & (run.trajectory['t_s'] > 340.0)
    assert np.all(run.trajectory['command1_rpm'][run.trajectory['t_s'] >= 330.0] == 0.0)
    assert np.max(np.abs(run.trajectory['z_m'][late] - 100.0)) < 0.5
    assert s['max_abs_pitch_deg'] < 30.0  # the one-tank surfacing keeps the pitch in limits


def test_a_pump_lost_while_sinking_surfaces_in_an_emergency_on_the_other():
    run = fly([PumpStuck(20.0, 2)])
    s = run.summary
    assert s['failsafe'] == 'driver_fault' and s['surfaced'] and s['completed']
    assert s['reason'] == 'pump driver fault: pump 2 does not answer (since 20.0 s)'
    emergency = run.trajectory['phase'] == 'EMERGENCY_SURFACE'
    assert np.any(run.trajectory['command1_rpm'][emergency] == -3000.0)
    assert np.all(run.trajectory['command2_rpm'][emergency] == 0.0)


def test_a_pump_lost_with_both_tanks_full_cannot_surface_on_the_pumps():
    # Physics: the lost tank stays full (+49.05 N), the other can give -49.05 N; nothing is
    # left to rise with, and the 60 deg nose-down pitch and the surge carry the vehicle down.
    run = fly([PumpStuck(100.0, 1)], config=NO_WEIGHT_IDEAL, max_duration_s=1000.0)
    s = run.summary
    assert s['failsafe'] == 'driver_fault' and not s['surfaced']
    assert s['final_phase'] == 'EMERGENCY_SURFACE'
    tr = run.trajectory
    assert tr['dw1_n'][-1] == pytest.approx(49.05, abs=0.01)
    assert tr['dw2_n'][-1] == pytest.approx(-49.05, abs=0.01)
    assert tr['z_m'][-1] > tr['z_m'][-2000]  # still going down, slowly


def test_stuck_valves_in_the_hover_surface_in_an_emergency():
    run = fly([ValveStuck(330.0, 2)])
    s = run.summary
    assert s['failsafe'] == 'driver_fault' and s['surfaced'] and s['completed']
    assert 'tank 2 valves stuck' in s['reason']


def test_valves_stuck_shut_on_a_full_tank_cannot_surface_on_the_pumps():
    run = fly([ValveStuck(100.0, 1)], config=NO_WEIGHT_IDEAL, max_duration_s=800.0)
    s = run.summary
    assert s['failsafe'] == 'driver_fault' and not s['surfaced']
    assert 'tank 1 valves stuck in closed' in s['reason']
    assert run.trajectory['dw1_n'][-1] == pytest.approx(49.05, abs=0.01)


def test_a_short_dropout_is_flown_through_a_long_one_surfaces():
    short = fly([DepthSensorDropout(330.0, 1.5)])
    assert short.summary['completed'] and short.summary['failsafe'] == ''
    assert events(short)[3].startswith('going on: no valid state after 329.9 s')
    assert events(short)[4] == 'the state is valid again'
    hover = short.trajectory['phase'] == 'HOVER'
    assert np.max(np.abs(short.trajectory['z_m'][hover][-300:] - 100.0)) < 0.5
    long = fly([DepthSensorDropout(330.0, 10.0)])
    assert long.summary['failsafe'] == 'state_timeout' and long.summary['surfaced']
    assert long.summary['reason'] == 'no valid state for 2.1 s (mission.state_timeout_s = 2 s)'
    assert long.summary['phases'][3] == {'phase': 'EMERGENCY_SURFACE', 't_start_s': 332.0}


def test_a_slow_leak_is_drained_a_faster_one_pitches_beyond_the_limit_and_surfaces():
    slow = fly([Leak(330.0, 1, 0.02)])
    assert slow.summary['completed'] and slow.summary['failsafe'] == ''
    fast = fly([Leak(330.0, 1, 0.1)])
    assert fast.summary['failsafe'] == 'pitch_limit' and fast.summary['surfaced']


def test_a_leak_faster_than_the_pump_cannot_surface_on_the_pumps():
    run = fly([Leak(330.0, 2, 0.5)], config=NO_WEIGHT, max_duration_s=900.0)
    assert not run.summary['surfaced'] and run.summary['final_phase'] == 'EMERGENCY_SURFACE'
    assert run.trajectory['dw2_n'][-1] > 49.05  # fuller than the pump ever fills it


@pytest.mark.parametrize('fault', [DensityStep(330.0, 1035.0), ExternalForce(330.0, 20.0)])
def test_a_density_step_or_a_payload_within_the_tanks_is_trimmed_out(fault):
    run = fly([fault])
    assert run.summary['completed'] and run.summary['failsafe'] == ''
    assert run.summary['surfaced']


def test_a_load_beyond_what_the_tanks_can_lift_cannot_surface_on_the_pumps():
    run = fly([ExternalForce(330.0, 120.0)], config=NO_WEIGHT, max_duration_s=900.0)
    assert not run.summary['surfaced']
    tr = run.trajectory
    assert tr['dw1_n'][-1] <= -48.5 and tr['dw2_n'][-1] <= -48.5 and tr['w_mps'][-1] > 0.0


@pytest.mark.parametrize(('fault', 'failsafe'), [
    (PumpStuck(100.0, 1), 'driver_fault'), (ValveStuck(100.0, 1), 'driver_fault'),
    (Leak(330.0, 2, 0.5), 'pitch_limit'), (ExternalForce(330.0, 120.0), 'not_rising')],
    ids=['pump lost, both tanks full', 'valves stuck on a full tank',
         'leak faster than the pump', 'load beyond the tanks'])
def test_where_pumping_cannot_surface_the_drop_weight_does(fault, failsafe):
    run = fly([fault], max_duration_s=1000.0)
    s = run.summary
    assert s['failsafe'] == failsafe
    released = [e['event'] for e in s['events'] if e['event'].startswith('drop weight')]
    assert len(released) == 1
    assert released[0].startswith('drop weight released: not rising for 60.0 s at ')
    assert released[0].endswith('pumping cannot surface the vehicle')
    emergency = run.trajectory['t_s'][run.trajectory['phase'] == 'EMERGENCY_SURFACE'][0]
    # the emergency pumps first; a SURFACE that did not rise for 60 s drops it at once
    wait = 0.0 if failsafe == 'not_rising' else 60.0
    assert wait <= s['weight_dropped_at_s'] - emergency <= wait + 400.0
    assert s['surfaced'] and s['completed']  # DONE at the surface, whatever the tanks hold
    assert s['max_depth_m'] < 415.0
    dropped = run.trajectory['weight_dropped'] == 1.0
    assert run.trajectory['t_s'][dropped][0] == pytest.approx(s['weight_dropped_at_s'] + 0.1)
    assert [e['t_s'] for e in s['events'] if e['event'].startswith('drop weight')] == [
        pytest.approx(s['weight_dropped_at_s'])]
    assert np.all(dropped[np.argmax(dropped):])  # it stays gone


def test_a_payload_dropped_in_the_hover_fills_the_tanks_to_their_limit_and_surfaces():
    run = fly([ExternalForce(250.0, -120.0)])
    s = run.summary
    assert s['failsafe'] == 'tank_limit' and s['surfaced'] and s['completed']
    assert 'full while the controller demands filling for 10.0 s' in s['reason']


def test_a_vehicle_too_light_to_dive_gives_up_at_the_surface():
    run = fly([ExternalForce(20.0, -120.0)])
    s = run.summary
    assert s['failsafe'] == 'tank_limit' and s['completed'] and s['max_depth_m'] < 5.0
    assert 'both tanks full and the vehicle does not sink for 10.0 s' in s['reason']


def test_the_depth_failsafe_surfaces_a_vehicle_pushed_beyond_its_rating():
    config = CONFIG.replace(**{'mission.target_depth_m': 100.0, 'mission.depth_rating_m': 100.0,
                               'mission.depth_margin_m': 2.0})
    run = fly([ExternalForce(250.0, 30.0)], config=config)
    s = run.summary
    assert s['failsafe'] == 'depth_rating' and s['surfaced']
    assert s['reason'].startswith('depth 102.0') and s['max_depth_m'] < 104.0


def test_the_energy_failsafe_keeps_the_reserve():
    config = CONFIG.replace(**{'mission.battery_energy_wh': 53.0})
    run = fly((), config=config)
    s = run.summary
    assert s['failsafe'] == 'energy_reserve' and s['surfaced']
    first = run.trajectory['energy_wh'][run.trajectory['phase'] == 'EMERGENCY_SURFACE'][0]
    assert 3.0 <= first < 3.1
