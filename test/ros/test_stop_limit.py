# SPDX-License-Identifier: Apache-2.0
"""A node told to stop ends within its stop limit, even stuck in a call that holds Python."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time

import pytest

pytestmark = pytest.mark.ros  # real rclpy

#: A node whose teardown hangs for 60 s in a C call that keeps the interpreter's lock (no
#: Python thread can run meanwhile), as a DDS call with its peers gone may.
HANGING_NODE = textwrap.dedent("""
    import ctypes
    import sys

    from rclpy.node import Node

    from vbs_ros.nodes.runner import spin_node


    class Hanging(Node):
        def __init__(self):
            super().__init__('vbs_hanging_teardown')
            print('up', flush=True)

        def destroy_node(self):
            ctypes.PyDLL(None).sleep(60)
            return super().destroy_node()


    sys.exit(spin_node(Hanging, stop_limit_s=2.0))
""")


def test_a_teardown_that_holds_the_interpreter_is_cut_short_by_the_kernel():
    proc = subprocess.Popen([sys.executable, '-c', HANGING_NODE], stdout=subprocess.PIPE,
                            text=True)
    try:
        assert proc.stdout.readline().strip() == 'up'
        sent = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        code = proc.wait(timeout=20)
        took = time.monotonic() - sent
    finally:
        proc.kill()
    assert code == -signal.SIGALRM
    assert took < 5.0  # the 2 s limit, not the 60 s of the teardown
