# SPDX-License-Identifier: Apache-2.0
"""The contract's floor: lockstep steps on every contract topic, with and without a recorder."""

from __future__ import annotations

import math

import pytest

pytestmark = pytest.mark.ros


@pytest.mark.parametrize('sensors_model', ['ideal', 'realistic'])
@pytest.mark.parametrize('recording', [False, True])
def test_floor_runs_the_contract(recording: bool, sensors_model: str) -> None:
    from vbs_ros.bench.floor import NOT_PER_STEP, measure_floor_step_us, step_topics
    from vbs_ros.nodes.topics import REALISTIC_ONLY, TOPICS

    steps = 50
    result = measure_floor_step_us(steps=steps, recording=recording,
                                   sensors_model=sensors_model)
    assert math.isfinite(result.step_us) and result.step_us > 0.0
    # The 1 Hz health is not in a step, nor the realistic sensors' topics in an ideal one.
    contract = {t.name for t in TOPICS} - NOT_PER_STEP
    if sensors_model == 'ideal':
        contract -= REALISTIC_ONLY
    assert NOT_PER_STEP == {'/diagnostics'}
    assert set(result.published) == contract
    for topic in step_topics(sensors_model):  # each step publishes each; the latched once
        assert result.published[topic.name] == (1 if topic.latched else steps), topic.name
    if recording:
        assert set(result.recorded) == contract
        assert all(count > 0 for count in result.recorded.values()), result.recorded
    else:
        assert result.recorded == {}


def test_a_floor_for_an_unknown_sensor_model_is_refused() -> None:
    from vbs_ros.bench.floor import measure_floor_step_us

    with pytest.raises(ValueError, match="sensors.model 'perfect'"):
        measure_floor_step_us(steps=5, sensors_model='perfect')
