# Design example 3 (DE3): 5.0 m AUV (Table 7), +-10 kg VBS (use
# --set tanks.buoyancy_change_kg=15 for the 15 kg variant), 400 m.
# Iyy, z_G and the lever arms are not in the paper; they are scaled from DE1:
# Iyy ~ m L^2 (133 x 1735/304.72 x (5/2.8)^2), z_G, L1, L2 ~ L.
/**:
  ros__parameters:
    vehicle:
      name: DE3
      length_m: 5.0
      diameter_m: 0.7143         # L/D = 7
      nose_length_m: 1.0
      middle_length_m: 2.75
      tail_length_m: 1.25
      mass_kg: 1735.0            # Table 7
      iyy_kg_m2: 2415.0
      z_g_m: 0.021875            # 0.01225 x 5/2.8
      tank1_lever_arm_m: 1.25
      tank2_lever_arm_m: 1.0714
    tanks:
      buoyancy_change_kg: 10.0
    controller:
      # A tenth of the pitch mode of this vehicle or less (DE2 0.19 rad/s, DE3 0.17 rad/s): the
      # trim does not follow that lightly damped mode (docs/control.md, section 2b).
      observer_moment_bandwidth_radps: 0.015
    mission:
      target_depth_m: 400.0
      hover_duration_s: 600.0
      depth_rating_m: 400.0
