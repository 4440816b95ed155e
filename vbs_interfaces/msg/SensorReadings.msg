# What the vehicle's sensors read at the start of lockstep step `step` (published by sim_node
# with sensors.model realistic; each reading held between its samples). The state estimator
# takes them. Core frame (the paper's): depth positive down; pitch positive nose up.
std_msgs/Header header      # stamp: sim time t_k; frame_id: "odom"
uint64 step                 # k: the step they start
float64 depth_m             # pressure sensor, converted with the assumed density, m, down
float64 pitch_rad           # AHRS pitch, rad, nose up
float64 pitch_rate_radps    # gyro pitch rate, rad/s
float64[2] tank_n           # level sensors, fore and aft, N relative to half-full
float64 heave_accel_mps2    # AHRS accelerometer, heave-axis specific force, m/s^2, body z down
                            # (about -g at rest; sampled with the pitch)
bool new_depth              # which sensors sampled at this step
bool new_ahrs
bool new_level
bool sensor_valid           # false while the state sensors are out (a fault)
bool weight_dropped         # the drop weight's release switch
