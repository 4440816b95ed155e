# SPDX-License-Identifier: Apache-2.0
"""Mission figures like the paper's Fig. 14, and the trajectory CSV.

:func:`write_mission_outputs` writes, into a folder, ``trajectory.csv`` (every column of
:data:`~vbs_ros.mission.metrics.TRAJECTORY_COLUMNS`), ``mission.png`` (Fig. 14: tank water
weights, pitch, heave velocity and depth against time, with the phases shaded) and
``pumps.png`` (commanded and actual pump speeds, flows, electrical power and energy); with
realistic sensors also ``estimate.png`` (the state estimate against the truth and the
measurements: depth, heave velocity, pitch, tank water, disturbance force).
Matplotlib runs on the Agg backend; nothing is shown.
"""

from __future__ import annotations

import csv
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from vbs_ros.estimation.kalman import SETTLED_W_SD_MPS
from vbs_ros.mission.metrics import TRAJECTORY_COLUMNS, phase_starts

__all__ = ['write_trajectory_csv', 'plot_mission', 'plot_pumps', 'plot_estimate',
           'write_mission_outputs']

_PHASE_COLOURS = {'SINK': '#d8e8f8', 'COAST': '#f4f4f4', 'HOVER': '#dff3df',
                  'SURFACE': '#fbeedd', 'EMERGENCY_SURFACE': '#f8d8d8'}


def write_trajectory_csv(trajectory: Mapping[str, np.ndarray], path: str | Path) -> Path:
    """Write the trajectory as CSV, one row per step, a header of column names."""
    path = Path(path)
    names = [n for n in TRAJECTORY_COLUMNS if n in trajectory]
    with path.open('w', newline='') as handle:
        writer = csv.writer(handle)
        writer.writerow(names)
        writer.writerows(zip(*(np.asarray(trajectory[n]).tolist() for n in names)))
    return path


#: Valve circuit positions, bottom to top of the pump figure's valve panel.
_VALVE_LEVELS = ('closed', 'pump', 'flood')


def _shade(axes: Sequence[Any], trajectory: Mapping[str, np.ndarray]) -> None:
    t = np.asarray(trajectory['t_s'], dtype=float)
    phases = phase_starts(t, trajectory['phase'])
    ends = [p['t_start_s'] for p in phases[1:]] + [float(t[-1])]
    for phase, end in zip(phases, ends):
        colour = _PHASE_COLOURS.get(phase['phase'])
        if colour is None:
            continue
        for ax in axes:
            ax.axvspan(phase['t_start_s'], end, color=colour, lw=0, zorder=0)


def _save(fig: Any, axes: Any, path: str | Path, title: str) -> Path:
    """Grid every panel, title the figure, write it as PNG and free it."""
    import matplotlib.pyplot as plt
    for ax in axes:
        ax.grid(True, alpha=0.3)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_mission(trajectory: Mapping[str, np.ndarray], path: str | Path, *,
                 target_depth_m: float, gravity_mps2: float = 9.81, title: str = '',
                 others: Mapping[str, Mapping[str, np.ndarray]] | None = None) -> Path:
    """Fig. 14 of the paper for a mission: (a) tank water, (b) pitch, (c) heave, (d) depth.

    ``others`` overlays more runs (label -> trajectory), dashed, to compare them.
    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    t = np.asarray(trajectory['t_s'], dtype=float)
    fig, axes = plt.subplots(4, 1, figsize=(8.0, 10.0), sharex=True)
    _shade(axes, trajectory)
    axes[0].plot(t, np.asarray(trajectory['dw1_n']) / gravity_mps2, label='fore tank (1)')
    axes[0].plot(t, np.asarray(trajectory['dw2_n']) / gravity_mps2, label='aft tank (2)')
    axes[0].set_ylabel('water from half-full (kg)')
    axes[0].legend(loc='best', fontsize='small')
    axes[1].plot(t, np.degrees(np.asarray(trajectory['theta_rad'])), color='C2')
    axes[1].set_ylabel('pitch (deg)')
    axes[2].plot(t, np.asarray(trajectory['w_mps']), color='C3')
    axes[2].set_ylabel('heave velocity (m/s, down)')
    axes[3].plot(t, np.asarray(trajectory['z_m']), color='C0')
    for i, (label, other) in enumerate((others or {}).items()):
        t_other = np.asarray(other['t_s'], dtype=float)
        style = {'ls': '--', 'lw': 0.9, 'color': f'C{5 + i}'}
        axes[0].plot(t_other, np.asarray(other['dw1_n']) / gravity_mps2, **style)
        axes[0].plot(t_other, np.asarray(other['dw2_n']) / gravity_mps2, **style)
        axes[1].plot(t_other, np.degrees(np.asarray(other['theta_rad'])), **style)
        axes[2].plot(t_other, np.asarray(other['w_mps']), **style)
        axes[3].plot(t_other, np.asarray(other['z_m']), label=label, **style)
    axes[3].axhline(target_depth_m, color='k', ls='--', lw=0.8, label='target')
    axes[3].invert_yaxis()
    axes[3].set_ylabel('depth (m)')
    axes[3].set_xlabel('time (s)')
    axes[3].legend(loc='best', fontsize='small')
    for ax, letter in zip(axes, 'abcd'):
        ax.set_title(f'({letter})', loc='left', fontsize='small')
    return _save(fig, axes, path, title)


def plot_pumps(trajectory: Mapping[str, np.ndarray], path: str | Path, *,
               title: str = '') -> Path:
    """Pump speeds (commanded and actual), tank flows, valve positions, power and energy."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    t = np.asarray(trajectory['t_s'], dtype=float)
    fig, axes = plt.subplots(5, 1, figsize=(8.0, 12.0), sharex=True)
    _shade(axes, trajectory)
    for i in (1, 2):
        axes[0].plot(t, trajectory[f'command{i}_rpm'], lw=0.8, label=f'pump {i} commanded')
        axes[0].plot(t, trajectory[f'speed{i}_rpm'], lw=0.8, ls=':', label=f'pump {i} actual')
        axes[1].plot(t, trajectory[f'flow{i}_n_per_s'], lw=0.8, label=f'tank {i}')
        level = [_VALVE_LEVELS.index(v) if v in _VALVE_LEVELS else np.nan
                 for v in np.asarray(trajectory[f'valve{i}']).astype(str)]
        axes[2].step(t, np.asarray(level) + (i - 1.5) * 0.08, where='post', lw=0.8,
                     label=f'tank {i}')
        axes[3].plot(t, trajectory[f'power{i}_w'], lw=0.8, label=f'pump {i}')
    axes[0].set_ylabel('pump speed (rpm, + fills)')
    axes[1].set_ylabel('flow (N/s, + fills)')
    axes[2].set_yticks(range(len(_VALVE_LEVELS)), _VALVE_LEVELS)
    axes[2].set_ylabel('valve position')
    axes[3].set_ylabel('electrical power (W)')
    axes[4].plot(t, trajectory['energy_wh'], color='k')
    axes[4].set_ylabel('energy used (Wh)')
    axes[4].set_xlabel('time (s)')
    for ax in axes[:4]:
        ax.legend(loc='best', fontsize='small')
    return _save(fig, axes, path, title)


def plot_estimate(trajectory: Mapping[str, np.ndarray], estimation: Mapping[str, np.ndarray],
                  path: str | Path, *, target_depth_m: float, title: str = '') -> Path:
    """The estimate against the truth and the measurements, per step.

    Panels: (a) depth, (b) heave velocity (not measured) with the estimate's +-2 sd,
    (c) pitch, (d) tank water (N), (e) the disturbance force estimate with its +-2 sd.
    ``estimation`` is :attr:`vbs_ros.sim.offline.MissionRun.estimation`.
    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    t = np.asarray(trajectory['t_s'], dtype=float)
    fig, axes = plt.subplots(5, 1, figsize=(8.0, 12.5), sharex=True)
    _shade(axes, trajectory)
    thin = {'lw': 0.6, 'alpha': 0.6}
    panels = ((0, 'z_m', 'depth_meas_m', 'z_est', 1.0, 'depth (m)'),
              (2, 'theta_rad', 'pitch_meas_rad', 'theta_est', 180.0 / np.pi, 'pitch (deg)'))
    for i, truth, measured, estimate, scale, label in panels:
        axes[i].plot(t, np.asarray(estimation[measured]) * scale, color='0.6', label='measured',
                     **thin)
        axes[i].plot(t, np.asarray(trajectory[truth]) * scale, color='k', lw=0.9, label='true')
        axes[i].plot(t, np.asarray(estimation[estimate]) * scale, color='C3', lw=0.9,
                     label='estimate')
        axes[i].set_ylabel(label)
    axes[0].axhline(target_depth_m, color='k', ls='--', lw=0.8)
    axes[0].invert_yaxis()
    w_est = np.asarray(estimation['w_est'])
    w_sd = np.asarray(estimation['w_sd'])
    axes[1].fill_between(t, w_est - 2.0 * w_sd, w_est + 2.0 * w_sd, color='C3', alpha=0.2,
                         lw=0, label='estimate +-2 sd')
    axes[1].plot(t, np.asarray(trajectory['w_mps']), color='k', lw=0.9, label='true')
    axes[1].plot(t, w_est, color='C3', lw=0.9, label='estimate')
    axes[1].set_ylabel('heave velocity (m/s, down)')
    for tank, colour in (('1', 'C0'), ('2', 'C1')):
        axes[3].plot(t, np.asarray(estimation[f'tank{tank}_meas_n']), color=colour,
                     label=f'tank {tank} measured', **thin)
        axes[3].plot(t, np.asarray(trajectory[f'dw{tank}_n']), color='k', lw=0.9)
        axes[3].plot(t, np.asarray(estimation[f'dw{tank}_est']), color=colour, lw=0.9, ls='--',
                     label=f'tank {tank} estimate')
    axes[3].set_ylabel('tank water (N, black: true)')
    force = np.asarray(estimation['force_est'])
    force_sd = np.asarray(estimation['force_sd'])
    axes[4].fill_between(t, force - 2.0 * force_sd, force + 2.0 * force_sd, color='C3',
                         alpha=0.2, lw=0, label='+-2 sd')
    axes[4].plot(t, force, color='C3', lw=0.9, label='estimate')
    settled = w_sd <= SETTLED_W_SD_MPS
    if settled.any() and not settled.all():
        # The filter's start (hundreds of newtons for a few seconds) would hide the rest.
        low = np.min(force[settled] - 2.0 * force_sd[settled])
        high = np.max(force[settled] + 2.0 * force_sd[settled])
        margin = 0.1 * max(high - low, 1.0)
        axes[4].set_ylim(low - margin, high + margin)
        axes[4].text(0.01, 0.04, f'the filter\'s start (to {t[np.argmax(settled)]:.0f} s) is '
                     'off scale',
                     transform=axes[4].transAxes, fontsize='small', color='0.4')
    axes[4].set_ylabel('disturbance force (N, down)')
    axes[4].set_xlabel('time (s)')
    for ax, letter in zip(axes, 'abcde'):
        ax.set_title(f'({letter})', loc='left', fontsize='small')
        ax.legend(loc='best', fontsize='small')
    return _save(fig, axes, path, title)


def write_mission_outputs(trajectory: Mapping[str, np.ndarray], folder: str | Path, *,
                          target_depth_m: float, gravity_mps2: float = 9.81,
                          title: str = '',
                          estimation: Mapping[str, np.ndarray] | None = None) -> dict[str, str]:
    """Write ``trajectory.csv``, ``mission.png``, ``pumps.png``; their paths by name.

    With a (non-empty) ``estimation`` (realistic sensors) also ``estimate.png``
    (:func:`plot_estimate`).
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    files = {
        'csv': str(write_trajectory_csv(trajectory, folder / 'trajectory.csv')),
        'mission_png': str(plot_mission(trajectory, folder / 'mission.png',
                                        target_depth_m=target_depth_m,
                                        gravity_mps2=gravity_mps2, title=title)),
        'pumps_png': str(plot_pumps(trajectory, folder / 'pumps.png', title=title)),
    }
    if estimation:
        files['estimate_png'] = str(plot_estimate(trajectory, estimation,
                                                  folder / 'estimate.png',
                                                  target_depth_m=target_depth_m, title=title))
    return files
