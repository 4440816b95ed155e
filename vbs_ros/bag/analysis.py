# SPDX-License-Identifier: Apache-2.0
"""What a recorded mission achieved, from its bag alone (no ROS needed).

The lockstep topics of the bag (``/vbs/state``, ``/vbs/mission/directive``,
``/vbs/pump_demand``, ``/vbs/pump_report``) are assembled into the same
trajectory columns as a live run (:class:`~vbs_ros.mission.trajectory.StepAssembler`)
and summarised by the same function (:func:`~vbs_ros.mission.metrics.run_summary`),
with the configuration the recorder stored in the bag. So ``vbs analyze`` on a
bag gives the figures of the run that recorded it. A damaged bag also says which
lockstep steps it lacks: the gaps in the ``step`` of ``/vbs/state``. With realistic sensors
``/vbs/estimate`` gives the estimation columns (:mod:`vbs_ros.estimation.columns`: the
readings, the estimate and its standard deviations), as offline.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from vbs_ros.bag.damage import BagDamage, BagDamaged
from vbs_ros.bag.reader import BagReader, open_bag
from vbs_ros.bag.writer import CONFIG_KEY
from vbs_ros.config import VbsConfig
from vbs_ros.config.loader import config_from_yaml
from vbs_ros.errors import BagError
from vbs_ros.estimation.columns import estimation_columns
from vbs_ros.estimation.kalman import STATES
from vbs_ros.mission.metrics import run_summary
from vbs_ros.mission.trajectory import DirectiveLog, StepAssembler

__all__ = ['BagMission', 'read_mission', 'bag_damage', 'compare_missions', 'COMPARED_KEYS',
           'STATE_TOPIC']

#: The lockstep topic whose ``step`` numbers every step of a run.
STATE_TOPIC = '/vbs/state'
ESTIMATE_TOPIC = '/vbs/estimate'
_KINDS = {STATE_TOPIC: 'state', '/vbs/mission/directive': 'directive',
          '/vbs/pump_demand': 'demand', '/vbs/pump_report': 'report'}
_HOLD_DEPTH = 2

#: Summary figures compared between two bags.
COMPARED_KEYS = ('max_depth_m', 'final_depth_m', 'overshoot_m', 'steady_state_error_m',
                 'max_heave_velocity_mps', 'max_abs_pitch_deg', 'energy_wh', 'sim_time_s')


@dataclass(frozen=True)
class BagMission:
    """A mission read back from a bag, and what of it the bag is missing.

    ``estimation`` holds, with realistic sensors, the columns of
    :mod:`vbs_ros.estimation.columns` for each step of ``trajectory`` (empty otherwise).
    """

    path: Path
    config: VbsConfig
    trajectory: dict[str, np.ndarray]
    summary: dict[str, Any]
    messages: dict[str, int]
    damage: BagDamage
    estimation: dict[str, np.ndarray] = field(default_factory=dict, repr=False)


def _bag_config(reader: BagReader) -> VbsConfig:
    """The configuration the recorder stored in the bag (the defaults if it stored none)."""
    custom = reader.custom_data
    return (config_from_yaml(custom[CONFIG_KEY], where=f'{reader.path} (custom_data)')
            if CONFIG_KEY in custom else VbsConfig())


def read_mission(path: str | Path, *, allow_damaged: bool = False) -> BagMission:
    """Read and summarise the mission recorded in the bag at ``path``.

    A damaged bag is read as far as it can be read; the figures are those of what
    is there, and ``damage`` says what is missing (steps included).

    Raises
    ------
    BagError
        not a bag, or it holds no step of a mission.
    BagDamaged
        the bag is damaged and ``allow_damaged`` is False.
    """
    path = Path(path)
    with open_bag(path, allow_damaged=True) as reader:
        config = _bag_config(reader)
        assembler = StepAssembler(config.sim.step_s)
        directives = DirectiveLog(config.sim.step_s)
        messages: dict[str, int] = {c.topic: 0 for c in reader.connections}
        target = math.nan
        steps: list[int] = []
        undecodable = 0
        estimates: dict[int, tuple[float, ...]] = {}
        for connection, _, raw in reader.messages():
            messages[connection.topic] += 1
            kind = _KINDS.get(connection.topic)
            if kind is None and connection.topic != ESTIMATE_TOPIC:
                continue
            try:
                msg = reader.deserialize(raw, connection.msgtype)
            except BagError:
                undecodable += 1
                continue
            if kind is None:
                estimates[int(msg.step)] = _estimation_row(msg, config.sim.step_s)
                continue
            if kind == 'state':
                steps.append(int(msg.step))
            if kind == 'directive':
                if msg.mode == _HOLD_DEPTH and math.isnan(target):
                    target = msg.target_depth_m
                directives.add(msg.step, msg.phase, msg.reason, msg.failsafe,
                               bool(assembler.rows))
            assembler.add(kind, msg)
        damage = reader.damage.with_steps(steps, undecodable)
    if damage.damaged and not allow_damaged:
        raise BagDamaged(path, damage)
    if not assembler.rows:
        msg = (f'{path}: no complete mission step in the bag (it needs /vbs/state, '
               '/vbs/mission/directive, /vbs/pump_demand and /vbs/pump_report)')
        raise BagError(msg)
    if math.isnan(target):
        target = config.mission.target_depth_m
    trajectory = assembler.columns()
    summary = run_summary(trajectory, config, target,
                          completed=assembler.done_step is not None, reason=directives.reason,
                          failsafe=directives.failsafe, events=directives.events)
    steps_flown = range(len(trajectory['t_s']))
    estimation = (estimation_columns([estimates[k] for k in steps_flown])
                  if estimates and all(k in estimates for k in steps_flown) else {})
    return BagMission(path, config, trajectory, summary, messages, damage, estimation)


def _estimation_row(msg: Any, step_s: float) -> tuple[float, ...]:
    """A StateEstimate as a row of :data:`~vbs_ros.estimation.columns.ESTIMATION_COLUMNS`.

    A bag from before the filter had its leak states gives NaN for them.
    """
    leak = getattr(msg, 'leak_n_per_s', (math.nan, math.nan))
    sd = (*msg.sd, *(math.nan,) * (len(STATES) - len(msg.sd)))
    return (msg.step * step_s, msg.depth_meas_m, msg.pitch_meas_rad, msg.pitch_rate_meas_radps,
            *msg.tank_meas_n, msg.heave_accel_meas_mps2, msg.theta_rad, msg.w_mps, msg.q_radps,
            msg.z_m, msg.dw1_n, msg.dw2_n, msg.force_n, msg.moment_n_m, msg.accel_bias_mps2,
            *leak, *sd)


def bag_damage(path: str | Path) -> BagDamage:
    """What a bag is missing, lockstep steps included (the ``step`` of ``/vbs/state``).

    Raises
    ------
    BagError
        not a bag, being recorded, or unreadable.
    """
    with open_bag(path, allow_damaged=True) as reader:
        states = [c for c in reader.connections if c.topic == STATE_TOPIC]
        steps, undecodable = [], 0
        for connection, _, raw in reader.messages(states):
            try:
                steps.append(int(reader.deserialize(raw, connection.msgtype).step))
            except BagError:
                undecodable += 1
        return reader.damage.with_steps(steps, undecodable)


def compare_missions(a: BagMission, b: BagMission) -> dict[str, Any]:
    """The differences between two recorded missions (b - a), figures and trajectories."""
    figures = {key: b.summary[key] - a.summary[key] for key in COMPARED_KEYS
               if isinstance(a.summary.get(key), float) and isinstance(b.summary.get(key), float)}
    steps = min(len(a.trajectory['t_s']), len(b.trajectory['t_s']))
    depth = np.abs(b.trajectory['z_m'][:steps] - a.trajectory['z_m'][:steps])
    pitch = np.abs(b.trajectory['theta_rad'][:steps] - a.trajectory['theta_rad'][:steps])
    return {
        'figures': figures,
        'max_depth_difference_m': float(depth.max()) if steps else math.nan,
        'max_pitch_difference_deg': float(np.degrees(pitch.max())) if steps else math.nan,
        'compared_steps': steps,
        'phases_a': a.summary['phases'],
        'phases_b': b.summary['phases'],
    }
