# SPDX-License-Identifier: Apache-2.0
"""The sweep engine: many offline missions from a spec, isolated, resumable, on any executor.

:func:`run_sweep` flies the runs of a :class:`~vbs_ros.studies.sweep_spec.SweepSpec` that a
results folder does not hold yet, and writes each as it finishes
(:mod:`vbs_ros.studies.sweep_results`). One run (:func:`fly`) is one
:func:`~vbs_ros.sim.offline.run_offline` mission: the base configuration with the run's
``set`` values for the controller and the world, its ``world`` values for the simulated
world alone, and its faults. Its row holds the run id and seed, every varying input, the
figures of ``vbs mission --json`` (:data:`~vbs_ros.studies.sweep_results.FIGURES`), with a
step fault (``external_force`` or ``density_step``: the first one) the hover figures of the
disturbance study after it (:data:`~vbs_ros.studies.sweep_results.HOVER_FIGURES`), and a verdict:

- ``completed``: DONE with no failsafe;
- ``failsafe:<which>``: a failsafe surfaced the vehicle (``time_limit`` included);
- ``timed_out``: not DONE when the run stopped (twice the mission's time limit);
- ``error``: the run raised, or it was still running after ``run_time_limit_s`` of wall
  time; ``message`` says which.

Isolation: every run flies in a child process forked for it (:func:`fly_isolated`), which
sends its row back through a pipe; an exception becomes an ``error`` row there, and a child
still running at its wall-time limit is killed (SIGKILL), its row an ``error`` too. The
``processes`` executor keeps up to ``workers`` such children at once; on ``dask`` each task
forks its one child on the worker the same way. Rows are the same bit for bit whichever
executor and number of workers fly them.
"""

from __future__ import annotations

import gc
import importlib
import math
import os
import select
import signal
import time
from collections.abc import Callable, Iterable, Iterator
from contextlib import ExitStack, contextmanager
from typing import Any

from vbs_ros.errors import ConfigError
from vbs_ros.faults import parse_faults
from vbs_ros.sim.offline import run_offline
from vbs_ros.studies.hover_study import hover_offset, step_figures
from vbs_ros.studies.sweep_results import (
    FIGURES,
    STEP_KINDS,
    ResultsFolder,
    row_from_json,
    row_to_json,
    summarize,
    write_outputs,
)
from vbs_ros.studies.sweep_spec import RunPlan, SweepSpec, plan_runs

__all__ = ['EXECUTORS', 'fly', 'fly_row', 'error_row', 'fly_isolated', 'run_sweep']

EXECUTORS = ('processes', 'dask')
_READ_BYTES = 1 << 16

Progress = Callable[[int, int, int], None]


def _verdict(summary: dict[str, Any]) -> str:
    if summary['failsafe']:
        return f"failsafe:{summary['failsafe']}"
    return 'completed' if summary['completed'] else 'timed_out'


def fly(spec: SweepSpec, plan: RunPlan) -> dict[str, Any]:
    """Fly one run of ``spec`` and return its row (see the module docstring).

    Raises
    ------
    VbsError, ValueError, ...
        Whatever the mission raises (:func:`fly_row` makes it an ``error`` row).
    """
    changes: dict[str, dict[str, Any]] = {'set': {}, 'world': {}}
    faults: list[dict[str, Any]] = [{'kind': kind} for kind in spec.fault_kinds]
    for item in spec.inputs:
        value = plan.values[item.name]
        if item.target == 'fault':
            faults[item.fault][item.key] = value
        elif item.target == 'case':
            case = spec.case(value)
            changes['set'].update(case.set)
            changes['world'].update(case.world)
        else:
            changes[item.target][item.key] = value
    config = spec.base.replace(**changes['set']) if changes['set'] else spec.base
    world = config.replace(**changes['world']) if changes['world'] else None
    mission = spec.mission
    flown = run_offline(config, world=world, faults=parse_faults({'faults': faults}, spec.path),
                        target_depth_m=mission.get('target_depth_m'),
                        hover_duration_s=mission.get('hover_duration_s'),
                        max_duration_s=mission.get('max_duration_s'))
    s = flown.summary
    row = _head(spec, plan)
    row['verdict'] = _verdict(s)
    row.update({key: float(s[key]) for key in FIGURES[:-1]})
    row['offset_m'] = hover_offset(flown.trajectory, s['target_depth_m'])
    steps = [f for f in faults if f['kind'] in STEP_KINDS]
    if steps:
        hover = step_figures(flown.trajectory, s['target_depth_m'], float(steps[0]['at_s']))
        row.update({f'hover_{key}': value for key, value in hover.items()})
    row.update({'completed': bool(s['completed']), 'surfaced': bool(s['surfaced']),
                'pump_speeds_feasible': bool(s['pump_speeds_feasible']),
                'sim_time_s': float(s['sim_time_s'])})
    return row


def _head(spec: SweepSpec, plan: RunPlan) -> dict[str, Any]:
    row: dict[str, Any] = {'run_id': plan.run_id, 'run_seed': plan.run_seed}
    row.update({item.name: plan.values[item.name] for item in spec.varying})
    row['clipped'] = ' '.join(plan.clipped)
    row['verdict'] = ''
    row['message'] = ''
    return row


def error_row(spec: SweepSpec, plan: RunPlan, message: str) -> dict[str, Any]:
    """The row of a run that did not give figures: verdict ``error`` and why."""
    row = _head(spec, plan)
    row['verdict'] = 'error'
    row['message'] = message
    return row


def fly_row(spec: SweepSpec, plan: RunPlan) -> dict[str, Any]:
    """:func:`fly`, with an exception as an ``error`` row (its type and message)."""
    try:
        return fly(spec, plan)
    except Exception as exc:  # noqa: BLE001 - a run's failure is a row, the sweep goes on
        return error_row(spec, plan, f'{type(exc).__name__}: {exc}')


class _Child:
    """A forked child process flying one run, its pipe and its deadline."""

    def __init__(self, spec: SweepSpec, plan: RunPlan) -> None:
        self.plan = plan
        self.deadline = time.monotonic() + spec.run_time_limit_s
        self.data = bytearray()
        read, write = os.pipe()
        pid = os.fork()
        if pid == 0:  # the child: fly, send the row, leave without the parent's cleanup
            # What the parent left for its garbage collector (a ROS node's C++ handles, in a
            # test run) is the parent's: collected here, without the parent's threads, it
            # crashed the child (a segfault while garbage-collecting).
            gc.freeze()
            code = 1
            try:
                os.close(read)
                payload = row_to_json(fly_row(spec, plan)).encode()
                view = memoryview(payload)
                while view:
                    view = view[os.write(write, view):]
                code = 0
            finally:
                os._exit(code)
        os.close(write)
        self.pid = pid
        self.fd = read

    def read(self) -> bool:
        """Read what the child sent; True at the end of its output."""
        chunk = os.read(self.fd, _READ_BYTES)
        self.data += chunk
        return not chunk

    def finish(self, spec: SweepSpec) -> dict[str, Any]:
        """The child's row, once its output ended (an error row if it died without one)."""
        os.close(self.fd)
        _, status = os.waitpid(self.pid, 0)
        if self.data and os.waitstatus_to_exitcode(status) == 0:
            return row_from_json(bytes(self.data))
        return error_row(spec, self.plan, f'the run process ended without a result (exit '
                         f'status {os.waitstatus_to_exitcode(status)})')

    def kill(self, spec: SweepSpec) -> dict[str, Any]:
        """Kill the child; the error row of a run past its wall-time limit."""
        os.kill(self.pid, signal.SIGKILL)
        os.waitpid(self.pid, 0)
        os.close(self.fd)
        return error_row(spec, self.plan, f'still running after run_time_limit_s = '
                         f'{spec.run_time_limit_s:g} s of wall time: killed')


def _fly_forked(spec: SweepSpec, plans: Iterable[RunPlan], workers: int
                ) -> Iterator[dict[str, Any]]:
    """Rows as their runs finish, up to ``workers`` forked children at once."""
    pending = iter(plans)
    running: dict[int, _Child] = {}
    exhausted = False
    try:
        while True:
            while not exhausted and len(running) < workers:
                plan = next(pending, None)
                if plan is None:
                    exhausted = True
                else:
                    # no interrupt between the fork and the record of the child: it would
                    # outlive the sweep (the child keeps SIGINT blocked: the parent ends it)
                    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
                    try:
                        child = _Child(spec, plan)
                        running[child.fd] = child
                    finally:
                        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
            if not running:
                return
            wait = max(0.0, min(c.deadline for c in running.values()) - time.monotonic())
            ready, _, _ = select.select(list(running), [], [], wait)
            for fd in ready:
                if running[fd].read():
                    yield running.pop(fd).finish(spec)
            now = time.monotonic()
            for fd in [fd for fd, c in running.items() if c.deadline <= now]:
                yield running.pop(fd).kill(spec)
    finally:  # interrupted or closed early: no child outlives the sweep
        for child in running.values():
            child.kill(spec)


def fly_isolated(spec: SweepSpec, plan: RunPlan) -> dict[str, Any]:
    """One run in its own forked child with the wall-time limit (a dask task)."""
    return next(_fly_forked(spec, (plan,), 1))


@contextmanager
def _dask_client(workers: int, scheduler: str | None) -> Iterator[Any]:
    """A client of the cluster at ``scheduler``, or of a LocalCluster of ``workers``."""
    # optional and untyped: an Any module
    distributed: Any = importlib.import_module('distributed')
    if scheduler is not None:
        with distributed.Client(scheduler) as client:
            yield client
        return
    with distributed.LocalCluster(n_workers=workers, processes=True, threads_per_worker=1,
                                  dashboard_address=':0') as cluster, \
            distributed.Client(cluster) as client:
        yield client


def _fly_dask(client: Any, spec: SweepSpec, plans: list[RunPlan]) -> Iterator[dict[str, Any]]:
    """Rows as their runs finish on the cluster of ``client``."""
    distributed: Any = importlib.import_module('distributed')
    shared = client.scatter(spec, broadcast=True)
    futures = [client.submit(fly_isolated, shared, plan, pure=False,
                             key=f'vbs-sweep-{spec.digest[:12]}-{plan.run_id}')
               for plan in plans]
    for future in distributed.as_completed(futures):
        yield future.result()


def run_sweep(spec: SweepSpec, out: os.PathLike[str] | str, *, executor: str = 'processes',
              workers: int | None = None, scheduler: str | None = None,
              progress: Progress | None = None, plots: bool = True) -> dict[str, Any]:
    """Fly the runs of ``spec`` that ``out`` lacks, then write the table, summary and plots.

    Parameters
    ----------
    spec : SweepSpec
    out : path
        The results folder (made if missing); it may hold runs of the same spec already.
    executor : str
        ``processes`` (forked children on this machine) or ``dask``.
    workers : int, optional
        Runs at once (default: the machine's cores); with ``dask`` and no ``scheduler``, the
        workers of the LocalCluster started for the sweep.
    scheduler : str, optional
        ``tcp://HOST:PORT`` of a running Dask scheduler (``dask`` only).
    progress : callable (done, total, failures), optional
        Called after each run (done counts the runs the folder held already).
    plots : bool
        Write the PNG figures too.

    Returns
    -------
    dict
        The summary (:func:`~vbs_ros.studies.sweep_results.summarize`), also in
        ``out/summary.json``.

    Raises
    ------
    ConfigError
        ``out`` holds runs of another spec, or the executor is unknown.
    """
    if executor not in EXECUTORS:
        msg = f'executor {executor!r}: use one of {", ".join(EXECUTORS)}'
        raise ConfigError(msg)
    folder = ResultsFolder.open(out, spec)
    done = folder.done()
    todo = plan_runs(spec, [i for i in range(spec.runs) if i not in done])
    at_once = max(1, int(workers if workers is not None else os.cpu_count() or 1))
    failures = sum(1 for r in done.values() if r['verdict'] == 'error')
    started = time.perf_counter()
    cpu = os.times()
    with ExitStack() as stack:
        rows: Iterator[dict[str, Any]]
        if executor == 'dask' and todo:
            client = stack.enter_context(_dask_client(at_once, scheduler))
            # the runs at once: the cluster's worker threads
            at_once = sum(w['nthreads'] for w in client.scheduler_info()['workers'].values())
            rows = _fly_dask(client, spec, todo)
        else:
            rows = _fly_forked(spec, todo, at_once)
        for row in rows:
            folder.write_run(row)
            done[row['run_id']] = row
            failures += row['verdict'] == 'error'
            if progress is not None:
                progress(len(done), spec.runs, failures)
    wall = time.perf_counter() - started
    # the forked run processes are children of this one (on dask: of the workers)
    cpu_time = (math.nan if executor == 'dask' else
                sum(os.times()[2:4]) - sum(cpu[2:4]))
    ordered = [done[i] for i in range(spec.runs)]
    summary = summarize(spec, ordered, flown=len(todo), wall_time_s=wall, workers=at_once,
                        executor=executor, cpu_time_s=cpu_time)
    write_outputs(folder, spec, ordered, summary, plots=plots)
    return summary
