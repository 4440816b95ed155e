# SPDX-License-Identifier: Apache-2.0
"""The contract's own floor of one lockstep step: what a step costs with no work in the nodes.

:func:`measure_floor_step_us` builds the system's graph with nothing in it but the contract:
one node per node of the system, each publishing the topics of one step that
:data:`~vbs_ros.nodes.topics.TOPICS` gives it (:func:`step_topics`: all but the 1 Hz health,
and but those of realistic sensors for an ideal step), with their types and QoS
(:func:`~vbs_ros.nodes.topics.qos_for`), and subscribing to the topics
:data:`~vbs_ros.nodes.topics.SUBSCRIPTIONS` gives it, plus the harness's collector on the
lockstep topics; all on the events executor, in one process, as the in-process harness runs.
Every message is built once, with realistic content (two elements in each array, short
strings), and the callbacks only pass them on along the lockstep chain
state -> supervisor -> directive -> controller -> demand -> driver -> report -> sim (with
realistic sensors: readings -> supervisor -> estimate and directive -> controller). With
``recording``, one more node holds a raw subscription on every topic that keeps the bytes,
as the recorder does before it writes them.

The floor follows the contract: a topic, a subscriber or a field added there is in the floor.
``vbs bench`` divides the system's step by it (``overhead_ratio``).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.node import Node
from rosidl_parser.definition import AbstractString, Array, BasicType, NamespacedType

from vbs_ros.harness.collector import LOCKSTEP_TOPICS
from vbs_ros.nodes.messages import message_class
from vbs_ros.nodes.runner import make_executor, spin_until
from vbs_ros.nodes.topics import (
    REALISTIC_ONLY,
    SUBSCRIPTIONS,
    TOPICS,
    Topic,
    qos_for,
    subscribe,
)

__all__ = ['FloorResult', 'LOCKSTEP_TRIGGERS', 'measure_floor_step_us', 'step_topics']

#: The lockstep chain of each sensor model: a node publishes its step once it has the
#: messages of that step on these topics (the sim starts each step from the driver's report
#: of the one before; on measured data the supervisor estimates from the readings, and the
#: controller acts on its estimate).
LOCKSTEP_TRIGGERS: dict[str, dict[str, tuple[str, ...]]] = {
    'ideal': {
        'sim_node': ('/vbs/pump_report',),
        'supervisor_node': ('/vbs/state',),
        'controller_node': ('/vbs/state', '/vbs/mission/directive'),
        'pump_driver_node': ('/vbs/state', '/vbs/pump_demand'),
    },
    'realistic': {
        'sim_node': ('/vbs/pump_report',),
        'supervisor_node': ('/vbs/sensors',),
        'controller_node': ('/vbs/estimate', '/vbs/mission/directive'),
        'pump_driver_node': ('/vbs/state', '/vbs/pump_demand'),
    },
}

#: The node name of the harness's collector in the floor's graph.
COLLECTOR = 'collector'
#: Topics that are not part of a step: the health, published at 1 Hz of sim time (three
#: messages in ten steps, next to the 210 of the lockstep).
NOT_PER_STEP = frozenset({'/diagnostics'})


def step_topics(sensors_model: str) -> tuple[Topic, ...]:
    """The contract topics of one step with ``sensors_model`` sensors: what the floor publishes."""
    left_out = NOT_PER_STEP | (REALISTIC_ONLY if sensors_model == 'ideal' else frozenset())
    return tuple(t for t in TOPICS if t.name not in left_out)


@dataclass(frozen=True)
class FloorResult:
    """One measurement of the floor.

    Attributes
    ----------
    step_us : float
        Wall time of one lockstep step (us).
    published : dict of str to int
        Messages published per topic during the timed steps (the latched phase once, before).
    recorded : dict of str to int
        Messages the raw recorder took per topic (empty without recording).
    """

    step_us: float
    published: dict[str, int]
    recorded: dict[str, int]


def _filled(msg: Any) -> Any:
    """``msg`` with every field set: numbers 1, strings of a few letters, two per array."""
    for name, slot in zip(msg.get_fields_and_field_types(), msg.SLOT_TYPES):
        if isinstance(slot, NamespacedType):
            setattr(msg, name, _filled(getattr(msg, name)))
        elif isinstance(slot, AbstractString):
            setattr(msg, name, 'hover')
        elif isinstance(slot, Array):
            value = 'hover' if isinstance(slot.value_type, AbstractString) else _value(
                slot.value_type)
            setattr(msg, name, [value] * slot.size)
        elif isinstance(slot, BasicType):
            setattr(msg, name, _value(slot))
    return msg


def _value(slot: BasicType) -> Any:
    if slot.typename == 'boolean':
        return True
    return 1.0 if slot.typename in ('float', 'double') else 1


class _FloorNode:
    """One node of the floor: its publishers, its pre-built messages, its step trigger."""

    def __init__(self, node: Node, owner: str, on_step: Callable[[], None],
                 sensors_model: str) -> None:
        self.node = node
        topics = [t for t in step_topics(sensors_model) if t.published_by(owner)]
        self.publishers = {t.name: node.create_publisher(message_class(t.msgtype), t.name,
                                                         qos_for(t)) for t in topics}
        self.messages = {t.name: _filled(message_class(t.msgtype)()) for t in topics}
        # The lockstep message of a node goes last, as the nodes publish it; the latched
        # phase is published on a change only, once here.
        self.per_step = [t.name for t in topics if not t.latched
                         and t.name not in LOCKSTEP_TOPICS.values()]
        self.per_step += [t.name for t in topics if t.name in LOCKSTEP_TOPICS.values()]
        self.published = dict.fromkeys(self.publishers, 0)
        self._on_step = on_step
        self._triggers = LOCKSTEP_TRIGGERS[sensors_model].get(owner, ())
        self._waiting = len(self._triggers)
        for topic in SUBSCRIPTIONS.get(owner, ()):
            subscribe(node, topic, self._take if topic in self._triggers else _ignore)

    def _take(self, _: object) -> None:
        self._waiting -= 1
        if self._waiting == 0:
            self._waiting = len(self._triggers)
            self._on_step()

    def publish_step(self) -> None:
        for topic in self.per_step:
            self.publishers[topic].publish(self.messages[topic])
            self.published[topic] += 1

    def publish_latched(self) -> None:
        for topic in self.publishers:
            if topic not in self.per_step:
                self.publishers[topic].publish(self.messages[topic])
                self.published[topic] += 1


def _ignore(_: object) -> None:
    """A subscription whose message does not start a step (it is paired elsewhere)."""


def measure_floor_step_us(steps: int = 2000, recording: bool = False,
                          executor_kind: str | None = None,
                          sensors_model: str = 'ideal') -> FloorResult:
    """Wall time of one lockstep step of the contract with no work in the nodes.

    Parameters
    ----------
    steps : int
        Lockstep steps timed.
    recording : bool
        Add a raw subscription on every topic that keeps the bytes (the recorder).
    executor_kind : str, optional
        As :func:`~vbs_ros.nodes.runner.make_executor` (the system's default if None).
    sensors_model : str
        ``sensors.model`` of the system the floor is for: 'ideal' or 'realistic'.
    """
    if sensors_model not in LOCKSTEP_TRIGGERS:
        msg = f'no lockstep chain for sensors.model {sensors_model!r}'
        raise ValueError(msg)
    context = Context()
    rclpy.init(context=context)
    executor = make_executor(context, executor_kind)
    try:
        done = [0]
        nodes: dict[str, _FloorNode] = {}

        def sim_step() -> None:
            done[0] += 1
            if done[0] < steps:
                nodes['sim_node'].publish_step()

        for owner in SUBSCRIPTIONS:
            on_step = sim_step if owner == 'sim_node' else (
                lambda owner=owner: nodes[owner].publish_step())
            node = rclpy.create_node(f'vbs_floor_{owner}', context=context)
            nodes[owner] = _FloorNode(node, owner, on_step, sensors_model)
        collector = rclpy.create_node(f'vbs_floor_{COLLECTOR}', context=context)
        for topic in LOCKSTEP_TOPICS.values():
            subscribe(collector, topic, _ignore)
        graph = [collector] + [n.node for n in nodes.values()]
        recorded: dict[str, list[bytes]] = {}
        if recording:
            recorder = rclpy.create_node('vbs_floor_recorder', context=context)
            for topic in step_topics(sensors_model):
                kept = recorded.setdefault(topic.name, [])
                subscribe(recorder, topic.name, kept.append, raw=True)
            graph.append(recorder)
        for node in graph:
            executor.add_node(node)
        if not spin_until(executor, lambda: _matched(nodes, recording), timeout_s=10.0):
            msg = 'the nodes of the floor did not discover each other within 10 s'
            raise RuntimeError(msg)
        for floor_node in nodes.values():
            floor_node.publish_latched()
        start = time.perf_counter()
        nodes['sim_node'].publish_step()
        spin_until(executor, lambda: done[0] >= steps, timeout_s=120.0, step_s=1.0)
        elapsed = time.perf_counter() - start
        if done[0] < steps:
            msg = f'the floor did {done[0]} of {steps} lockstep steps within 120 s'
            raise RuntimeError(msg)
        published = {topic: count for n in nodes.values() for topic, count in n.published.items()}
        return FloorResult(elapsed / steps * 1e6, published,
                           {topic: len(kept) for topic, kept in recorded.items()})
    finally:
        executor.shutdown()
        rclpy.shutdown(context=context)


def _matched(nodes: dict[str, _FloorNode], recording: bool) -> bool:
    """Every publisher sees each subscription the contract (and the recorder) gives it."""
    for floor_node in nodes.values():
        for topic, publisher in floor_node.publishers.items():
            wanted = (sum(topic in subs for subs in SUBSCRIPTIONS.values())
                      + int(topic in LOCKSTEP_TOPICS.values()) + int(recording))
            if publisher.get_subscription_count() < wanted:
                return False
    return True
