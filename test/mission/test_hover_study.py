# SPDX-License-Identifier: Apache-2.0
"""The disturbance study: the default controller's hover goals, in the design world and off it.

The goals are docs/control.md's, on the true state: the study flies on ideal sensors.

DE1, 300 m, 1800 s of hover, a step at 1200 s. The missions of the default kind fly once for
the module, on two processes (about half a minute).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import IDEAL_SENSORS

from vbs_ros.config import VbsConfig
from vbs_ros.studies.hover_study import (
    OFF_MODEL_WORLDS,
    STEP_CASES,
    estimator_figures,
    hover_disturbance_study,
    off_model_changes,
    step_figures,
)

#: The goals per step: (largest error m, back inside 0.1 m within s, energy Wh).
GOALS = {'+10 N': (0.10, 30.0, 1.7), '-10 N': (0.10, 30.0, 1.7), '+30 N': (0.70, 60.0, 6.5),
         '1020 kg/m^3': (0.20, 40.0, 3.5), '1011.7 kg/m^3': (1.20, 60.0, 8.5)}


@pytest.fixture(scope='module')
def rows():
    config = VbsConfig().replace(**IDEAL_SENSORS)  # the goals are docs/control.md's, ideal
    assert config.controller.kind == 'trim'
    return hover_disturbance_study(config, kinds=('trim',), processes=2)


def _row(rows, world, case):
    return next(r for r in rows if r['world'] == world and r['case'] == case)


@pytest.mark.parametrize('case', [c for c, _, _ in STEP_CASES])
def test_default_controller_meets_the_hover_goals(rows, case):
    row = _row(rows, 'design model', case)
    error, recovery, energy = GOALS[case]
    assert row['completed'] and row['pump_speeds_feasible']
    assert row['max_error_m'] <= error
    assert row['recovery_s'] <= recovery
    assert row['energy_wh'] <= energy
    assert abs(row['pitch_mean_deg']) <= 0.5 and row['depth_band_m'] <= 0.1
    if case == '+10 N':
        assert row['pump_starts_per_h'] <= 24.0 and row['valve_changes_per_h'] <= 120.0
    assert row['nominal_overshoot_m'] <= 0.30 and row['nominal_energy_wh'] <= 34.6


@pytest.mark.parametrize('world', [name for name, _ in OFF_MODEL_WORLDS])
@pytest.mark.parametrize('case', [c for c, _, _ in STEP_CASES])
def test_goals_hold_within_one_and_a_half_off_the_design_model(rows, world, case):
    row = _row(rows, world, case)
    error, recovery, energy = GOALS[case]
    assert row['completed'] and row['pump_speeds_feasible']
    assert row['max_error_m'] <= 1.5 * error
    assert row['recovery_s'] <= 1.5 * recovery
    assert row['energy_wh'] <= 1.5 * energy
    assert abs(row['pitch_mean_deg']) <= 0.75 and row['depth_band_m'] <= 0.15
    if case == '+10 N':
        assert row['pump_starts_per_h'] <= 36.0 and row['valve_changes_per_h'] <= 180.0


@pytest.mark.parametrize('world', [name for name, _ in OFF_MODEL_WORLDS])
def test_no_limit_cycle_off_the_design_model(rows, world):
    """A pitch oscillation with hundreds of pump starts an hour is the failure looked for."""
    for case, _, _ in STEP_CASES:
        row = _row(rows, world, case)
        # Measured at most 30 starts and 114 valve changes an hour; a limit cycle is hundreds
        # (the moment channel at 0.1 rad/s, near the pitch mode, made 60 and 252).
        assert row['pump_starts_per_h'] <= 48.0, case
        assert row['valve_changes_per_h'] <= 240.0, case
        assert abs(row['pitch_mean_deg']) <= 0.5 and row['depth_band_m'] <= 0.1, case


def test_off_model_worlds_differ_by_20_to_30_percent():
    config = VbsConfig()
    for _, factors in OFF_MODEL_WORLDS:
        changes = off_model_changes(config, factors)
        keys = {k.split('.')[1] for k in changes}
        assert {'crossflow_drag_coefficient', 'z_wdot_nd', 'z_g_m', 'tank1_lever_arm_m',
                'tank2_lever_arm_m'} <= keys
        for key, factor in factors:
            assert 0.2 - 1e-9 <= abs(factor - 1.0) <= 0.3 + 1e-9
            section, name = key.split('.')
            assert changes[key] == pytest.approx(getattr(getattr(config, section), name) * factor)


def test_step_figures_on_a_made_up_hover():
    t = np.arange(0.0, 2000.0, 0.1)
    z = np.full(t.shape, 300.0)
    after = (t >= 1200.0) & (t < 1250.0)
    z[after] += 0.3 * np.sin(np.pi * (t[after] - 1200.0) / 50.0)  # out and back in 50 s
    command = np.zeros(t.shape)
    command[(t >= 1500.0) & (t < 1501.0)] = -700.0  # one pump start in the last 600 s
    valve = np.where(command != 0.0, 'PUMP', 'CLOSED')
    trajectory = {'t_s': t, 'z_m': z, 'theta_rad': np.full(t.shape, math.radians(0.2)),
                  'energy_wh': t / 1000.0, 'phase': np.full(t.shape, 'HOVER'),
                  'command1_rpm': command, 'command2_rpm': np.zeros(t.shape),
                  'valve1': valve, 'valve2': np.full(t.shape, 'CLOSED')}
    figures = step_figures(trajectory, 300.0, 1200.0)
    assert figures['max_error_m'] == pytest.approx(0.3, abs=1e-6)
    first_inside = 1200.0 + 50.0 * (1.0 - math.asin(0.1 / 0.3) / math.pi)
    assert figures['recovery_s'] == pytest.approx(first_inside - 1200.0, abs=0.11)
    assert figures['pitch_mean_deg'] == pytest.approx(0.2)
    assert figures['depth_band_m'] == pytest.approx(0.0, abs=1e-12)
    assert figures['energy_wh'] == pytest.approx((t[-1] - 1200.0) / 1000.0)
    assert figures['pump_starts_per_h'] == pytest.approx(6.0)  # 1 in 600 s
    assert figures['valve_changes_per_h'] == pytest.approx(12.0)  # open and shut
    assert figures['depth_rms_m'] == pytest.approx(0.0, abs=1e-12)  # the last 600 s are still
    # The estimator's figures: none with ideal sensors; w off by 1 mm/s, the force learnt 95 %.
    assert all(math.isnan(v) for v in estimator_figures(trajectory, {}, 1200.0, 10.0).values())
    estimation = {'w_est': np.full(t.shape, 0.001),
                  'force_est': np.where(t >= 1230.0, 9.5, 0.0)}
    trajectory['w_mps'] = np.zeros(t.shape)
    figures = estimator_figures(trajectory, estimation, 1200.0, 10.0)
    assert figures['w_error_rms_mps'] == pytest.approx(0.001)
    assert figures['force_estimate_ratio'] == pytest.approx(0.95)
    assert math.isnan(estimator_figures(trajectory, estimation, 1200.0, math.nan)
                      ['force_estimate_ratio'])


def test_the_study_flies_each_kind_on_each_sensor_model():
    rows = hover_disturbance_study(
        VbsConfig(), kinds=('trim',), cases=(('+10 N', 'force', 10.0),), worlds=(),
        sensor_models=('ideal', 'realistic'), target_depth_m=50.0, hover_duration_s=300.0,
        step_at_s=300.0, nominal_depth_m=50.0, nominal_hover_s=60.0, processes=1)
    by_model = {row['sensors']: row for row in rows}
    assert set(by_model) == {'ideal', 'realistic'} and len(rows) == 2
    ideal, realistic = by_model['ideal'], by_model['realistic']
    assert math.isnan(ideal['w_error_rms_mps']) and math.isnan(ideal['force_estimate_ratio'])
    assert realistic['w_error_rms_mps'] <= 0.02
    assert realistic['force_estimate_ratio'] == pytest.approx(1.0, abs=0.1)
    assert ideal['max_error_m'] != realistic['max_error_m']
    assert ideal['nominal_overshoot_m'] != realistic['nominal_overshoot_m']
    assert ideal['completed'] and realistic['completed']
