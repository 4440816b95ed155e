# SPDX-License-Identifier: Apache-2.0
"""recorder_node: every ``/vbs/...`` topic and ``/clock`` into a rosbag2 bag.

Subscriptions are raw (the CDR bytes go to the bag as they came), reliable and
as deep as the publishers, so a lockstep run at full speed loses nothing. The
node only batches the bytes; a writer process of its own serialises the bag on
another core (:class:`~vbs_ros.bag.writer.BagWriterProcess`). The bag is closed
cleanly when the node is destroyed, at the end of a mission, on
SIGINT and on SIGTERM; checkpoints keep what was recorded readable if the
process dies (see :mod:`vbs_ros.bag.writer`).

Parameters: ``bag_path`` (folder to create; default ``out/bags/vbs_<time>``),
``storage`` (``mcap`` or ``sqlite3``), ``compression`` (MCAP chunk compression: ``zstd``,
the default, ``lz4`` or ``none``; sqlite3 takes ``none``). Message timestamps are the node's clock:
with ``use_sim_time``, the newest ``/clock`` (read from its bytes), as
``ros2 bag record --use-sim-time`` does.
"""

from __future__ import annotations

import struct
import sys
import time
from pathlib import Path

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosbags.interfaces import Qos

from vbs_ros.bag.writer import (
    COMPRESSIONS,
    CONFIG_KEY,
    DEFAULT_COMPRESSION,
    STORAGES,
    BagWriterProcess,
    reliable_qos,
)
from vbs_ros.config.loader import config_to_yaml
from vbs_ros.nodes.messages import message_class
from vbs_ros.nodes.ros_params import declare_config
from vbs_ros.nodes.runner import spin_node
from vbs_ros.nodes.topics import HISTORY_DEPTH, TOPICS, qos_for

__all__ = ['RecorderNode', 'main', 'DRAIN_QUIET_S']

_CLOCK = struct.Struct('<iI')

#: After SIGINT/SIGTERM, how long no message must arrive before the bag is closed (s).
DRAIN_QUIET_S = 0.3
#: How often the received messages are handed to the writer process (s of wall time).
FLUSH_PERIOD_S = 0.2


def _offered_qos() -> dict[str, Qos]:
    return {t.name: reliable_qos(HISTORY_DEPTH, transient_local=t.latched) for t in TOPICS}


class RecorderNode(Node):
    """Records the system's topics into one bag."""

    def __init__(self, **kwargs) -> None:
        super().__init__('recorder_node', **kwargs)
        default_path = f'out/bags/vbs_{time.strftime("%Y%m%d_%H%M%S")}'
        path = self.declare_parameter(
            'bag_path', default_path,
            ParameterDescriptor(description='bag folder to create (must not exist)',
                                read_only=True)).value
        storage = self.declare_parameter(
            'storage', 'mcap',
            ParameterDescriptor(description='rosbag2 storage plugin',
                                additional_constraints=f'one of {", ".join(STORAGES)}',
                                read_only=True)).value
        compression = self.declare_parameter(
            'compression', DEFAULT_COMPRESSION if storage == 'mcap' else 'none',
            ParameterDescriptor(description='MCAP chunk compression',
                                additional_constraints=f'one of {", ".join(COMPRESSIONS)}',
                                read_only=True)).value
        # The run's configuration goes into the bag, so the analysis knows the step,
        # the limits and the vehicle of the run it reads.
        config = declare_config(self)
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        self.bag = BagWriterProcess(path, {t.name: t.msgtype for t in TOPICS},
                                    storage=storage, compression=compression,
                                    qos=_offered_qos(),
                                    custom_data={CONFIG_KEY: config_to_yaml(config)})
        self._sim_time = self.get_parameter('use_sim_time').value
        self._clock_ns = 0
        # On sim time, what arrives between two /clock messages is stamped with the first:
        # kept per topic by the lists' own append (no Python call per message) and handed on
        # with its stamp when the next /clock comes, or at a flush.
        self._pending: dict[str, list[bytes]] = {
            t.name: [] for t in TOPICS if self._sim_time and t.name != '/clock'}
        # Flushes on wall time: on sim time a lockstep run would flush every other step
        # (one pipe write per 40 messages), and a paused sim would never flush.
        self.create_timer(FLUSH_PERIOD_S, self._flush,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._recorded = [
            self.create_subscription(message_class(t.msgtype), t.name, self._writer_for(t.name),
                                     qos_for(t), raw=True)
            for t in TOPICS]
        self.get_logger().info(f'recording {len(TOPICS)} topics to {path} ({storage}, '
                               f'compression {compression})')

    def _writer_for(self, topic: str):
        write = self.bag.write
        if not self._sim_time:
            clock = self.get_clock()

            def record_wall(data: bytes) -> None:
                write(topic, clock.now().nanoseconds, data)
            return record_wall
        if topic == '/clock':
            def record_clock(data: bytes) -> None:
                self._hand_on_pending()
                # CDR: 4-byte encapsulation header, int32 sec, uint32 nanosec (little endian)
                sec, nanosec = _CLOCK.unpack_from(data, 4)
                self._clock_ns = sec * 1_000_000_000 + nanosec
                write(topic, self._clock_ns, data)
            return record_clock
        return self._pending[topic].append

    def _hand_on_pending(self) -> None:
        """Give the bag what arrived since the newest /clock, stamped with it."""
        stamp = self._clock_ns
        arrived = [(topic, stamp, data) for topic, received in self._pending.items()
                   for data in received]
        if arrived:
            for received in self._pending.values():
                received.clear()
            self.bag.write_batch(arrived)

    def _flush(self) -> None:
        self._hand_on_pending()
        self.bag.flush()

    def matched(self) -> bool:
        """Whether every topic that has a publisher in the graph is connected to us."""
        return all(sub.get_publisher_count() > 0 or self.count_publishers(sub.topic_name) == 0
                   for sub in self._recorded)

    @property
    def messages_recorded(self) -> dict[str, int]:
        """Messages recorded so far, per topic."""
        self._hand_on_pending()
        return dict(self.bag.counts)

    def destroy_node(self) -> None:
        """Close the bag (checking it holds every message recorded), then the node."""
        self._hand_on_pending()
        self.bag.close()
        super().destroy_node()


def _drain(executor, node: RecorderNode) -> None:
    """Take messages until none arrived for ``DRAIN_QUIET_S``, so nothing in flight is lost."""
    quiet_since = time.monotonic()
    total = sum(node.messages_recorded.values())
    while time.monotonic() - quiet_since < DRAIN_QUIET_S:
        executor.spin_once(timeout_sec=0.02)
        if sum(node.messages_recorded.values()) != total:
            total = sum(node.messages_recorded.values())
            quiet_since = time.monotonic()


def main(args: list[str] | None = None) -> int:
    """Record until SIGINT or SIGTERM, then drain what is in flight and close the bag."""
    return spin_node(RecorderNode, args, drain=_drain, stop_limit_s=None)  # the bag must close


if __name__ == '__main__':
    sys.exit(main())
