# SPDX-License-Identifier: Apache-2.0
"""The whole mission through the core alone, no ROS: ``vbs mission --offline``.

Step k, from ``t_k = k dt`` to ``t_k + dt`` (docs/architecture.md), with the objects each
node owns:

1. the plant state ``x_k`` and whether the state sensor gives it (``sensor_valid``), from
   :class:`~vbs_ros.plant.simulator.VehicleSimulator` (sim_node); what the sensors measure
   of it and the estimate made from that and the flows of step k-1
   (:class:`~vbs_ros.sim.step.StateSensing`; ideal sensors: ``x_k`` itself), which steps 2
   and 3 get;
2. ``MissionLogic.step(t_k, Observation) -> Directive`` (supervisor_node): the state of step k
   with the pump driver's report of step k-1 (energy, fault, demands, pumps and valves ok);
3. ``DepthController.update(t_k, x_k, directive, sensor_valid) -> demand`` (controller_node);
4. ``PumpDriver.step(t_k, demand, DriverConditions) -> reports`` (pump_driver_node), with
   the true depth and tank water (the driver's own pressure and level sensors);
5. ``VehicleSimulator.advance(flows_k)`` (sim_node): RK4 with the reported flows held, and
   the plant faults of ``t_k``.

Only floats and small frozen records pass between them, as they would in messages, so the
nodes reproduce this trajectory to the last digit. ``world`` (another configuration) builds
the plant and the simulated hydraulics from other parameters than the ones the controller
was designed with: robustness runs, denser water, an external force. ``faults``
(:mod:`vbs_ros.faults`) go to the simulator (plant and sensor faults) and to the simulated
pump backend (stuck pumps and valves).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from enum import Enum
from typing import Any

import numpy as np

from vbs_ros.config.schema import VbsConfig
from vbs_ros.control.controller import DepthController
from vbs_ros.control.directive import Phase
from vbs_ros.drivers.base import DriverConditions
from vbs_ros.drivers.pump_driver import PumpDriver
from vbs_ros.drivers.sim import SimPumpBackend
from vbs_ros.estimation.columns import estimation_columns
from vbs_ros.fault_schedule import FaultSchedule
from vbs_ros.faults import Fault, fault_to_dict
from vbs_ros.health.diagnostics import HealthMonitor
from vbs_ros.mission.metrics import run_summary
from vbs_ros.mission.phases import MissionLogic
from vbs_ros.mission.records import MissionGoal
from vbs_ros.mission.trajectory import columns_from_rows
from vbs_ros.plant.simulator import VehicleSimulator
from vbs_ros.sim.step import (
    NO_FEEDBACK,
    DriverFeedback,
    StateSensing,
    observe,
    release_if_ordered,
)

__all__ = ['MissionRun', 'run_offline']


@dataclass(frozen=True)
class MissionRun:
    """A mission flown offline.

    Attributes
    ----------
    trajectory : dict of str to ndarray
        One row per step, columns of :data:`~vbs_ros.mission.metrics.TRAJECTORY_COLUMNS`
        (the state at the start of the step, what was demanded, commanded and delivered
        during it, the energy used by its end, the phase). Read-only arrays.
    summary : dict
        :func:`~vbs_ros.mission.metrics.mission_summary` (with ``surfaced``) plus
        ``wall_time_s``, ``real_time_factor``, ``controller``, ``completed`` (DONE),
        ``reason`` (why the last phase was entered), ``failsafe`` (the one that started the
        emergency surfacing, '' if none), ``events`` (``[{'t_s', 'event'}]``: phase changes,
        failsafes, notices) and ``faults`` (the injected ones, as their file entries).
    goal : MissionGoal
        The dive.
    config : VbsConfig
        What the controller, the mission and the driver were built from.
    estimation : dict of str to ndarray
        With realistic sensors, one row per step as ``trajectory``: the columns of
        :mod:`vbs_ros.estimation.columns` (the readings, the estimate, its standard
        deviations); empty with ideal sensors (the estimate is the truth).
    """

    trajectory: dict[str, np.ndarray]
    summary: dict[str, Any]
    goal: MissionGoal
    config: VbsConfig = field(repr=False)
    estimation: dict[str, np.ndarray] = field(default_factory=dict, repr=False)


def run_offline(config: VbsConfig, *, target_depth_m: float | None = None,
                hover_duration_s: float | None = None, world: VbsConfig | None = None,
                abort_at_s: float | None = None, abort_reason: str = 'operator abort',
                max_duration_s: float | None = None,
                faults: Sequence[Fault] | None = None,
                health: HealthMonitor | None = None) -> MissionRun:
    """Fly one mission offline: sink, coast, hover, surface.

    Parameters
    ----------
    config : VbsConfig
        Controller (``controller.kind`` lqr or lqi), mission, pump driver, and by default
        the plant and the hydraulics.
    target_depth_m, hover_duration_s : float, optional
        The dive (default ``mission.target_depth_m``, ``mission.hover_duration_s``).
    world : VbsConfig, optional
        The plant and the simulated hydraulics from these parameters instead (the true
        vehicle and water, when they differ from what the controller was designed for).
    abort_at_s : float, optional
        Abort the mission at this time (s): EMERGENCY_SURFACE with ``abort_reason``.
    max_duration_s : float, optional
        The mission's time limit (s; default ``mission.max_duration_s``): the time-limit
        failsafe surfaces the vehicle then, and the run stops at twice this time if it is
        still not DONE.
    faults : sequence of Fault, optional
        Faults to inject (:func:`vbs_ros.faults.load_faults`), times from the start (s);
        by default those of ``sim.faults_file``.
    health : HealthMonitor, optional
        Given the supervisor's and the driver's part of each step, as the nodes give theirs
        (its ``history`` holds the ``/diagnostics`` entries of the run afterwards).

    Returns
    -------
    MissionRun

    Raises
    ------
    MissionRefused
        The goal is refused (target beyond the rating, ...).
    ModelError
        No controller can be designed for the configuration.
    """
    world = config if world is None else world
    mission = config.mission
    goal = MissionGoal(mission.target_depth_m if target_depth_m is None else target_depth_m,
                       mission.hover_duration_s if hover_duration_s is None
                       else hover_duration_s)
    dt = config.sim.step_s

    schedule = FaultSchedule.from_config(faults, world)
    sim = VehicleSimulator(world, faults=schedule)
    controller = DepthController.from_config(config)
    logic = MissionLogic.from_config(config, controller.brake_time_constant_s)
    if max_duration_s is not None:
        logic.settings = replace(logic.settings, max_duration_s=float(max_duration_s))
    goal = logic.start(goal)
    driver = PumpDriver.from_config(
        config, backend=SimPumpBackend.from_config(world, faults=schedule))
    abort_step = math.inf if abort_at_s is None else round(float(abort_at_s) / dt)
    sensing = StateSensing(config, world)
    estimates: list[tuple[float, ...]] = []

    rows: list[tuple[float, ...]] = []
    labels: list[tuple[Enum, Enum, Enum, Enum, Enum]] = []
    steps = max(1, math.ceil(logic.settings.run_limit_s / dt - 1e-9))
    done = Phase.DONE
    feedback = NO_FEEDBACK
    flows: tuple[float, float] | None = None
    delivered = (0.0, 0.0)
    wall = time.perf_counter()
    for k in range(steps):
        t = k * dt
        if k == abort_step:
            logic.abort(abort_reason)
        x = sim.x
        valid = sim.sensor_valid
        seen = sensing.estimate(k, x, valid, delivered)
        if sensing.last is not None and sensing.measurement is not None:
            est = sensing.last
            estimates.append((t, *sensing.measurement[:6], *est.x, est.force_n,
                              est.moment_n_m, est.accel_bias_mps2, *est.leak_n_per_s,
                              *est.sd))
        directive = logic.step(t, observe(seen, valid, feedback, sim.weight_dropped))
        if health is not None:
            health.supervise(k, seen, valid, sim.weight_dropped, flows, logic,
                             feedback.energy_wh, sensing.last)
        demand = controller.update(t, seen, directive, valid,
                                   None if sensing.last is None else sensing.last.for_trim())
        r1, r2 = driver.step(t, demand, DriverConditions(x[3], x[4], x[5]))
        delivered = (r1.flow_n_per_s, r2.flow_n_per_s)
        if health is not None:
            health.drive(k, (r1, r2), driver)
            flows = delivered
        feedback = DriverFeedback.of(driver.energy_j, driver.fault,
                                     (r1.demand_rpm, r2.demand_rpm), (r1.pump_ok, r2.pump_ok),
                                     (r1.valves_ok, r2.valves_ok))
        rows.append((t, *x, r1.demand_rpm, r2.demand_rpm, r1.command_rpm, r2.command_rpm,
                         r1.speed_rpm, r2.speed_rpm, r1.flow_n_per_s, r2.flow_n_per_s,
                         r1.fcv_opening, r2.fcv_opening, r1.electrical_power_w,
                         r2.electrical_power_w, feedback.energy_wh,
                         float(sim.weight_dropped)))
        labels.append((r1.valve, r2.valve, r1.mode, r2.mode, directive.phase))
        if directive.phase is done:
            break
        release_if_ordered(sim, directive)
        sim.advance(r1.flow_n_per_s, r2.flow_n_per_s)
    wall = time.perf_counter() - wall

    trajectory = _columns(rows, labels)
    summary = run_summary(trajectory, config, goal.target_depth_m,
                          completed=logic.phase is Phase.DONE, reason=logic.state.reason,
                          failsafe=logic.failsafe.value,
                          events=[{'t_s': e.t_s, 'event': e.text} for e in logic.events],
                          wall_time_s=wall)
    summary['faults'] = [fault_to_dict(f) for f in schedule.faults]

    estimation = {} if sensing.ideal else estimation_columns(estimates)
    return MissionRun(trajectory=trajectory, summary=summary, goal=goal, config=config,
                      estimation=estimation)


def _columns(rows: list[tuple[float, ...]],
             labels: list[tuple[Enum, Enum, Enum, Enum, Enum]]) -> dict[str, np.ndarray]:
    """The rows as columns; the enum labels by their values, as the messages carry them."""
    names = {e: str(e.value) for e in {e for row in labels for e in row}}
    return columns_from_rows(rows, [tuple(names[e] for e in row) for row in labels])

