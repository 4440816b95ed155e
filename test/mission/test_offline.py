# SPDX-License-Identifier: Apache-2.0
"""Whole missions offline: the issue's acceptance figures for DE1, DE2, DE3 and disturbances."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from helpers import IDEAL_SENSORS, assert_control_limits, assert_pump_commands_feasible

from vbs_ros.bench.offline import offline_mission_benchmark
from vbs_ros.config import load_config
from vbs_ros.errors import MissionRefused
from vbs_ros.sim.offline import run_offline

CONFIG = Path(__file__).resolve().parents[2] / 'config'
RUNS: dict[tuple[str, bool], object] = {}


def flown(name, ideal_sensors=False):
    """Each design example's nominal mission, flown once for all the tests that read it.

    On the default sensors, or on ideal ones (``ideal_sensors``) for a figure of the true state.
    """
    if (name, ideal_sensors) not in RUNS:
        RUNS[name, ideal_sensors] = run_offline(
            load_config(CONFIG / f'{name}.yaml', IDEAL_SENSORS if ideal_sensors else None))
    return RUNS[name, ideal_sensors]


@pytest.mark.parametrize('name', ['de1', 'de2', 'de3'])
def test_nominal_mission_meets_the_acceptance_figures(name):
    run = flown(name)
    s = run.summary
    assert s['completed'] and s['controller'] == 'trim'
    assert [p['phase'] for p in s['phases']] == ['SINK', 'COAST', 'HOVER', 'SURFACE', 'DONE']
    assert_control_limits(s)
    assert s['final_depth_m'] <= 0.5
    assert_pump_commands_feasible(run.trajectory)
    assert s['pump_speeds_feasible']


def test_hover_lasts_the_requested_time_from_when_the_target_is_held():
    s = flown('de1', ideal_sensors=True).summary  # the hover is timed on the true depth
    hover = next(p['t_start_s'] for p in s['phases'] if p['phase'] == 'SURFACE')
    assert hover - s['time_to_target_s'] == pytest.approx(600.0, abs=0.11)


def test_energy_is_the_hydraulic_work_at_depth_over_the_motor_efficiency():
    s = flown('de1').summary
    # Both tanks emptied twice (braking at the take-over depth, surfacing at 400 m), and
    # what the hover re-trims (about 5 N for the trim kind).
    assert 0.99 * 4 * 49.05 <= s['water_pumped_out_n'] <= 1.04 * 4 * 49.05
    # At most all the water pumped out at the deepest point (400 m and its overshoot).
    assert (0.9 * 196.2 * 330.0 / 3600.0 < s['hydraulic_energy_wh']
            < s['water_pumped_out_n'] * s['max_depth_m'] / 3600.0)
    ratio = s['energy_wh'] / s['hydraulic_energy_wh']
    assert 1.0 / 0.645 <= ratio <= 1.0 / 0.645 * 1.15


def test_the_run_is_deterministic():
    config = load_config(CONFIG / 'de1.yaml')
    a = run_offline(config, target_depth_m=60.0, hover_duration_s=100.0)
    b = run_offline(config, target_depth_m=60.0, hover_duration_s=100.0)
    for name, column in a.trajectory.items():
        assert np.array_equal(column, b.trajectory[name]), name


@pytest.mark.parametrize('world', [
    {'environment.external_force_n': 10.0}, {'environment.external_force_n': -10.0},
    {'environment.water_density_kg_m3': 1025.0 * 1.01},
    {'environment.water_density_kg_m3': 1025.0 * 0.99}])
def test_lqi_holds_the_target_under_steady_disturbances(world):
    config = load_config(CONFIG / 'de1.yaml', {**IDEAL_SENSORS, 'controller.kind': 'lqi'})
    run = run_offline(config, world=config.replace(**world), hover_duration_s=1200.0)
    assert run.summary['completed']
    assert run.summary['steady_state_error_m'] <= 0.3


def test_plain_lqr_settles_metres_off_under_a_steady_force():
    # 26 m below a target at the rating is beyond the depth failsafe (rating + 15 m) and the
    # drop weight's depth switch (425 m): the point here is the offset, so both are moved out
    # of the way.
    config = load_config(CONFIG / 'de1.yaml', {**IDEAL_SENSORS, 'controller.kind': 'lqr',
                                               'mission.depth_margin_m': 100,
                                               'drop_weight.release_depth_m': 600})
    run = run_offline(config, world=config.replace(**{'environment.external_force_n': 10.0}),
                      hover_duration_s=1200.0)
    assert run.summary['failsafe'] == ''
    z = run.trajectory['z_m'][run.trajectory['phase'] == 'HOVER']
    assert z[-3000:].mean() - 400.0 == pytest.approx(26.0, abs=1.5)  # LQR's static 10 N offset


def test_abort_surfaces_in_an_emergency():
    config = load_config(CONFIG / 'de1.yaml')
    run = run_offline(config, abort_at_s=300.0, abort_reason='operator abort')
    phases = [p['phase'] for p in run.summary['phases']]
    assert phases == ['SINK', 'COAST', 'EMERGENCY_SURFACE', 'DONE']
    assert run.summary['reason'] == 'operator abort' and run.summary['completed']
    first = run.trajectory['command1_rpm'][run.trajectory['phase'] == 'EMERGENCY_SURFACE'][:50]
    assert np.any(first == -3000.0)


def test_a_goal_beyond_the_rating_is_refused():
    with pytest.raises(MissionRefused, match='beyond the depth rating'):
        run_offline(load_config(CONFIG / 'de1.yaml'), target_depth_m=450.0)


def test_benchmark_reports_the_real_time_factor():
    """What it reports hangs together; how fast is for ``vbs bench`` to say, not a test."""
    config = load_config(CONFIG / 'de1.yaml')
    result = offline_mission_benchmark(config.replace(**{'mission.target_depth_m': 50.0,
                                                         'mission.hover_duration_s': 60.0}),
                                       repeats=1)
    assert result['offline_rtf'] == pytest.approx(result['sim_time_s'] / result['wall_time_s'])
    assert result['us_per_step'] == pytest.approx(1e6 * result['wall_time_s'] / result['steps'])
    assert result['steps'] == pytest.approx(result['sim_time_s'] / 0.1, abs=1)
    assert result['vehicle'] == 'DE1' and result['controller'] == 'trim'
