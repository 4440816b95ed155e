# SPDX-License-Identifier: Apache-2.0
"""The trim kind: its rest point under a steady force is level and on depth, exactly."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vbs_ros.config import VbsConfig
from vbs_ros.config.loader import load_config
from vbs_ros.control.controller import DepthController
from vbs_ros.control.directive import ControlMode, Directive
from vbs_ros.control.trim import TrimRegulator
from vbs_ros.control.trim_design import EstimatedDisturbance, TrimDesign, trim_equilibrium
from vbs_ros.errors import ConfigError
from vbs_ros.plant.linear import linear_model
from vbs_ros.plant.state import DW1, DW2

ROOT = Path(__file__).resolve().parents[2]

CONFIG = VbsConfig().replace(**{'controller.kind': 'trim'})
HOLD = Directive(ControlMode.HOLD_DEPTH, target_depth_m=300.0)
L1, L2 = CONFIG.vehicle.tank1_lever_arm_m, CONFIG.vehicle.tank2_lever_arm_m


def design() -> TrimDesign:
    controller = DepthController.from_config(CONFIG)
    assert controller.kind == 'trim'
    return controller.design


@pytest.mark.parametrize('force_n', [10.0, -10.0, 30.0, 38.8])
def test_rest_point_under_a_steady_force_is_level_and_on_depth(force_n):
    gains = design()
    # A force at the centre of gravity, as tank water: d1 + d2 = F, L1 d1 = L2 d2.
    d = force_n * np.array([L2, L1]) / (L1 + L2)
    rest = trim_equilibrium(gains, d, target_depth_m=300.0)
    theta, w, q, z, dw1, dw2 = rest[:6]
    assert abs(theta) < 1e-12 and abs(w) < 1e-12 and abs(q) < 1e-12
    assert z == pytest.approx(300.0, abs=1e-9)
    assert (dw1, dw2) == pytest.approx(tuple(-d), rel=1e-9)  # dw1 + dw2 = -F, L2 : L1
    assert dw1 * L1 == pytest.approx(dw2 * L2, rel=1e-9)
    assert rest[8:] == pytest.approx(tuple(d), rel=1e-9)  # the estimate is the force


def test_rest_point_under_a_pitch_moment_is_level_too():
    gains = design()
    d = np.array([2.0, -2.0])  # a moment and no force
    rest = trim_equilibrium(gains, d, target_depth_m=50.0)
    assert abs(rest[0]) < 1e-12 and rest[3] == pytest.approx(50.0, abs=1e-9)
    assert rest[[DW1, DW2]] == pytest.approx((-2.0, 2.0), rel=1e-9)


def test_closed_loop_on_the_linear_model_settles_at_the_level_trim():
    """The controller object itself, stepped on the design model with a steady 10 N."""
    controller = DepthController.from_config(CONFIG)
    gains = controller.design
    A, B = np.array(gains.A), np.array(gains.B)
    d = 10.0 * np.array([L2, L1]) / (L1 + L2)
    push = np.zeros(6)
    push[[1, 2]] = gains.E @ d
    x = np.array([0.0, 0.0, 0.0, 300.0, 0.0, 0.0])
    dt = 0.1
    for k in range(6000):
        u = np.array(controller.update(k * dt, x, HOLD))
        x = x + dt * (A @ (x - [0, 0, 0, 300.0, 0, 0]) + B @ u + push)
    assert controller.integrating
    assert controller.trim.estimate_n == pytest.approx(tuple(d), rel=1e-6)
    # At rest within the deadband: the tanks within their start bands of the trim, so
    # level and on depth to within those (the hover goals: 0.5 deg, 0.1 m).
    band = max(gains.drain_band_n[0], gains.fill_band_n[0])
    assert abs(x[1]) < 2e-3
    assert abs(np.degrees(x[0])) < 0.5 and abs(x[3] - 300.0) < 0.1
    assert abs(x[DW1] + d[0]) <= band and abs(x[DW2] + d[1]) <= band


@pytest.mark.parametrize('example', ['de1', 'de2', 'de3'])
def test_moment_channel_is_a_decade_below_the_pitch_mode(example):
    """The lightly damped pitch mode is not followed into the trim, off the model too.

    Off the design model the observer reads the mode's unexplained pitch acceleration as a
    moment; a channel near the mode moves the set points with it, and the deadband's pulses
    keep the mode going (a pump start a minute, DE1 with z_G 25 % low and wM = 0.1 rad/s).
    """
    config = load_config(ROOT / 'config' / f'{example}.yaml')
    poles = np.linalg.eigvals(linear_model(config).A)
    pitch_mode_radps = max(abs(p) for p in poles if abs(p.imag) > 1e-9)
    assert config.controller.observer_moment_bandwidth_radps <= 0.1 * pitch_mode_radps


def test_an_estimated_force_is_trimmed_at_once_its_moment_through_the_low_pass():
    trim = TrimRegulator(design())
    wm = trim.design.estimate_moment_bandwidth_radps
    quiet = EstimatedDisturbance((0.0, 0.0), (0.0, 0.0), 0.0, (0.0, 0.0))
    trim.assume(0.0, quiet, True)
    force = 10.0 * np.array([L2, L1]) / (L1 + L2)  # 10 N at the centre of gravity
    moment = np.array([-1.0, 1.0])  # 1 N of water moved fore to aft: a pure moment
    dt = 0.1
    half = None
    for k in range(1, 3001):
        trim.assume(k * dt, quiet._replace(d_n=tuple(force + moment)), True)
        if k == 1:
            # The force is all there at the first step, the moment hardly begun.
            assert np.sum(trim.estimate_n) == pytest.approx(10.0, abs=1e-9)
            assert abs(trim.estimate_n[1] - force[1]) < 0.01
        if half is None and trim.estimate_n[1] - force[1] >= 0.5:  # half the moment's water
            half = k * dt
    assert trim.estimate_n == pytest.approx(tuple(force + moment), abs=1e-3)  # in 300 s
    # A second-order low-pass at wM with damping 0.7 is half-way at wM t = 1.43.
    assert trim.design.damping == 0.7
    assert half == pytest.approx(1.43 / wm, rel=0.03)
    trim.assume(300.1, quiet._replace(d_n=(0.0, 0.0)), False)  # an invalid step: kept
    assert trim.estimate_n == pytest.approx(tuple(force + moment), abs=1e-3)


@pytest.mark.parametrize('sign', [-1.0, 1.0])
def test_deadband_has_hysteresis_in_tank_water(sign):
    controller = DepthController.from_config(CONFIG)
    trim = controller.trim
    gains = controller.design
    start, stop = gains.drain_band_n if sign < 0.0 else gains.fill_band_n

    def speed(error):  # fine within the fine band, then fast
        knee = gains.fine_band_n
        return (gains.fine_gain_rpm_per_n * min(error, knee)
                + gains.tank_gain_rpm_per_n * max(error - knee, 0.0))

    def tank(error):  # the fore tank this far below (+) or above (-) its set point
        return (0.0, 0.0, 0.0, 300.0, -sign * error, 0.0)

    trim.observe(0.0, tank(0.0), True)
    assert trim.demand(tank(0.0), 300.0) == (0.0, 0.0)
    assert trim.demand(tank(0.9 * start), 300.0) == (0.0, 0.0)
    u1, u2 = trim.demand(tank(1.1 * start), 300.0)
    assert u1 == pytest.approx(sign * speed(1.1 * start)) and u2 == 0.0
    # Once running, it runs until within the stop band.
    assert trim.demand(tank(0.9 * start), 300.0)[0] == pytest.approx(sign * speed(0.9 * start))
    assert trim.demand(tank(0.5 * stop), 300.0) == (0.0, 0.0)
    assert trim.demand(tank(2.0), 300.0)[0] == pytest.approx(sign * speed(2.0))
    assert gains.fine_gain_rpm_per_n < gains.tank_gain_rpm_per_n


def test_observer_skips_invalid_states_and_keeps_its_estimate():
    controller = DepthController.from_config(CONFIG)
    trim = controller.trim
    sinking = (0.0, 0.0, 0.0, 300.0, 0.0, 0.0)
    for k in range(50):  # the vehicle accelerates down: a force the model lacks
        trim.observe(k * 0.1, (0.0, 0.001 * k, 0.0, 300.0, 0.0, 0.0), True)
    estimate = trim.estimate_n
    assert estimate[0] > 0.0 and estimate[1] > 0.0
    trim.observe(5.0, sinking, False)
    assert trim.estimate_n == estimate


def test_inverted_deadband_is_refused():
    with pytest.raises(ConfigError, match='trim_drain_stop_n'):
        DepthController.from_config(CONFIG.replace(**{'controller.trim_drain_start_n': 0.1,
                                                      'controller.trim_drain_stop_n': 0.2}))
