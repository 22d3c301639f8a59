# The kart: an electric go-kart with a VLP-16 on a mast (see README "Frames and units").
# Angles are in degrees here and converted to radians where they are read.
vehicle:
  name: evgp-kart
  wheelbase_m: 1.05
  track_m: 0.95
  max_steering_deg: 25.0
  max_steering_rate_degps: 100.0   # lock to lock (50 deg) in 0.5 s
  steering_lag_s: 0.15
  speed_lag_s: 0.5
  actuation_delay_s: 0.02
  max_speed_mps: 15.0
  max_accel_mps2: 3.0
  max_decel_mps2: 6.0
  max_lat_accel_mps2: 8.8          # about 0.9 g of grip
  length_m: 1.8
  width_m: 1.2
  rear_overhang_m: 0.3
  T_base_lidar: {x_m: 0.6, y_m: 0.0, z_m: 0.75, roll_deg: 0.0, pitch_deg: 0.0, yaw_deg: 0.0}
  can_profile: dbc                 # dbc (profiles/can/kart.dbc) or vesc
  vesc:
    controller_id: 23
    gear_ratio: 4.0
    wheel_radius_m: 0.14
    pole_pairs: 7
    brake_current_a: 40.0
    steering_controller_id: 24
    steering_actuator_deg_per_wheel_deg: 10.0
