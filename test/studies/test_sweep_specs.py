# SPDX-License-Identifier: Apache-2.0
"""The shipped sweep specs (config/sweeps/), and ``vbs robustness`` flown on the engine."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from helpers import IDEAL_SENSORS

from vbs_ros.config import VbsConfig
from vbs_ros.studies.robustness import STUDY_SPECS, study_spec_file, weight_study
from vbs_ros.studies.sweep_spec import load_spec, parse_spec, plan_runs

SWEEPS = Path(__file__).resolve().parents[2] / 'config' / 'sweeps'


@pytest.mark.parametrize('path', sorted(SWEEPS.glob('*.yaml')), ids=lambda p: p.name)
def test_every_shipped_spec_is_valid(path: Path) -> None:
    spec = load_spec(path)
    assert len(plan_runs(spec)) == spec.runs >= 8


def test_the_monte_carlo_spec_draws_what_vbs_robustness_always_drew() -> None:
    # one generator, run after run, each key's factor uniform in 1 +- 0.2 narrowed to its
    # range, times the nominal value; the trim density follows the water
    spec = load_spec(study_spec_file('monte_carlo'))
    nominal = VbsConfig()
    rng = np.random.default_rng(0)
    for plan in plan_runs(spec)[:5]:
        for item in spec.inputs[:-1]:
            section, name = item.key.split('.')
            value = float(getattr(getattr(nominal, section), name))
            low, high = 0.8, 1.2
            if item.key == 'environment.water_density_kg_m3':
                low, high = 950.0 / value, 1100.0 / value
            assert plan.values[item.name] == value * float(rng.uniform(low, high))
        assert (plan.values['world:environment.trim_density_kg_m3']
                == plan.values['world:environment.water_density_kg_m3'])


def test_cases_and_factors(tmp_path: Path) -> None:
    spec = parse_spec({'sampling': 'grid', 'set': {'controller.kind': {'grid': ['lqr', 'lqi']}},
                       'cases': [{'case': 'a', 'set': {'controller.r_diag': {'factor': 2.0}}},
                                 {'case': 'b', 'world': {'vehicle.mass_kg': {
                                     'factor': 1.5, 'of': 'vehicle.iyy_kg_m2'}}}]},
                      tmp_path / 'spec.yaml')
    assert [tuple(p.values.values()) for p in plan_runs(spec)] == [
        ('lqr', 'a'), ('lqr', 'b'), ('lqi', 'a'), ('lqi', 'b')]
    assert spec.case('a').set == {'controller.r_diag': (1000.0, 1000.0)}
    assert spec.case('b').world == {'vehicle.mass_kg': 1.5 * 133.0}


def test_the_weight_study_gives_the_table_6_figures_of_vbs_robustness() -> None:
    assert set(STUDY_SPECS) == {'weights', 'disturbances', 'monte_carlo'}
    rows = weight_study(VbsConfig().replace(**IDEAL_SENSORS), processes=2)  # the paper's
    assert [(r['case'], r['kind']) for r in rows] == [
        (case, kind) for kind in ('lqr', 'lqi')
        for case in ('Eq. 34', 'Q x 1.25', 'Q x 1.5', 'R x 1.25', 'R x 1.5')]
    # as `vbs robustness` printed them before it flew on the sweep engine
    first, lqi = rows[0], rows[5]
    assert f"{first['overshoot_m']:.3g} {first['steady_state_error_m']:.3g}" == '0.64 0.142'
    assert f"{lqi['overshoot_m']:.3g} {lqi['offset_m']:.3g}" == '0.313 -0.00105'
    assert all(r['completed'] and r['verdict'] == 'completed' for r in rows)
