# SPDX-License-Identifier: Apache-2.0
"""Each node over real rclpy takes what it is sent as untrusted: bad messages and parameters.

A message no core value can come from (NaN, an infinity, 1e308, an unknown phase or mode) is
counted, logged now and then, and dropped; the node lives on and the next good message is
handled as usual. A parameter change is validated on every node against the schema, and what
cannot change while running is read-only.
"""

from __future__ import annotations

import math

import pytest
import rclpy
from rclpy.parameter import Parameter

from vbs_interfaces.msg import (
    MissionDirective,
    PumpDemand,
    PumpReport,
    StateEstimate,
    VehicleState,
)
from vbs_ros.control.directive import Phase
from vbs_ros.errors import MissionRefused
from vbs_ros.mission.records import MissionGoal, Observation
from vbs_ros.nodes.controller_node import ControllerNode
from vbs_ros.nodes.lockstep import MAX_PENDING, StepPairs
from vbs_ros.nodes.pump_driver_node import PumpDriverNode
from vbs_ros.nodes.runner import make_executor, spin_until
from vbs_ros.nodes.sim_node import SimNode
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


def talker(executor, ros_context):
    return add(executor, rclpy.create_node('rogue', context=ros_context))


def connect(executor, *publishers):
    assert spin_until(executor, lambda: all(p.get_subscription_count() > 0 for p in publishers),
                      timeout_s=10.0)


def report(step, flow=0.0, **fields):
    msg = PumpReport(step=step, flow_n_per_s=[flow, 0.0], valve_position=['closed', 'closed'],
                     mode=['off', 'off'], pump_ok=[True, True], valves_ok=[True, True])
    for key, value in fields.items():
        setattr(msg, key, value)
    return msg


#: What the controller pairs with the directive: the true state, or the estimate.
CONTROLLER_INPUT = {'ideal': ('/vbs/state', state),
                    'realistic': ('/vbs/estimate',
                                  lambda step, **fields: StateEstimate(step=step,
                                                                       sensor_valid=True,
                                                                       **fields))}


@pytest.mark.parametrize('model', sorted(CONTROLLER_INPUT))
def test_an_unknown_phase_or_mode_is_dropped_and_the_controller_goes_on(ros_context, executor,
                                                                        model):
    controller = add(executor, ControllerNode(context=ros_context, parameter_overrides=[
        Parameter('sensors.model', value=model)]))
    rogue = talker(executor, ros_context)
    topic, make_input = CONTROLLER_INPUT[model]
    input_pub = rogue.create_publisher(type(make_input(0)), topic, 10)
    directive_pub = rogue.create_publisher(MissionDirective, '/vbs/mission/directive', 10)
    demands = []
    subscribe(rogue, '/vbs/pump_demand', demands.append)
    connect(executor, input_pub, directive_pub)
    directive_pub.publish(MissionDirective(step=0, phase='FOO', mode=2, target_depth_m=10.0))
    directive_pub.publish(MissionDirective(step=0, phase='HOVER', mode=99, target_depth_m=10.0))
    directive_pub.publish(MissionDirective(step=0, phase='HOVER', mode=2,
                                           target_depth_m=math.inf))
    input_pub.publish(make_input(0, z_m=10.0))
    assert spin_until(executor, lambda: controller.guard.rejected.get(
        '/vbs/mission/directive') == 3, timeout_s=5.0)
    assert demands == []  # nothing paired with a dropped directive
    directive_pub.publish(MissionDirective(step=0, phase='HOVER', mode=2, target_depth_m=10.0))
    assert spin_until(executor, lambda: len(demands) == 1, timeout_s=5.0)
    assert demands[0].step == 0


@pytest.mark.parametrize('field', ['z_m', 'theta_rad', 'w_mps', 'dw1_n'])
@pytest.mark.parametrize('value', [math.nan, math.inf, -math.inf, 1e308, -1e308])
def test_a_state_out_of_physics_is_dropped_by_the_pump_driver(ros_context, executor, field,
                                                             value):
    driver = add(executor, PumpDriverNode(context=ros_context))
    rogue = talker(executor, ros_context)
    state_pub = rogue.create_publisher(VehicleState, '/vbs/state', 10)
    demand_pub = rogue.create_publisher(PumpDemand, '/vbs/pump_demand', 10)
    reports = []
    subscribe(rogue, '/vbs/pump_report', reports.append)
    connect(executor, state_pub, demand_pub)
    bad = state(0, z_m=50.0)
    setattr(bad, field, value)
    state_pub.publish(bad)
    demand_pub.publish(PumpDemand(step=0, demand_rpm=[1800.0, 1800.0]))
    assert spin_until(executor, lambda: driver.guard.rejected.get('/vbs/state') == 1,
                      timeout_s=5.0)
    state_pub.publish(state(1, z_m=50.0))
    demand_pub.publish(PumpDemand(step=1, demand_rpm=[1800.0, 1800.0]))
    assert spin_until(executor, lambda: len(reports) == 1, timeout_s=5.0)
    assert [r.step for r in reports] == [1]


def test_a_report_of_absurd_flows_is_dropped_by_the_simulator(ros_context, executor):
    sim = add(executor, SimNode(context=ros_context, parameter_overrides=[
        Parameter('sim.autostart', value=False), Parameter('sim.initial_depth_m', value=50.0)]))
    rogue = talker(executor, ros_context)
    report_pub = rogue.create_publisher(PumpReport, '/vbs/pump_report', 10)
    connect(executor, report_pub)
    sim.start()
    for bad in (report(0, flow=1e9), report(0, flow=math.nan), report(0, total_energy_j=-1.0),
                report(0, valve_position=['open', 'closed']), report(0, mode=['x', 'off'])):
        report_pub.publish(bad)
    assert spin_until(executor, lambda: sim.guard.rejected.get('/vbs/pump_report') == 5,
                      timeout_s=5.0)
    assert sim.sim.step_index == 0
    report_pub.publish(report(0, flow=1.0))
    assert spin_until(executor, lambda: sim.sim.step_index == 1, timeout_s=5.0)
    assert sim.sim.x[4] == pytest.approx(0.1)


def test_unmatched_lockstep_halves_are_bounded():
    pairs = StepPairs()
    for step in range(10 * MAX_PENDING):
        assert pairs.add(0, step, step) is None  # the partner never answers
    assert len(pairs.pending(0)) == MAX_PENDING
    assert min(pairs.pending(0)) == 9 * MAX_PENDING


@pytest.mark.parametrize(('node_class', 'key', 'value', 'reason'), [
    (SupervisorNode, 'mission.target_depth_m', 'foo', 'expected a number'),
    (SupervisorNode, 'mission.depth_rating_m', -5.0, 'out of range'),
    (PumpDriverNode, 'pump.max_rpm', 'foo', 'expected a number'),
    (PumpDriverNode, 'pump.min_rpm', 3000.0, 'min_rpm < design_rpm'),
    (SimNode, 'sim.lockstep_timeout_s', 'foo', 'expected a number'),
    (ControllerNode, 'pump.min_rpm', -5.0, 'out of range'),
])
def test_every_node_validates_a_parameter_change_with_the_schema(ros_context, executor,
                                                                 node_class, key, value, reason):
    node = add(executor, node_class(context=ros_context))
    result = node.set_parameters([Parameter(key, value=value)])[0]
    assert not result.successful and reason in result.reason


@pytest.mark.parametrize('node_class', [SimNode, ControllerNode, PumpDriverNode,
                                        SupervisorNode])
def test_the_step_and_the_clock_are_read_only_while_running(ros_context, executor, node_class):
    node = add(executor, node_class(context=ros_context))
    result = node.set_parameters([Parameter('sim.step_s', value=5.0)])[0]
    assert not result.successful and 'read-only' in result.reason
    clock = node.get_parameter('use_sim_time').value
    result = node.set_parameters([Parameter('use_sim_time', value=not clock)])[0]
    assert not result.successful and 'use_sim_time is fixed' in result.reason
    assert node.get_parameter('use_sim_time').value is clock


def test_the_supervisor_takes_new_mission_parameters_only_between_missions(ros_context,
                                                                           executor):
    supervisor = add(executor, SupervisorNode(context=ros_context))
    result = supervisor.set_parameters([Parameter('mission.depth_rating_m', value=50.0)])[0]
    assert not result.successful  # the configured target (400 m) would be beyond it
    result = supervisor.set_parameters_atomically([
        Parameter('mission.depth_rating_m', value=50.0),
        Parameter('mission.target_depth_m', value=40.0)])
    assert result.successful and supervisor.logic.settings.depth_rating_m == 50.0
    with pytest.raises(MissionRefused, match='beyond the depth rating 50 m'):
        supervisor.logic.start(MissionGoal(300.0, 10.0))
    supervisor.logic.start(MissionGoal(40.0, 10.0))
    supervisor.logic.step(0.0, Observation(0.0, 0.0, 0.0, 0.0, 0.0))
    assert supervisor.logic.phase is Phase.SINK
    result = supervisor.set_parameters([Parameter('mission.depth_rating_m', value=400.0)])[0]
    assert not result.successful and 'a mission is running' in result.reason
