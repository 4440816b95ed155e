# SPDX-License-Identifier: Apache-2.0
"""The whole system without a launch file: build the nodes, fly a mission, get it back.

:class:`VbsSystem` is a facade over a launcher and a collector. The launcher
(:class:`~vbs_ros.harness.launcher.SystemLauncher`) starts sim_node, controller_node,
pump_driver_node and supervisor_node (and recorder_node when a bag is asked for), either
all in this process on one executor, or each as its own executable (``processes=True``, as
on a vehicle). The collector node (:class:`~vbs_ros.harness.collector.Collector`) rebuilds
the mission trajectory from the topics, in the columns of the offline runner, so both
front ends are compared and summarised the same way::

    with VbsSystem(load_config('config/de1.yaml')) as system:
        run = system.fly(target_depth_m=400.0, hover_duration_s=600.0)
    run.summary['overshoot_m']

The mission is started through the public ``/vbs/start_mission`` service, before
the first step, so a lockstep run starts at sim time 0 like the offline one.

Isolation: by default a system claims a ROS domain of its own on this machine
(:mod:`vbs_ros.harness.domains`), so two systems never share goals or messages;
``private_domain=False`` (``vbs up``) runs on the environment's ``ROS_DOMAIN_ID``, where
clients find it, and refuses to start where another system's nodes already are.

Node processes are supervised: one that dies is said within half a second of wall time
(``report``), the survivors go on bringing the vehicle up (:mod:`vbs_ros.harness.node_loss`
says when such a run is over), and the run says which died (``summary['node_failures']``);
the nodes die with the harness, even on ``kill -9``.

With ``pump_driver.backend: serial`` and no port configured, the system starts the
device emulator (:class:`vbs_ros.drivers.emulator.DeviceEmulator`) in this process,
gives its ports to the pump driver, feeds it the depth and tank water of each state
(the load on its pumps), and stops it on :meth:`VbsSystem.close`.
"""

from __future__ import annotations

import math
import signal
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future
from std_srvs.srv import SetBool, Trigger

from vbs_interfaces.srv import StartMission
from vbs_ros.config import VbsConfig
from vbs_ros.errors import MissionRefused, VbsError
from vbs_ros.harness.collector import Collector
from vbs_ros.harness.domains import DomainClaim, claim_domain, environment_domain
from vbs_ros.harness.launch import NodeExit
from vbs_ros.harness.launcher import Recording, SystemLauncher
from vbs_ros.harness.node_loss import RunAfterLoss, death_notice
from vbs_ros.harness.readiness import NODE_NAMES, graph_ready
from vbs_ros.mission.metrics import run_summary
from vbs_ros.mission.records import MissionSettings
from vbs_ros.nodes.runner import make_executor, spin_until
from vbs_ros.nodes.topics import subscribe

__all__ = ['VbsSystem', 'SystemRun', 'Progress', 'NODE_NAMES']

#: How often the running system checks its node processes (s of wall time).
POLL_S = 0.5
#: How long the nodes may take to connect (s of wall time). Four node processes import
#: rclpy and numpy in about 10 s of CPU; on two loaded cores that is over 30 s of wall time.
#: A node process that ends while starting is refused at once, so the wait is for a hang.
CONNECT_TIMEOUT_S = 90.0


@dataclass(frozen=True)
class Progress:
    """What a long run shows while it runs."""

    phase: str
    depth_m: float
    sim_time_s: float
    wall_time_s: float

    @property
    def real_time_factor(self) -> float:
        """Sim time over wall time so far."""
        return self.sim_time_s / self.wall_time_s if self.wall_time_s > 0 else 0.0


@dataclass(frozen=True)
class SystemRun:
    """A mission flown through the nodes: trajectory columns, summary, message counts."""

    trajectory: dict[str, np.ndarray]
    summary: dict[str, Any]
    messages_published: dict[str, int]
    messages_recorded: dict[str, int] | None
    bag: Path | None


def _say(text: str) -> None:
    sys.stderr.write(f'{text}\n')
    sys.stderr.flush()


class VbsSystem:
    """The four nodes (and the recorder) running; a context manager.

    Parameters
    ----------
    config : VbsConfig
        The configuration every node gets.
    world : VbsConfig, optional
        The simulated world (sim_node's vehicle and water) when it differs from what the
        controller and the mission were built for.
    bag : Path, optional
        Record every topic to this bag folder (created; must not exist).
    storage : str
        Bag storage, 'mcap' or 'sqlite3'.
    compression : str, optional
        MCAP chunk compression, 'zstd', 'lz4' or 'none' (default: the recorder's).
    processes : bool
        Each node as its own executable instead of all in this process.
    executor : str, optional
        'events' (default) or 'single' (see :mod:`vbs_ros.nodes.runner`).
    handle_signals : bool
        End a run on SIGINT/SIGTERM with KeyboardInterrupt, between executor slices
        (False: the caller handles them).
    log_level : str
        Log level of the nodes ('info', 'warn', ...); warnings and errors always show.
    private_domain : bool
        Claim a ROS domain of its own (True), or use the environment's.
    log_dir : Path, optional
        Where the node processes' logs go (default: a temporary folder removed on close).
    report : callable, optional
        Takes one line for each node process that dies (default: standard error).
    foxglove_port : int, optional
        Serve the system live to Foxglove on this port (0: any free one; see
        :mod:`vbs_ros.nodes.foxglove_bridge`), in this process; :attr:`foxglove` is the bridge.
    foxglove_host : str
        The address the Foxglove server binds (default this machine only).
    """

    def __init__(self, config: VbsConfig, *, world: VbsConfig | None = None,
                 bag: Path | None = None, storage: str = 'mcap',
                 compression: str | None = None, processes: bool = False,
                 executor: str | None = None, handle_signals: bool = True,
                 log_level: str = 'info', private_domain: bool = True,
                 log_dir: Path | None = None,
                 report: Callable[[str], None] | None = None,
                 foxglove_port: int | None = None, foxglove_host: str = '127.0.0.1') -> None:
        self.config = config
        self.world = config if world is None else world
        self.bag = Path(bag) if bag is not None else None
        self.processes = processes
        self.failures: list[NodeExit] = []
        self._report = _say if report is None else report
        self._claim: DomainClaim | None = claim_domain() if private_domain else None
        self.domain_id = self._claim.domain_id if self._claim else environment_domain()
        self._tmp = tempfile.TemporaryDirectory(prefix='vbs_system_')
        self.log_dir = Path(log_dir) if log_dir is not None else Path(self._tmp.name)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.interrupted = False
        # SIGINT and SIGTERM are noted here and acted on between executor slices: left to
        # rclpy, they shut the context down under callbacks that are still publishing, and a
        # KeyboardInterrupt raised inside a native callback surfaces as a RuntimeError.
        self._old_handlers: dict[int, Any] = {}
        self._stop: Future | None = None
        if handle_signals and threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._old_handlers[sig] = signal.signal(sig, self._note_interrupt)
        self.context = Context()
        rclpy.init(context=self.context, domain_id=self.domain_id,
                   signal_handler_options=SignalHandlerOptions.NO)
        self.executor = make_executor(self.context, executor)
        self.collector: Collector | None = None
        self.launcher = SystemLauncher(
            config, self.world, self.context, self.executor, processes=processes,
            recording=None if self.bag is None else Recording(self.bag, storage, compression),
            domain_id=self.domain_id, log_level=log_level, log_dir=self.log_dir)
        self._foxglove_address = (foxglove_host, foxglove_port)
        try:
            self.launcher.start_emulator()  # before the nodes: they open its ports
            self.config = self.launcher.config
            self._start()
        except BaseException:
            self.close()
            raise

    def _note_interrupt(self, signum: int, frame: object) -> None:
        self.interrupted = True
        if self._stop is not None and not self._stop.done():
            self._stop.set_result(False)

    def _spin_until(self, predicate: Callable[[], bool], timeout_s: float) -> bool:
        """:func:`spin_until`, ended by a SIGINT/SIGTERM (KeyboardInterrupt)."""
        done = spin_until(self.executor, lambda: self.interrupted or predicate(), timeout_s)
        if self.interrupted:
            raise KeyboardInterrupt
        return done

    @property
    def nodes(self) -> dict[str, Node]:
        """The in-process nodes by name (empty with ``processes``)."""
        return self.launcher.nodes

    @property
    def pids(self) -> dict[str, int]:
        """The process id of each node process (empty in-process)."""
        return self.launcher.pids

    @property
    def emulator(self) -> Any:
        """The device emulator the system started (None without one)."""
        return self.launcher.emulator

    @property
    def recorder(self) -> Node | None:
        """The in-process recorder while it records (None otherwise)."""
        return self.launcher.recorder

    @property
    def foxglove(self) -> Node | None:
        """The Foxglove bridge (None without ``foxglove_port``)."""
        return self.launcher.foxglove

    def _start(self) -> None:
        self.collector = Collector(self.config, self.processes, context=self.context)
        self.executor.add_node(self.collector)
        if self.emulator is not None:
            subscribe(self.collector, '/vbs/state', self.launcher.feed_emulator)
        self.launcher.start_nodes()
        host, port = self._foxglove_address
        if port is not None:
            self.launcher.start_foxglove(host, port)
        self._start_client = self.collector.create_client(StartMission, '/vbs/start_mission')
        self._abort_client = self.collector.create_client(Trigger, '/vbs/abort')
        self._sim_run_client = self.collector.create_client(SetBool, '/vbs/sim/run')
        if not self._spin_until(self._connected, timeout_s=CONNECT_TIMEOUT_S):
            msg = (f'the nodes did not connect within {CONNECT_TIMEOUT_S:g} s on ROS domain '
                   f'{self.domain_id} (logs: {self.log_dir})')
            raise VbsError(msg)
        if self._claim is None:  # a claimed domain is this system's alone
            self._refuse_a_shared_domain()
        if self.processes:  # the graph has seen every endpoint; let the other processes match
            self.spin_for(0.5)

    def _connected(self) -> bool:
        self.launcher.refuse_ended_processes()
        if not (self._start_client.service_is_ready() and self._sim_run_client.service_is_ready()):
            return False
        return graph_ready(self.collector, self.nodes, self.processes, self.bag is not None)

    def _refuse_a_shared_domain(self) -> None:
        """Two systems on one domain would share goals and messages: refuse to be the second."""
        names = [n for n, _ in self.collector.get_node_names_and_namespaces()]
        doubled = sorted({n for n in names if n in NODE_NAMES and names.count(n) > 1})
        if doubled:
            msg = (f'another vbs system is on ROS domain {self.domain_id} ({", ".join(doubled)} '
                   'twice): give this one another ROS_DOMAIN_ID, or stop the other (one that '
                   'was just killed stays in the graph for a few seconds)')
            raise VbsError(msg)

    def _call(self, client: Any, request: Any, timeout_s: float = 10.0) -> Any:
        future = client.call_async(request)
        if not self._spin_until(future.done, timeout_s):
            msg = f'{client.srv_name} did not answer within {timeout_s:g} s'
            raise VbsError(msg)
        return future.result()

    def start_mission(self, target_depth_m: float, hover_duration_s: float) -> str:
        """Ask the supervisor for a dive; raises MissionRefused with its reason."""
        response = self._call(self._start_client, StartMission.Request(
            target_depth_m=float(target_depth_m), hover_duration_s=float(hover_duration_s)))
        if not response.accepted:
            raise MissionRefused(response.message)
        return response.message

    def abort(self) -> str:
        """Ask the supervisor to abort (emergency surfacing)."""
        return self._call(self._abort_client, Trigger.Request()).message

    def node_names(self) -> list[str]:
        """The system's nodes seen in the ROS graph."""
        return sorted({name for name, _ in self.collector.get_node_names_and_namespaces()}
                      - {self.collector.get_name()})

    def start_stepping(self) -> None:
        """Let the simulator step (lockstep, or paced by sim.real_time_factor)."""
        self._call(self._sim_run_client, SetBool.Request(data=True))

    def check_nodes(self) -> list[NodeExit]:
        """The node processes that died since the last check; each is reported once.

        On the environment's domain it also refuses another system that shows up there.
        A SIGINT noted since the last check raises KeyboardInterrupt here.
        """
        if self.interrupted:
            raise KeyboardInterrupt
        if self._claim is None:
            self._refuse_a_shared_domain()
        procs = self.launcher.procs
        if procs is None:
            return []
        ended = procs.poll()
        for exit_ in ended:
            self.failures.append(exit_)
            self.collector.lose(exit_.name)
            self._report(death_notice(exit_, self.collector.latest_state,
                                      self.config.sim.step_s, procs.log_path(exit_.name)))
        return ended

    @property
    def sim_alive(self) -> bool:
        """Whether the simulator still runs."""
        return all(f.name != 'sim_node' for f in self.failures)

    def spin_for(self, seconds: float) -> None:
        """Run the in-process nodes for ``seconds`` of wall time, watching the processes."""
        deadline = time.monotonic() + seconds
        while True:
            left = deadline - time.monotonic()
            if left <= 0.0:
                return
            self._spin_until(lambda: False, timeout_s=min(left, POLL_S))
            self.check_nodes()

    def fly(self, target_depth_m: float | None = None, hover_duration_s: float | None = None,
            progress: Callable[[Progress], None] | None = None,
            progress_every_s: float = 1.0, keep_recording: bool = False) -> SystemRun:
        """Fly one mission to DONE and return it.

        The mission's time limit (``mission.max_duration_s``) surfaces the vehicle; the run
        stops at twice it if the vehicle is still not DONE. The system can fly again
        afterwards (the vehicle starts where this mission ended). The recording ends with
        the mission unless ``keep_recording``; then :meth:`finish_recording` ends it.
        """
        target = self.begin(target_depth_m, hover_duration_s)
        return self.follow(target, progress, progress_every_s, keep_recording)

    def begin(self, target_depth_m: float | None = None,
              hover_duration_s: float | None = None) -> float:
        """Start a mission (and the stepping); :meth:`follow` collects it. The target (m)."""
        mission = self.config.mission
        target = mission.target_depth_m if target_depth_m is None else target_depth_m
        hover = mission.hover_duration_s if hover_duration_s is None else hover_duration_s
        limit = MissionSettings.from_config(self.config, 1.0).run_limit_s
        self.collector.reset(math.ceil(limit / self.config.sim.step_s - 1e-9))
        self.start_mission(target, hover)
        self.start_stepping()
        return float(target)

    def follow(self, target_depth_m: float, progress: Callable[[Progress], None] | None = None,
               progress_every_s: float = 1.0, keep_recording: bool = False) -> SystemRun:
        """Run the system until the mission :meth:`begin` started is DONE; the run.

        If a node process dies meanwhile, the run goes on while the others bring the vehicle
        up, and ends once it floats at the surface (or nothing moves any more, or the
        simulator itself died); ``summary['node_failures']`` says which died and how.
        """
        collector = self.collector
        wall0 = time.perf_counter()

        def show() -> None:
            state = collector.latest_state
            if state is not None:
                progress(Progress(collector.directives.phase, state.z_m,
                                  state.step * self.config.sim.step_s,
                                  time.perf_counter() - wall0))

        timer = collector.create_timer(progress_every_s, show) if progress else None
        after_loss = RunAfterLoss(self.config.sim.step_s, self.config.mission.surface_depth_m)
        # The executor runs natively until the collector has the last row; in slices, so
        # that a SIGINT/SIGTERM noted meanwhile ends the run (KeyboardInterrupt; the caller
        # closes, the bag too), and so that a node process that died is seen within a slice.
        # The executor returns from a slice only when it is idle or the future is done: a
        # busy lockstep never idles, so a noted signal completes ``stop`` to end the slice.
        stop = self._stop = Future()
        collector.finished.add_done_callback(lambda _: stop.done() or stop.set_result(True))
        while not collector.finished.done():
            self.executor.spin_until_future_complete(stop, timeout_sec=POLL_S)
            self.check_nodes()
            if self.failures and after_loss.over(collector.latest_state, self.sim_alive,
                                                 time.monotonic()):
                collector.finish()
        wall = time.perf_counter() - wall0
        if timer is not None:
            collector.destroy_timer(timer)
        trajectory = collector.assembler.columns()
        if not trajectory['t_s'].size:
            msg = f'no step of the mission was flown: {self.failures[0].describe()}' if (
                self.failures) else 'no step of the mission was flown'
            raise VbsError(msg)
        log = collector.directives
        summary = run_summary(trajectory, self.config, target_depth_m,
                              completed=collector.assembler.done_step is not None,
                              reason=log.reason, failsafe=log.failsafe, events=log.events,
                              wall_time_s=wall)
        if self.failures:
            summary['node_failures'] = [f.describe() for f in self.failures]
        else:
            self._stop_stepping()
        published = self.messages_published()
        recorded = None if keep_recording else self.finish_recording()
        return SystemRun(trajectory, summary, published, recorded, self.bag)

    def _stop_stepping(self) -> None:
        self._call(self._sim_run_client, SetBool.Request(data=False))
        self.spin_for(0.2)  # let what is in flight arrive: the recorder sees the last step

    def messages_published(self) -> dict[str, int]:
        """Per topic: counted by the publishing nodes (in-process) or by the collector."""
        return self.launcher.messages_published(self.collector.received)

    def finish_recording(self) -> dict[str, int] | None:
        """Stop the recorder (it drains, then closes the bag); the counts of the bag."""
        return self.launcher.finish_recording()

    def close(self) -> None:
        """Stop every node (the recorder closes its bag) and the processes."""
        try:
            if self.collector is not None:
                self.finish_recording()
        finally:
            self.launcher.stop_processes()
            self.executor.shutdown()
            self.launcher.destroy()
            if self.collector is not None:
                self.collector.destroy_node()
            if self.context.ok():
                rclpy.shutdown(context=self.context)
            if self._claim is not None:
                self._claim.release()
            self._tmp.cleanup()
            for sig, handler in self._old_handlers.items():
                signal.signal(sig, handler)
            self._old_handlers.clear()

    def __enter__(self) -> VbsSystem:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

