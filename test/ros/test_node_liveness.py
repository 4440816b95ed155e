# SPDX-License-Identifier: Apache-2.0
"""Each node, over real rclpy, when the node it depends on goes silent.

The supervisor takes a driver that leaves its demands unanswered as lost and says so on
/vbs/status (no more stale pump speeds); the pump driver, left without demands while the
vehicle goes on, empties the tanks on its own; the simulator, left without reports, goes on
with the pumps stopped instead of waiting for ever.
"""

from __future__ import annotations

import math
import time

import pytest
import rclpy
from rclpy.parameter import Parameter

from vbs_interfaces.msg import MissionDirective, PumpDemand, PumpReport, VbsStatus, VehicleState
from vbs_ros.mission.records import MissionGoal
from vbs_ros.nodes.lockstep import MAX_PENDING
from vbs_ros.nodes.pump_driver_node import PumpDriverNode
from vbs_ros.nodes.runner import make_executor, spin_until
from vbs_ros.nodes.sim_node import SimNode, Stepping
from vbs_ros.nodes.supervisor_node import SupervisorNode
from vbs_ros.nodes.topics import subscribe

pytestmark = pytest.mark.ros  # real DDS: needs rclpy and the built interfaces


def state(step, **fields):
    """A VehicleState of ``step`` as sim_node would send it (sea water around)."""
    return VehicleState(step=step, water_density_kg_m3=1025.0, sensor_valid=True, **fields)


@pytest.fixture
def executor(ros_context):
    executor = make_executor(ros_context)
    yield executor
    executor.shutdown()
    for node in executor.get_nodes():
        node.destroy_node()


def add(executor, node):
    executor.add_node(node)
    return node


def test_the_supervisor_surfaces_and_says_so_when_the_driver_stops_answering(ros_context,
                                                                            executor):
    # The talker plays sim_node with /vbs/state, the input of the supervisor on ideal sensors.
    supervisor = add(executor, SupervisorNode(context=ros_context, parameter_overrides=[
        Parameter('mission.node_timeout_s', value=0.5),
        Parameter('sensors.model', value='ideal')]))
    talker = add(executor, rclpy.create_node('talker', context=ros_context))
    state_pub = talker.create_publisher(VehicleState, '/vbs/state', 10)
    demand_pub = talker.create_publisher(PumpDemand, '/vbs/pump_demand', 10)
    report_pub = talker.create_publisher(PumpReport, '/vbs/pump_report', 10)
    statuses: list[VbsStatus] = []
    directives: list[MissionDirective] = []
    subscribe(talker, '/vbs/status', statuses.append)
    subscribe(talker, '/vbs/mission/directive', directives.append)
    assert spin_until(executor, lambda: state_pub.get_subscription_count() > 0
                      and report_pub.get_subscription_count() > 0
                      and supervisor.publishers_.subscription_count('/vbs/status') > 0
                      and supervisor.publishers_.subscription_count('/vbs/mission/directive') > 0,
                      timeout_s=10.0)
    supervisor.logic.start(MissionGoal(30.0, 10.0))
    report = PumpReport(valve_position=['pump', 'pump'], mode=['pump', 'pump'],
                        pump_ok=[True, True], valves_ok=[True, True],
                        speed_rpm=[1800.0, 1800.0])
    for step in range(3):  # a healthy start: each demand answered by a report
        state_pub.publish(state(step, z_m=1.0))
        assert spin_until(executor, lambda s=step: len(directives) > s, timeout_s=5.0)
        demand_pub.publish(PumpDemand(step=step, demand_rpm=[1800.0, 1800.0]))
        report.step = step
        report_pub.publish(report)
        spin_until(executor, lambda: False, timeout_s=0.05)
    assert statuses[-1].driver_alive and list(statuses[-1].pump_speed_rpm) == [1800.0, 1800.0]
    state_pub.publish(state(3, z_m=1.0))  # the driver dies: no more reports
    assert spin_until(executor, lambda: len(directives) > 3, timeout_s=5.0)
    demand_pub.publish(PumpDemand(step=3, demand_rpm=[1800.0, 1800.0]))
    spin_until(executor, lambda: False, timeout_s=0.8)
    for step in (4, 5, 6):  # the simulator goes on without it
        state_pub.publish(state(step, z_m=1.0))
    assert spin_until(executor, lambda: directives[-1].step == 5, timeout_s=5.0)
    last = directives[-1]
    assert last.phase == 'EMERGENCY_SURFACE' and last.failsafe == 'driver_lost'
    assert last.drop_weight
    status = statuses[-1]
    assert not status.driver_alive and status.failsafe == 'driver_lost'
    assert all(math.isnan(v) for v in status.pump_speed_rpm)  # nothing known of the pumps
    assert list(status.valve_position) == ['unknown', 'unknown']


def armed_driver(ros_context, executor):
    """A pump driver (0.3 s node timeout) that has answered one state with its demand."""
    driver = add(executor, PumpDriverNode(context=ros_context, parameter_overrides=[
        Parameter('mission.node_timeout_s', value=0.3)]))
    talker = add(executor, rclpy.create_node('talker', context=ros_context))
    state_pub = talker.create_publisher(VehicleState, '/vbs/state', 500)
    demand_pub = talker.create_publisher(PumpDemand, '/vbs/pump_demand', 10)
    reports: list[PumpReport] = []
    subscribe(talker, '/vbs/pump_report', reports.append)
    assert spin_until(executor, lambda: state_pub.get_subscription_count() > 0
                      and demand_pub.get_subscription_count() > 0
                      and driver.publishers_.subscription_count('/vbs/pump_report') > 0,
                      timeout_s=10.0)
    state_pub.publish(state(0, z_m=50.0, dw1_n=40.0, dw2_n=40.0))
    demand_pub.publish(PumpDemand(step=0, demand_rpm=[0.0, 0.0]))
    assert spin_until(executor, lambda: len(reports) == 1, timeout_s=5.0)
    return driver, state_pub, demand_pub, reports


def test_a_driver_left_without_demands_empties_the_tanks_on_its_own(ros_context, executor):
    driver, state_pub, demand_pub, reports = armed_driver(ros_context, executor)
    state_pub.publish(state(1, z_m=50.0, dw1_n=40.0, dw2_n=40.0))  # no demand
    began = time.monotonic()
    assert spin_until(executor, lambda: len(reports) == 2, timeout_s=5.0)
    assert 0.3 <= time.monotonic() - began <= 2.0
    assert reports[1].step == 1 and reports[1].autonomous and driver.autonomous
    assert list(reports[1].demand_rpm) == [-3000.0, -3000.0]
    for step in range(2, 40):  # every later state is answered at once, draining
        state_pub.publish(state(step, z_m=50.0, dw1_n=40.0, dw2_n=40.0))
        assert spin_until(executor, lambda n=step: len(reports) > n, timeout_s=5.0)
    assert reports[-1].autonomous and reports[-1].flow_n_per_s[0] < -1.0
    demand_pub.publish(PumpDemand(step=40, demand_rpm=[0.0, 0.0]))
    state_pub.publish(state(40, z_m=50.0, dw1_n=40.0, dw2_n=40.0))
    assert spin_until(executor, lambda: len(reports) > 40, timeout_s=5.0)
    assert not reports[-1].autonomous and not driver.autonomous  # demands again: follow them


def test_a_driver_fed_states_faster_than_its_queue_still_empties_the_tanks(ros_context,
                                                                         executor):
    """The driver counts from the first state no demand answered.

    States that come fast with no demand (a free-running simulator) churn the driver's bounded
    queue of waiting states: its oldest entry is always young, and yet the demands stopped
    long ago.
    """
    driver, state_pub, demand_pub, reports = armed_driver(ros_context, executor)
    step = 1
    began = time.monotonic()
    while not driver.autonomous and time.monotonic() - began < 3.0:
        for _ in range(20):  # 20 states every 10 ms, far more than the queue holds
            state_pub.publish(state(step, z_m=50.0, dw1_n=40.0, dw2_n=40.0))
            step += 1
        spin_until(executor, lambda: False, timeout_s=0.01, step_s=0.005)
    assert driver.autonomous and time.monotonic() - began < 1.5
    assert spin_until(executor, lambda: reports[-1].autonomous, timeout_s=5.0)


def free_running_sim(ros_context, executor):
    """A stepping sim_node with no pump driver (0.3 s lockstep timeout), and a report talker."""
    sim = add(executor, SimNode(context=ros_context, parameter_overrides=[
        Parameter('sim.autostart', value=False), Parameter('sim.lockstep_timeout_s', value=0.3),
        Parameter('sim.free_run_factor', value=100.0)]))
    talker = add(executor, rclpy.create_node('talker', context=ros_context))
    report_pub = talker.create_publisher(PumpReport, '/vbs/pump_report', 10)
    assert spin_until(executor, lambda: report_pub.get_subscription_count() > 0, timeout_s=10.0)
    sim.start()
    return sim, report_pub


def test_the_simulator_goes_on_without_reports_and_back_to_lockstep_when_one_comes(
        ros_context, executor):
    sim, report_pub = free_running_sim(ros_context, executor)
    assert spin_until(executor, lambda: sim.sim.step_index >= 50, timeout_s=10.0)
    assert sim.stepping is Stepping.FREE_RUN and sim.timeouts == 1
    step = sim.sim.step_index
    report_pub.publish(PumpReport(step=step, valve_position=['closed', 'closed'],
                                  mode=['off', 'off'], pump_ok=[True, True],
                                  valves_ok=[True, True]))
    assert spin_until(executor, lambda: sim.stepping is Stepping.LOCKSTEP, timeout_s=5.0)
    held = sim.sim.step_index
    spin_until(executor, lambda: False, timeout_s=0.2)  # shorter than the lockstep timeout
    assert sim.sim.step_index == held  # waits for the next report again


def test_a_late_report_brings_the_free_run_back_to_lockstep(ros_context, executor):
    """A loaded driver answers after the free run's next step: its report is late, not lost.

    It is not applied (never stale flows), but it says the driver is back: the simulator
    waits for the current step's report in lockstep again, or the driver's own emptying of
    the tanks would never reach the plant. A report far older than any pending step does not.
    """
    sim, report_pub = free_running_sim(ros_context, executor)
    assert spin_until(executor, lambda: sim.sim.step_index >= 200, timeout_s=10.0)
    assert sim.stepping is Stepping.FREE_RUN

    def report(step: int) -> PumpReport:
        return PumpReport(step=step, valve_position=['closed', 'closed'], mode=['off', 'off'],
                          pump_ok=[True, True], valves_ok=[True, True])

    report_pub.publish(report(sim.sim.step_index - MAX_PENDING - 50))  # ancient: ignored
    spin_until(executor, lambda: False, timeout_s=0.2)
    assert sim.stepping is Stepping.FREE_RUN
    report_pub.publish(report(sim.sim.step_index - 3))
    assert spin_until(executor, lambda: sim.stepping is Stepping.LOCKSTEP, timeout_s=5.0)
    held = sim.sim.step_index
    spin_until(executor, lambda: False, timeout_s=0.2)
    assert sim.sim.step_index == held  # the late report was not applied: it waits for its own
    report_pub.publish(report(held))
    assert spin_until(executor, lambda: sim.sim.step_index == held + 1, timeout_s=5.0)
