# The state estimator's estimate of lockstep step `step` (published by sim_node with
# sensors.model realistic): what the supervisor and the controller act on.
# Core frame (the paper's): body x forward, z down; depth positive down; pitch positive nose up.
std_msgs/Header header      # stamp: sim time t_k; frame_id: "odom"
uint64 step                 # k: the step whose measurements it takes
float64 theta_rad           # pitch, rad, positive nose up
float64 w_mps               # heave velocity, m/s, positive down (not measured: from the model)
float64 q_radps             # pitch rate, rad/s
float64 z_m                 # depth, m, positive down
float64 dw1_n               # fore tank water relative to half-full, N, positive heavier
float64 dw2_n               # aft tank water relative to half-full, N, positive heavier
float64 force_n             # disturbance force, N, positive down
float64 moment_n_m          # disturbance pitch moment, N m, positive nose up
float64 accel_bias_mps2     # the accelerometer's heave bias, m/s^2
float64[2] leak_n_per_s     # water entering the fore and aft tank other than the pump's counted
                            # flow (a leak), N/s, positive filling
float64[11] sd              # standard deviation of each of the above, in their order and units
                            # (theta, w, q, z, dw1, dw2, force, moment, accel_bias, leak1,
                            # leak2): the covariance's diagonal
float64[2] disturbance_n    # the disturbance as the water in the fore and aft tank that makes it, N
float64[2] disturbance_sd_n # their standard deviations, N
float64 depth_meas_m        # the readings it took (held between samples): pressure depth, m, down
float64 pitch_meas_rad      # AHRS pitch, rad, nose up
float64 pitch_rate_meas_radps  # gyro pitch rate, rad/s
float64[2] tank_meas_n      # level sensors, fore and aft, N relative to half-full
float64 heave_accel_meas_mps2  # accelerometer, heave specific force, m/s^2, body z down
bool sensor_valid           # false while the state sensors are out: the estimate runs on the model
bool weight_dropped         # the emergency drop weight has been released (its switch says so)
