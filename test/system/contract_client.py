# SPDX-License-Identifier: Apache-2.0
"""A client that knows only the README's contract: start a dive, watch it go down.

Run as a script by test_processes.py, in its own process, with plain rclpy and
the vbs_interfaces/std_msgs types; it imports nothing else of vbs_ros.
Prints one JSON line: what it saw.
"""

import json
import sys
import time

import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64, String

from vbs_interfaces.srv import StartMission


def main() -> int:
    target, watch_until_m = float(sys.argv[1]), float(sys.argv[2])
    rclpy.init()
    node = rclpy.create_node('contract_client')
    seen = {'phases': [], 'max_depth_m': 0.0}
    node.create_subscription(Float64, '/vbs/depth',
                             lambda m: seen.update(max_depth_m=max(seen['max_depth_m'], m.data)),
                             QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    latched = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    node.create_subscription(String, '/vbs/mission/phase',
                             lambda m: seen['phases'].append(m.data), latched)
    client = node.create_client(StartMission, '/vbs/start_mission')
    if not client.wait_for_service(timeout_sec=30.0):
        print(json.dumps({'error': 'no /vbs/start_mission'}))
        return 1
    future = client.call_async(StartMission.Request(target_depth_m=target, hover_duration_s=5.0))
    rclpy.spin_until_future_complete(node, future, timeout_sec=10.0)
    if future.result() is None:
        print(json.dumps({'error': 'no answer from /vbs/start_mission within 10 s'}))
        return 1
    seen['accepted'] = future.result().accepted
    seen['message'] = future.result().message
    deadline = time.monotonic() + 120.0
    while seen['max_depth_m'] < watch_until_m and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.1)
    print(json.dumps(seen))
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
