# SPDX-License-Identifier: Apache-2.0
"""Messages to core values and back: the one place where the nodes meet their messages.

Every message a node receives is untrusted: another process, a replayed bag or a rogue
publisher may send NaN, infinities, values no vehicle reaches, or names no enum knows. Each
``*_from_msg`` function checks its message against :class:`MessageLimits` (physical bounds,
with margin, from the configuration) and returns core values, or raises
:class:`RejectedMessage` saying which field is wrong; the node then counts the message and
drops it (:class:`vbs_ros.nodes.guard.InputGuard`). The ``*_msg`` functions build the
outgoing messages from core values.

Frames: the core's (depth positive down, pitch positive nose up); the ENU/FLU public topics
are :mod:`vbs_ros.nodes.frames`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from vbs_interfaces.msg import (
    MissionDirective,
    PumpDemand,
    PumpReport,
    SensorReadings,
    StateEstimate,
    VehicleState,
)
from vbs_ros.config import VbsConfig
from vbs_ros.control.actuation import ActuationMode
from vbs_ros.control.directive import ControlMode, Directive, Phase
from vbs_ros.drivers.pump_driver import TankDriveReport
from vbs_ros.estimation.kalman import STATES, Estimate
from vbs_ros.estimation.sensors import Measurement
from vbs_ros.health.diagnostics import HealthEntry
from vbs_ros.hydraulics.tank import TankModel
from vbs_ros.hydraulics.valves import ValvePosition
from vbs_ros.mission.records import Failsafe

__all__ = ['RejectedMessage', 'MessageLimits', 'StateSample', 'ReadingsSample', 'ReportSample',
           'state_from_msg', 'readings_from_msg', 'estimate_from_msg', 'directive_from_msg',
           'demand_from_msg', 'report_from_msg', 'state_msg', 'readings_msg', 'estimate_msg',
           'directive_msg', 'demand_msg', 'report_msg', 'diagnostics_msg']


class RejectedMessage(ValueError):
    """A received message that no core value can come from; the text says which field."""


@dataclass(frozen=True)
class MessageLimits:
    """Physical bounds of what the messages may carry, with a wide margin.

    Attributes
    ----------
    depth_m : (float, float)
        Depth (m, positive down): from above the surface to beyond any rating.
    speed_mps, rate_radps : float
        Largest heave velocity (m/s) and pitch rate (rad/s).
    tank_n : (float, float)
        Tank water relative to half-full (N): an empty tank to one 1.5 times full.
    flow_n_per_s : float
        Largest tank flow (N/s): ten times the fastest pump plus the open flow control valve.
    pump_rpm : float
        Largest commanded or measured pump speed (rpm): twice ``pump.max_rpm``.
    demand_rpm : float
        Largest demand a controller may send (rpm): its demands are continuous and unlimited
        (the driver makes them feasible), but not beyond this.
    power_w, energy_j : float
        Largest power (W) and energy (J) a report may carry.
    density_kg_m3 : (float, float)
        Water density (kg/m^3): fresh water to the densest brine, with margin.
    accel_mps2 : float
        Largest specific force an accelerometer reading may carry (m/s^2): 16 g, the AHRS's
        range.
    """

    depth_m: tuple[float, float]
    speed_mps: float
    rate_radps: float
    tank_n: tuple[float, float]
    flow_n_per_s: float
    pump_rpm: float
    demand_rpm: float = 1e6
    power_w: float = 1e7
    energy_j: float = 1e13
    density_kg_m3: tuple[float, float] = (900.0, 1200.0)
    accel_mps2: float = 157.0

    @classmethod
    def from_config(cls, config: VbsConfig) -> MessageLimits:
        """The bounds of ``config``'s vehicle."""
        tank = TankModel.from_config(config)
        pump = config.pump
        env = config.environment
        pump_flow = (pump.displacement_cc_per_rev * 1e-6 * 1100.0 * env.gravity_mps2
                     * pump.max_rpm / 60.0)
        flood = config.valves.flood_max_flow_kg_per_min / 60.0 * env.gravity_mps2
        return cls(depth_m=(-10.0, 12000.0), speed_mps=50.0, rate_radps=50.0,
                   tank_n=(tank.dw_at_fill(0.0) - 1.0, tank.dw_at_fill(1.5)),
                   flow_n_per_s=10.0 * (pump_flow + flood), pump_rpm=2.0 * pump.max_rpm)


#: Largest disturbance force (N), moment (N m) or deviation an estimate may carry.
_DISTURBANCE_LIMIT = 1e7


def _finite(name: str, value: float, low: float, high: float) -> float:
    value = float(value)
    if not low <= value <= high:  # also refuses NaN
        msg = f'{name} = {value!r} is outside [{low:g}, {high:g}]'
        raise RejectedMessage(msg)
    return value


def _pair(name: str, values: Sequence[float], low: float, high: float) -> tuple[float, float]:
    if len(values) != 2:
        msg = f'{name} has {len(values)} elements, not 2'
        raise RejectedMessage(msg)
    return (_finite(f'{name}[0]', values[0], low, high),
            _finite(f'{name}[1]', values[1], low, high))


def _member(enum: type, name: str, value: object):  # noqa: ANN202 (the enum's own type)
    try:
        return enum(value)
    except ValueError:
        known = ', '.join(repr(m.value) for m in enum)
        msg = f'{name} = {value!r} is not one of {known}'
        raise RejectedMessage(msg) from None


class StateSample(NamedTuple):
    """A checked VehicleState: the step, the state tuple and what the sensors say of it."""

    step: int
    x: tuple[float, float, float, float, float, float]
    sensor_valid: bool
    weight_dropped: bool
    stamp: Time


class ReadingsSample(NamedTuple):
    """A checked SensorReadings: the step, the readings and what the vehicle knows with them."""

    step: int
    measurement: Measurement
    sensor_valid: bool
    weight_dropped: bool
    stamp: Time


class ReportSample(NamedTuple):
    """A checked PumpReport: what the supervisor and the simulator take from it."""

    step: int
    flows_n_per_s: tuple[float, float]
    demand_rpm: tuple[float, float]
    speed_rpm: tuple[float, float]
    valve: tuple[str, str]
    total_energy_j: float
    fault: str
    pump_ok: tuple[bool, bool]
    valves_ok: tuple[bool, bool]
    autonomous: bool


def state_from_msg(msg: VehicleState, limits: MessageLimits) -> StateSample:
    """The checked state of a VehicleState (raises RejectedMessage)."""
    x = _checked_state(msg, limits)
    _finite('water_density_kg_m3', msg.water_density_kg_m3, *limits.density_kg_m3)
    return StateSample(int(msg.step), x, bool(msg.sensor_valid), bool(msg.weight_dropped),
                       msg.header.stamp)


def _checked_state(msg: VehicleState | StateEstimate,
                   limits: MessageLimits) -> tuple[float, float, float, float, float, float]:
    low, high = limits.depth_m
    tank_low, tank_high = limits.tank_n
    return (_finite('theta_rad', msg.theta_rad, -math.pi, math.pi),
            _finite('w_mps', msg.w_mps, -limits.speed_mps, limits.speed_mps),
            _finite('q_radps', msg.q_radps, -limits.rate_radps, limits.rate_radps),
            _finite('z_m', msg.z_m, low, high),
            _finite('dw1_n', msg.dw1_n, tank_low, tank_high),
            _finite('dw2_n', msg.dw2_n, tank_low, tank_high))


def readings_from_msg(msg: SensorReadings, limits: MessageLimits) -> ReadingsSample:
    """The checked readings of a SensorReadings (raises RejectedMessage)."""
    tank = limits.tank_n
    m = Measurement(_finite('depth_m', msg.depth_m, *limits.depth_m),
                    _finite('pitch_rad', msg.pitch_rad, -math.pi, math.pi),
                    _finite('pitch_rate_radps', msg.pitch_rate_radps, -limits.rate_radps,
                            limits.rate_radps),
                    *_pair('tank_n', msg.tank_n, *tank),
                    _finite('heave_accel_mps2', msg.heave_accel_mps2, -limits.accel_mps2,
                            limits.accel_mps2),
                    bool(msg.new_depth), bool(msg.new_ahrs), bool(msg.new_level))
    return ReadingsSample(int(msg.step), m, bool(msg.sensor_valid), bool(msg.weight_dropped),
                          msg.header.stamp)


def estimate_from_msg(msg: StateEstimate, limits: MessageLimits) -> tuple[StateSample, Estimate]:
    """The estimated state of a StateEstimate as a StateSample, and the whole estimate.

    Raises RejectedMessage (a state out of bounds, a non-finite or negative deviation).
    """
    x = _checked_state(msg, limits)
    big = _DISTURBANCE_LIMIT
    sd = tuple(_finite(f'sd[{i}]', msg.sd[i], 0.0, big) for i in range(len(STATES)))
    estimate = Estimate(x, _finite('force_n', msg.force_n, -big, big),
                        _finite('moment_n_m', msg.moment_n_m, -big, big),
                        _finite('accel_bias_mps2', msg.accel_bias_mps2, -big, big),
                        _pair('leak_n_per_s', msg.leak_n_per_s, -big, big),
                        _pair('disturbance_n', msg.disturbance_n, -big, big), sd,
                        _pair('disturbance_sd_n', msg.disturbance_sd_n, 0.0, big))
    sample = StateSample(int(msg.step), x, bool(msg.sensor_valid), bool(msg.weight_dropped),
                         msg.header.stamp)
    return sample, estimate


def directive_from_msg(msg: MissionDirective, limits: MessageLimits) -> tuple[int, Directive]:
    """The step and the core :class:`Directive` of a MissionDirective (raises RejectedMessage)."""
    mode = _member(ControlMode, 'mode', msg.mode)
    phase = _member(Phase, 'phase', msg.phase)
    _member(Failsafe, 'failsafe', msg.failsafe)
    target = float(msg.target_depth_m)
    if mode is ControlMode.HOLD_DEPTH:
        target = _finite('target_depth_m', target, 0.0, limits.depth_m[1])
    rpm = _pair('open_loop_rpm', msg.open_loop_rpm, -limits.pump_rpm, limits.pump_rpm)
    return int(msg.step), Directive(mode=mode, target_depth_m=target, open_loop_rpm=rpm,
                                    phase=phase, reason=msg.reason,
                                    drop_weight=bool(msg.drop_weight))


def demand_from_msg(msg: PumpDemand, limits: MessageLimits) -> tuple[int, tuple[float, float]]:
    """The step and the demanded speeds (rpm) of a PumpDemand (raises RejectedMessage)."""
    return int(msg.step), _pair('demand_rpm', msg.demand_rpm, -limits.demand_rpm,
                                limits.demand_rpm)


def report_from_msg(msg: PumpReport, limits: MessageLimits) -> ReportSample:
    """The checked content of a PumpReport (raises RejectedMessage)."""
    for name in ('hydraulic_power_w', 'electrical_power_w'):
        _pair(name, getattr(msg, name), -limits.power_w, limits.power_w)
    _pair('energy_j', msg.energy_j, 0.0, limits.energy_j)
    _pair('command_rpm', msg.command_rpm, -limits.pump_rpm, limits.pump_rpm)
    _pair('fcv_opening', msg.fcv_opening, 0.0, 1.0)
    valves = tuple(_member(ValvePosition, f'valve_position[{i}]', v).value
                   for i, v in enumerate(msg.valve_position))
    for i, mode in enumerate(msg.mode):
        _member(ActuationMode, f'mode[{i}]', mode)
    return ReportSample(
        step=int(msg.step),
        flows_n_per_s=_pair('flow_n_per_s', msg.flow_n_per_s, -limits.flow_n_per_s,
                            limits.flow_n_per_s),
        demand_rpm=_pair('demand_rpm', msg.demand_rpm, -limits.demand_rpm, limits.demand_rpm),
        speed_rpm=_pair('speed_rpm', msg.speed_rpm, -limits.pump_rpm, limits.pump_rpm),
        valve=(valves[0], valves[1]),
        total_energy_j=_finite('total_energy_j', msg.total_energy_j, 0.0, limits.energy_j),
        fault=msg.fault, pump_ok=(bool(msg.pump_ok[0]), bool(msg.pump_ok[1])),
        valves_ok=(bool(msg.valves_ok[0]), bool(msg.valves_ok[1])),
        autonomous=bool(msg.autonomous))


def state_msg(step: int, stamp: Time, x: Sequence[float], water_density_kg_m3: float,
              sensor_valid: bool, weight_dropped: bool) -> VehicleState:
    """The VehicleState of step ``step`` (frame ``odom``; the core's depth-down values)."""
    theta, w, q, z, dw1, dw2 = x
    msg = VehicleState(step=step, theta_rad=theta, w_mps=w, q_radps=q, z_m=z, dw1_n=dw1,
                       dw2_n=dw2, water_density_kg_m3=water_density_kg_m3,
                       sensor_valid=sensor_valid, weight_dropped=weight_dropped)
    msg.header.stamp = stamp
    msg.header.frame_id = 'odom'
    return msg


def readings_msg(step: int, stamp: Time, m: Measurement, sensor_valid: bool,
                 weight_dropped: bool) -> SensorReadings:
    """The SensorReadings of step ``step`` (frame ``odom``; the core's depth-down values)."""
    msg = SensorReadings(step=step, depth_m=m.depth_m, pitch_rad=m.pitch_rad,
                         pitch_rate_radps=m.pitch_rate_radps, tank_n=[m.tank1_n, m.tank2_n],
                         heave_accel_mps2=m.heave_accel_mps2,
                         new_depth=m.new_depth, new_ahrs=m.new_ahrs, new_level=m.new_level,
                         sensor_valid=sensor_valid, weight_dropped=weight_dropped)
    msg.header.stamp = stamp
    msg.header.frame_id = 'odom'
    return msg


def estimate_msg(step: int, stamp: Time, estimate: Estimate, measurement: Measurement,
                 sensor_valid: bool, weight_dropped: bool) -> StateEstimate:
    """The StateEstimate of step ``step`` and the readings it took (frame ``odom``; depth down)."""
    theta, w, q, z, dw1, dw2 = estimate.x
    msg = StateEstimate(step=step, theta_rad=theta, w_mps=w, q_radps=q, z_m=z, dw1_n=dw1,
                        dw2_n=dw2, force_n=estimate.force_n, moment_n_m=estimate.moment_n_m,
                        accel_bias_mps2=estimate.accel_bias_mps2,
                        leak_n_per_s=list(estimate.leak_n_per_s), sd=list(estimate.sd),
                        disturbance_n=list(estimate.disturbance_n),
                        disturbance_sd_n=list(estimate.disturbance_sd_n),
                        depth_meas_m=measurement.depth_m, pitch_meas_rad=measurement.pitch_rad,
                        pitch_rate_meas_radps=measurement.pitch_rate_radps,
                        tank_meas_n=[measurement.tank1_n, measurement.tank2_n],
                        heave_accel_meas_mps2=measurement.heave_accel_mps2,
                        sensor_valid=sensor_valid, weight_dropped=weight_dropped)
    msg.header.stamp = stamp
    msg.header.frame_id = 'odom'
    return msg


def directive_msg(step: int, stamp: Time, directive: Directive,
                  failsafe: Failsafe) -> MissionDirective:
    """The MissionDirective of step ``step``."""
    msg = MissionDirective(step=step, phase=directive.phase.value, reason=directive.reason,
                           failsafe=failsafe.value, mode=directive.mode.value,
                           target_depth_m=directive.target_depth_m,
                           open_loop_rpm=[float(v) for v in directive.open_loop_rpm],
                           drop_weight=directive.drop_weight)
    msg.header.stamp = stamp
    return msg


def demand_msg(step: int, stamp: Time, demand: Sequence[float]) -> PumpDemand:
    """The PumpDemand of step ``step`` (rpm per pump, positive fills)."""
    msg = PumpDemand(step=step, demand_rpm=[float(demand[0]), float(demand[1])])
    msg.header.stamp = stamp
    return msg


def report_msg(step: int, stamp: Time, reports: Sequence[TankDriveReport], total_energy_j: float,
               fault: str, autonomous: bool) -> PumpReport:
    """The PumpReport of step ``step`` from the driver's per-tank reports."""
    msg = PumpReport(
        step=step,
        demand_rpm=[r.demand_rpm for r in reports],
        command_rpm=[r.command_rpm for r in reports],
        speed_rpm=[r.speed_rpm for r in reports],
        flow_n_per_s=[r.flow_n_per_s for r in reports],
        hydraulic_power_w=[r.hydraulic_power_w for r in reports],
        electrical_power_w=[r.electrical_power_w for r in reports],
        energy_j=[r.energy_j for r in reports],
        total_energy_j=total_energy_j,
        fcv_opening=[r.fcv_opening for r in reports],
        valve_position=[r.valve.value for r in reports],
        mode=[r.mode.value for r in reports],
        pump_ok=[r.pump_ok for r in reports],
        valves_ok=[r.valves_ok for r in reports],
        fault=fault, autonomous=autonomous)
    msg.header.stamp = stamp
    return msg


def diagnostics_msg(stamp: Time, entries: Sequence[HealthEntry]) -> DiagnosticArray:
    """The DiagnosticArray of ``entries`` (stamp: the sim time they were made at)."""
    msg = DiagnosticArray(status=[
        DiagnosticStatus(level=bytes((int(e.level),)), name=e.name, message=e.message,
                         hardware_id=e.hardware_id,
                         values=[KeyValue(key=key, value=value) for key, value in e.values])
        for e in entries])
    msg.header.stamp = stamp
    return msg
