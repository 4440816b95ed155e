# SPDX-License-Identifier: Apache-2.0
"""The state estimator: ideal sensors pass the truth through; on realistic ones it tracks it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import IDEAL_SENSORS
from scipy.linalg import expm

from vbs_ros.config import VbsConfig
from vbs_ros.control.controller import design_model
from vbs_ros.estimation.kalman import KalmanEstimator, discretise
from vbs_ros.estimation.sensors import SensorSuite
from vbs_ros.faults import ExternalForce
from vbs_ros.sim.offline import run_offline
from vbs_ros.sim.step import StateSensing

IDEAL = VbsConfig().replace(**IDEAL_SENSORS)
REALISTIC = IDEAL.replace(**{'sensors.model': 'realistic'})
#: A short dive: 50 m, hover from about 82 s (within 0.5 m from about 200 s) to 498 s.
DIVE = {'target_depth_m': 50.0, 'hover_duration_s': 300.0}
STEP_AT_S = 300.0
RUNS: dict[str, object] = {}


def flown(name):
    """The short dive with a +10 N step at 300 s, once per configuration."""
    if name not in RUNS:
        config = {'ideal': IDEAL, 'realistic': REALISTIC,
                  'ideal, other figures': IDEAL.replace(**{
                      'sensors.seed': 7, 'sensors.pressure_noise_pa': 500.0,
                      'sensors.level_bias_n': -2.0, 'sensors.force_walk': 3.0})}[name]
        RUNS[name] = run_offline(config, faults=(ExternalForce(at_s=STEP_AT_S, force_n=10.0),),
                                 **DIVE)
    return RUNS[name]


def test_ideal_sensors_hand_on_the_true_state_itself():
    sensing = StateSensing(IDEAL)
    x = (0.01, 0.02, 0.003, 42.0, 1.0, -1.0)
    assert sensing.estimate(0, x, True, (0.0, 0.0)) is x
    assert sensing.estimate(1, x, False, (1.0, 2.0)) is x
    assert sensing.sensors is None and sensing.last is None


def test_with_ideal_sensors_their_figures_change_nothing():
    a, b = flown('ideal'), flown('ideal, other figures')
    assert a.trajectory.keys() == b.trajectory.keys()
    for name, column in a.trajectory.items():
        assert np.array_equal(column, b.trajectory[name]), name
    assert a.estimation == {} == b.estimation


def test_realistic_sensors_fly_on_the_estimate_and_are_deterministic():
    run = flown('realistic')
    again = run_offline(REALISTIC, faults=(ExternalForce(at_s=STEP_AT_S, force_n=10.0),),
                        **DIVE)
    for name, column in run.trajectory.items():
        assert np.array_equal(column, again.trajectory[name]), name
    assert not np.array_equal(run.trajectory['z_m'], flown('ideal').trajectory['z_m'])
    assert run.summary['completed'] and run.summary['failsafe'] == ''  # no trip on noise
    assert len(run.estimation['t_s']) == len(run.trajectory['t_s'])


def test_the_estimate_tracks_w_and_converges_on_a_step_disturbance():
    run = flown('realistic')
    t = run.trajectory['t_s']
    hovering = run.trajectory['phase'].astype(str) == 'HOVER'
    # The hover time counts from the first time within 0.5 m (the braking approach before
    # it is where the linear model misses most of the drag).
    held = hovering & (t >= t[np.flatnonzero(
        hovering & (np.abs(run.trajectory['z_m'] - 50.0) <= 0.5))[0]])
    w_error = run.estimation['w_est'] - run.trajectory['w_mps']
    assert np.sqrt(np.mean(w_error[held] ** 2)) <= 0.005
    assert np.sqrt(np.mean(w_error[hovering] ** 2)) <= 0.02
    force = run.estimation['force_est']
    before = force[np.searchsorted(t, STEP_AT_S) - 1]
    after = force[np.searchsorted(t, STEP_AT_S + 60.0)]
    assert after - before == pytest.approx(10.0, rel=0.1)
    sd = run.estimation['force_sd']
    assert np.all(sd[hovering] > 0.0)
    assert sd[np.searchsorted(t, STEP_AT_S + 60.0)] < 0.5  # the step is learnt, and known


def test_the_discrete_model_is_the_exponential_of_the_continuous_one():
    model = design_model(IDEAL)
    density = np.array([0.0, 1e-3, 2e-3, 0.0, 0.0, 0.0, 0.1, 0.05, 1e-4, 0.0, 0.0])
    phi, gamma, qd = discretise(model, (0.7, 0.6), 0.1, density)
    assert np.allclose(phi[:6, :6], expm(np.asarray(model.A) * 0.1), atol=1e-12)
    assert np.allclose(gamma[4:6], np.eye(2) * 0.1)
    # A random walk alone over one step: variance density^2 dt.
    assert qd[6, 6] == pytest.approx(0.1 ** 2 * 0.1, rel=1e-9)
    assert qd[7, 7] == pytest.approx(0.05 ** 2 * 0.1, rel=1e-9)
    assert qd[8, 8] == pytest.approx(1e-4 ** 2 * 0.1, rel=1e-9)
    assert np.array_equal(phi[8], np.eye(11)[8])  # the bias moves nothing, nothing moves it
    # An unexplained flow fills its own tank, as a flow held over the step does.
    assert np.allclose(phi[4:6, 9:11], gamma[4:6], atol=1e-12)
    assert np.array_equal(phi[9:11, 9:11], np.eye(2))
    walk = density.copy()
    walk[9:11] = 0.2
    qd_leak = discretise(model, (0.7, 0.6), 0.1, walk)[2] - qd
    assert qd_leak[9, 9] == pytest.approx(0.2 ** 2 * 0.1, rel=1e-9)
    assert qd_leak[4, 4] == pytest.approx(0.2 ** 2 * 0.1 ** 3 / 3, rel=1e-6)  # integrated walk
    assert np.allclose(qd, qd.T) and np.all(np.linalg.eigvalsh(qd) >= -1e-15)


def test_a_dropout_predicts_without_measurements():
    sensors = SensorSuite.from_config(REALISTIC)
    kf = KalmanEstimator(REALISTIC, sensors)
    x = (0.0, 0.0, 0.0, 100.0, 0.0, 0.0)
    for k in range(50):
        kf.step((0.0, 0.0), sensors.measure(k, x), True)
    sd_before = kf.estimate.sd
    for k in range(50, 60):
        kf.step((0.0, 0.0), sensors.measure(k, x), False)
    assert kf.estimate.sd[3] > sd_before[3]  # depth no longer measured: less certain


def test_the_step_detector_fires_on_a_force_step_and_not_on_noise():
    sensors = SensorSuite.from_config(REALISTIC)
    kf = KalmanEstimator(REALISTIC, sensors)
    truth = np.zeros(11)
    truth[3] = 300.0
    for k in range(6000):  # 600 s of hover on noise alone, then a +10 N step
        if k == 6000 - 600:
            assert kf.jumps == 0
            truth[6] = 10.0
        kf.step((0.0, 0.0), sensors.measure(k, tuple(truth[:6])), True)
        truth = kf.phi @ truth
    assert kf.jumps >= 1
    assert kf.estimate.force_n == pytest.approx(10.0, abs=1.0)


def _seconds_to_see_a_step(config: VbsConfig) -> tuple[float, float]:
    """After a +10 N step in a 300 m hover: when the detector fires, when the estimate is 5 N."""
    sensors = SensorSuite.from_config(config)
    kf = KalmanEstimator(config, sensors)
    truth = np.zeros(11)
    truth[3] = 300.0
    step_at = 600  # 60 s of hover on noise alone first
    seen = half = math.inf
    for k in range(step_at + 100):
        if k == step_at:
            assert kf.jumps == 0
            truth[6] = 10.0
        kf.step((0.0, 0.0), sensors.measure(k, tuple(truth[:6])), True)
        after_s = (k - step_at) * config.sim.step_s
        if kf.jumps and seen == math.inf:
            seen = after_s
        if k >= step_at and kf.estimate.force_n > 5.0 and half == math.inf:
            half = after_s
        truth = kf.phi @ truth
    return seen, half


def test_the_accelerometer_sees_a_force_step_sooner_than_the_depth_alone():
    seen, half = _seconds_to_see_a_step(REALISTIC)
    # An accelerometer a thousand times noisier tells the filter nothing: the depth alone.
    depth_seen, depth_half = _seconds_to_see_a_step(
        REALISTIC.replace(**{'sensors.accel_noise_mps2': 5.0}))
    assert seen <= 1.0  # a few samples: the depth has moved 4 mm, less than its noise
    assert depth_seen >= 1.5  # the depth alone: once it has moved several times its noise
    assert depth_seen >= 2.0 * seen
    assert half < depth_half


def _leak_followed(config: VbsConfig) -> tuple[float, float, float]:
    """The estimated leak, the tank's error and its deviation (N/s, N, N) after a leak.

    0.05 kg/s into the fore tank for the last 120 s of a 300 m hover, after 600 s on noise.
    """
    sensors = SensorSuite.from_config(config)
    kf = KalmanEstimator(config, sensors)
    truth = np.zeros(11)
    truth[3] = 300.0
    for k in range(7200):
        if k == 6000:
            truth[9] = 0.05 * config.environment.gravity_mps2
        kf.step((0.0, 0.0), sensors.measure(k, tuple(truth[:6])), True)
        truth = kf.phi @ truth
    estimate = kf.estimate
    return estimate.leak_n_per_s[0], estimate.x[4] - truth[4], estimate.sd[4]


def test_a_leak_is_found_by_its_level_detector_and_followed():
    leak, error, sd = _leak_followed(REALISTIC)
    assert leak == pytest.approx(0.05 * 9.81, rel=0.02)
    assert abs(error) < 1.0 and sd < 0.5  # the level sensor's offset (0.3 N) and noise
    # Without a detector the filter trusts its count of the flows: the leak is never seen.
    leak, error, _ = _leak_followed(REALISTIC.replace(**{'sensors.level_jump_threshold': 1e6}))
    assert leak == 0.0 and error < -50.0


def test_the_level_detectors_are_quiet_on_noise_and_a_force_step():
    sensors = SensorSuite.from_config(REALISTIC)
    kf = KalmanEstimator(REALISTIC, sensors)
    truth = np.zeros(11)
    truth[3] = 300.0
    for k in range(12000):  # 1200 s of hover, a +10 N step after 600 s
        if k == 6000:
            truth[6] = 10.0
        kf.step((0.0, 0.0), sensors.measure(k, tuple(truth[:6])), True)
        truth = kf.phi @ truth
    assert kf.jumps >= 1 and kf.leak_jumps == 0 and kf.estimate.leak_n_per_s == (0.0, 0.0)
