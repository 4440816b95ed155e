# SPDX-License-Identifier: Apache-2.0
"""``vbs lqr``, ``vbs mission --offline`` and ``vbs robustness``: their JSON and their errors."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from vbs_ros.cli import main
from vbs_ros.cli.mission import STABLE_KEYS
from vbs_ros.config.loader import read_yaml
from vbs_ros.studies.hover_study import hover_offset
from vbs_ros.studies.robustness import markdown_table, study_spec_file

CONFIG = Path(__file__).resolve().parents[2] / 'config'


def run_json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_lqr_paper_json(capsys):
    out = run_json(capsys, ['lqr', '--model', 'paper', '--json'])
    assert len(out['K']) == 2 and all(len(row) == 6 for row in out['K'])
    assert len(out['closed_loop_poles']) == 6 and out['stable'] is True
    assert all(len(p) == 2 for p in out['closed_loop_poles'])
    assert max(out['pole_relative_errors']) <= 0.20
    assert all(abs(r - 1.0) <= 0.25 for row in out['gain_ratio'] for r in row)


@pytest.mark.parametrize('model', ['de1', 'de2', 'de3'])
def test_lqr_design_examples_each_have_their_own_stable_gains(capsys, model):
    out = run_json(capsys, ['lqr', '--model', model, '--json'])
    assert out['stable'] and out['model'] == model.upper()
    lqi = run_json(capsys, ['lqr', '--model', model, '--kind', 'lqi', '--json'])
    assert lqi['stable'] and len(lqi['closed_loop_poles']) == 8
    assert np.shape(lqi['Ki']) == (2, 2)
    depth = run_json(capsys, ['lqr', '--model', model, '--kind', 'lqi_depth', '--json'])
    assert depth['stable'] and np.shape(depth['Ki']) == (2, 1)


def test_mission_offline_json_and_outputs(capsys, tmp_path):
    out = run_json(capsys, ['mission', '--offline', '--config', str(CONFIG / 'de1.yaml'),
                            '--set', 'sensors.model=ideal',
                            '--target-depth-m', '40', '--hover-s', '60', '--json',
                            '--out', str(tmp_path)])
    assert list(out)[:len(STABLE_KEYS)] == list(STABLE_KEYS)
    assert out['target_depth_m'] == 40.0 and out['completed']
    assert out['phases'][0] == {'phase': 'SINK', 't_start_s': 0.0}
    assert out['real_time_factor'] > 0.0
    with (tmp_path / 'trajectory.csv').open() as handle:
        rows = list(csv.reader(handle))
    assert rows[0][:7] == ['t_s', 'theta_rad', 'w_mps', 'q_radps', 'z_m', 'dw1_n', 'dw2_n']
    assert 'command1_rpm' in rows[0] and 'valve2' in rows[0] and rows[0][-1] == 'phase'
    assert len(rows) - 1 == round(out['sim_time_s'] / 0.1)
    for name in ('mission.png', 'pumps.png'):
        assert (tmp_path / name).read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    assert 'estimate_png' not in out['files']  # ideal sensors: the estimate is the truth


def test_mission_offline_on_realistic_sensors_plots_the_estimate(capsys, tmp_path):
    out = run_json(capsys, ['mission', '--offline', '--set', 'sensors.model=realistic',
                            '--target-depth-m', '40', '--hover-s', '60', '--json',
                            '--out', str(tmp_path)])
    assert out['completed'] and out['failsafe'] == ''
    assert out['files']['estimate_png'] == str(tmp_path / 'estimate.png')
    assert (tmp_path / 'estimate.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_mission_refused_goal_exits_2_with_the_reason(capsys):
    assert main(['mission', '--offline', '--target-depth-m', '500']) == 2
    assert 'beyond the depth rating' in capsys.readouterr().err


def test_robustness_weights_json(capsys):
    out = run_json(capsys, ['robustness', '--only', 'weights', '--set',
                            'mission.target_depth_m=30', '--set', 'mission.hover_duration_s=60',
                            '--processes', '2', '--json'])
    rows = out['weights']
    cases = [c['case'] for c in read_yaml(study_spec_file('weights'), 'sweep spec')['cases']]
    assert len(cases) == 5
    assert [(r['case'], r['kind']) for r in rows] == [
        (case, kind) for kind in ('lqr', 'lqi') for case in cases]
    assert all(r['completed'] and r['pump_speeds_feasible'] for r in rows)


def test_markdown_and_offset_helpers():
    table = markdown_table([{'a': 1.23456, 'b': 'x'}], ['a', 'b'])
    assert table.splitlines() == ['| a | b |', '|---|---|', '| 1.23 | x |']
    trajectory = {'t_s': [0.0, 1.0, 2.0], 'phase': ['HOVER'] * 3, 'z_m': [9.0, 11.0, 12.0]}
    assert hover_offset(trajectory, 10.0, window_s=1.0) == pytest.approx(1.5)
