# SPDX-License-Identifier: Apache-2.0
r"""Level-trim hover control at run time: the observer, the trim and the deadband of a run.

The gains and the analysis are in :mod:`vbs_ros.control.trim_design`.

Deadband with hysteresis, per tank, in water: a tank heavier than its set point by
``controller.trim_drain_start_n`` is drained until within ``trim_drain_stop_n``, one lighter
by ``trim_fill_start_n`` is filled until within ``trim_fill_stop_n``; otherwise the demand is 0
(pump off, valves closed), so that the hover does not chatter on the estimate's last digits.
The bands differ because the strokes do: at depth a small fill floods through the metering
valve, which has no smallest stroke and costs nothing, while a drain is at least a pulse of
the pump (0.3 s at 700 rpm). So the trim is made good finely from the filling side, and the
vehicle is left with little net weight to drift on. The depth band keeps the last
centimetre of drift from asking for a return (which takes two strokes, one to start it and
one to stop it); the analysis of the design holds with it open (b = 0), and with it the rest point
is on depth within b.
"""

from __future__ import annotations

import math

from vbs_ros.control.trim_design import EstimatedDisturbance, TrimDesign

__all__ = ['TrimRegulator']


class TrimRegulator:
    """The observer, the trim and the deadband of one run (what the controller node owns).

    Parameters
    ----------
    design : TrimDesign
        The gains.
    """

    def __init__(self, design: TrimDesign) -> None:
        self.design = design
        self._av_w = tuple(float(v) for v in design.A_v[0])
        self._av_q = tuple(float(v) for v in design.A_v[1])
        self._e = tuple(float(v) for v in design.E.flat)
        self._lv = tuple(float(v) for v in design.L_v.flat)
        self._ld = tuple(float(v) for v in design.L_d.flat)
        self._s1, self._s2 = (float(v) for v in design.split)
        self.reset()

    def reset(self) -> None:
        """Forget the estimate (a new run or a new target)."""
        self._x_prev: tuple[float, ...] | None = None
        self._t_prev = math.nan
        self._vw = self._vq = 0.0
        self._d1 = self._d2 = 0.0
        self._on1 = self._on2 = False
        self._widen1 = self._widen2 = 0.0
        self._moment: tuple[float, float] | None = None

    @property
    def estimate_n(self) -> tuple[float, float]:
        r"""The disturbance estimate :math:`\hat d` (N of fore and aft tank water)."""
        return self._d1, self._d2

    def observe(self, t: float, x: tuple[float, ...], valid: bool) -> None:
        """Step the observer to ``t`` from the previous state; then remember ``x``.

        A step without a valid state is not observed; the next valid one restarts the
        heave and pitch estimates from the measurement and keeps the disturbance estimate.
        """
        if not valid:
            self._x_prev = None
            return
        prev = self._x_prev
        if prev is None:
            self._vw, self._vq = x[1], x[2]
        else:
            h = t - self._t_prev
            aw = self._av_w
            aq = self._av_q
            e11, e12, e21, e22 = self._e
            v11, v12, v21, v22 = self._lv
            g11, g12, g21, g22 = self._ld
            d1 = self._d1
            d2 = self._d2
            ew = prev[1] - self._vw
            eq = prev[2] - self._vq
            self._vw += h * (aw[0] * prev[0] + aw[1] * prev[1] + aw[2] * prev[2]
                             + aw[3] * prev[3] + aw[4] * prev[4] + aw[5] * prev[5]
                             + e11 * d1 + e12 * d2 + v11 * ew + v12 * eq)
            self._vq += h * (aq[0] * prev[0] + aq[1] * prev[1] + aq[2] * prev[2]
                             + aq[3] * prev[3] + aq[4] * prev[4] + aq[5] * prev[5]
                             + e21 * d1 + e22 * d2 + v21 * ew + v22 * eq)
            self._d1 = d1 + h * (g11 * ew + g12 * eq)
            self._d2 = d2 + h * (g21 * ew + g22 * eq)
        self._x_prev = x
        self._t_prev = t

    def assume(self, t: float, disturbance: EstimatedDisturbance, valid: bool) -> None:
        r"""Take the disturbance of a state estimator instead of observing it.

        The start bands of the deadband widen by ``band_sigmas`` standard deviations of each
        tank's set-point error :math:`r_i - dw_i`, of :math:`\hat d_i`, :math:`s_i k_w w`
        and :math:`dw_i` (taken as independent): the tanks move for errors the estimate can
        tell from its own uncertainty, not for its noise.

        The estimate's force goes into the trim at once; its moment through a second-order
        low-pass (``estimate_moment_bandwidth_radps``, ``damping``), so that the trim does not
        follow the lightly damped pitch mode, which off the design model the filter reads as
        a moment (docs/sensors.md, section 4).

        Parameters
        ----------
        t : float
            The clock (s).
        disturbance : EstimatedDisturbance
            E.g. the Kalman filter's (:meth:`vbs_ros.estimation.kalman.Estimate.for_trim`).
        valid : bool
            Whether the state is valid at ``t``; if not the estimate is kept.
        """
        if not valid:
            return
        design = self.design
        d1, d2 = disturbance.d_n
        force = d1 + d2
        moment = self._s1 * d2 - self._s2 * d1  # the moment, as water moved fore to aft (N)
        if self._moment is None:
            self._moment = (moment, 0.0)
        else:
            h = t - self._t_prev
            wm = design.estimate_moment_bandwidth_radps
            held, rate = self._moment
            rate += h * (wm * wm * (moment - held) - 2.0 * design.damping * wm * rate)
            self._moment = (held + h * rate, rate)
        held = self._moment[0]
        self._d1 = self._s1 * force - held
        self._d2 = self._s2 * force + held
        self._t_prev = t
        speed = design.speed_gain_n_s_per_m * disturbance.w_sd_mps
        (sd1, sd2), (sw1, sw2) = disturbance.d_sd_n, disturbance.dw_sd_n
        sigmas = design.band_sigmas
        self._widen1 = sigmas * math.sqrt(sd1 ** 2 + (self._s1 * speed) ** 2 + sw1 ** 2)
        self._widen2 = sigmas * math.sqrt(sd2 ** 2 + (self._s2 * speed) ** 2 + sw2 ** 2)

    def set_points_n(self, x: tuple[float, ...], target_depth_m: float) -> tuple[float, float]:
        """The tank set points r (N, relative to half-full): trim, depth and speed terms."""
        design = self.design
        limit = design.force_limit_n
        error = x[3] - target_depth_m
        band = design.depth_band_m
        error -= max(-band, min(band, error))
        force = design.depth_gain_n_per_m * error + design.speed_gain_n_s_per_m * x[1]
        force = max(-limit, min(limit, force))
        return -self._d1 - self._s1 * force, -self._d2 - self._s2 * force

    def demand(self, x: tuple[float, ...], target_depth_m: float) -> tuple[float, float]:
        """Each pump's demand towards its set point, through the deadband (rpm, + fills)."""
        r1, r2 = self.set_points_n(x, target_depth_m)
        e1 = r1 - x[4]
        e2 = r2 - x[5]
        design = self.design
        self._on1 = _running(self._on1, e1, design.drain_band_n, design.fill_band_n,
                             self._widen1)
        self._on2 = _running(self._on2, e2, design.drain_band_n, design.fill_band_n,
                             self._widen2)
        return (self._speed(e1) if self._on1 else 0.0), (self._speed(e2) if self._on2 else 0.0)

    def _speed(self, error: float) -> float:
        """The demand for a tank ``error`` N below its set point: fine, then fast (rpm)."""
        design = self.design
        size = abs(error)
        knee = design.fine_band_n
        if size <= knee:
            speed = size * design.fine_gain_rpm_per_n
        else:
            speed = knee * design.fine_gain_rpm_per_n + (size - knee) * design.tank_gain_rpm_per_n
        return speed if error > 0.0 else -speed


def _running(on: bool, error: float, drain: tuple[float, float],
             fill: tuple[float, float], widen: float) -> bool:
    """Whether a tank ``error`` N below its set point (negative: above) is to be moved.

    ``widen`` (N) is added to the start band (the estimate's uncertainty; 0 on the truth).
    """
    start, stop = fill if error > 0.0 else drain
    size = abs(error)
    return size >= start + widen or (on and size > stop)
