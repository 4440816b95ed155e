# SPDX-License-Identifier: Apache-2.0
"""The public contract: every topic and service of the system, its type, unit and QoS.

Nodes, the recorder, the replay and the README all take the names from here.
Units and frames: depth positive down (m); ``/vbs/pose`` and ``/vbs/twist`` in
REP-103/105 frames (see :mod:`vbs_ros.nodes.frames`); pump speeds in rpm,
positive filling; flows in kg/s of water, positive filling; powers in W.

QoS: every topic is reliable with a deep history, so a recorder that falls
behind in a lockstep run at full speed still gets every message; ``/vbs/mission/phase``
is also transient-local, so a late subscriber learns the current phase.
"""

from __future__ import annotations

from dataclasses import dataclass

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

__all__ = ['Topic', 'TOPICS', 'SERVICES', 'SUBSCRIPTIONS', 'REALISTIC_ONLY', 'qos_for',
           'pump_topic', 'tank_topic', 'HISTORY_DEPTH', 'TopicPublishers', 'subscribe']

#: History depth of every publisher and subscription: what a slow reader may fall behind by.
HISTORY_DEPTH = 5000


@dataclass(frozen=True)
class Topic:
    """One topic of the contract."""

    name: str
    msgtype: str          # 'pkg/msg/Type'
    publisher: str        # the node that publishes it ('a, b': each of them)
    description: str
    latched: bool = False

    def published_by(self, node: str) -> bool:
        """Whether ``node`` publishes this topic."""
        return node in self.publisher.split(', ')


def pump_topic(pump: int, leaf: str) -> str:
    """``/vbs/pump1/speed`` and the like (pump 1 fore, 2 aft)."""
    return f'/vbs/pump{pump}/{leaf}'


def tank_topic(tank: int, leaf: str) -> str:
    """``/vbs/tank1/water_kg`` and the like (tank 1 fore, 2 aft)."""
    return f'/vbs/tank{tank}/{leaf}'


_PER_PUMP = [
    ('command', 'std_msgs/msg/Float64', 'controller_node',
     'demanded pump speed, rpm, positive fills (continuous; the driver makes it feasible)'),
    ('speed', 'std_msgs/msg/Float64', 'pump_driver_node', 'measured pump speed, rpm'),
    ('flow', 'std_msgs/msg/Float64', 'pump_driver_node',
     'water flow into the tank, kg/s, positive fills (mean over the step)'),
    ('valve', 'std_msgs/msg/String', 'pump_driver_node', 'valve circuit position of the tank'),
    ('power', 'std_msgs/msg/Float64', 'pump_driver_node', 'electrical power of the pump, W'),
]

TOPICS: tuple[Topic, ...] = (
    Topic('/clock', 'rosgraph_msgs/msg/Clock', 'sim_node', 'simulation time'),
    Topic('/vbs/depth', 'std_msgs/msg/Float64', 'sim_node',
          'depth, m, positive down (realistic sensors: the pressure sensor\'s)'),
    Topic('/vbs/pose', 'geometry_msgs/msg/PoseStamped', 'sim_node',
          'pose in odom (ENU): z = -depth, pitch in the orientation (realistic sensors: the '
          'pressure depth and the AHRS pitch)'),
    Topic('/vbs/twist', 'geometry_msgs/msg/TwistStamped', 'sim_node',
          'velocity in base_link (FLU): linear.x surge, linear.z = -heave, angular.y = -q '
          '(realistic sensors: the gyro\'s q; linear.z NaN, no sensor gives the heave)'),
    *(Topic(tank_topic(t, 'water_kg'), 'std_msgs/msg/Float64', 'sim_node',
            f'water in tank {t} ({"fore" if t == 1 else "aft"}), kg (realistic sensors: '
            'the level sensor\'s)') for t in (1, 2)),
    Topic('/vbs/state', 'vbs_interfaces/msg/VehicleState', 'sim_node',
          'the true plant state of each step (lockstep): what the supervisor and the '
          'controller act on with ideal sensors; with realistic ones the truth for the '
          'simulated pump hardware and for analysis only'),
    Topic('/vbs/sensors', 'vbs_interfaces/msg/SensorReadings', 'sim_node',
          'realistic sensors: the readings of each step (lockstep; depth m down, pitch rad, '
          'pitch rate rad/s, heave specific force m/s^2, tank water N), which the '
          'supervisor\'s estimator takes'),
    Topic('/vbs/estimate', 'vbs_interfaces/msg/StateEstimate', 'supervisor_node',
          'realistic sensors: the Kalman estimate of each step (lockstep; odom, depth down; '
          'rad, m/s, rad/s, m, N, N m) with its standard deviations, the disturbance and the '
          'readings it took: what the supervisor and the controller act on'),
    Topic('/vbs/mission/phase', 'std_msgs/msg/String', 'supervisor_node',
          'mission phase: IDLE SINK COAST HOVER SURFACE DONE EMERGENCY_SURFACE', latched=True),
    Topic('/vbs/mission/directive', 'vbs_interfaces/msg/MissionDirective', 'supervisor_node',
          'what the controller must do this step (lockstep)'),
    Topic('/vbs/status', 'vbs_interfaces/msg/VbsStatus', 'supervisor_node',
          'the VBS at a glance: phase, depth, tanks, pumps, energy, fault'),
    Topic('/vbs/pump_demand', 'vbs_interfaces/msg/PumpDemand', 'controller_node',
          'demanded pump speeds of this step (lockstep)'),
    Topic('/vbs/pump_report', 'vbs_interfaces/msg/PumpReport', 'pump_driver_node',
          'what the pumps and valves did this step (lockstep)'),
    *(Topic(pump_topic(p, leaf), msgtype, node, description)
      for p in (1, 2) for leaf, msgtype, node, description in _PER_PUMP),
    Topic('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray',
          'sim_node, supervisor_node, pump_driver_node',
          'the health of each part the node knows, at 1 Hz of sim time (docs/diagnostics.md)'),
)

#: Topics published only with ``sensors.model: realistic`` (docs/sensors.md).
REALISTIC_ONLY = frozenset({'/vbs/sensors', '/vbs/estimate'})

#: The contract topics each node subscribes to (the harness waits for all of them to match).
SUBSCRIPTIONS: dict[str, tuple[str, ...]] = {
    'sim_node': ('/vbs/pump_report', '/vbs/mission/directive'),
    'controller_node': ('/vbs/state', '/vbs/estimate', '/vbs/mission/directive'),
    'pump_driver_node': ('/vbs/state', '/vbs/pump_demand'),
    'supervisor_node': ('/vbs/state', '/vbs/sensors', '/vbs/pump_report',
                        '/vbs/pump_demand'),
}

#: name -> (type, server node, description)
SERVICES = {
    '/vbs/start_mission': ('vbs_interfaces/srv/StartMission', 'supervisor_node',
                           'start a dive: target_depth_m, hover_duration_s -> accepted, message'),
    '/vbs/abort': ('std_srvs/srv/Trigger', 'supervisor_node',
                   'abort the mission: emergency surfacing'),
    '/vbs/sim/run': ('std_srvs/srv/SetBool', 'sim_node',
                     'start (true) or pause (false) the simulation'),
}


def qos_for(topic: Topic) -> QoSProfile:
    """The QoS of ``topic``, the same for its publisher, subscribers and the recorder."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=HISTORY_DEPTH,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if topic.latched
                      else DurabilityPolicy.VOLATILE)


class TopicPublishers:
    """The publishers of every contract topic that node ``owner`` publishes, with counts.

    ``counts[topic]`` is the number of messages published, which ``vbs mission``
    reports as ``messages_published`` and the bag tests compare with the recording.
    """

    def __init__(self, node, owner: str) -> None:
        from vbs_ros.nodes.messages import message_class
        self._publishers = {t.name: node.create_publisher(message_class(t.msgtype), t.name,
                                                          qos_for(t))
                            for t in TOPICS if t.published_by(owner)}
        self.counts: dict[str, int] = dict.fromkeys(self._publishers, 0)

    def publish(self, topic: str, msg: object) -> None:
        """Publish ``msg`` on ``topic`` and count it."""
        self._publishers[topic].publish(msg)
        self.counts[topic] += 1

    def subscription_count(self, topic: str) -> int:
        """How many subscriptions are matched to ``topic``."""
        return self._publishers[topic].get_subscription_count()


def subscribe(node, topic: str, callback, raw: bool = False):
    """Subscribe ``node`` to a contract topic with the contract's type and QoS."""
    from vbs_ros.nodes.messages import message_class
    spec = _BY_NAME[topic]
    return node.create_subscription(message_class(spec.msgtype), topic, callback, qos_for(spec),
                                    raw=raw)


_BY_NAME = {t.name: t for t in TOPICS}
