# SPDX-License-Identifier: Apache-2.0
"""The sensor models: seeded, sampled and held, biased, quantised, depth from pressure."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vbs_ros.config import VbsConfig
from vbs_ros.errors import ConfigError
from vbs_ros.estimation.sensors import SensorChannel, SensorSuite

REALISTIC = VbsConfig().replace(**{'sensors.model': 'realistic'})
X = (0.01, 0.02, -0.003, 300.0, 4.0, -2.0)


def _readings(config: VbsConfig, steps: int = 50) -> list[tuple[float, ...]]:
    suite = SensorSuite.from_config(config)
    return [tuple(suite.measure(k, X)[:5]) for k in range(steps)]


def test_same_seed_same_readings_other_seed_other_readings():
    assert _readings(REALISTIC) == _readings(REALISTIC)
    other = REALISTIC.replace(**{'sensors.seed': 2})
    assert _readings(REALISTIC) != _readings(other)


def test_a_slow_sensor_holds_its_last_sample():
    slow = REALISTIC.replace(**{'sensors.pressure_rate_hz': 2.0})
    suite = SensorSuite.from_config(slow)  # pressure 2 Hz, AHRS 10 Hz, level 1 Hz at 0.1 s
    assert suite.periods == (5, 1, 10)
    got = [suite.measure(k, X) for k in range(20)]
    assert [m.new_depth for m in got[:6]] == [True, False, False, False, False, True]
    assert all(m.depth_m == got[0].depth_m for m in got[:5])
    assert got[5].depth_m != got[0].depth_m
    assert all(m.tank1_n == got[0].tank1_n for m in got[:10])
    assert all(m.new_ahrs for m in got)


def test_depth_is_pressure_converted_with_the_assumed_density():
    quiet = {'sensors.pressure_noise_pa': 0.0, 'sensors.pressure_bias_pa': 0.0,
             'sensors.pressure_quantum_pa': 0.0}
    exact = SensorSuite.from_config(REALISTIC.replace(**quiet)).measure(0, X)
    assert exact.depth_m == pytest.approx(300.0, abs=1e-9)
    # Water 1 % lighter than the sensor assumes: the depth reads 1 % short.
    world = VbsConfig().replace(**{'environment.water_density_kg_m3': 1025.0 * 0.99})
    suite = SensorSuite.from_config(REALISTIC.replace(**quiet), world)
    assert suite.measure(0, X).depth_m == pytest.approx(297.0, rel=1e-9)
    biased = REALISTIC.replace(**{**quiet, 'sensors.pressure_bias_pa': 1025.0 * 9.81 * 0.1})
    assert SensorSuite.from_config(biased).measure(0, X).depth_m == pytest.approx(300.1)


def test_depth_conversion_is_the_sensors_own_whatever_the_world():
    """sim_node has only the world's parameters: the conversion must not come from them."""
    quiet = REALISTIC.replace(**{'sensors.pressure_noise_pa': 0.0, 'sensors.pressure_bias_pa': 0.0,
                                 'sensors.pressure_quantum_pa': 0.0})
    world = quiet.replace(**{'environment.atmospheric_pressure_pa': 102325.0,
                             'environment.gravity_mps2': 9.81 * 1.005})
    vehicle_side = SensorSuite.from_config(quiet, world).measure(0, X).depth_m
    world_side = SensorSuite.from_config(world).measure(0, X).depth_m
    assert world_side == vehicle_side
    # 1000 Pa more at the surface than the sensor subtracts, and g 0.5 % larger: deeper.
    assert vehicle_side == pytest.approx(300.0 * 1.005 + 1000.0 / (1025.0 * 9.81), rel=1e-9)


def test_noise_and_bias_have_their_figures():
    channel = SensorChannel(noise_sd=0.5, bias=2.0, quantum=0.0)
    rng = np.random.default_rng(0)
    readings = np.array([channel.read(1.0, float(n)) for n in rng.standard_normal(20000)])
    assert readings.mean() == pytest.approx(3.0, abs=0.02)
    assert readings.std() == pytest.approx(0.5, rel=0.03)
    rounded = SensorChannel(noise_sd=0.0, bias=0.0, quantum=0.25)
    assert rounded.read(1.1, 0.0) == 1.0
    assert rounded.read(1.2, 0.0) == 1.25
    assert rounded.variance == pytest.approx(0.25 ** 2 / 12.0)


def test_the_level_sensor_sees_the_water_and_its_bias():
    suite = SensorSuite.from_config(REALISTIC.replace(**{'sensors.level_noise_n': 0.0}))
    m = suite.measure(0, X)
    bias = REALISTIC.sensors.level_bias_n
    quantum = REALISTIC.sensors.level_quantum_n
    assert m.tank1_n == pytest.approx(4.0 + bias, abs=quantum / 2 + 1e-12)
    assert m.tank2_n == pytest.approx(-2.0 + bias, abs=quantum / 2 + 1e-12)
    assert math.isfinite(m.pitch_rad) and math.isfinite(m.pitch_rate_radps)


def test_the_schema_refuses_an_unknown_model_and_a_negative_noise():
    with pytest.raises(ConfigError, match='sensors.model'):
        VbsConfig().replace(**{'sensors.model': 'perfect'})
    with pytest.raises(ConfigError, match='sensors.pressure_noise_pa'):
        VbsConfig().replace(**{'sensors.pressure_noise_pa': -1.0})


def test_the_accelerometer_reads_the_mean_acceleration_less_gravity_and_its_bias():
    quiet = REALISTIC.replace(**{'sensors.accel_noise_mps2': 0.0, 'sensors.accel_bias_walk': 0.0,
                                 'sensors.accel_quantum_mps2': 0.0})
    suite = SensorSuite.from_config(quiet)
    g = quiet.environment.gravity_mps2
    bias = quiet.sensors.accel_bias_mps2
    theta = X[0]
    assert suite.measure(0, X).heave_accel_mps2 == pytest.approx(-g * math.cos(theta) + bias)
    faster = (theta, X[1] + 0.003, *X[2:])  # w up by 3 mm/s over the 0.1 s interval
    assert suite.measure(1, faster).heave_accel_mps2 == pytest.approx(
        0.03 - g * math.cos(theta) + bias)


def test_the_accelerometer_leaves_the_other_draws_as_they_were():
    suite = SensorSuite.from_config(REALISTIC)  # pressure and AHRS each step, level each 10th
    rng = np.random.default_rng(REALISTIC.sensors.seed)  # the draws without an accelerometer
    for k in range(30):
        m = suite.measure(k, X)
        depth_draw = rng.standard_normal()
        theta_draw, rate_draw = rng.standard_normal(2)
        if k % 10 == 0:
            level_draws = rng.standard_normal(2)
        p = suite.pressure.read(suite.water.pressure_at(X[3]), float(depth_draw))
        assert m.depth_m == (p - REALISTIC.environment.atmospheric_pressure_pa) / (
            REALISTIC.sensors.assumed_density_kg_m3 * REALISTIC.environment.gravity_mps2)
        assert m.pitch_rad == suite.pitch.read(X[0], float(theta_draw))
        assert m.pitch_rate_radps == suite.gyro.read(X[2], float(rate_draw))
        assert m.tank2_n == suite.level.read(X[5], float(level_draws[1]))
    suite = SensorSuite.from_config(REALISTIC)
    accel = [suite.measure(k, X).heave_accel_mps2 for k in range(200)]
    g = REALISTIC.environment.gravity_mps2
    spread = np.std(np.array(accel) + g * math.cos(X[0]))
    assert spread == pytest.approx(REALISTIC.sensors.accel_noise_mps2, rel=0.2)
