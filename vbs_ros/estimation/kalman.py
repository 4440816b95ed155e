# SPDX-License-Identifier: Apache-2.0
r"""The state estimator: a linear discrete Kalman filter over the vertical-plane model.

The state is the vehicle's with a disturbance force and pitch moment, the accelerometer's
bias and the water each tank takes without its pump,
:math:`s = (\theta, w, q, z, dw_1, dw_2, F, M, b, l_1, l_2)` (rad, m/s, rad/s, m, N, N, N,
N m, m/s^2, N/s, N/s); the model is the one the controller is designed on
(:func:`vbs_ros.control.controller.design_model`: Eq. 25 linearised, or Eq. 33), with the
pump flows as known inputs and the disturbance as random walks:

.. math::

    \dot x = A x + G (F, M)^T + [0; 0; 0; 0; f_1 + l_1; f_2 + l_2] + w_x, \qquad
    \dot F = w_F, \quad \dot M = w_M, \quad \dot b = w_b, \quad \dot l_i = w_l,

:math:`G = E T^{-1}` the heave and pitch acceleration of a force and a moment
(:math:`E` the tank columns of :math:`A`, :math:`T` from the lever arms,
:func:`vbs_ros.control.trim_design.force_moment_matrix`). :math:`F` is positive down; it includes
what the linear model misses (the quadratic cross-flow drag, a density other than the trim
density). :math:`l_i` is water that enters tank i (N/s; negative: leaves) other than the
flow the driver counts: a leak, or a pump that delivers other than its displacement says.
Without it the filter would trust its count of the flows over the level sensor for ever, and
a leaking tank's estimate would stay where the count puts it. White noise drives w and q
(``sensors.heave_process_noise``, ``sensors.pitch_process_noise``) and the random walks
(``sensors.force_walk``, ``sensors.moment_walk``, the bias's ``sensors.accel_bias_walk``,
the unexplained flows' ``sensors.leak_walk``, 0 by default: the level noise a walk lets into
the tank estimates reaches the trim's deadband, and a leak is a step the detectors below
find); the model is discretised
over the control step exactly (matrix exponential, the flows held over the step, Van Loan's
method for the process noise).

A step of the disturbance (a weight taken on, water of another density) is far faster than
a random walk slow enough to leave the hover quiet, so the filter watches its depth and its
accelerometer innovations for one, and each tank level's for a leak starting: a two-sided
CUSUM of each one's normalised innovations
:math:`r = \nu / \sqrt{S}` (:math:`g^\pm = \max(0, g^\pm \pm r - 1/2)`, a shift of one
standard deviation sought) raises an alarm at ``sensors.jump_threshold`` (depth),
``sensors.accel_jump_threshold`` (accelerometer) or ``sensors.level_jump_threshold`` (a
tank level). The sum that raised it was last zero n steps before: the estimate of when the
force (or the leak) changed. A step :math:`\delta F` then would have moved the state by
:math:`v \delta F`, :math:`v = \Phi^n e_F` (the force, and the heave speed and depth it has
made since), so the covariance takes :math:`J^2 v v^T`, ``J`` = ``sensors.jump_force_n``, and
the depth and accelerometer sums start again: the next depth samples move the force, w and z
together, along what such a step does. A leak the same, with :math:`e_{l_i}` and
``sensors.jump_leak_n_per_s``, and its own tank's sums.

The measurements are those of :class:`~vbs_ros.estimation.sensors.SensorSuite`: depth,
pitch, pitch rate, the heave specific force and the two tank levels, each used when its
sensor gives a new sample, with the variance of its noise and resolution. The specific force
with gravity's projection added back, :math:`f + g \cos\hat\theta`, is the mean heave
acceleration over the sample interval :math:`T` plus the bias; over the model it is linear in
the state, :math:`(w_k - w_{k-P})/T + b = e_w^T (I - \Phi^{-P}) s_k / T + b` (P steps a
sample; the flows' part of that increment, :math:`10^{-5}` m/s^2 and less, is left out). A
force step shows in it at the next sample, not once it has moved the depth. w is not
measured: it is estimated from the depth, the acceleration, the model and the flows.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import expm

from vbs_ros.control.controller import design_model
from vbs_ros.control.trim_design import EstimatedDisturbance, force_moment_matrix
from vbs_ros.plant.state import DW1, DW2, THETA, Q, W, Z

if TYPE_CHECKING:
    from vbs_ros.config.schema import VbsConfig
    from vbs_ros.estimation.sensors import Measurement, SensorSuite
    from vbs_ros.plant.linear import LinearModel

__all__ = ['SETTLED_W_SD_MPS', 'STATES', 'Estimate', 'KalmanEstimator', 'discretise']

#: The filter's states, in order.
STATES = ('theta', 'w', 'q', 'z', 'dw1', 'dw2', 'force', 'moment', 'accel_bias', 'leak1',
          'leak2')
_F, _M, _B, _L1, _L2 = 6, 7, 8, 9, 10
_N = len(STATES)
#: The filter has settled from its first readings once its w is known to this (m/s): 5 to 7 s
#: into a DE1 dive. Before, its force and w are its start, not the vehicle's.
SETTLED_W_SD_MPS = 0.002


class Estimate(NamedTuple):
    r"""The estimate of one step.

    Attributes
    ----------
    x : tuple of float
        ``(theta, w, q, z, dw1, dw2)`` (rad, m/s, rad/s, m, N, N).
    force_n, moment_n_m : float
        The disturbance force (N, positive down) and pitch moment (N m, positive nose up).
    accel_bias_mps2 : float
        The accelerometer's heave bias (m/s^2).
    leak_n_per_s : (float, float)
        The water entering the fore and aft tank other than the pump's counted flow (N/s,
        positive filling): a leak.
    disturbance_n : (float, float)
        The same as the water in the fore and aft tank that would make them (N), the
        :math:`\hat d` of the trim kind (:mod:`vbs_ros.control.trim`).
    sd : tuple of float
        The standard deviation of each of :data:`STATES` (the covariance's diagonal).
    disturbance_sd_n : (float, float)
        The standard deviations of ``disturbance_n`` (N).
    """

    x: tuple[float, ...]
    force_n: float
    moment_n_m: float
    accel_bias_mps2: float
    leak_n_per_s: tuple[float, float]
    disturbance_n: tuple[float, float]
    sd: tuple[float, ...]
    disturbance_sd_n: tuple[float, float]

    @property
    def leak_sd_n_per_s(self) -> tuple[float, float]:
        """The standard deviations of ``leak_n_per_s`` (N/s)."""
        return self.sd[_L1], self.sd[_L2]

    def for_trim(self) -> EstimatedDisturbance:
        """What the trim kind takes of it (:meth:`~vbs_ros.control.trim.TrimRegulator.assume`)."""
        sd = self.sd
        return EstimatedDisturbance(self.disturbance_n, self.disturbance_sd_n, sd[W],
                                    (sd[DW1], sd[DW2]))


def discretise(model: LinearModel, lever_arms_m: tuple[float, float], step_s: float,
               noise_density: NDArray[np.float64]
               ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The filter's model over one step: transition, input (the flows) and process noise.

    Parameters
    ----------
    model : LinearModel
        The vehicle's linear model.
    lever_arms_m : (float, float)
        :math:`L_1`, :math:`L_2` (m).
    step_s : float
        The step (s).
    noise_density : ndarray, shape (11,)
        Standard deviation of the white noise driving each state, per square root of a
        second.

    Returns
    -------
    Phi, Gamma, Qd : ndarray, shape (11, 11), (11, 2), (11, 11)
    """
    a = np.zeros((_N, _N))
    a[:6, :6] = model.A
    e = np.asarray(model.A, dtype=float)[[W, Q]][:, [DW1, DW2]]
    a[[W, Q], _F:_B] = e @ np.linalg.inv(force_moment_matrix(lever_arms_m))
    a[DW1, _L1] = a[DW2, _L2] = 1.0
    b = np.zeros((_N, 2))
    b[DW1, 0] = b[DW2, 1] = 1.0
    joint = np.zeros((_N + 2, _N + 2))
    joint[:_N, :_N] = a
    joint[:_N, _N:] = b
    block = expm(joint * step_s)
    phi = block[:_N, :_N]
    gamma = block[:_N, _N:]
    # Van Loan: the exponential of [[-A, Qc], [0, A']] dt holds Phi^-1 Qd in its corner.
    qc = np.diag(np.asarray(noise_density, dtype=float) ** 2)
    van_loan = np.zeros((2 * _N, 2 * _N))
    van_loan[:_N, :_N] = -a
    van_loan[:_N, _N:] = qc
    van_loan[_N:, _N:] = a.T
    corner = expm(van_loan * step_s)
    qd = phi @ corner[:_N, _N:]
    return phi, gamma, 0.5 * (qd + qd.T)


class KalmanEstimator:
    """The filter of one run (what the vehicle's estimator owns).

    Parameters
    ----------
    config : VbsConfig
        The design model and the lever arms, ``sim.step_s``, the ``sensors.*`` process noise,
        ``environment.gravity_mps2`` (what the accelerometer's reading is corrected by).
    sensors : SensorSuite
        The sensors it reads: the variance of each measurement, the accelerometer's interval.
    """

    def __init__(self, config: VbsConfig, sensors: SensorSuite) -> None:
        params = config.sensors
        vehicle = config.vehicle
        density = np.zeros(_N)
        density[W] = params.heave_process_noise
        density[Q] = params.pitch_process_noise
        density[_F] = params.force_walk
        density[_M] = params.moment_walk
        density[_B] = params.accel_bias_walk
        density[[_L1, _L2]] = params.leak_walk
        arms = (vehicle.tank1_lever_arm_m, vehicle.tank2_lever_arm_m)
        self.phi, self.gamma, self.qd = discretise(design_model(config), arms,
                                                   config.sim.step_s, density)
        self._t_inv = np.linalg.inv(force_moment_matrix(arms))
        self.variances = (sensors.depth_variance_m2, sensors.pitch.variance,
                          sensors.gyro.variance, sensors.level.variance, sensors.accel.variance)
        self._rows = np.eye(_N)
        # The mean acceleration over the accelerometer's interval, and its bias.
        period = sensors.periods[1]
        back = np.linalg.matrix_power(np.linalg.inv(self.phi), period)
        self.accel_row = (self._rows[W] - back[W]) / sensors.accel_interval_s
        self.accel_row[_B] = 1.0
        self.gravity_mps2 = config.environment.gravity_mps2
        # Each innovation channel's step detector: its alarm level, the state that stepped,
        # the variance that step gets, and the channels that start again with it (a force
        # step shows in the depth and the accelerometer alike; a leak in its own tank).
        force = (_F, params.jump_force_n ** 2, (0, 1))
        self._detectors = (
            (params.jump_threshold, *force), (params.accel_jump_threshold, *force),
            (params.level_jump_threshold, _L1, params.jump_leak_n_per_s ** 2, (2,)),
            (params.level_jump_threshold, _L2, params.jump_leak_n_per_s ** 2, (3,)))
        self._initial_sd = np.array([0.0, 0.05, 0.0, 0.0, 0.0, 0.0, 10.0, 5.0,
                                     abs(params.accel_bias_mps2), 0.0, 0.0])
        self.reset()

    def reset(self) -> None:
        """Forget the estimate (a new run): the next step starts from its measurements."""
        self.s = np.zeros(_N)
        self.P = np.zeros((_N, _N))
        self._started = False
        self._cusum = [[0.0, 0.0] for _ in self._detectors]
        self._since = [[0, 0] for _ in self._detectors]
        self._k = 0
        self.jumps = 0
        self.leak_jumps = 0

    @property
    def estimate(self) -> Estimate:
        """The current estimate with its standard deviations."""
        s = self.s
        sd = np.sqrt(np.maximum(np.diag(self.P), 0.0))
        t_inv = self._t_inv
        d = t_inv @ s[_F:_B]
        d_sd = np.sqrt(np.maximum(np.diag(t_inv @ self.P[_F:_B, _F:_B] @ t_inv.T), 0.0))
        return Estimate(tuple(float(v) for v in s[:6]), float(s[_F]), float(s[_M]),
                        float(s[_B]), (float(s[_L1]), float(s[_L2])),
                        (float(d[0]), float(d[1])), tuple(float(v) for v in sd),
                        (float(d_sd[0]), float(d_sd[1])))

    def step(self, flows_n_per_s: tuple[float, float], m: Measurement,
             valid: bool = True) -> Estimate:
        """Predict over the last step with its flows, then correct with the new samples.

        Parameters
        ----------
        flows_n_per_s : (float, float)
            The pump flows of the last step (N/s, positive filling), as the driver reported.
        m : Measurement
            This step's readings.
        valid : bool
            False while the state sensors are out (a dropout): predict only.
        """
        if not self._started:
            if not valid:
                return self.estimate
            self.s[:] = (m.pitch_rad, 0.0, m.pitch_rate_radps, m.depth_m, m.tank1_n,
                         m.tank2_n, 0.0, 0.0, 0.0, 0.0, 0.0)
            var_z, var_theta, var_q, var_level, _ = self.variances
            sd = self._initial_sd.copy()
            sd[[THETA, Q, Z, DW1, DW2]] = np.sqrt(
                (var_theta, var_q, var_z, var_level, var_level))
            self.P = np.diag(sd ** 2)
            self._started = True
            return self.estimate
        self._k += 1
        self.s = self.phi @ self.s + self.gamma @ np.asarray(flows_n_per_s, dtype=float)
        self.P = self.phi @ self.P @ self.phi.T + self.qd
        if valid:
            var_z, var_theta, var_q, var_level, var_accel = self.variances
            rows = self._rows
            if m.new_depth:
                self._watch(0, self._correct(rows[Z], m.depth_m, var_z))
            if m.new_ahrs:
                self._correct(rows[THETA], m.pitch_rad, var_theta)
                self._correct(rows[Q], m.pitch_rate_radps, var_q)
                # Gravity's projection added back, at the pitch just estimated.
                accel = m.heave_accel_mps2 + self.gravity_mps2 * float(np.cos(self.s[THETA]))
                self._watch(1, self._correct(self.accel_row, accel, var_accel))
            if m.new_level:
                self._watch(2, self._correct(rows[DW1], m.tank1_n, var_level))
                self._watch(3, self._correct(rows[DW2], m.tank2_n, var_level))
        return self.estimate

    def _correct(self, h: NDArray[np.float64], y: float, variance: float) -> float:
        """The update with one measurement ``y = h s + noise``; its normalised innovation."""
        P = self.P
        column = P @ h
        total = float(h @ column) + variance
        if not total > 0.0:  # a state known exactly, read by an exact sensor: nothing to learn
            return 0.0
        gain = column / total
        innovation = y - float(h @ self.s)
        self.s += gain * innovation
        P -= np.outer(gain, column)
        self.P = 0.5 * (P + P.T)
        return float(innovation / np.sqrt(total))

    def _watch(self, channel: int, r: float) -> None:
        """The CUSUM of a channel's innovations; on an alarm, a step of the state it watches.

        Channels: 0 the depth, 1 the accelerometer (the force), 2 and 3 the tank levels.
        """
        cusum, since = self._cusum[channel], self._since[channel]
        sums = (cusum[0] + r - 0.5, cusum[1] - r - 0.5)
        for side, value in enumerate(sums):
            if value <= 0.0:
                cusum[side] = 0.0
                since[side] = self._k
            else:
                cusum[side] = value
        side = 0 if cusum[0] >= cusum[1] else 1
        threshold, state, variance, restart = self._detectors[channel]
        if cusum[side] < threshold:
            return
        v = np.zeros(_N)
        v[state] = 1.0
        for _ in range(self._k - since[side]):
            v = self.phi @ v
        self.P += variance * np.outer(v, v)
        if state == _F:
            self.jumps += 1
        else:
            self.leak_jumps += 1
        for again in restart:
            self._cusum[again] = [0.0, 0.0]
            self._since[again] = [self._k, self._k]
