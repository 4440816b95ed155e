# SPDX-License-Identifier: Apache-2.0
"""sim_node: the plant, and the clock of the whole system.

It publishes ``/clock`` and runs on the wall clock itself (``use_sim_time`` is
forced false: it *is* the time source). Each step it publishes the vehicle's
true state (``/vbs/state``), what its sensors give (the public ``/vbs/depth``,
``/vbs/pose``, ``/vbs/twist``, ``/vbs/tankN/water_kg``) and integrates the flows the pump
driver reports for that step (``/vbs/pump_report``). It never applies flows older than the
step: a step without its report is taken with the pumps stopped.

With ``sensors.model: realistic`` it measures the state
(:class:`~vbs_ros.estimation.sensors.SensorSuite`, the world's water) and the public topics
carry the readings (the pressure depth, the AHRS pitch and gyro, the level sensors; no sensor
gives the heave velocity: NaN in ``/vbs/twist``), and all of them go, with the step and the
AHRS accelerometer's heave specific force, on ``/vbs/sensors``, which the supervisor's state
estimator takes (docs/sensors.md).

How it steps (:class:`Stepping`):

- ``LOCKSTEP`` (``sim.real_time_factor: 0``): step k+1 is computed as soon as the
  driver's report of step k arrives, so a run is deterministic and as fast as the
  messages allow. Stepping starts once the controller, the pump driver and the
  supervisor are connected (with ``sim.autostart``; else on ``/vbs/sim/run`` or
  ``start()``). ``/vbs/sim/run`` (std_srvs/SetBool) starts (true) and pauses (false).
- ``FREE_RUN``: a report that does not come within ``sim.lockstep_timeout_s`` of wall
  time means the pump driver is lost; the plant goes on without it, with the pumps
  stopped, at ``sim.free_run_factor`` times real time (the world does not wait for a dead
  process), and back to LOCKSTEP as soon as the driver reports again (a late report of a
  recent step included: the free run's steps may come faster than a loaded driver answers).
- ``PACED`` (``sim.real_time_factor: r > 0``): one step every ``sim.step_s / r`` seconds
  of wall time with the report of the step if it came, for hardware in the loop.

The emergency drop weight is released on the supervisor's order (``drop_weight`` in
``/vbs/mission/directive``), and by its own mechanism in the plant
(:class:`~vbs_ros.plant.simulator.WeightRelease`: its timer and depth switch).

Every message it takes is checked first (:mod:`vbs_ros.nodes.conversions`); a bad one is
counted, logged now and then, and dropped. Its parameters are validated like every node's,
and taken only before the first step (``sim.step_s`` is read-only).
"""

from __future__ import annotations

import math
import sys
import time
from enum import Enum

from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64
from std_srvs.srv import SetBool

from vbs_ros.config import VbsConfig
from vbs_ros.control.directive import Directive
from vbs_ros.errors import ConfigError
from vbs_ros.estimation.sensors import SensorSuite
from vbs_ros.fault_schedule import FaultSchedule
from vbs_ros.health.diagnostics import LockstepHealth, Period
from vbs_ros.nodes.conversions import (
    MessageLimits,
    ReportSample,
    diagnostics_msg,
    directive_from_msg,
    readings_msg,
    report_from_msg,
    state_msg,
)
from vbs_ros.nodes.frames import pose_from_state, stamp_from_seconds, twist_from_state
from vbs_ros.nodes.guard import InputGuard
from vbs_ros.nodes.lockstep import MAX_PENDING
from vbs_ros.nodes.ros_params import declare_config, on_config_change
from vbs_ros.nodes.runner import spin_node
from vbs_ros.nodes.topics import TopicPublishers
from vbs_ros.plant.simulator import VehicleSimulator
from vbs_ros.sim.step import release_if_ordered

__all__ = ['SimNode', 'Stepping', 'main']

#: Nodes whose subscriptions to /vbs/state must exist before lockstep starts.
LOCKSTEP_SUBSCRIBERS = 3
_STOPPED = (0.0, 0.0)


class Stepping(Enum):
    """What makes sim_node take its next step (see the module docstring)."""

    LOCKSTEP = 'lockstep'
    FREE_RUN = 'free_run'
    PACED = 'paced'


class SimNode(Node):
    """The plant simulator node (see the module docstring)."""

    def __init__(self, **kwargs) -> None:
        super().__init__('sim_node', **kwargs)
        if self.get_parameter('use_sim_time').value:
            self.get_logger().warning('sim_node is the clock: use_sim_time forced to false')
            self.set_parameters([Parameter('use_sim_time', value=False)])
        self.config = declare_config(self)
        self._build(self.config)
        on_config_change(self, self._reconfigure)
        self.publishers_ = TopicPublishers(self, 'sim_node')
        self.guard = InputGuard(self)
        self._report_sub = self.guard.subscribe(
            '/vbs/pump_report', lambda m: report_from_msg(m, self.limits), self._on_report)
        self.guard.subscribe('/vbs/mission/directive',
                             lambda m: directive_from_msg(m, self.limits), self._on_directive)
        self.create_service(SetBool, '/vbs/sim/run', self._on_run_service)
        self._flows: tuple[int, tuple[float, float]] = (-1, _STOPPED)  # (step, flows)
        self._held_flows: tuple[float, float] | None = None
        self.timeouts = 0
        self.steps_without_report = 0
        self.running = False
        self._published_step = -1
        self._last_progress = time.monotonic()
        rtf = self.config.sim.real_time_factor
        self.stepping = Stepping.PACED if rtf > 0.0 else Stepping.LOCKSTEP
        if rtf > 0.0:
            self.create_timer(self.config.sim.step_s / rtf, self._paced_step)
        else:
            self.create_timer(min(0.05, self.config.sim.lockstep_timeout_s / 4),
                              self._lockstep_watchdog)
            self._free_run_timer = self.create_timer(
                self.config.sim.step_s / self.config.sim.free_run_factor, self._free_step)
            self._free_run_timer.cancel()

    def _build(self, config: VbsConfig) -> None:
        self.sim = VehicleSimulator(config, faults=FaultSchedule.from_config(None, config))
        self.limits = MessageLimits.from_config(config)
        self.health = LockstepHealth(config)
        self.health_period = Period(config.sim.step_s)
        self.surge_mps = config.vehicle.surge_speed_mps
        self.sensors = (None if config.sensors.model == 'ideal'
                        else SensorSuite.from_config(config))

    def _reconfigure(self, config: VbsConfig) -> None:
        """Take a validated parameter change before the first step only (a new plant)."""
        if self.running or self.sim.step_index > 0:
            msg = ('sim_node takes its parameters before the first step only: restart it with '
                   'the new parameters')
            raise ConfigError(msg)
        self.config = config
        self._build(config)

    @property
    def lockstep(self) -> bool:
        """Whether the node steps on the driver's reports (real_time_factor 0)."""
        return self.config.sim.real_time_factor == 0.0

    def ready(self) -> bool:
        """Whether the nodes of the lockstep loop are connected."""
        state_subs = self.publishers_.subscription_count('/vbs/state')
        if self.sensors is not None:  # the supervisor takes the readings
            state_subs += self.publishers_.subscription_count('/vbs/sensors')
        return state_subs >= LOCKSTEP_SUBSCRIBERS and self._report_sub.get_publisher_count() > 0

    def start(self) -> None:
        """Start stepping: the first state, or on from where a pause left off."""
        if self.running:
            return
        self.running = True
        self._last_progress = time.monotonic()
        if self._published_step < 0:
            self._publish_state()
        elif self._held_flows is not None:  # the report came while paused
            flows, self._held_flows = self._held_flows, None
            self._advance(flows)
        elif self.stepping is Stepping.FREE_RUN:
            self._free_run_timer.reset()

    def pause(self) -> None:
        """Stop stepping (a report that comes meanwhile is kept for the next start)."""
        self.running = False
        if self.stepping is Stepping.FREE_RUN:
            self._free_run_timer.cancel()

    def _on_run_service(self, request: SetBool.Request,
                        response: SetBool.Response) -> SetBool.Response:
        if request.data:
            self.start()
        else:
            self.pause()
        response.success = True
        response.message = 'stepping' if self.running else 'paused'
        return response

    def _lockstep_watchdog(self) -> None:
        if not self.running:
            if self.config.sim.autostart and self.ready():
                self.get_logger().info('controller, pump driver and supervisor connected: '
                                       'stepping in lockstep')
                self.start()
            return
        if self.stepping is not Stepping.LOCKSTEP:
            return
        waited = time.monotonic() - self._last_progress
        if waited > self.config.sim.lockstep_timeout_s:
            self.timeouts += 1
            self.stepping = Stepping.FREE_RUN
            self.get_logger().error(
                f'no pump report for step {self.sim.step_index} after {waited:.2f} s: the pump '
                f'driver is lost; the plant goes on with the pumps stopped at '
                f'{self.config.sim.free_run_factor:g} x real time until a report comes')
            self._free_run_timer.reset()
            self._advance_without_report()

    def _free_step(self) -> None:
        if self.running:
            self._advance_without_report()

    def _advance_without_report(self) -> None:
        self.steps_without_report += 1
        self._advance(_STOPPED)

    def _on_report(self, report: ReportSample) -> None:
        if self.stepping is Stepping.PACED:
            self._flows = (report.step, report.flows_n_per_s)
            return
        if report.step != self.sim.step_index:
            # An old step's report is never applied; but in FREE_RUN it says the driver
            # answers again, later than the free run's steps come: wait for it in lockstep
            # (it answers every state), or its flows would never be applied again.
            if (self.stepping is Stepping.FREE_RUN
                    and 0 < self.sim.step_index - report.step <= MAX_PENDING):
                self._back_to_lockstep(report.step)
            return
        if self.stepping is Stepping.FREE_RUN:
            self._back_to_lockstep(report.step)
        if self.running:
            self._advance(report.flows_n_per_s)
        else:
            self._held_flows = report.flows_n_per_s

    def _back_to_lockstep(self, step: int) -> None:
        self.stepping = Stepping.LOCKSTEP
        self._free_run_timer.cancel()
        self._last_progress = time.monotonic()
        self.get_logger().warning(f'a pump report for step {step} came: back to lockstep')

    def _on_directive(self, step_directive: tuple[int, Directive]) -> None:
        step, directive = step_directive
        if step <= self.sim.step_index and not self.sim.weight_dropped:
            release_if_ordered(self.sim, directive)
            if self.sim.weight_dropped:  # said once, when it happens, not on every directive
                self.get_logger().error(f'step {self.sim.step_index}: drop weight released, '
                                        'ordered by the supervisor')

    def _paced_step(self) -> None:
        if not self.running:
            if self.config.sim.autostart:
                self.start()
            return
        step, flows = self._flows
        if step == self.sim.step_index:
            self._advance(flows)
        else:
            self._advance_without_report()

    def _advance(self, flows: tuple[float, float]) -> None:
        released = self.sim.weight_dropped
        self.sim.advance(flows[0], flows[1])
        if self.sim.weight_dropped and not released:
            self.get_logger().error(f'drop weight released: {self.sim.weight.reason}')
        self._publish_state()

    def _publish_state(self) -> None:
        sim = self.sim
        if sim.step_index == self._published_step:
            return
        self._published_step = sim.step_index
        self._last_progress = time.monotonic()
        t = sim.t
        theta, w, q, z, dw1, dw2 = sim.x
        stamp = stamp_from_seconds(t)
        publish = self.publishers_.publish
        publish('/clock', Clock(clock=stamp))
        sensor_valid = sim.sensor_valid
        water1, water2 = sim.water_kg()
        if self.sensors is not None:
            m = self.sensors.measure(sim.step_index, sim.x)
            z, theta, w, q = m.depth_m, m.pitch_rad, math.nan, m.pitch_rate_radps
            water1, water2 = sim.tank.water_mass_kg(m.tank1_n), sim.tank.water_mass_kg(m.tank2_n)
            publish('/vbs/sensors', readings_msg(sim.step_index, stamp, m, sensor_valid,
                                                 sim.weight_dropped))
        if sensor_valid:  # a depth sensor dropout silences what the sensors give
            publish('/vbs/depth', Float64(data=z))
            publish('/vbs/pose', pose_from_state(t, z, theta))
            publish('/vbs/twist', twist_from_state(t, self.surge_mps, w, q))
        publish('/vbs/tank1/water_kg', Float64(data=water1))
        publish('/vbs/tank2/water_kg', Float64(data=water2))
        publish('/vbs/state', state_msg(sim.step_index, stamp, sim.x, sim.water_density_kg_m3(),
                                        sensor_valid, sim.weight_dropped))
        if self.health_period.due(sim.step_index):
            entry = self.health.entry(t, time.monotonic(), self.stepping.value,
                                      self.steps_without_report)
            publish('/diagnostics', diagnostics_msg(stamp, [entry]))


def main(args: list[str] | None = None) -> int:
    """Run sim_node until SIGINT or SIGTERM."""
    return spin_node(SimNode, args)


if __name__ == '__main__':
    sys.exit(main())
