# SPDX-License-Identifier: Apache-2.0
r"""The sensors of the vehicle: depth from pressure, an AHRS, the tank levels.

Each sensor samples the true state at its own rate (``sensors.*_rate_hz``, at most once per
control step; between samples its last sample is held), adds its bias and a Gaussian noise
from one seeded generator (``sensors.seed``: a run is deterministic) and rounds to its
resolution:

- depth: the pressure sensor reads the absolute pressure of the water column at the true
  depth, :math:`p = p_a + g \int_0^z \rho\, dz` (the configured water of the world; a density
  step of a fault changes the water around the vehicle, not the column above it), plus bias
  and noise; it is converted back as a depth sensor does, with the configured atmosphere and
  an assumed density, :math:`z_m = (p - p_a) / (\rho_a g)`: a density error is a depth scale
  error;
- AHRS: pitch with its offset and noise, and pitch rate with the gyro's bias and noise; its
  accelerometer's heave axis gives the specific force, the mean over the sample interval of
  :math:`\dot w - g \cos\theta` (the velocity increment over the interval, as an AHRS outputs
  it, less gravity's projection), with a bias that walks (its in-run instability) and noise
  from a stream of its own (the same generator, jumped: the other channels' draws are those
  they were without it);
- tank water: a level sensor per tank (weight of water relative to half-full), which also
  sees the water that floods in through the metering valve, which pump-stroke counting would
  miss.

The heave velocity w is not measured (no DVL in mid-water). Figures and sources:
docs/sensors.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from vbs_ros.environment import WaterColumn

if TYPE_CHECKING:
    from collections.abc import Sequence

    from vbs_ros.config.schema import VbsConfig

__all__ = ['Measurement', 'SensorChannel', 'SensorSuite']


class Measurement(NamedTuple):
    """What the sensors give at one step: the held samples, and which of them are new.

    Attributes
    ----------
    depth_m : float
        Depth from the pressure sensor (m, positive down).
    pitch_rad, pitch_rate_radps : float
        The AHRS's pitch (rad, nose up) and pitch rate (rad/s).
    tank1_n, tank2_n : float
        Water in the fore and aft tank from the level sensors (N, relative to half-full).
    heave_accel_mps2 : float
        The AHRS accelerometer's heave-axis specific force (m/s^2, body z down: about -g at
        rest), sampled with the pitch.
    new_depth, new_ahrs, new_level : bool
        Whether the pressure sensor, the AHRS, the level sensors sampled at this step.
    """

    depth_m: float
    pitch_rad: float
    pitch_rate_radps: float
    tank1_n: float
    tank2_n: float
    heave_accel_mps2: float
    new_depth: bool
    new_ahrs: bool
    new_level: bool


@dataclass(frozen=True)
class SensorChannel:
    """One measured quantity: bias, noise, resolution.

    Attributes
    ----------
    noise_sd, bias, quantum : float
        Standard deviation of the noise, the offset and the resolution (0: none), in the
        unit of the quantity.
    """

    noise_sd: float
    bias: float
    quantum: float

    def read(self, value: float, normal: float) -> float:
        """``value`` as the sensor gives it, with ``normal`` a standard normal draw."""
        reading = value + self.bias + self.noise_sd * normal
        quantum = self.quantum
        return round(reading / quantum) * quantum if quantum > 0.0 else reading

    @property
    def variance(self) -> float:
        """Variance of the reading about value + bias: noise and rounding (unit^2)."""
        return self.noise_sd ** 2 + self.quantum ** 2 / 12.0


def _period_steps(rate_hz: float, step_s: float) -> int:
    """Control steps per sample: at most one sample a step."""
    return max(1, round(1.0 / (rate_hz * step_s)))


class SensorSuite:
    """The pressure sensor, the AHRS and the level sensors of one run (what sim_node owns).

    Parameters
    ----------
    config : VbsConfig
        ``sensors.*`` (the figures, the seed, and the depth sensor's own constants for the
        conversion of pressure to depth: ``assumed_density_kg_m3``, ``assumed_atmosphere_pa``,
        ``assumed_gravity_mps2``, so that the conversion is the same whatever world the sensor
        is in) and ``sim.step_s``.
    water : WaterColumn
        The true water column the pressure sensor is in.
    """

    def __init__(self, config: VbsConfig, water: WaterColumn) -> None:
        params = config.sensors
        step = config.sim.step_s
        self.water = water
        self.pressure = SensorChannel(params.pressure_noise_pa, params.pressure_bias_pa,
                                      params.pressure_quantum_pa)
        self.pitch = SensorChannel(params.pitch_noise_rad, params.pitch_bias_rad,
                                   params.pitch_quantum_rad)
        self.gyro = SensorChannel(params.gyro_noise_radps, params.gyro_bias_radps,
                                  params.gyro_quantum_radps)
        self.level = SensorChannel(params.level_noise_n, params.level_bias_n,
                                   params.level_quantum_n)
        self.accel = SensorChannel(params.accel_noise_mps2, params.accel_bias_mps2,
                                   params.accel_quantum_mps2)
        self.periods = (_period_steps(params.pressure_rate_hz, step),
                        _period_steps(params.ahrs_rate_hz, step),
                        _period_steps(params.level_rate_hz, step))
        self._p_atm = params.assumed_atmosphere_pa
        self._rho_g = params.assumed_density_kg_m3 * params.assumed_gravity_mps2
        self.accel_interval_s = self.periods[1] * step
        # The bias's walk over one sample interval (m/s^2).
        self._bias_step = params.accel_bias_walk * math.sqrt(self.accel_interval_s)
        self.seed = params.seed
        self.reset()

    @classmethod
    def from_config(cls, config: VbsConfig, world: VbsConfig | None = None) -> SensorSuite:
        """The sensors of ``config`` in the water of ``world`` (default ``config``)."""
        return cls(config, WaterColumn.from_config(config if world is None else world))

    @property
    def depth_variance_m2(self) -> float:
        """Variance of the depth reading (m^2)."""
        return self.pressure.variance / self._rho_g ** 2

    def reset(self) -> None:
        """Start the noise again from the seed (a new run)."""
        self._rng = np.random.default_rng(self.seed)
        self._accel_rng = np.random.Generator(np.random.PCG64(self.seed).jumped())
        self._depth = self._pitch = self._rate = self._tank1 = self._tank2 = 0.0
        self._accel = self._accel_drift = 0.0
        self._w_sampled: float | None = None

    def measure(self, k: int, x: Sequence[float]) -> Measurement:
        """The readings at step ``k`` of the true state ``x = (theta, w, q, z, dw1, dw2)``."""
        new_depth = k % self.periods[0] == 0
        new_ahrs = k % self.periods[1] == 0
        new_level = k % self.periods[2] == 0
        rng = self._rng
        if new_depth:
            p = self.pressure.read(self.water.pressure_at(x[3]), float(rng.standard_normal()))
            self._depth = (p - self._p_atm) / self._rho_g
        if new_ahrs:
            theta, rate = rng.standard_normal(2)
            self._pitch = self.pitch.read(x[0], float(theta))
            self._rate = self.gyro.read(x[2], float(rate))
            self._accel = self._specific_force(x[0], x[1])
        if new_level:
            n1, n2 = rng.standard_normal(2)
            self._tank1 = self.level.read(x[4], float(n1))
            self._tank2 = self.level.read(x[5], float(n2))
        return Measurement(self._depth, self._pitch, self._rate, self._tank1, self._tank2,
                           self._accel, new_depth, new_ahrs, new_level)

    def _specific_force(self, theta: float, w: float) -> float:
        """The accelerometer's heave reading: the mean of w' - g cos(theta) since its last sample.

        The first sample has no interval before it: it reads the vehicle at rest.
        """
        previous = w if self._w_sampled is None else self._w_sampled
        self._w_sampled = w
        mean_accel = (w - previous) / self.accel_interval_s
        noise, drift = self._accel_rng.standard_normal(2)
        reading = self.accel.read(mean_accel - self.water.gravity_mps2 * math.cos(theta)
                                  + self._accel_drift, float(noise))
        self._accel_drift += self._bias_step * float(drift)
        return reading
