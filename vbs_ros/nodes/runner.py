# SPDX-License-Identifier: Apache-2.0
"""What every node executable shares: the executor, and init, spin, clean shutdown.

rclpy's ``EventsExecutor`` (experimental in Jazzy) costs about 12 us per message
hop here against 150 us for the ``SingleThreadedExecutor``; it is the default,
and ``VBS_EXECUTOR=single`` selects the standard one.
"""

from __future__ import annotations

import ctypes
import math
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from vbs_ros.errors import VbsError

__all__ = ['EXECUTORS', 'make_executor', 'spin_until', 'spin_node', 'PARENT_PID_VARIABLE']

EXECUTORS = ('events', 'single')


def make_executor(context: Context, kind: str | None = None) -> Executor:
    """An executor for ``context``: 'events' (default) or 'single' (or $VBS_EXECUTOR)."""
    kind = kind or os.environ.get('VBS_EXECUTOR', 'events')
    if kind == 'events':
        return EventsExecutor(context=context)
    if kind == 'single':
        return SingleThreadedExecutor(context=context)
    msg = f'executor {kind!r} is not known; use one of {", ".join(EXECUTORS)}'
    raise ValueError(msg)


def spin_until(executor: Executor, predicate, timeout_s: float, step_s: float = 0.05) -> bool:
    """Spin until ``predicate()`` is true or ``timeout_s`` of wall time passed."""
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            return False
        executor.spin_once(timeout_sec=step_s)
    return True


#: Set by the harness to its pid: a node started with it ends when the harness ends.
PARENT_PID_VARIABLE = 'VBS_PARENT_PID'
_PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:
    """With ``VBS_PARENT_PID``: have the kernel send SIGTERM when that parent dies (Linux).

    A parent that died before this ran (the node was reparented already) ends it at once.
    """
    parent = os.environ.get(PARENT_PID_VARIABLE, '')
    if not parent.isdigit():
        return
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
    if os.getppid() != int(parent):
        sys.exit(1)


#: How long a node may take to end once told to (s): a teardown that hangs beyond it (DDS
#: with its peers gone, say) is cut short, so that a node never outlives its harness.
STOP_LIMIT_S = 5.0


def spin_node(factory: Callable[[], Node], args: list[str] | None = None,
              drain: Callable[[Executor, Node], None] | None = None,
              fatal: Callable[[Any], str] | None = None,
              stop_limit_s: float | None = STOP_LIMIT_S) -> int:
    """Create the node, spin it until SIGINT or SIGTERM, destroy it (closing what it holds).

    The signals are handled here, not by rclpy (whose SIGTERM handler ends the process
    without running ``destroy_node``): the loop stops, ``drain`` (if given) may still
    spin to take what is in flight, then the node is destroyed and rclpy shut down. A
    node may also end the run by shutting rclpy down (replay_node at the end of its bag).
    ``fatal(node)``, when given, says why a node that was created cannot run ('' if it
    can): the executable then ends at once with exit code 2, as it does when creating the
    node raises a :class:`~vbs_ros.errors.VbsError` (a bad parameter file, say). Once a
    signal has come, the process ends within ``stop_limit_s`` (rounded up to a second; cut
    short, it ends by SIGALRM; None: no limit, for a node whose teardown must finish, the
    recorder's bag).
    """
    _die_with_parent()
    stop = threading.Event()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)

    def on_signal(*_: Any) -> None:
        if stop_limit_s is not None and not stop.is_set():
            # The kernel's alarm, not a Python timer: a teardown stuck in a call that holds
            # the interpreter (a DDS write with its readers gone) would stop a timer too.
            signal.signal(signal.SIGALRM, signal.SIG_DFL)
            signal.alarm(math.ceil(stop_limit_s))
        stop.set()

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, on_signal)
    node = None
    executor = make_executor(rclpy.get_default_context())
    try:
        try:
            node = factory()
        except VbsError as exc:
            sys.stderr.write(f'{exc}\n')
            return 2
        why = fatal(node) if fatal is not None else ''
        if why:
            node.get_logger().fatal(why)
            return 2
        executor.add_node(node)
        # Not executor.spin(): the events executor's spin() (rclpy 7.1) never serves a
        # service request from another process; spin_once() in a loop does.
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
        if drain is not None and rclpy.ok():
            drain(executor, node)
    except ExternalShutdownException:
        pass
    finally:
        executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
