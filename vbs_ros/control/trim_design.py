# SPDX-License-Identifier: Apache-2.0
r"""The design of level-trim hover control: the disturbance observer and the trim that cancels it.

The ``trim`` kind of :class:`~vbs_ros.control.controller.DepthController` (docs/control.md,
section 2b). On the linear vertical-plane model (Eq. 25 / 33),
:math:`\dot x = A x + B u`, the heave and pitch rows are

.. math::

    \dot v = A_v x + E d, \qquad v = (w, q), \quad A_v = A_{[w, q], :}, \quad
    E = A_{[w, q], [dw_1, dw_2]},

where :math:`d = (d_1, d_2)` is the steady force and pitch moment the model does not
explain, written as the water in the fore and aft tank that would make them (N): a force
F at the centre of gravity is :math:`d_1 + d_2 = F`, :math:`L_1 d_1 = L_2 d_2`. E is
invertible when the tanks sit on either side of the centre of gravity, so any force and
moment have one such d. The tank water is measured (dw1, dw2 are in the state), so the pump
flows need no model of their own: they are in x.

Observer (Luenberger, the disturbance states constant), with the force
:math:`F = d_1 + d_2` and the moment :math:`M = L_2 d_2 - L_1 d_1` as its channels,
:math:`(F, M) = T d`:

.. math::

    \dot{\hat v} = A_v x + E \hat d + L_v (v - \hat v), \qquad
    \dot{\hat d} = L_d (v - \hat v), \qquad
    L_v = E T^{-1} \Lambda_1 T E^{-1}, \quad L_d = T^{-1} \Lambda_2 T E^{-1},

with :math:`\Lambda_1 = \mathrm{diag}(2 \zeta \omega_F, 2 \zeta \omega_M)`,
:math:`\Lambda_2 = \mathrm{diag}(\omega_F^2, \omega_M^2)`, so that the error of each
channel obeys :math:`\ddot{\tilde F} + 2 \zeta \omega_F \dot{\tilde F} + \omega_F^2
\tilde F = 0` (and the same for M with :math:`\omega_M`): ``controller.
observer_bandwidth_radps`` :math:`\omega_F` (a force step is met fast),
``controller.observer_moment_bandwidth_radps`` :math:`\omega_M` (slower: the pitch mode
of the vehicle, lightly damped, is not followed into the trim), ``controller.
observer_damping`` :math:`\zeta`. It is stepped with the controller: forward Euler over the
step from the previous state.

Trim and regulation: the tank set points are the level trim that cancels the estimate, plus
a net weight for the depth and the heave speed, split so that it makes no moment
(:math:`s = (L_2, L_1) / (L_1 + L_2)`),

.. math::

    r = -\hat d - s\, \mathrm{sat}_{F_{max}}\!\left(k_z\, \mathrm{dz}_b(z - z_t)
    + k_w w\right), \qquad u_i = \frac{r_i - dw_i}{k \tau},

with :math:`\mathrm{dz}_b` the depth error beyond :math:`\pm b`
(``controller.trim_depth_band_m``; 0 within), k the pump's N/s per rpm and :math:`\tau`
(``controller.trim_tank_time_constant_s``) the time constant with which each tank follows
its set point (within ``controller.trim_fine_band_n`` of it, the longer
``controller.trim_fine_time_constant_s``: a small drain is then one pulse of the pump planned
to the water owed, and a small fill at depth is slow enough to flood): state feedback
:math:`u = -K x - K_d \hat d + u_0`. A set point beyond a
tank's capacity is not clipped: its pump keeps demanding, which is what the supervisor's
tank-limit failsafe looks for (a disturbance larger than the VBS can trim). At any equilibrium
:math:`\dot{\hat d} = 0` gives :math:`v = \hat v` and then
:math:`\hat d = -E^{-1} A_v x`: the estimate explains the state at rest whatever the true
plant, and :math:`u = 0` (:math:`dw = r`) leaves :math:`E^{-1} a_\theta \theta + s \delta =
0` (:math:`a_\theta` the pitch column of :math:`A_v`), two independent directions (a pure
moment and a pure force), so :math:`\theta = 0` and :math:`\delta = 0`: level and on depth
(:func:`trim_equilibrium`). The regulator that runs it, with its deadband, is
:class:`vbs_ros.control.trim.TrimRegulator`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vbs_ros.control.lqr import LqiDesign
from vbs_ros.errors import ConfigError
from vbs_ros.plant.state import DW1, DW2, Q, W, Z

if TYPE_CHECKING:
    from vbs_ros.plant.linear import LinearModel

__all__ = ['EstimatedDisturbance', 'TrimDesign', 'design_trim', 'force_moment_matrix',
           'trim_equilibrium']


def _frozen(array: ArrayLike) -> NDArray[np.float64]:
    array = np.array(array, dtype=float, copy=True)
    array.setflags(write=False)
    return array


class EstimatedDisturbance(NamedTuple):
    r"""A state estimator's disturbance, and how uncertain what the trim acts on is.

    Attributes
    ----------
    d_n : (float, float)
        :math:`\hat d`, as the water in the fore and aft tank that would make the force and
        moment (N).
    d_sd_n : (float, float)
        Its standard deviations (N).
    w_sd_mps : float
        Standard deviation of the heave speed estimate (m/s).
    dw_sd_n : (float, float)
        Standard deviations of the tank water estimates (N).
    """

    d_n: tuple[float, float]
    d_sd_n: tuple[float, float]
    w_sd_mps: float
    dw_sd_n: tuple[float, float]


@dataclass(frozen=True)
class TrimDesign:
    r"""The gains of the ``trim`` kind.

    Attributes
    ----------
    approach : LqiDesign
        The depth-only LQI whose state gains fly the approach until the hover engages (the
        hand-over of the ``lqi_depth`` kind; its integral is not used).
    A, B : ndarray, shape (6, 6), (6, 2)
        The design model.
    A_v : ndarray, shape (2, 6)
        Its heave and pitch rows.
    E : ndarray, shape (2, 2)
        How tank water moves heave and pitch (columns dw1, dw2 of A_v).
    split : ndarray, shape (2,)
        s: the share of a net weight each tank takes so that it makes no moment.
    K : ndarray, shape (2, 6)
        The state gains of the linear law (rpm per unit of each state).
    K_d : ndarray, shape (2, 2)
        The gains on the estimate (rpm per N).
    depth_gain_n_per_m, speed_gain_n_s_per_m, force_limit_n : float
        :math:`k_z`, :math:`k_w`, :math:`F_{max}`.
    tank_gain_rpm_per_n : float
        :math:`1 / (k \tau)`.
    fine_band_n, fine_gain_rpm_per_n : float
        Within ``fine_band_n`` of its set point a tank is moved at ``1 / (k tau_f)``.
    L_v, L_d : ndarray, shape (2, 2)
        The observer's gains.
    bandwidth_radps, moment_bandwidth_radps, damping : float
        :math:`\omega_F`, :math:`\omega_M` (rad/s) and :math:`\zeta` of the observer.
    drain_band_n, fill_band_n : (float, float)
        The deadband (N of tank water): (start, stop) of draining and of filling.
    band_sigmas : float
        With an estimator's disturbance (:meth:`TrimRegulator.assume`), each start band is
        widened by this many standard deviations of the tank's set-point error.
    estimate_moment_bandwidth_radps : float
        With an estimator's disturbance, its moment reaches the trim through a second-order
        low-pass of this natural frequency (rad/s) and damping ``damping``; its force at once.
    """

    approach: LqiDesign
    A: NDArray[np.float64]
    B: NDArray[np.float64]
    A_v: NDArray[np.float64]
    E: NDArray[np.float64]
    split: NDArray[np.float64]
    K: NDArray[np.float64]
    K_d: NDArray[np.float64]
    depth_gain_n_per_m: float
    speed_gain_n_s_per_m: float
    force_limit_n: float
    depth_band_m: float
    tank_gain_rpm_per_n: float
    fine_band_n: float
    fine_gain_rpm_per_n: float
    L_v: NDArray[np.float64]
    L_d: NDArray[np.float64]
    bandwidth_radps: float
    moment_bandwidth_radps: float
    damping: float
    drain_band_n: tuple[float, float]
    fill_band_n: tuple[float, float]
    band_sigmas: float = 0.0
    estimate_moment_bandwidth_radps: float = 0.1


def force_moment_matrix(lever_arms_m: tuple[float, float]) -> NDArray[np.float64]:
    r"""T: the force and pitch moment of water in the fore and aft tank, :math:`(F, M) = T d`.

    Parameters
    ----------
    lever_arms_m : (float, float)
        :math:`L_1`, :math:`L_2` (m), the fore tank forward, the aft tank aft of the centre
        of gravity.

    Returns
    -------
    ndarray, shape (2, 2)
        :math:`[[1, 1], [-L_1, L_2]]`: F (N, positive down) and M (N m, positive nose up)
        per N of tank water, as the tank columns of the linear model (Eq. 25).
    """
    l1, l2 = (float(v) for v in lever_arms_m)
    return np.array([[1.0, 1.0], [-l1, l2]])


def design_trim(model: LinearModel, approach: LqiDesign, lever_arms_m: tuple[float, float], *,
                depth_gain_n_per_m: float, speed_gain_n_s_per_m: float, force_limit_n: float,
                depth_band_m: float, tank_time_constant_s: float, fine_band_n: float,
                fine_time_constant_s: float, bandwidth_radps: float,
                moment_bandwidth_radps: float, damping: float,
                drain_band_n: tuple[float, float],
                fill_band_n: tuple[float, float], band_sigmas: float = 0.0,
                estimate_moment_bandwidth_radps: float = 0.1) -> TrimDesign:
    r"""Design the ``trim`` kind on a linear model.

    Parameters
    ----------
    model : LinearModel
        The design model (Eq. 25 / 33); its B gives k, N/s per rpm.
    approach : LqiDesign
        The approach gains (the depth-only LQI of the same model).
    lever_arms_m : (float, float)
        :math:`L_1`, :math:`L_2` (m): the fore tank forward, the aft tank aft of the centre
        of gravity.
    depth_gain_n_per_m, speed_gain_n_s_per_m, force_limit_n : float
        :math:`k_z` (N/m), :math:`k_w` (N s/m), :math:`F_{max}` (N).
    tank_time_constant_s : float
        :math:`\tau` (s).
    fine_band_n, fine_time_constant_s : float
        Within ``fine_band_n`` (N) of its set point a tank follows it with
        ``fine_time_constant_s`` (s) instead.
    bandwidth_radps, moment_bandwidth_radps, damping : float
        The observer's :math:`\omega_F`, :math:`\omega_M` (rad/s) and :math:`\zeta`.
    drain_band_n, fill_band_n : (float, float)
        The deadband (N): a tank heavier (lighter) than its set point by the first of
        ``drain_band_n`` (``fill_band_n``) is drained (filled) until within the second.
    band_sigmas : float
        The start bands widen by this many standard deviations of the set-point error when
        the disturbance comes from a state estimator (:meth:`TrimRegulator.assume`).
    estimate_moment_bandwidth_radps : float
        The low-pass of that estimator's moment on its way to the trim (rad/s).

    Raises
    ------
    ConfigError
        The deadband is inverted, or the tanks cannot make a force and a moment apart.
    """
    for what, (start, stop) in (('drain', drain_band_n), ('fill', fill_band_n)):
        if stop > start:
            msg = (f'controller.trim_{what}_stop_n ({stop:g}) must be at most '
                   f'controller.trim_{what}_start_n ({start:g})')
            raise ConfigError(msg)
    l1, l2 = (float(v) for v in lever_arms_m)
    A = np.asarray(model.A, dtype=float)
    B = np.asarray(model.B, dtype=float)
    a_v = A[[W, Q], :]
    E = a_v[:, [DW1, DW2]]
    if not l1 + l2 > 0.0 or abs(float(np.linalg.det(E))) <= 1e-12 * float(
            np.abs(E).max()) ** 2:
        msg = ('the tanks cannot trim a force and a pitch moment apart (they are not on '
               'either side of the centre of gravity); check the lever arms')
        raise ConfigError(msg)
    split = np.array([l2, l1]) / (l1 + l2)
    flow_per_rpm = float(B[DW1, 0])
    tank_gain = 1.0 / (flow_per_rpm * tank_time_constant_s)
    K = np.zeros((2, 6))
    K[0, DW1] = K[1, DW2] = tank_gain
    K[:, Z] = tank_gain * split * depth_gain_n_per_m
    K[:, W] = tank_gain * split * speed_gain_n_s_per_m
    T = force_moment_matrix((l1, l2))
    t_inv = np.linalg.inv(T)
    e_inv = np.linalg.inv(E)
    rates = np.array([bandwidth_radps, moment_bandwidth_radps], dtype=float)
    l_v = E @ t_inv @ np.diag(2.0 * damping * rates) @ T @ e_inv
    l_d = t_inv @ np.diag(rates ** 2) @ T @ e_inv
    return TrimDesign(approach=approach, A=_frozen(A), B=_frozen(B), A_v=_frozen(a_v),
                      E=_frozen(E), split=_frozen(split), K=_frozen(K),
                      K_d=_frozen(tank_gain * np.eye(2)),
                      depth_gain_n_per_m=float(depth_gain_n_per_m),
                      speed_gain_n_s_per_m=float(speed_gain_n_s_per_m),
                      force_limit_n=float(force_limit_n), depth_band_m=float(depth_band_m),
                      tank_gain_rpm_per_n=tank_gain, fine_band_n=float(fine_band_n),
                      fine_gain_rpm_per_n=1.0 / (flow_per_rpm * fine_time_constant_s),
                      L_v=_frozen(l_v), L_d=_frozen(l_d), bandwidth_radps=float(bandwidth_radps),
                      moment_bandwidth_radps=float(moment_bandwidth_radps),
                      damping=float(damping),
                      drain_band_n=(float(drain_band_n[0]), float(drain_band_n[1])),
                      fill_band_n=(float(fill_band_n[0]), float(fill_band_n[1])),
                      band_sigmas=float(band_sigmas),
                      estimate_moment_bandwidth_radps=float(estimate_moment_bandwidth_radps))


def trim_equilibrium(design: TrimDesign, disturbance: Sequence[float],
                     target_depth_m: float = 0.0) -> NDArray[np.float64]:
    r"""The rest point of the linear closed loop (model, observer, law) under a steady d.

    Solves, by linear algebra, :math:`0 = A x + B u + E_6 d`,
    :math:`0 = A_v x + E \hat d + L_v (v - \hat v)`,
    :math:`0 = L_d (v - \hat v)` with the law
    :math:`u = -K (x - z_t e_z) - K_d \hat d` (deadband open, limits not reached).

    Parameters
    ----------
    design : TrimDesign
        The gains (their model is the plant here).
    disturbance : (float, float)
        The true d (N of fore and aft tank water).
    target_depth_m : float
        :math:`z_t` (m).

    Returns
    -------
    ndarray, shape (10,)
        :math:`(x, \hat v, \hat d)` at rest.
    """
    n = 6
    A, B, K, E = design.A, design.B, design.K, design.E
    M = np.zeros((n + 4, n + 4))
    rhs = np.zeros(n + 4)
    M[:n, :n] = A - B @ K
    M[:n, n + 2:] = -B @ design.K_d
    rhs[:n] = -B @ K[:, Z] * target_depth_m
    rhs[[W, Q]] -= E @ np.asarray(disturbance, dtype=float)
    M[n:n + 2, :n] = design.A_v
    M[n:n + 2, [W, Q]] += design.L_v
    M[n:n + 2, n:n + 2] = -design.L_v
    M[n:n + 2, n + 2:] = E
    M[n + 2:, [W, Q]] = design.L_d
    M[n + 2:, n:n + 2] = -design.L_d
    solution: NDArray[np.float64] = np.asarray(np.linalg.solve(M, rhs), dtype=np.float64)
    return solution
