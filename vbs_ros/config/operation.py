# SPDX-License-Identifier: Apache-2.0
"""The sections of the schema that say how the vehicle is flown and run.

The controller, the mission, the simulator, the pump driver, the drop weight and the
sensors; the vehicle and its water are in :mod:`vbs_ros.config.sections`, whose
conventions (SI units, z positive down, dw1 and dw2 in N relative to half-full) hold here.
"""

from __future__ import annotations

from dataclasses import dataclass

from vbs_ros.config.sections import param

__all__ = [
    'ControllerParams',
    'MissionParams',
    'SimParams',
    'PumpDriverParams',
    'DropWeightParams',
    'SensorParams',
]


@dataclass(frozen=True)
class ControllerParams:
    """Depth and pitch controller (Section 4.3)."""

    kind: str = param('trim', '-', 'lqr: the paper\'s regulator (Eq. 35); lqi: LQR with '
                       'integrals of the depth and the pitch error and anti-windup; '
                       'lqi_depth: of the depth error only; trim: disturbance observer, level '
                       'trim and deadband', choices=('lqr', 'lqi', 'lqi_depth', 'trim'))
    design_model: str = param('plant', '-', 'Linear model the gains are designed on: the '
                               'configured plant, or the paper\'s printed DE1 matrices',
                               choices=('plant', 'paper'))
    q_diag: tuple[float, ...] = param(
        (3e3, 1.0, 1.0, 9e3, 6e3, 6e3), 'mixed', 'Diagonal of Q for (theta, w, q, z, dw1, '
        'dw2) (Eq. 34)', minimum=0.0, maximum=1e12)
    r_diag: tuple[float, ...] = param((500.0, 500.0), '1/rpm^2', 'Diagonal of R (Eq. 34)',
                                       minimum=1e-12, maximum=1e12)
    integral_weight: float = param(1000.0, '1/(m^2 s^2)', 'Weight of the depth-error '
                                    'integral (lqi only)', minimum=1e-12, maximum=1e12)
    pitch_integral_weight: float = param(1000.0, '1/(rad^2 s^2)', 'Weight of the '
                                          'pitch-error integral (lqi only)', minimum=1e-12,
                                          maximum=1e12)
    integral_engage_speed_mps: float = param(
        0.01, 'm/s', 'LQI anti-windup: the integrator engages once |w| is at most this in '
        'HOLD_DEPTH (after the braking approach)', minimum=0.0, maximum=10.0)
    integral_error_limit_m: float = param(
        10.0, 'm', 'LQI anti-windup: the integrated depth error is limited to +-this',
        minimum=0.001, maximum=1e4)
    integral_pitch_limit_rad: float = param(
        0.1, 'rad', 'LQI anti-windup: the integrated pitch error is limited to +-this',
        minimum=0.001, maximum=1.0)
    observer_bandwidth_radps: float = param(
        2.5, 'rad/s', 'trim: natural frequency of the disturbance observer\'s force channel',
        minimum=0.01, maximum=5.0)
    observer_moment_bandwidth_radps: float = param(
        0.02, 'rad/s', 'trim: natural frequency of the observer\'s pitch-moment channel (a '
        'tenth of the pitch mode\'s or less, so that the trim does not follow that mode)',
        minimum=0.001, maximum=5.0)
    trim_band_sigmas: float = param(
        2.0, '-', 'trim: on an estimated state (sensors.model realistic), the start bands of '
        'the deadband widen by this many standard deviations of the set-point error',
        minimum=0.0, maximum=100.0)
    trim_estimate_moment_bandwidth_radps: float = param(
        0.1, 'rad/s', 'trim: on an estimated state (sensors.model realistic), the Kalman '
        'filter\'s pitch-moment estimate reaches the trim through a low-pass of this natural '
        'frequency (its force at once), so that the trim does not follow the pitch mode',
        minimum=0.001, maximum=5.0)
    observer_damping: float = param(0.7, '-', 'trim: damping ratio of the disturbance '
                                     'observer', minimum=0.1, maximum=5.0)
    trim_depth_gain_n_per_m: float = param(
        11.7, 'N/m', 'trim: net weight asked of the tanks per metre of depth error, on top of '
        'the trim', minimum=0.0, maximum=1e4)
    trim_speed_gain_n_s_per_m: float = param(
        150.0, 'N s/m', 'trim: net weight asked of the tanks per m/s of heave speed',
        minimum=0.0, maximum=1e6)
    trim_force_limit_n: float = param(
        16.8, 'N', 'trim: limit of the net weight the depth and speed terms ask for',
        minimum=0.0, maximum=1e4)
    trim_depth_band_m: float = param(
        0.015, 'm', 'trim: deadband, depth errors within +-this ask nothing of the tanks (the '
        'depth term counts beyond it)', minimum=0.0, maximum=10.0)
    trim_tank_time_constant_s: float = param(
        0.42, 's', 'trim: time constant with which a pump follows its tank set point '
        '(demand = error / (k tau))', minimum=0.01, maximum=600.0)
    trim_fine_band_n: float = param(
        0.4, 'N', 'trim: within this of its set point a tank follows it with '
        'trim_fine_time_constant_s', minimum=0.0, maximum=50.0)
    trim_fine_time_constant_s: float = param(
        4.0, 's', 'trim: time constant near the set point (the pulse period: a small drain is '
        'one planned pulse, a small fill at depth floods)', minimum=0.01, maximum=600.0)
    trim_drain_start_n: float = param(
        0.22, 'N', 'trim: deadband, a pump starts draining once its tank is this much heavier '
        'than its set point', minimum=0.0, maximum=50.0)
    trim_drain_stop_n: float = param(
        0.05, 'N', 'trim: deadband, a draining pump stops within this of the set point; at '
        'most trim_drain_start_n', minimum=0.0, maximum=50.0)
    trim_fill_start_n: float = param(
        0.1, 'N', 'trim: deadband, a tank starts filling once this much lighter than its set '
        'point (at depth it floods, finely metered, no pump start)', minimum=0.0,
        maximum=50.0)
    trim_fill_stop_n: float = param(
        0.01, 'N', 'trim: deadband, a filling tank stops within this of the set point; at '
        'most trim_fill_start_n', minimum=0.0, maximum=50.0)
    min_pulse_s: float = param(
        0.3, 's', 'Actuation: shortest pump pulse at min_rpm; smaller demands are carried over '
        'to later pulses', minimum=0.0, maximum=600.0)


@dataclass(frozen=True)
class MissionParams:
    """Dive, hover and surface (the supervisor's mission)."""

    target_depth_m: float = param(400.0, 'm', 'Depth to hover at, positive down', minimum=0.0,
                                   maximum=11000.0)
    hover_duration_s: float = param(600.0, 's', 'Time to hover once at the target',
                                     minimum=0.0, maximum=1e7)
    depth_rating_m: float = param(400.0, 'm', 'Rated depth; deeper is a failsafe',
                                   minimum=1.0, maximum=11000.0)
    sink_rpm: float = param(1800.0, 'rpm', 'Pump speed while ballasting open loop (SINK)',
                             minimum=0.0, maximum=1e5)
    surface_rpm: float = param(1800.0, 'rpm', 'Pump speed while de-ballasting open loop '
                                '(SURFACE)', minimum=0.0, maximum=1e5)
    tank_limit_tolerance: float = param(
        0.01, '-', 'A tank within this fraction of its capacity of full or empty counts as '
        'full or empty (SINK and SURFACE end there)', minimum=0.0, maximum=0.5)
    coast_margin: float = param(1.5, '-', 'Safety factor on the stopping distance when '
                                 'choosing where the controller takes over', minimum=1.0,
                                 maximum=10.0)
    hover_tolerance_m: float = param(0.5, 'm', 'Depth error within which the vehicle counts '
                                      'as holding the target', minimum=0.01, maximum=100.0)
    surface_depth_m: float = param(0.5, 'm', 'Depth above which the vehicle is at the surface',
                                    minimum=0.0, maximum=10.0)
    max_pitch_deg: float = param(30.0, 'deg', 'Pitch beyond which the mission aborts',
                                  minimum=1.0, maximum=90.0)
    state_timeout_s: float = param(2.0, 's', 'Age of the newest state beyond which the '
                                    'mission aborts', minimum=0.05, maximum=600.0)
    battery_energy_wh: float = param(800.0, 'Wh', 'Energy available to the VBS (2.88 MJ)',
                                      minimum=0.0, maximum=1e7)
    energy_reserve_wh: float = param(50.0, 'Wh', 'Energy kept for an emergency surfacing',
                                      minimum=0.0, maximum=1e7)
    max_duration_s: float = param(20000.0, 's', 'Mission time limit (sim time)', minimum=1.0,
                                   maximum=1e8)
    depth_margin_m: float = param(
        15.0, 'm', 'Depth beyond depth_rating_m at which the depth failsafe fires: room for '
        'the overshoot of a hover at the rated depth (12.6 m for DE1 in water 1 % lighter '
        'than the trim)', minimum=0.0, maximum=1000.0)
    tank_limit_time_s: float = param(
        10.0, 's', 'Time a tank may stay at its fill limit while the controller demands more '
        'before the mission aborts (the target is not holdable)', minimum=0.0, maximum=600.0)
    continue_on_one_pump: bool = param(
        True, '-', 'A pump lost while holding the target does not abort the mission when the '
        'other tank can hold it and surface the vehicle (docs/faults.md); false: surface at '
        'once')
    node_timeout_s: float = param(
        2.0, 's', 'Wall time without the controller\'s demands or the pump driver\'s reports '
        'after which the supervisor takes that node as lost and surfaces (the drop weight '
        'goes when the driver is lost)', minimum=0.1, maximum=600.0)
    rise_timeout_s: float = param(
        60.0, 's', 'EMERGENCY_SURFACE: time the vehicle may fail to rise (heave velocity not '
        'upward) before the supervisor releases the drop weight', minimum=1.0, maximum=3600.0)


@dataclass(frozen=True)
class SimParams:
    """The plant simulator and its clock."""

    step_s: float = param(0.1, 's', 'Simulation and control step (control runs every step)',
                           minimum=1e-4, maximum=10.0)
    real_time_factor: float = param(0.0, '-', '0: lockstep, as fast as the messages allow; '
                                     '>0: paced to the wall clock', minimum=0.0, maximum=1e4)
    lockstep_timeout_s: float = param(2.0, 's', 'Wall time to wait for the pump driver '
                                       'before stepping anyway (with a warning)',
                                       minimum=0.001, maximum=600.0)
    free_run_factor: float = param(
        50.0, '-', 'Lockstep with the pump driver lost (no report within lockstep_timeout_s): '
        'the plant goes on without it, with the pumps stopped, at this multiple of real time '
        'until a report comes again', minimum=0.1, maximum=1e4)
    initial_depth_m: float = param(0.0, 'm', 'Depth at start, positive down', minimum=0.0,
                                    maximum=11000.0)
    autostart: bool = param(True, '-', 'Start stepping as soon as the lockstep loop is '
                             'connected (the harness starts it itself once a goal is set)')
    faults_file: str = param('', '-', 'YAML file of faults to inject (docs/faults.md): the plant '
                              'and sensor faults in sim_node, the pump and valve faults in the '
                              'simulated pump backend; empty: none')


@dataclass(frozen=True)
class PumpDriverParams:
    """The pump/BLDC driver and its hardware backend."""

    backend: str = param('sim', '-', 'Pump hardware: sim, the simulated pumps and valves of '
                          'the core hydraulics; serial, a VESC motor controller per pump on its '
                          'serial port (docs/serial.md)', choices=('sim', 'serial'))
    autostart: bool = param(True, '-', 'Configure and activate the lifecycle node at '
                             'start-up')
    valve_backend: str = param('serial', '-', 'Valves with backend serial: serial, the valve '
                                'board on valve_port (its line protocol); sim, simulated valves '
                                'that move at once', choices=('sim', 'serial'))
    pump1_port: str = param('', '-', 'Serial port of the fore pump\'s VESC (e.g. '
                             '/dev/serial/by-id/usb-...); empty: vbs mission starts the device '
                             'emulator')
    pump2_port: str = param('', '-', 'Serial port of the aft pump\'s VESC; empty: vbs mission '
                             'starts the device emulator')
    valve_port: str = param('', '-', 'Serial port of the valve board; empty: vbs mission '
                             'starts the device emulator')
    baudrate: int = param(115200, 'baud', 'Line speed of the VESC UARTs and the valve board '
                           '(8N1; the VESC UART app default is 115200)', minimum=1200,
                           maximum=4000000)
    pole_pairs: int = param(7, '-', 'Pole pairs of the pump motors: the VESC speaks electrical '
                             'rpm = mechanical rpm x pole_pairs', minimum=1, maximum=100)
    watchdog_s: float = param(1.0, 's', 'Wall time without a pump demand after which the '
                               'driver stops the pumps and shuts the valves (must exceed '
                               'sim.step_s / sim.real_time_factor when paced)', minimum=0.05,
                               maximum=600.0)
    io_timeout_s: float = param(0.1, 's', 'Bound of every serial read and write; an answer '
                                 'not there in time is asked for once more, then a fault',
                                 minimum=0.001, maximum=5.0)


@dataclass(frozen=True)
class DropWeightParams:
    """The emergency drop weight: a dense weight released when pumping cannot surface.

    It is part of ``vehicle.mass_kg`` (the vehicle is trimmed with it), carried at the centre
    of gravity. Its release mechanism (a burn-wire) acts on the supervisor's order and, on
    its own, on a timer started when the vehicle first dives and on a depth switch: neither
    needs any other node.
    """

    mass_kg: float = param(
        20.0, 'kg', 'Mass of the weight (0: none); in water it weighs m g (1 - rho / '
        'rho_weight): 170.8 N for DE1, more than both full tanks (98.1 N)', minimum=0.0,
        maximum=1e4)
    density_kg_m3: float = param(7850.0, 'kg/m^3', 'Density of the weight (steel 7850, lead '
                                  '11340)', minimum=1100.0, maximum=25000.0)
    timer_s: float = param(
        25000.0, 's', 'The release timer: the weight goes this long after the vehicle first '
        'dives below mission.surface_depth_m, whatever the nodes do (longer than '
        'mission.max_duration_s)', minimum=1.0, maximum=1e8)
    release_depth_m: float = param(
        425.0, 'm', 'The depth switch: the weight goes deeper than this, whatever the nodes do '
        '(beyond mission.depth_rating_m + depth_margin_m)', minimum=1.0, maximum=12000.0)


@dataclass(frozen=True)
class SensorParams:
    """What the vehicle measures of its state, and the filter that estimates it (docs/sensors.md).

    ``ideal`` hands the controller and the supervisor the true state; ``realistic`` makes the
    measurements of a pressure sensor (depth), an AHRS (pitch, pitch rate and heave specific
    force) and a level sensor per tank from the true state, with the noise, bias,
    quantisation and sample rate below, and a Kalman filter estimates the state and the
    disturbance from them. The heave velocity w is not measured. Figures: docs/sensors.md,
    with their sources.
    """

    model: str = param('realistic', '-', 'ideal: the controller and the supervisor get the true '
                       'state; realistic: the estimate of the Kalman filter from the sensors '
                       'below', choices=('ideal', 'realistic'))
    seed: int = param(1, '-', 'Seed of the sensor noise (a run is deterministic)', minimum=0,
                      maximum=2**31 - 1)
    pressure_noise_pa: float = param(50.0, 'Pa', 'Pressure sensor: noise standard deviation '
                                     '(Keller 36 Xi W class, 50 bar)', minimum=0.0,
                                     maximum=1e6)
    pressure_bias_pa: float = param(200.0, 'Pa', 'Pressure sensor: offset left after zeroing '
                                    'at the surface', minimum=-1e6, maximum=1e6)
    pressure_quantum_pa: float = param(25.0, 'Pa', 'Pressure sensor: resolution (5 ppm of '
                                       '50 bar); 0: none', minimum=0.0, maximum=1e6)
    pressure_rate_hz: float = param(10.0, 'Hz', 'Pressure sensor: sample rate (the last sample '
                                    'is held between samples)', minimum=1e-3, maximum=1e4)
    assumed_density_kg_m3: float = param(
        1025.0, 'kg/m^3', 'Density the depth sensor converts pressure to depth with (an error '
        'is a depth scale error)', minimum=950.0, maximum=1100.0)
    assumed_atmosphere_pa: float = param(
        101325.0, 'Pa', 'Surface pressure the depth sensor subtracts (zeroed at the surface; '
        'the world\'s environment.atmospheric_pressure_pa differing is a depth offset)',
        minimum=5e4, maximum=1.5e5)
    assumed_gravity_mps2: float = param(
        9.81, 'm/s^2', 'Gravity the depth sensor converts pressure to depth with (the world\'s '
        'environment.gravity_mps2 differing is a depth scale error)', minimum=9.7, maximum=9.9)
    pitch_noise_rad: float = param(0.001, 'rad', 'AHRS: pitch noise standard deviation',
                                   minimum=0.0, maximum=1.0)
    pitch_bias_rad: float = param(0.0035, 'rad', 'AHRS: pitch offset (mounting and '
                                  'levelling residual)', minimum=-1.0, maximum=1.0)
    pitch_quantum_rad: float = param(1e-4, 'rad', 'AHRS: pitch resolution; 0: none',
                                     minimum=0.0, maximum=1.0)
    gyro_noise_radps: float = param(3.9e-4, 'rad/s', 'AHRS: pitch-rate noise standard '
                                    'deviation (0.007 deg/s/sqrt(Hz) over 10 Hz)',
                                    minimum=0.0, maximum=1.0)
    gyro_bias_radps: float = param(4.8e-5, 'rad/s', 'AHRS: gyro bias (10 deg/h)',
                                   minimum=-1.0, maximum=1.0)
    gyro_quantum_radps: float = param(1e-5, 'rad/s', 'AHRS: pitch-rate resolution; 0: none',
                                      minimum=0.0, maximum=1.0)
    ahrs_rate_hz: float = param(10.0, 'Hz', 'AHRS: sample rate', minimum=1e-3, maximum=1e4)
    accel_noise_mps2: float = param(
        3.7e-3, 'm/s^2', 'AHRS accelerometer, heave axis: noise standard deviation of a '
        'sample (Xsens MTi-1: 120 micro-g/sqrt(Hz) over the AHRS rate, 10 Hz)', minimum=0.0,
        maximum=10.0)
    accel_bias_mps2: float = param(
        0.01, 'm/s^2', 'AHRS accelerometer, heave axis: offset at the start of the run (about '
        '1 mg); also the filter\'s initial uncertainty of it', minimum=-10.0, maximum=10.0)
    accel_bias_walk: float = param(
        2.9e-5, 'm/s^(3/2)', 'AHRS accelerometer, heave axis: random walk of the bias (the '
        'MTi-1\'s in-run instability, 0.03 mg, reached in 100 s)', minimum=0.0, maximum=1.0)
    accel_quantum_mps2: float = param(1e-5, 'm/s^2', 'AHRS accelerometer: resolution; 0: none',
                                      minimum=0.0, maximum=1.0)
    level_noise_n: float = param(0.2, 'N', 'Tank level sensor: noise standard deviation, in '
                                 'weight of water', minimum=0.0, maximum=1e4)
    level_bias_n: float = param(0.3, 'N', 'Tank level sensor: offset, in weight of water',
                                minimum=-1e4, maximum=1e4)
    level_quantum_n: float = param(0.05, 'N', 'Tank level sensor: resolution; 0: none',
                                   minimum=0.0, maximum=1e4)
    level_rate_hz: float = param(1.0, 'Hz', 'Tank level sensor: sample rate', minimum=1e-3,
                                 maximum=1e4)
    heave_process_noise: float = param(
        5e-5, 'm/s^(3/2)', 'Kalman filter: white acceleration noise on w (what the linear '
        'model misses of the heave; small, as the accelerometer reads the heave acceleration '
        'and the step detectors catch a step)', minimum=0.0, maximum=1e3)
    pitch_process_noise: float = param(
        2e-4, 'rad/s^(3/2)', 'Kalman filter: white angular acceleration noise on q',
        minimum=0.0, maximum=1e3)
    force_walk: float = param(0.02, 'N/s^(1/2)', 'Kalman filter: random walk of the '
                              'disturbance force', minimum=0.0, maximum=1e4)
    jump_threshold: float = param(
        10.0, '-', 'Kalman filter: alarm level of the CUSUM of the normalised depth innovations '
        'that detects a step of the disturbance force', minimum=0.5, maximum=1e6)
    accel_jump_threshold: float = param(
        10.0, '-', 'Kalman filter: alarm level of the CUSUM of the normalised accelerometer '
        'innovations that detects a step of the disturbance force', minimum=0.5, maximum=1e6)
    jump_force_n: float = param(20.0, 'N', 'Kalman filter: standard deviation added to the '
                                'force estimate on a detected step (0: none)', minimum=0.0,
                                maximum=1e4)
    moment_walk: float = param(0.02, 'N m/s^(1/2)', 'Kalman filter: random walk of the '
                               'disturbance moment', minimum=0.0, maximum=1e4)
    leak_walk: float = param(
        0.0, 'N/s^(3/2)', 'Kalman filter: random walk of the water each tank takes without '
        'its pump (a leak; a delivery other than counted); 0: it changes only in the steps '
        'the level detectors find', minimum=0.0, maximum=1e4)
    level_jump_threshold: float = param(
        10.0, '-', 'Kalman filter: alarm level of the CUSUM of the normalised innovations of '
        'each tank level that detects a leak (water the counted flows do not explain)',
        minimum=0.5, maximum=1e6)
    jump_leak_n_per_s: float = param(
        1.0, 'N/s', 'Kalman filter: standard deviation added to a tank\'s unexplained flow '
        'on a detected leak (0: none)', minimum=0.0, maximum=1e4)
