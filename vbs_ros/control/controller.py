# SPDX-License-Identifier: Apache-2.0
r"""The depth and pitch controller: the paper's LQR (Eq. 35) or its integral variant (LQI).

The controller turns the vehicle state and the mission's directive into a *demanded* pump
speed per tank (rpm, positive fills), continuous and unlimited, as the linear model's input
(Eq. 33: ``B = Q rho g eta / 60`` N/s per rpm). Making that demand feasible for real pumps is
the actuation's job (:mod:`vbs_ros.control.actuation`, in the pump driver).

LQR, the paper's law (Eq. 35) with the desired state
:math:`x_d = (0, 0, 0, z_t, 0, 0)` (level, at rest, at the target depth, half-full tanks):

.. math::

    u = -K (x - x_d).

LQI: the same state feedback designed on the model augmented with
:math:`\xi = \int (z - z_t)\, dt` (:func:`vbs_ros.control.lqr.design_lqi`),

.. math::

    u = -K_x (x - x_d) - K_i \xi ,

so that any steady disturbance (water denser or lighter than the trim density, an extra
weight) is trimmed out by the tanks and leaves no depth error. Anti-windup, by conditional
integration:

- the integrator is engaged once the approach has settled, i.e. from the first step in
  HOLD_DEPTH at which :math:`|w|` is at most ``controller.integral_engage_speed_mps``
  (during the long braking approach from the take-over depth the depth error is tens of
  metres for hundreds of seconds and would wind it up);
- the integrand is limited to :math:`\pm` ``controller.integral_error_limit_m``;
- integration stops while a pump demand is beyond ``pump.max_rpm`` or a tank is at its limit
  and the integral would push it further (the pumps or the tanks saturate).

The integrator is reset whenever HOLD_DEPTH starts or its target changes. All of the state
(the integral, the engagement, the previous step) lives in the object: it is what the
controller node owns.

When the state sensor drops out (``sensor_valid`` false, a ``depth_sensor_dropout``), the
controller holds the last valid state: the law is evaluated on it, the integrator neither
integrates nor engages, and it resumes integrating one step after the state is valid again
(so the gap is not integrated with a stale error). Before any valid state, HOLD_DEPTH
demands nothing.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from vbs_ros.control.directive import ControlMode, Directive
from vbs_ros.control.lqr import LqiDesign, LqrDesign, design_lqi, design_lqr
from vbs_ros.control.trim import TrimRegulator
from vbs_ros.control.trim_design import EstimatedDisturbance, TrimDesign, design_trim
from vbs_ros.errors import ConfigError
from vbs_ros.hydraulics.tank import TankModel
from vbs_ros.plant.state import DW1, DW2

if TYPE_CHECKING:
    from vbs_ros.config.schema import VbsConfig
    from vbs_ros.plant.linear import LinearModel

__all__ = ['KINDS', 'ControllerLimits', 'DepthController', 'design_for_config', 'design_model']

#: Integrated outputs: the depth error (m s) and, for ``lqi``, the pitch error (rad s).
_DEPTH_OUTPUT = ((0.0, 0.0, 0.0, 1.0, 0.0, 0.0),)
_DEPTH_PITCH_OUTPUT = ((0.0, 0.0, 0.0, 1.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0, 0.0, 0.0))
#: Controller kinds (``controller.kind``).
KINDS = ('trim', 'lqi', 'lqi_depth', 'lqr')


@dataclass(frozen=True)
class ControllerLimits:
    """What the controller knows of the actuators, for anti-windup.

    Attributes
    ----------
    max_rpm : float
        Highest pump speed (rpm).
    tank_capacity_n : float
        Water one tank takes or gives from half-full (N).
    engage_speed_mps : float
        The integrator engages once :math:`|w|` is at most this (m/s).
    error_limit_m : float
        Limit of the integrated depth error (m).
    pitch_error_limit_rad : float
        Limit of the integrated pitch error (rad).
    """

    max_rpm: float
    tank_capacity_n: float
    engage_speed_mps: float
    error_limit_m: float
    pitch_error_limit_rad: float = 0.1


def design_model(config: VbsConfig) -> LinearModel:
    """The linear model the controller of ``config`` is designed on (``controller.design_model``).

    'plant': the linearised configured plant (:func:`vbs_ros.plant.linear.linear_model`);
    'paper': Eq. 33.
    """
    from vbs_ros.plant.linear import linear_model, paper_linear_model
    if config.controller.design_model == 'paper':
        return paper_linear_model()
    return linear_model(config)


def design_for_config(config: VbsConfig, kind: str | None = None,
                      model: LinearModel | None = None) -> LqrDesign | LqiDesign | TrimDesign:
    """The LQR, LQI or trim design of a configuration.

    Parameters
    ----------
    config : VbsConfig
        Weights from ``controller.q_diag``, ``r_diag``, ``integral_weight``,
        ``pitch_integral_weight``; the design model from ``controller.design_model``
        ('plant': the linearised configured plant; 'paper': Eq. 33).
    kind : {'trim', 'lqi', 'lqi_depth', 'lqr'}, optional
        Overrides ``controller.kind``. 'lqi' integrates the depth and the pitch error,
        'lqi_depth' the depth error alone; 'trim' approaches with the 'lqi_depth' state gains
        and hovers around the level trim of its disturbance estimate
        (:mod:`vbs_ros.control.trim_design`, the ``controller.trim_*`` and ``observer_*`` keys).
    model : LinearModel, optional
        Design on this model instead.
    """
    params = config.controller
    kind = params.kind if kind is None else kind
    if model is None:
        model = design_model(config)
    if kind == 'lqr':
        return design_lqr(model.A, model.B, params.q_diag, params.r_diag)
    if kind == 'lqi':
        return design_lqi(model.A, model.B, _DEPTH_PITCH_OUTPUT, params.q_diag, params.r_diag,
                          (params.integral_weight, params.pitch_integral_weight))
    if kind in ('lqi_depth', 'trim'):
        depth = design_lqi(model.A, model.B, _DEPTH_OUTPUT, params.q_diag, params.r_diag,
                           (params.integral_weight,))
        if kind == 'lqi_depth':
            return depth
        vehicle = config.vehicle
        return design_trim(model, depth, (vehicle.tank1_lever_arm_m, vehicle.tank2_lever_arm_m),
                           depth_gain_n_per_m=params.trim_depth_gain_n_per_m,
                           speed_gain_n_s_per_m=params.trim_speed_gain_n_s_per_m,
                           force_limit_n=params.trim_force_limit_n,
                           depth_band_m=params.trim_depth_band_m,
                           tank_time_constant_s=params.trim_tank_time_constant_s,
                           fine_band_n=params.trim_fine_band_n,
                           fine_time_constant_s=params.trim_fine_time_constant_s,
                           bandwidth_radps=params.observer_bandwidth_radps,
                           moment_bandwidth_radps=params.observer_moment_bandwidth_radps,
                           damping=params.observer_damping,
                           drain_band_n=(params.trim_drain_start_n, params.trim_drain_stop_n),
                           fill_band_n=(params.trim_fill_start_n, params.trim_fill_stop_n),
                           band_sigmas=params.trim_band_sigmas,
                           estimate_moment_bandwidth_radps=(
                               params.trim_estimate_moment_bandwidth_radps))
    msg = f'controller kind {kind!r}: use one of {", ".join(KINDS)}'
    raise ConfigError(msg)


def _design_kind(design: LqrDesign | LqiDesign | TrimDesign) -> str:
    """The kind a design makes: 'lqr', 'lqi_depth' (depth integral), 'lqi' (and pitch), 'trim'."""
    if isinstance(design, TrimDesign):
        return 'trim'
    if not isinstance(design, LqiDesign):
        return 'lqr'
    outputs = tuple(tuple(float(v) for v in row) for row in design.C)
    if outputs == _DEPTH_OUTPUT:
        return 'lqi_depth'
    if outputs == _DEPTH_PITCH_OUTPUT:
        return 'lqi'
    msg = 'a depth controller integrates the depth error, or the depth and the pitch error'
    raise ConfigError(msg)


class DepthController:
    """LQR, LQI or trim depth and pitch control, with the state of one run.

    Parameters
    ----------
    design : LqrDesign, LqiDesign or TrimDesign
        The gains. An :class:`LqiDesign` makes it the integral variant: of the depth error
        (``C`` = ``_DEPTH_OUTPUT``), or of the depth and the pitch error. A
        :class:`~vbs_ros.control.trim_design.TrimDesign` flies the approach with its ``approach``
        state gains and, once engaged (as the integrator), hovers with its
        :class:`~vbs_ros.control.trim.TrimRegulator`.
    limits : ControllerLimits
        Actuator limits for the anti-windup.
    """

    def __init__(self, design: LqrDesign | LqiDesign | TrimDesign,
                 limits: ControllerLimits) -> None:
        self.design = design
        self.limits = limits
        self._kind = _design_kind(design)
        gains: LqrDesign | LqiDesign
        if isinstance(design, TrimDesign):
            self._trim: TrimRegulator | None = TrimRegulator(design)
            gains = design.approach
        else:
            self._trim = None
            gains = design
        kx = gains.Kx if isinstance(gains, LqiDesign) else gains.K
        if kx.shape != (2, 6):
            msg = f'a depth controller needs 2 x 6 state gains, got {kx.shape}'
            raise ConfigError(msg)
        self._k1 = tuple(float(v) for v in kx[0])
        self._k2 = tuple(float(v) for v in kx[1])
        if isinstance(design, LqiDesign):
            ki = design.Ki
            self._ki1: tuple[float, ...] = tuple(float(v) for v in ki[0])
            self._ki2: tuple[float, ...] = tuple(float(v) for v in ki[1])
        else:
            self._ki1 = self._ki2 = ()
        self._flow_per_rpm = float(gains.B[DW1, 0])
        self._x_valid: tuple[float, ...] | None = None
        self.reset()

    @classmethod
    def from_config(cls, config: VbsConfig, kind: str | None = None,
                    model: LinearModel | None = None) -> DepthController:
        """The controller of a configuration (see :func:`design_for_config`)."""
        params = config.controller
        limits = ControllerLimits(max_rpm=config.pump.max_rpm,
                                  tank_capacity_n=TankModel.from_config(config).capacity_n,
                                  engage_speed_mps=params.integral_engage_speed_mps,
                                  error_limit_m=params.integral_error_limit_m,
                                  pitch_error_limit_rad=params.integral_pitch_limit_rad)
        return cls(design_for_config(config, kind, model), limits)

    @property
    def kind(self) -> str:
        """'lqr', 'lqi' (depth and pitch integrals), 'lqi_depth' (depth integral) or 'trim'."""
        return self._kind

    @property
    def integral(self) -> float:
        r"""The depth-error integral :math:`\xi_z` (m s); 0 for the LQR."""
        return self._xi[0] if self._xi else 0.0

    @property
    def pitch_integral(self) -> float:
        r"""The pitch-error integral :math:`\xi_\theta` (rad s); 0 without one."""
        return self._xi[1] if len(self._xi) > 1 else 0.0

    @property
    def integrating(self) -> bool:
        """Whether the integrator (for 'trim': the hover around the trim) is engaged."""
        return self._engaged

    @property
    def trim(self) -> TrimRegulator | None:
        """The observer and trim of the 'trim' kind (None for the others)."""
        return self._trim

    @property
    def brake_time_constant_s(self) -> float:
        r"""Time constant with which the state feedback removes equal excess in both tanks (s).

        With :math:`dw_1 = dw_2 = dW/2` the tank rows of the closed loop give
        :math:`\dot{dW} = -k (K_{15} + K_{16} + K_{25} + K_{26}) dW / 2`, k the pump's
        N/s per rpm, hence :math:`\tau = 2 / (k \sum K_{dw})`. The mission uses it for
        the stopping distance.
        """
        total = self._k1[DW1] + self._k1[DW2] + self._k2[DW1] + self._k2[DW2]
        if not total > 0.0:
            msg = ('the controller does not remove excess tank water (the dw gains sum to '
                   f'{total:g}); increase the dw weights of controller.q_diag')
            raise ConfigError(msg)
        return 2.0 / (self._flow_per_rpm * total)

    def reset(self) -> None:
        """Forget the integrals and the previous step (a new run or a new target)."""
        self._xi = [0.0] * len(self._ki1)
        self._engaged = False
        self._target = math.nan
        self._t_prev = math.nan
        self._e_prev = (0.0, 0.0)
        self._may_integrate = False
        if self._trim is not None:
            self._trim.reset()

    @property
    def last_valid_state(self) -> tuple[float, ...] | None:
        """The newest state given with ``sensor_valid`` true (what a dropout holds)."""
        return self._x_valid

    def update(self, t: float, x: Sequence[float] | np.ndarray,
               directive: Directive, sensor_valid: bool = True,
               disturbance: EstimatedDisturbance | None = None) -> tuple[float, float]:
        """The demanded pump speeds for step ``t``.

        Parameters
        ----------
        t : float
            The clock (s).
        x : array_like, shape (6,)
            The vehicle state ``[theta, w, q, z, dw1, dw2]`` (rad, m/s, rad/s, m, N, N).
        directive : Directive
            The mission's order: OFF gives zeros, OPEN_LOOP its speeds, HOLD_DEPTH the
            control law at its target.
        sensor_valid : bool
            Whether ``x`` is a valid measurement; if not, the last valid state is used.
        disturbance : EstimatedDisturbance, optional
            A state estimator's disturbance and its uncertainty: the trim kind uses it in
            place of its own observer (the other kinds have integrators and ignore it).

        Returns
        -------
        (float, float)
            Demanded speed of the fore and aft pump (rpm, positive fills), unlimited.
        """
        if sensor_valid:
            self._x_valid = tuple(map(float, x))
        mode = directive.mode
        if mode is not ControlMode.HOLD_DEPTH:
            if not math.isnan(self._target):
                self.reset()
            if mode is ControlMode.OPEN_LOOP:
                rpm = directive.open_loop_rpm
                return float(rpm[0]), float(rpm[1])
            return 0.0, 0.0
        target = directive.target_depth_m
        if target != self._target:
            self.reset()
            self._target = target
        held = self._x_valid
        if held is None:
            return 0.0, 0.0
        trim = self._trim
        if trim is not None:
            if disturbance is None:
                trim.observe(t, held, sensor_valid)
            else:
                trim.assume(t, disturbance, sensor_valid)
            self._engage(held[1], sensor_valid)
            if self._engaged:
                return trim.demand(held, target)
        return self._state_feedback(t, held, target, sensor_valid)

    def _engage(self, w: float, sensor_valid: bool) -> None:
        """The braking approach is over once the heave speed is small (then integrate)."""
        if sensor_valid and not self._engaged and abs(w) <= self.limits.engage_speed_mps:
            self._engaged = True

    def _state_feedback(self, t: float, held: tuple[float, ...], target: float,
                        sensor_valid: bool) -> tuple[float, float]:
        """The LQR law, with the LQI's integrals and their anti-windup when it has them."""
        theta, w, q, z, dw1, dw2 = held
        error = z - target
        xi = self._xi
        if xi:
            if self._may_integrate and sensor_valid:
                span = t - self._t_prev
                for j in range(len(xi)):
                    xi[j] += self._e_prev[j] * span
            self._engage(w, sensor_valid)
        k1 = self._k1
        k2 = self._k2
        u1 = -(k1[0] * theta + k1[1] * w + k1[2] * q + k1[3] * error + k1[4] * dw1
               + k1[5] * dw2)
        u2 = -(k2[0] * theta + k2[1] * w + k2[2] * q + k2[3] * error + k2[4] * dw1
               + k2[5] * dw2)
        if xi:
            u1, u2 = self._integral_action(u1, u2, error, theta, dw1, dw2, sensor_valid)
        self._t_prev = t
        return u1, u2

    def _integral_action(self, u1: float, u2: float, error: float, theta: float, dw1: float,
                         dw2: float, sensor_valid: bool) -> tuple[float, float]:
        """The integrals' part of the demands; whether they may integrate at the next step."""
        xi = self._xi
        ki1, ki2 = self._ki1, self._ki2
        limits = self.limits
        e_z = max(-limits.error_limit_m, min(limits.error_limit_m, error))
        e_theta = max(-limits.pitch_error_limit_rad, min(limits.pitch_error_limit_rad, theta))
        push1 = -ki1[0] * e_z
        push2 = -ki2[0] * e_z
        u1 -= ki1[0] * xi[0]
        u2 -= ki2[0] * xi[0]
        if len(xi) > 1:
            push1 -= ki1[1] * e_theta
            push2 -= ki2[1] * e_theta
            u1 -= ki1[1] * xi[1]
            u2 -= ki2[1] * xi[1]
        self._may_integrate = sensor_valid and self._engaged and not (
            self._saturated(u1, dw1, push1) or self._saturated(u2, dw2, push2))
        self._e_prev = (e_z, e_theta)
        return u1, u2

    def _saturated(self, demand: float, water: float, push: float) -> bool:
        """Whether integrating would push a pump or a tank further into its limit."""
        if push == 0.0:
            return False
        limits = self.limits
        if push > 0.0:
            return demand >= limits.max_rpm or (demand > 0.0 and
                                                water >= limits.tank_capacity_n)
        return demand <= -limits.max_rpm or (demand < 0.0 and
                                             water <= -limits.tank_capacity_n)
