# SPDX-License-Identifier: Apache-2.0
"""The health entries of the VBS (what ``/diagnostics`` carries), built from core objects.

Each part is judged by the node that owns it, once every :data:`PERIOD_S` of sim time
(:class:`Period`):

- the pump driver (:class:`DriverHealth`): ``vbs/pump1``, ``vbs/pump2`` (speed against
  command, power against the motor's limit, driver health, the serial link's errors and
  reconnections) and ``vbs/valves1``, ``vbs/valves2`` (position, stuck, time in position
  against the dwell);
- the supervisor (:class:`SupervisorHealth`): ``vbs/tank1``, ``vbs/tank2`` (fill against
  the limits, water that comes or goes without a pump), ``vbs/depth_sensor`` (dropout, age
  of the last valid reading), ``vbs/buoyancy`` (a vertical force the plant model does not
  explain: the water's density or a load changed), ``vbs/battery`` (energy left against the
  reserve) and ``vbs/mission`` (phase, active failsafe);
- the simulator (:class:`LockstepHealth`): ``vbs/lockstep`` (steps taken without a pump
  report, real-time factor).

Levels follow the ROS convention (``diagnostic_msgs/DiagnosticStatus``): OK; WARN for
degraded (a pump lost while the mission goes on, a tank near its limit, a short sensor
dropout, something the model does not explain); ERROR for what ends the mission (a pump or
valves that do not answer, a failsafe, energy at the reserve, a lost pump driver); STALE for
what cannot be judged now. Each entry's figures are key/values whose keys end with their
unit. docs/diagnostics.md lists every entry and key.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum
from typing import Any

from vbs_ros.config.schema import VbsConfig
from vbs_ros.control.directive import Phase
from vbs_ros.estimation.kalman import SETTLED_W_SD_MPS, Estimate
from vbs_ros.hydraulics.tank import TankModel
from vbs_ros.mission.phases import MissionLogic
from vbs_ros.mission.records import Failsafe
from vbs_ros.plant.dynamics import PlantModel
from vbs_ros.plant.integrate import rk4_step_tuple
from vbs_ros.plant.state import W

__all__ = ['PERIOD_S', 'DriverHealth', 'HealthEntry', 'HealthMonitor', 'Level',
           'LockstepHealth', 'Period', 'SupervisorHealth', 'link_counts']

#: Sim time between two sets of entries (s): 1 Hz, the convention's rate.
PERIOD_S = 1.0
#: A motor at this fraction of its power limit or more is near it (WARN).
POWER_WARN_FRACTION = 0.95
#: A tank within this fill fraction of a limit is near it (WARN).
NEAR_LIMIT_FILL = 0.02
#: Water entering or leaving a tank without its pump beyond this (kg/s) is a leak (WARN); a
#: tenth of the smallest leak config/faults/ injects, far above rounding.
UNEXPLAINED_FLOW_WARN_KG_PER_S = 0.005
#: A vertical force the model does not explain beyond this (N) is a change of the water or
#: of the load (WARN); a 0.1 % density change is about 3 N on DE1.
UNEXPLAINED_FORCE_WARN_N = 5.0
#: On measured data, an estimated figure is beyond its threshold only by this many of its
#: standard deviations more (on the true state the deviation is 0).
ESTIMATE_SIGMAS = 3.0
#: On measured data the unexplained force is the mean of this many periods: the filter's
#: corrections of w make a 1 s mean wander by several newtons (about 2.5 N s over its length).
MEASURED_FORCE_PERIODS = 10
#: On measured data the force threshold (N): the 10 s mean of a healthy DE1 mission reaches
#: 5.8 N where the pumps run hardest (seeds 1 to 3).
MEASURED_FORCE_WARN_N = 10.0
#: Energy left below this many reserves is low (WARN); at one reserve it is an ERROR.
BATTERY_WARN_RESERVES = 2.0
#: A paced simulation slower than this fraction of its real-time factor lags (WARN).
RTF_WARN_FRACTION = 0.9


class Level(IntEnum):
    """The level of an entry, as ``diagnostic_msgs/DiagnosticStatus`` numbers it."""

    OK = 0
    WARN = 1
    ERROR = 2
    STALE = 3


@dataclass(frozen=True)
class HealthEntry:
    """One part's health: a ``DiagnosticStatus`` without ROS.

    Attributes
    ----------
    name : str
        Stable name (``vbs/pump1``).
    hardware_id : str
        What the part is (a serial port, or ``sim:pump1``).
    level : Level
    message : str
        One line: what is wrong, or what it does.
    values : tuple of (str, str)
        Figures as key/values; keys end with their unit (``speed_rpm``).
    """

    name: str
    hardware_id: str
    level: Level
    message: str
    values: tuple[tuple[str, str], ...]

    def value(self, key: str) -> str:
        """The value of ``key``."""
        return dict(self.values)[key]


def _text(value: Any) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return f'{value:.6g}'
    return str(value)


def _entry(name: str, hardware_id: str, level: Level, message: str,
           **values: Any) -> HealthEntry:
    return HealthEntry(name, hardware_id, level, message,
                       tuple((key, _text(value)) for key, value in values.items()))


class Period:
    """The steps at which entries are due: every ``period_s`` of sim time, step 0 too."""

    def __init__(self, step_s: float, period_s: float = PERIOD_S) -> None:
        self.steps = max(1, round(period_s / step_s))

    def due(self, step: int) -> bool:
        """Whether entries are due at ``step``."""
        return step % self.steps == 0


def link_counts(backend: Any) -> list[tuple[int, int]] | None:
    """(errors, reconnections) of each pump's serial link; None for a backend without links.

    Errors are what the link met and recovered from: CRC and framing errors and implausible
    answers; reconnections are the port's openings after the first.
    """
    motors = getattr(backend, 'motors', None)
    if motors is None:
        return None
    return [(m.decoder.crc_errors + m.decoder.framing_errors
             + sum(m.plausibility.counts.values()), max(0, m.link.generation - 1))
            for m in motors]


class DriverHealth:
    """The pump driver's entries: each pump and each tank's valve circuit."""

    def __init__(self, config: VbsConfig) -> None:
        pd = config.pump_driver
        serial = pd.backend == 'serial'
        self.max_power_w = config.pump.motor_max_power_w
        self.dwell_s = config.valves.dwell_s
        self.pump_ids = tuple(port if serial and port else f'{pd.backend}:pump{i}'
                              for i, port in ((1, pd.pump1_port), (2, pd.pump2_port)))
        board = serial and pd.valve_backend == 'serial' and pd.valve_port
        self.valve_ids = tuple(f'{pd.valve_port}:V{i}' if board else f'sim:valves{i}'
                               for i in (1, 2))
        self._errors = [0, 0]

    def entries(self, t: float, reports: Sequence[Any], driver: Any) -> list[HealthEntry]:
        """The four entries after a step of ``driver`` that gave ``reports`` (t in s)."""
        links = link_counts(driver.backend)
        healthy = getattr(driver.backend, 'healthy', True)
        pumps = [self._pump(i, r, driver, links[i] if links else None, healthy)
                 for i, r in enumerate(reports)]
        return pumps + [self._valves(i, t, r, driver) for i, r in enumerate(reports)]

    def _pump(self, i: int, report: Any, driver: Any, link: tuple[int, int] | None,
              healthy: bool) -> HealthEntry:
        errors, reconnections = link if link is not None else (0, 0)
        new_errors, self._errors[i] = errors - self._errors[i], errors
        power = report.electrical_power_w
        if not report.pump_ok:
            level, message = Level.ERROR, driver.pump_faults[i] or 'the pump does not answer'
        elif not healthy:
            level, message = Level.ERROR, f'the driver is faulted: {driver.fault}'
        elif power >= POWER_WARN_FRACTION * self.max_power_w:
            level, message = Level.WARN, f'at {power:.0f} W of its {self.max_power_w:g} W limit'
        elif new_errors > 0:
            level, message = Level.WARN, f'{new_errors} link errors in the last period'
        else:
            level = Level.OK
            message = f'{report.mode.value} at {report.speed_rpm:.0f} rpm' if (
                report.speed_rpm) else 'stopped'
        return _entry(f'vbs/pump{i + 1}', self.pump_ids[i], level, message,
                      demand_rpm=report.demand_rpm, command_rpm=report.command_rpm,
                      speed_rpm=report.speed_rpm,
                      speed_error_rpm=report.speed_rpm - report.command_rpm,
                      mode=report.mode.value, power_w=power, power_limit_w=self.max_power_w,
                      pump_ok=report.pump_ok, driver_fault=driver.fault,
                      link_errors=errors if link is not None else 'none (simulated)',
                      link_reconnections=reconnections if link is not None
                      else 'none (simulated)')

    def _valves(self, i: int, t: float, report: Any, driver: Any) -> HealthEntry:
        status = driver.valves[i]
        in_position = t - status.since_s
        if not report.valves_ok:
            level, message = Level.ERROR, driver.valve_faults[i] or 'the valves do not move'
        else:
            level, message = Level.OK, f'{report.valve.value}'
        return _entry(f'vbs/valves{i + 1}', self.valve_ids[i], level, message,
                      position=report.valve.value, fcv_opening=report.fcv_opening,
                      in_position_s=in_position, dwell_s=self.dwell_s,
                      stuck=not report.valves_ok)


class SupervisorHealth:
    """The supervisor's entries: tanks, depth sensor, buoyancy, battery, mission.

    :meth:`observe` takes every step's state; :meth:`entries` judges what came since the
    last entries. A heave the plant model does not explain (the water's density or a load
    changed) is a residual of consecutive valid states: the state the model gives from the
    one before it, with the tank water that was measured, against the state measured. On
    the true state, so is water that comes into a tank without its reported flow (a leak).
    On measured data (an estimate given to :meth:`observe`) the leak is the filter's own
    estimate of it, judged against its deviation, and the force the mean of
    :data:`MEASURED_FORCE_PERIODS` periods from the moment the filter's w is settled.
    """

    def __init__(self, config: VbsConfig) -> None:
        self.model = PlantModel.from_config(config)
        self.tank = TankModel.from_config(config)
        self.step_s = config.sim.step_s
        self.fill_limits = (config.tanks.fill_min, config.tanks.fill_max)
        self.gravity_mps2 = config.environment.gravity_mps2
        mission = config.mission
        self.state_timeout_s = mission.state_timeout_s
        self.battery_wh = mission.battery_energy_wh
        self.reserve_wh = mission.energy_reserve_wh
        self._heave_mass_kg = self.model.mass_matrix[0][0]
        self._last: tuple[int, tuple[float, ...]] | None = None  # last valid (step, x)
        self._last_valid_s = math.nan
        self._x: tuple[float, ...] = (0.0,) * 6
        self._t = 0.0
        self._valid = True
        self._dropped = False
        measured = config.sensors.model != 'ideal'
        periods = MEASURED_FORCE_PERIODS if measured else 1
        self.force_window_s = periods * PERIOD_S
        self._force_periods: deque[tuple[float, float]] = deque(maxlen=periods)  # sum N, pairs
        self.force_threshold_n = MEASURED_FORCE_WARN_N if measured else UNEXPLAINED_FORCE_WARN_N
        self._force = [0.0, 0]          # this period's sum (N), pairs
        self._flows = [0.0, 0.0, 0]     # sums (kg/s), pairs
        self._leak: tuple[tuple[float, float], tuple[float, float]] | None = None  # kg/s, sd

    def observe(self, step: int, x: Sequence[float], sensor_valid: bool, weight_dropped: bool,
                flows_n_per_s: tuple[float, float] | None,
                estimate: Estimate | None = None) -> None:
        """Take the state of ``step`` and the flows reported for the step before (N/s).

        ``flows_n_per_s`` is None when the pump report of the step before is not known;
        ``estimate`` is the filter's of this step on measured data (``x`` its state), None on
        the true state.
        """
        x = tuple(x)
        t = step * self.step_s
        self._t, self._x, self._valid, self._dropped = t, x, sensor_valid, weight_dropped
        if estimate is not None:
            g = self.gravity_mps2
            (l1, l2), (sd1, sd2) = estimate.leak_n_per_s, estimate.leak_sd_n_per_s
            self._leak = ((l1 / g, l2 / g), (sd1 / g, sd2 / g))
        if not sensor_valid:
            self._last = None
            return
        self._last_valid_s = t
        if estimate is not None and estimate.sd[W] > SETTLED_W_SD_MPS:
            return
        last, self._last = self._last, (step, x)
        if last is None or last[0] != step - 1:
            return
        dt = self.step_s
        before = last[1]
        u1, u2 = (x[4] - before[4]) / dt, (x[5] - before[5]) / dt
        predicted = rk4_step_tuple(before, u1, u2, dt, self.model)
        self._force[0] += (x[1] - predicted[1]) / dt * self._heave_mass_kg
        self._force[1] += 1
        if flows_n_per_s is not None and estimate is None:
            g = self.gravity_mps2
            self._flows[0] += (u1 - flows_n_per_s[0]) / g
            self._flows[1] += (u2 - flows_n_per_s[1]) / g
            self._flows[2] += 1

    def entries(self, logic: MissionLogic, energy_wh: float) -> list[HealthEntry]:
        """The entries of what came since the last ones (``energy_wh``: used so far)."""
        self._force_periods.append((self._force[0], self._force[1]))
        pairs = sum(n for _, n in self._force_periods)
        force = sum(f for f, _ in self._force_periods) / pairs if pairs else math.nan
        if self._leak is not None:
            unexplained, deviation = self._leak
        else:
            f1, f2, flow_pairs = self._flows
            unexplained = (f1 / flow_pairs, f2 / flow_pairs) if flow_pairs else (math.nan,) * 2
            deviation = (0.0, 0.0)
        self._force, self._flows = [0.0, 0], [0.0, 0.0, 0]
        tanks = [self._tank(i, unexplained[i], deviation[i]) for i in (0, 1)]
        return [*tanks, self._sensor(), self._buoyancy(force), self._battery(energy_wh),
                self._mission(logic)]

    def _tank(self, i: int, unexplained_kg_per_s: float, sd_kg_per_s: float) -> HealthEntry:
        dw = self._x[4 + i]
        fill = self.tank.fill_fraction(dw)
        low, high = self.fill_limits
        if fill < low - NEAR_LIMIT_FILL or fill > high + NEAR_LIMIT_FILL:
            level, message = Level.ERROR, f'fill {fill:.3f} beyond its limits [{low:g}, {high:g}]'
        elif abs(unexplained_kg_per_s) > (UNEXPLAINED_FLOW_WARN_KG_PER_S
                                          + ESTIMATE_SIGMAS * sd_kg_per_s):
            how = 'enters' if unexplained_kg_per_s > 0 else 'leaves'
            level = Level.WARN
            message = (f'water {how} without the pump: {abs(unexplained_kg_per_s):.3f} kg/s '
                       '(a leak?)')
        elif fill <= low + NEAR_LIMIT_FILL or fill >= high - NEAR_LIMIT_FILL:
            level, message = Level.WARN, f'fill {fill:.3f} near its limit'
        else:
            level, message = Level.OK, f'fill {fill:.3f}'
        return _entry(f'vbs/tank{i + 1}', f'tank{i + 1}', level, message,
                      water_kg=self.tank.water_mass_kg(dw), fill=fill, fill_min=low,
                      fill_max=high, unexplained_flow_kg_per_s=unexplained_kg_per_s,
                      unexplained_flow_sd_kg_per_s=sd_kg_per_s)

    def _sensor(self) -> HealthEntry:
        age = self._t - self._last_valid_s
        if self._valid:
            level, message = Level.OK, 'valid'
        elif age <= self.state_timeout_s:
            level, message = Level.WARN, f'dropout: no valid reading for {age:.1f} s'
        else:
            level = Level.ERROR
            message = (f'lost: no valid reading for {age:.1f} s (timeout '
                       f'{self.state_timeout_s:g} s)')
        return _entry('vbs/depth_sensor', 'depth_sensor', level, message,
                      valid=self._valid, age_s=age if not self._valid else 0.0,
                      timeout_s=self.state_timeout_s,
                      depth_m=self._x[3] if self._valid else math.nan)

    def _buoyancy(self, force_n: float) -> HealthEntry:
        if self._dropped:
            level, message = Level.WARN, 'drop weight released: the model no longer applies'
        elif math.isnan(force_n):
            level, message = Level.STALE, 'no consecutive valid states to judge'
        elif abs(force_n) > self.force_threshold_n:
            level = Level.WARN
            message = (f'{abs(force_n):.1f} N {"down" if force_n > 0 else "up"} that the model '
                       'does not explain (water density or a load changed)')
        else:
            level, message = Level.OK, 'as the model gives'
        return _entry('vbs/buoyancy', 'vehicle', level, message, unexplained_force_n=force_n,
                      threshold_n=self.force_threshold_n,
                      window_s=self.force_window_s,
                      weight_dropped=self._dropped)

    def _battery(self, used_wh: float) -> HealthEntry:
        left = self.battery_wh - used_wh
        if left <= self.reserve_wh:
            level, message = Level.ERROR, f'{left:.1f} Wh left: at the reserve'
        elif left <= BATTERY_WARN_RESERVES * self.reserve_wh:
            level, message = Level.WARN, f'{left:.1f} Wh left: near the reserve'
        else:
            level, message = Level.OK, f'{left:.1f} Wh left'
        return _entry('vbs/battery', 'battery', level, message, energy_used_wh=used_wh,
                      energy_left_wh=left, reserve_wh=self.reserve_wh,
                      capacity_wh=self.battery_wh)

    def _mission(self, logic: MissionLogic) -> HealthEntry:
        state = logic.state
        phase = logic.phase
        failsafe = logic.failsafe
        if failsafe is not Failsafe.NONE or phase is Phase.EMERGENCY_SURFACE:
            level = Level.ERROR
            message = f'{phase.value}: {state.reason}'
        elif state.degraded or state.notice:
            level = Level.WARN
            message = f'{phase.value}: going on: {state.degraded or state.notice}'
        else:
            level = Level.OK
            message = f'{phase.value}: {state.reason}' if state.reason else phase.value
        target = state.goal.target_depth_m if state.goal is not None else math.nan
        return _entry('vbs/mission', 'supervisor', level, message, phase=phase.value,
                      reason=state.reason, failsafe=failsafe.value, target_depth_m=target,
                      degraded=state.degraded, notice=state.notice)


class LockstepHealth:
    """The simulator's entry: how it steps, the steps taken without a report, the speed."""

    def __init__(self, config: VbsConfig) -> None:
        self.target_rtf = config.sim.real_time_factor
        self._last: tuple[float, float, int] | None = None  # sim s, wall s, without report

    def entry(self, t: float, wall_s: float, stepping: str,
              steps_without_report: int) -> HealthEntry:
        """The entry at sim time ``t`` (s) and wall time ``wall_s`` (s, monotonic)."""
        last, self._last = self._last, (t, wall_s, steps_without_report)
        if last is None or wall_s <= last[1]:
            rtf, recent = math.nan, 0
        else:
            rtf = (t - last[0]) / (wall_s - last[1])
            recent = steps_without_report - last[2]
        if stepping == 'free_run':
            level, message = Level.ERROR, 'no pump reports: stepping with the pumps stopped'
        elif recent:
            level, message = Level.WARN, f'{recent} steps without a pump report in the period'
        elif self.target_rtf > 0 and rtf < RTF_WARN_FRACTION * self.target_rtf:
            level, message = Level.WARN, f'{rtf:.2f} x real time of {self.target_rtf:g}'
        else:
            level, message = Level.OK, f'{stepping} at {rtf:.0f} x real time' if (
                math.isfinite(rtf)) else stepping
        return _entry('vbs/lockstep', 'sim_node', level, message, stepping=stepping,
                      steps_without_report=steps_without_report,
                      steps_without_report_period=recent, real_time_factor=rtf,
                      target_real_time_factor=self.target_rtf)


class HealthMonitor:
    """The supervisor's and the pump driver's entries of a run without ROS (offline).

    The offline runner calls :meth:`supervise` where the supervisor steps and :meth:`drive`
    after the driver's step, as the nodes do; ``history`` holds ``(t, entries)`` every
    :data:`PERIOD_S`.
    """

    def __init__(self, config: VbsConfig) -> None:
        self.period = Period(config.sim.step_s)
        self.step_s = config.sim.step_s
        self.supervisor = SupervisorHealth(config)
        self.driver = DriverHealth(config)
        self.history: list[tuple[float, list[HealthEntry]]] = []

    def supervise(self, step: int, x: Sequence[float], sensor_valid: bool,
                  weight_dropped: bool, flows_n_per_s: tuple[float, float] | None,
                  logic: MissionLogic, energy_wh: float,
                  estimate: Estimate | None = None) -> None:
        """The supervisor's part of ``step`` (after the mission logic's step)."""
        self.supervisor.observe(step, x, sensor_valid, weight_dropped, flows_n_per_s, estimate)
        if self.period.due(step):
            self.history.append((step * self.step_s,
                                 self.supervisor.entries(logic, energy_wh)))

    def drive(self, step: int, reports: Sequence[Any], driver: Any) -> None:
        """The pump driver's part of ``step`` (after its step)."""
        if self.period.due(step):
            self.history[-1][1].extend(self.driver.entries(step * self.step_s, reports, driver))
