# SPDX-License-Identifier: Apache-2.0
"""The estimation of a run as columns, one row per step: what the offline runner and a bag give.

``t_s``, the readings (:data:`MEASUREMENT_COLUMNS`), the estimate (``<state>_est`` for each
of :data:`~vbs_ros.estimation.kalman.STATES`) and its standard deviations (``<state>_sd``):
the columns :func:`vbs_ros.mission.figures.plot_estimate` draws.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from vbs_ros.estimation.kalman import STATES

__all__ = ['MEASUREMENT_COLUMNS', 'ESTIMATION_COLUMNS', 'estimation_columns']

#: The readings: pressure depth (m), AHRS pitch (rad) and rate (rad/s), tank levels (N), the
#: accelerometer's heave specific force (m/s^2).
MEASUREMENT_COLUMNS = ('depth_meas_m', 'pitch_meas_rad', 'pitch_rate_meas_radps',
                       'tank1_meas_n', 'tank2_meas_n', 'heave_accel_meas_mps2')
#: Every column, in the order of a row.
ESTIMATION_COLUMNS = ('t_s', *MEASUREMENT_COLUMNS, *(f'{n}_est' for n in STATES),
                      *(f'{n}_sd' for n in STATES))


def estimation_columns(rows: Sequence[Sequence[float]]) -> dict[str, np.ndarray]:
    """The rows (each in the order of :data:`ESTIMATION_COLUMNS`) as read-only columns."""
    table = np.array(rows, dtype=float).reshape(-1, len(ESTIMATION_COLUMNS))
    columns = {name: table[:, i] for i, name in enumerate(ESTIMATION_COLUMNS)}
    for column in columns.values():
        column.setflags(write=False)
    return columns
