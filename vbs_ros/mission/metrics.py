# SPDX-License-Identifier: Apache-2.0
"""What a mission achieved, from its trajectory as plain columns.

:func:`mission_summary` takes a mapping of column name to array (a trajectory of
:func:`vbs_ros.sim.offline.run_offline`, a CSV read back, or the columns the bag analysis
extracts from a recording) and returns the figures of ``vbs mission``: depth, overshoot,
steady-state error, heave velocity, pitch, energy and the phases with their start times.

Columns (:data:`TRAJECTORY_COLUMNS`; units in the names, depth positive down, pump speeds and
flows positive filling). The summary needs ``t_s``, ``z_m``, ``w_mps``, ``theta_rad`` and
``phase``; ``energy_wh``, the flows and the pump commands are used when present.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:
    from vbs_ros.config.schema import VbsConfig

__all__ = ['TRAJECTORY_COLUMNS', 'mission_summary', 'run_summary', 'phase_starts',
           'hydraulic_energy_j', 'speeds_feasible']

#: Column names of a mission trajectory, in CSV order.
TRAJECTORY_COLUMNS: tuple[str, ...] = (
    't_s', 'theta_rad', 'w_mps', 'q_radps', 'z_m', 'dw1_n', 'dw2_n',
    'demand1_rpm', 'demand2_rpm', 'command1_rpm', 'command2_rpm', 'speed1_rpm', 'speed2_rpm',
    'flow1_n_per_s', 'flow2_n_per_s', 'fcv1', 'fcv2', 'valve1', 'valve2', 'mode1', 'mode2',
    'power1_w', 'power2_w', 'energy_wh', 'weight_dropped', 'phase',
)


def _column(trajectory: Mapping[str, ArrayLike], name: str) -> np.ndarray:
    try:
        values = trajectory[name]
    except KeyError:
        msg = f'the trajectory has no column {name!r} (it has {sorted(trajectory)})'
        raise KeyError(msg) from None
    return np.asarray(values, dtype=float)


def phase_starts(t: ArrayLike, phase: ArrayLike) -> list[dict[str, Any]]:
    """The phases in order with their start times: ``[{'phase': NAME, 't_start_s': T}]``."""
    times = np.asarray(t, dtype=float)
    names = [str(p) for p in np.asarray(phase)]
    result: list[dict[str, Any]] = []
    for time, name in zip(times, names):
        if not result or result[-1]['phase'] != name:
            result.append({'phase': name, 't_start_s': float(time)})
    return result


def hydraulic_energy_j(z_m: ArrayLike, flows_n_per_s: ArrayLike, dt_s: ArrayLike) -> float:
    r"""Least hydraulic work of pumping the water out at depth (J).

    Pumping a weight :math:`dW` of water out against the sea pressure :math:`\rho g z`
    (the tank air is near atmospheric) takes :math:`\rho g z \cdot dW / (\rho g) = z\,dW`:
    :math:`E = \sum z\,\max(-f, 0)\,\Delta t` over both tanks, f the flow in N/s
    (negative emptying). Water taken in costs nothing here (flooding is free; pumping in
    against the lower tank pressure is not counted).
    """
    z = np.asarray(z_m, dtype=float)
    flows = np.atleast_2d(np.asarray(flows_n_per_s, dtype=float))
    dt = np.asarray(dt_s, dtype=float)
    out = np.clip(-flows, 0.0, None).sum(axis=0)
    return float(np.sum(np.clip(z, 0.0, None) * out * dt))


def speeds_feasible(commands_rpm: ArrayLike, min_rpm: float, max_rpm: float,
                    tol: float = 1e-9) -> bool:
    """Whether every commanded pump speed is 0 or within [min_rpm, max_rpm] in magnitude."""
    speeds = np.abs(np.asarray(commands_rpm, dtype=float))
    ok = (speeds == 0.0) | ((speeds >= min_rpm - tol) & (speeds <= max_rpm + tol))
    return bool(np.all(ok))


def mission_summary(trajectory: Mapping[str, ArrayLike], *, target_depth_m: float,
                    hover_tolerance_m: float = 0.5, min_rpm: float | None = None,
                    max_rpm: float | None = None,
                    surface_depth_m: float | None = None) -> dict[str, Any]:
    """The figures of a mission from its trajectory columns.

    Parameters
    ----------
    trajectory : mapping of str to array
        Columns of :data:`TRAJECTORY_COLUMNS` (at least ``t_s``, ``z_m``, ``w_mps``,
        ``theta_rad``, ``phase``), one row per step.
    target_depth_m : float
        The hover target (m, positive down).
    hover_tolerance_m : float
        Depth error within which the target counts as held (m).
    min_rpm, max_rpm : float, optional
        Pump speed limits; with both, ``pump_speeds_feasible`` says whether every command
        was 0 or within them.
    surface_depth_m : float, optional
        With it, ``surfaced`` says whether the last depth is at most this (m): whether the
        vehicle ended at the surface, however the mission ended.

    Returns
    -------
    dict
        ``target_depth_m``, ``max_depth_m``, ``final_depth_m``, ``overshoot_m`` (deepest
        point below the target, 0 if never below), ``steady_state_error_m`` (mean absolute
        error over the last half of the hold: from the first time within the tolerance in
        HOVER to the end of HOVER; NaN without a hover), ``max_heave_velocity_mps``,
        ``max_abs_pitch_deg``, ``energy_wh``, ``sim_time_s``, ``phases``, and
        ``time_to_target_s`` (first time within the tolerance, from the first sample),
        ``hydraulic_energy_wh`` (:func:`hydraulic_energy_j`), ``water_pumped_out_n``,
        ``final_phase``, ``pump_speeds_feasible``, ``surfaced``, ``weight_dropped_at_s`` (start
        of the step in which the drop weight went; NaN if it did not).
    """
    t = _column(trajectory, 't_s')
    z = _column(trajectory, 'z_m')
    w = _column(trajectory, 'w_mps')
    theta = _column(trajectory, 'theta_rad')
    phase = np.asarray(trajectory['phase']).astype(str)
    if t.size == 0:
        msg = 'the trajectory is empty'
        raise ValueError(msg)
    target = float(target_depth_m)
    error = z - target
    within = np.abs(error) <= hover_tolerance_m
    hovering = phase == 'HOVER'
    steady = math.nan
    held = np.flatnonzero(hovering & within)
    if held.size:
        hover_end = t[np.flatnonzero(hovering)[-1]]
        middle = 0.5 * (t[held[0]] + hover_end)
        window = hovering & (t >= middle)
        steady = float(np.mean(np.abs(error[window])))
    reached = np.flatnonzero(within)
    dt = np.diff(t, append=t[-1] + (t[-1] - t[-2] if t.size > 1 else 0.0))
    summary: dict[str, Any] = {
        'target_depth_m': target,
        'max_depth_m': float(z.max()),
        'final_depth_m': float(z[-1]),
        'overshoot_m': float(max(z.max() - target, 0.0)),
        'steady_state_error_m': steady,
        'max_heave_velocity_mps': float(np.abs(w).max()),
        'max_abs_pitch_deg': float(np.degrees(np.abs(theta).max())),
        'energy_wh': float(_column(trajectory, 'energy_wh')[-1]) if 'energy_wh' in trajectory
        else math.nan,
        'sim_time_s': float(t[-1] - t[0] + dt[-1]),
        'time_to_target_s': float(t[reached[0]] - t[0]) if reached.size else math.nan,
        'phases': phase_starts(t, phase),
        'final_phase': str(phase[-1]),
    }
    if 'flow1_n_per_s' in trajectory and 'flow2_n_per_s' in trajectory:
        flows = np.vstack([_column(trajectory, 'flow1_n_per_s'),
                           _column(trajectory, 'flow2_n_per_s')])
        summary['hydraulic_energy_wh'] = hydraulic_energy_j(z, flows, dt) / 3600.0
        summary['water_pumped_out_n'] = float(np.sum(np.clip(-flows, 0.0, None).sum(axis=0)
                                                     * dt))
    if min_rpm is not None and max_rpm is not None and 'command1_rpm' in trajectory:
        commands = np.concatenate([_column(trajectory, 'command1_rpm'),
                                   _column(trajectory, 'command2_rpm')])
        summary['pump_speeds_feasible'] = speeds_feasible(commands, min_rpm, max_rpm)
    if surface_depth_m is not None:
        summary['surfaced'] = bool(z[-1] <= surface_depth_m)
    if 'weight_dropped' in trajectory:
        dropped = np.flatnonzero(_column(trajectory, 'weight_dropped') > 0.0)
        # the row after the step in which the weight went
        summary['weight_dropped_at_s'] = (float(t[dropped[0]] - dt[dropped[0] - 1])
                                          if dropped.size and dropped[0] > 0 else
                                          float(t[0]) if dropped.size else math.nan)
    return summary


def run_summary(trajectory: Mapping[str, np.ndarray], config: VbsConfig, target_depth_m: float,
                *, completed: bool, reason: str = '', failsafe: str = '',
                events: Sequence[Mapping[str, Any]] = (),
                wall_time_s: float | None = None) -> dict[str, Any]:
    """The summary of a flown mission, the same for every front end.

    :func:`mission_summary` with the configuration's tolerances and pump limits, and how the
    run ended: ``controller``, ``completed`` (DONE), ``reason`` (why the last phase was
    entered), ``failsafe`` (the one that started an emergency surfacing, '' if none) and
    ``events`` (``[{'t_s', 'event'}]``); with ``wall_time_s`` (s) also ``wall_time_s`` and
    ``real_time_factor``. The offline runner, the harness and the analysis of a bag all
    build their summary here.
    """
    mission = config.mission
    summary = mission_summary(trajectory, target_depth_m=target_depth_m,
                              hover_tolerance_m=mission.hover_tolerance_m,
                              min_rpm=config.pump.min_rpm, max_rpm=config.pump.max_rpm,
                              surface_depth_m=mission.surface_depth_m)
    if wall_time_s is not None:
        summary['wall_time_s'] = wall_time_s
        summary['real_time_factor'] = (summary['sim_time_s'] / wall_time_s if wall_time_s > 0.0
                                       else math.inf)
    summary['controller'] = config.controller.kind
    summary['sensors'] = config.sensors.model
    summary['completed'] = completed
    summary['reason'] = reason
    summary['failsafe'] = failsafe
    summary['events'] = list(events)
    return summary
