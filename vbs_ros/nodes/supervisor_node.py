# SPDX-License-Identifier: Apache-2.0
"""supervisor_node: the mission state machine of the core (sink, coast, hover, surface).

It accepts goals on ``/vbs/start_mission`` (refused with the reason when the goal
is bad or a mission runs) and aborts on ``/vbs/abort``; both take effect at the
next step. For each step it pairs the state of step k with the
pump driver's report of step k-1 (energy used, faults), runs the mission logic
and publishes the directive for the controller (``/vbs/mission/directive``), the
phase (``/vbs/mission/phase``, on change, latched) and the aggregated status
(``/vbs/status``). The state is the plant's (``/vbs/state``) with ``sensors.model: ideal``.
With ``realistic`` it is the vehicle's state estimator: it pairs the readings of step k
(``/vbs/sensors``) with the report of step k-1, whose flows the filter takes
(:meth:`~vbs_ros.sim.step.StateSensing.take`), publishes the estimate (``/vbs/estimate``,
which the controller acts on) and runs the mission on it: its failsafes and its status see
what the vehicle knows.

It watches the other nodes on the wall clock (:mod:`vbs_ros.liveness`): the controller
must answer each directive with a demand (``/vbs/pump_demand``), the pump driver each
demand with a report; one that leaves something unanswered for ``mission.node_timeout_s``
is lost, and the mission logic surfaces (``controller_lost``, ``driver_lost``: with the
driver lost, the drop weight goes). A paused system asks nothing and loses nobody. A
simulator that stops publishing states during a mission is said on ``/vbs/status``
(published then once a second of wall time).

Every message and request it takes is checked first; a bad one is counted, logged now and
then, and dropped or refused, so ten thousand refused requests cost nothing but their
answers. Its parameters are validated like every node's and taken only while no mission
runs.
"""

from __future__ import annotations

import math
import sys
import time

from rclpy.node import Node
from std_msgs.msg import String
from std_srvs.srv import Trigger

from vbs_interfaces.msg import VbsStatus
from vbs_interfaces.srv import StartMission
from vbs_ros.config import VbsConfig
from vbs_ros.errors import ConfigError, MissionRefused
from vbs_ros.health.diagnostics import Period, SupervisorHealth
from vbs_ros.hydraulics.tank import TankModel
from vbs_ros.liveness import AnswerWatch, Heartbeat
from vbs_ros.mission.phases import MissionLogic
from vbs_ros.mission.records import ACTIVE_PHASES, EventKind, MissionGoal, Observation
from vbs_ros.nodes.conversions import (
    MessageLimits,
    ReadingsSample,
    ReportSample,
    StateSample,
    demand_from_msg,
    diagnostics_msg,
    directive_msg,
    estimate_msg,
    readings_from_msg,
    report_from_msg,
    state_from_msg,
)
from vbs_ros.nodes.guard import InputGuard
from vbs_ros.nodes.lockstep import MAX_PENDING
from vbs_ros.nodes.ros_params import declare_config, on_config_change
from vbs_ros.nodes.runner import spin_node
from vbs_ros.nodes.topics import TopicPublishers
from vbs_ros.sim.step import NO_FEEDBACK, DriverFeedback, StateSensing, observe
from vbs_ros.units import J_PER_WH

__all__ = ['SupervisorNode', 'main']

_UNKNOWN_PAIR = (math.nan, math.nan)
#: The log level of each kind of mission event; plain phase changes are logged with the
#: phase (:meth:`SupervisorNode._publish_phase`).
_LOG_LEVEL = {EventKind.FAILSAFE: lambda logger: logger.error,
              EventKind.WEIGHT: lambda logger: logger.error,
              EventKind.DEGRADED: lambda logger: logger.warning,
              EventKind.NOTICE: lambda logger: logger.warning,
              EventKind.RECOVERED: lambda logger: logger.warning}


class SupervisorNode(Node):
    """The mission supervisor node (see the module docstring)."""

    def __init__(self, **kwargs) -> None:
        super().__init__('supervisor_node', **kwargs)
        self.config = declare_config(self)
        self._build(self.config)
        on_config_change(self, self._reconfigure)
        self.energy_j = 0.0
        self.fault = ''
        self._reports: dict[int, ReportSample] = {}
        self._held: StateSample | ReadingsSample | None = None
        self._last_report: ReportSample | None = None
        timeout = self.config.mission.node_timeout_s
        self.controller_watch = AnswerWatch(timeout)  # directive -> demand
        self.driver_watch = AnswerWatch(timeout)  # demand -> report
        self.state_heartbeat = Heartbeat(timeout)
        self.publishers_ = TopicPublishers(self, 'supervisor_node')
        self.guard = InputGuard(self)
        self.guard.subscribe('/vbs/state', lambda m: state_from_msg(m, self.limits),
                             self._on_true_state)
        self.guard.subscribe('/vbs/sensors', lambda m: readings_from_msg(m, self.limits),
                             self._on_readings)
        self.guard.subscribe('/vbs/pump_report', lambda m: report_from_msg(m, self.limits),
                             self._on_report)
        self.guard.subscribe('/vbs/pump_demand', lambda m: demand_from_msg(m, self.limits),
                             self._on_demand)
        self.create_service(StartMission, '/vbs/start_mission', self._on_start)
        self.create_service(Trigger, '/vbs/abort', self._on_abort)
        self.create_timer(1.0, self._watch_state)
        self._published_phase = ''
        self._stepped = False
        self._state_lost_said = False
        self._publish_phase(self.logic.phase.value, 'waiting for a goal')

    def _build(self, config: VbsConfig) -> None:
        self.logic = MissionLogic.from_config(config)
        self.tank = TankModel.from_config(config)
        self.limits = MessageLimits.from_config(config)
        self._lockstep = config.sim.real_time_factor == 0.0
        self.health = SupervisorHealth(config)
        self.health_period = Period(config.sim.step_s)
        self.sensing = StateSensing(config)

    def _reconfigure(self, config: VbsConfig) -> None:
        """Take a validated parameter change while no mission runs (a new mission logic)."""
        if self.logic.phase in ACTIVE_PHASES:
            msg = (f'a mission is running (phase {self.logic.phase.value}): the supervisor '
                   'takes new parameters once it is DONE or aborted')
            raise ConfigError(msg)
        if config.sensors.model != self.config.sensors.model and self._stepped:
            # sim_node publishes the readings or not from its first step on.
            msg = ('sensors.model is taken before the first step only (sim_node publishes '
                   'the readings or not from then on): restart the system to change it')
            raise ConfigError(msg)
        logic = self.logic
        self.config = config
        self._build(config)
        logic.settings = self.logic.settings  # the mission's state and log stay as they were
        self.logic = logic

    def _on_start(self, request: StartMission.Request,
                  response: StartMission.Response) -> StartMission.Response:
        goal = MissionGoal(request.target_depth_m, request.hover_duration_s)
        try:
            goal = self.logic.start(goal)
        except MissionRefused as exc:
            response.accepted = False
            response.message = str(exc)
            self.guard.reject('/vbs/start_mission', f'mission refused: {exc}')
            return response
        response.accepted = True
        response.message = (f'mission accepted: {goal.target_depth_m:g} m, hover '
                            f'{goal.hover_duration_s:g} s')
        self.get_logger().info(response.message)
        return response

    def _on_abort(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        running = self.logic.phase in ACTIVE_PHASES
        self.logic.abort('abort requested')
        response.success = running
        response.message = ('emergency surfacing' if running else
                            f'nothing to abort (phase {self.logic.phase.value})')
        if running:
            self.get_logger().warning(f'abort: {response.message}')
        else:
            self.guard.reject('/vbs/abort', response.message)
        return response

    def _on_true_state(self, state: StateSample) -> None:
        if self.config.sensors.model == 'ideal':
            self._on_state(state)

    def _on_readings(self, readings: ReadingsSample) -> None:
        if self.config.sensors.model != 'ideal':
            self._on_state(readings)

    def _on_state(self, state: StateSample | ReadingsSample) -> None:
        self.state_heartbeat.beat(time.monotonic())
        if not self._lockstep:
            self._step(state)
            return
        if self._held is not None:  # the sim stepped without a report (its timeout)
            held, self._held = self._held, None
            self._step(held)
        if state.step == 0 or (state.step - 1) in self._reports:
            self._take_report(self._reports.pop(state.step - 1, None))
            self._step(state)
        else:
            self._held = state

    def _on_demand(self, _: object) -> None:
        self.controller_watch.answered()
        self.driver_watch.asked(time.monotonic())

    def _on_report(self, report: ReportSample) -> None:
        self.driver_watch.answered()
        if not self._lockstep:
            self._take_report(report)
            return
        held = self._held
        if held is not None and held.step == report.step + 1:
            self._held = None
            self._take_report(report)
            self._step(held)
        else:
            self._reports[report.step] = report
            if len(self._reports) > MAX_PENDING:
                del self._reports[min(self._reports)]

    def _take_report(self, report: ReportSample | None) -> None:
        """Count the energy of a step's report and note its fault."""
        if report is None:
            return
        self.energy_j = report.total_energy_j
        self.fault = report.fault
        self._last_report = report

    def _estimated(self, readings: ReadingsSample) -> StateSample:
        """The estimate of step k from its readings and the flows of step k-1, published."""
        report = self._last_report
        flows = (report.flows_n_per_s if report is not None and report.step == readings.step - 1
                 else (0.0, 0.0))  # no report: the plant took the step with the pumps stopped
        estimate = self.sensing.take(readings.measurement, readings.sensor_valid, flows)
        self.publishers_.publish('/vbs/estimate', estimate_msg(
            readings.step, readings.stamp, estimate, readings.measurement,
            readings.sensor_valid, readings.weight_dropped))
        return StateSample(readings.step, estimate.x, readings.sensor_valid,
                           readings.weight_dropped, readings.stamp)

    def _step(self, taken: StateSample | ReadingsSample) -> None:
        """One step of the mission logic for the state of step k (report k-1 taken)."""
        self._stepped = True
        state = self._estimated(taken) if isinstance(taken, ReadingsSample) else taken
        step = state.step
        t = step * self.config.sim.step_s
        report = self._last_report
        now = time.monotonic()
        feedback = NO_FEEDBACK if report is None else DriverFeedback.of(
            self.energy_j, self.fault, report.demand_rpm, report.pump_ok, report.valves_ok)
        obs = observe(state.x, state.sensor_valid, feedback, state.weight_dropped,
                      controller_alive=self.controller_watch.alive(now),
                      driver_alive=self.driver_watch.alive(now))
        events = len(self.logic.events)
        directive = self.logic.step(t, obs)
        self._log_events(events)
        self.publishers_.publish('/vbs/mission/directive',
                                 directive_msg(step, state.stamp, directive,
                                               self.logic.failsafe))
        self.controller_watch.asked(now)
        self._publish_phase(directive.phase.value, directive.reason)
        self._publish_status(state, obs, directive.phase.value, directive.reason,
                             directive.target_depth_m)
        self._publish_health(state, report)

    def _publish_health(self, state: StateSample, report: ReportSample | None) -> None:
        """Take the state into the health figures; publish the entries when they are due."""
        flows = report.flows_n_per_s if report is not None and \
            report.step == state.step - 1 else None
        self.health.observe(state.step, state.x, state.sensor_valid, state.weight_dropped,
                            flows, self.sensing.last)
        if self.health_period.due(state.step):
            entries = self.health.entries(self.logic, self.energy_j / J_PER_WH)
            self.publishers_.publish('/diagnostics', diagnostics_msg(state.stamp, entries))

    def _log_events(self, since: int) -> None:
        """Log what the mission logic noted this step: failsafes, and what it goes on through.

        Plain phase changes are logged by :meth:`_publish_phase`.
        """
        logger = self.get_logger()
        for event in self.logic.events[since:]:
            level = _LOG_LEVEL.get(event.kind)
            if level is not None:
                level(logger)(f'{event.t_s:.1f} s: {event.text}')

    def _watch_state(self) -> None:
        """Wall-clock tick: say on /vbs/status when the simulator's states stopped."""
        now = time.monotonic()
        silence = self.state_heartbeat.silence_s(now)
        if self.logic.phase not in ACTIVE_PHASES or not self.state_heartbeat.lost(now):
            self._state_lost_said = False
            return
        reason = f'no state from sim_node for {silence:.1f} s'
        if not self._state_lost_said:
            self._state_lost_said = True
            self.get_logger().error(f'{reason}: the simulator (or the sensors) is lost')
        status = VbsStatus(phase=self.logic.phase.value, reason=reason,
                           depth_m=math.nan, target_depth_m=math.nan,
                           heave_velocity_mps=math.nan, pitch_rad=math.nan,
                           tank_water_kg=_UNKNOWN_PAIR, tank_fill=_UNKNOWN_PAIR,
                           pump_speed_rpm=_UNKNOWN_PAIR, energy_wh=self.energy_j / J_PER_WH,
                           fault=self.fault, failsafe=self.logic.failsafe.value,
                           controller_alive=self.controller_watch.alive(now),
                           driver_alive=self.driver_watch.alive(now))
        status.header.frame_id = 'odom'
        self.publishers_.publish('/vbs/status', status)

    def _publish_phase(self, phase: str, reason: str) -> None:
        if phase != self._published_phase:
            self._published_phase = phase
            self.publishers_.publish('/vbs/mission/phase', String(data=phase))
            self.get_logger().info(f'phase {phase}: {reason}')

    def _publish_status(self, state: StateSample, obs: Observation, phase: str, reason: str,
                        target_depth_m: float) -> None:
        tank = self.tank
        report = self._last_report
        theta, w, _, z, dw1, dw2 = state.x
        status = VbsStatus(phase=phase, reason=reason, depth_m=z,
                           target_depth_m=target_depth_m, heave_velocity_mps=w,
                           pitch_rad=theta,
                           tank_water_kg=[tank.water_mass_kg(dw1), tank.water_mass_kg(dw2)],
                           tank_fill=[tank.fill_fraction(dw1), tank.fill_fraction(dw2)],
                           energy_wh=self.energy_j / J_PER_WH, fault=self.fault,
                           failsafe=self.logic.failsafe.value,
                           controller_alive=obs.controller_alive,
                           driver_alive=obs.driver_alive, weight_dropped=state.weight_dropped)
        if report is not None and obs.driver_alive:
            status.pump_speed_rpm = list(report.speed_rpm)
            status.valve_position = list(report.valve)
        else:  # nothing is known of pumps that no driver reports
            status.pump_speed_rpm = list(_UNKNOWN_PAIR)
            status.valve_position = ['unknown', 'unknown']
        status.header.stamp = state.stamp
        status.header.frame_id = 'odom'
        self.publishers_.publish('/vbs/status', status)


def main(args: list[str] | None = None) -> int:
    """Run supervisor_node until SIGINT or SIGTERM."""
    return spin_node(SupervisorNode, args)


if __name__ == '__main__':
    sys.exit(main())
