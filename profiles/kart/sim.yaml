# The simulator (kart sim): timing, the simulated VLP-16, the kart model, the ground, lap evaluation, generated tracks.
sim:
  lockstep_latency_s: 0.015     # modelled LiDAR-to-actuator pipeline latency in lockstep (real runs measure ~few ms)
  lockstep_wait_s: 1.0          # wall time to wait for a revolution's command before counting it dropped
  startup_wait_s: 90.0          # wall time for the stack to come up and arm the kart
  feedback_period_s: 0.02       # CAN feedback every 20 ms of sim time
  step_s: 0.005                 # model and evaluation step
  max_sim_time_s: 900.0
  standstill_end_s: 3.0         # a kart stopped this long after moving ends the run
  open_track_end_margin_m: 3.0  # the base this close to the end: the front is 1.5 m ahead, and stops 0.5 m short
  cone_shape: auto              # auto: kart cones on built-in and generated tracks, FS cones on track files
  auto_arm: true                # act as the operator: re-arm the kart when it stands latched
  lidar:
    rpm: 600.0
    range_noise_sigma_m: 0.02
    dropout_probability: 0.01
    spurious_fraction: 0.0        # rain or dust: this share of firings returns from a particle within
    spurious_max_range_m: 4.0     #   spurious_max_range_m instead of the surface
    blocked_from_deg: 0.0         # a blocked sector of the head's azimuth, clockwise from the sensor's +x
    blocked_to_deg: 0.0           #   (equal: none)
    seed: 1
  ground:                       # the kart rests on it by its four wheels, so it pitches and rolls with it
    height_m: 0.0
    slope_x_deg: 0.0              # grade along map x (2.29 deg = 4 %); on a closed track: uphill and downhill
    slope_y_deg: 0.0              # banking along map y
    hill:                         # a round crest (height_m > 0) or dip (< 0), raised-cosine profile
      height_m: 0.0
      diameter_m: 30.0
      at_m: 0.0                   #   centred on the centreline this far along the track (or x_m/y_m instead)
    bumps:                        # sin(2 pi x / L) + sin(2 pi y / L), trough to top height_m
      height_m: 0.0
      wavelength_m: 2.0
  obstacle:                     # a stationary box on the track (size_m 0: none); touching it counts like a cone
    size_m: 0.0                   # side of its square footprint (0.5: a 0.5 m cube with height_m 0.5)
    height_m: 0.5
    at_m: 100.0                   # this far along the centreline from the start
    offset_m: 0.0                 # from the centreline, + = left
  # Where the world differs from the stack's configuration (all nominal here). The simulated kart's own grip, lags
  # and delay are its plant file: kart sim --plant FILE (default: the stack's vehicle file).
  mount:                        # the LiDAR's true mount against the plant's T_base_lidar
    x_m: 0.0
    y_m: 0.0
    z_m: 0.0                      # -0.05: mounted 5 cm lower than configured
    roll_deg: 0.0
    pitch_deg: 0.0                # + = tilted nose down
    yaw_deg: 0.0
  body:                         # pitch and roll of the body on its tyres
    pitch_deg_per_mps2: 0.0       # nose down per m/s2 of braking
    roll_deg_per_mps2: 0.0        # outward per m/s2 of lateral acceleration
    time_constant_s: 0.15
  feedback:                     # what the kart reports on CAN
    speed_noise_sigma_mps: 0.0
    speed_scale: 1.0              # 1.05: reports 5 % too fast (a wrong wheel radius)
    steering_noise_sigma_deg: 0.0
    steering_offset_deg: 0.0      # the wheels stand this far left of the actuator's angle: the kart pulls
    seed: 7
  lap:                          # a cone is touched where the simulated cone stands: its body and base plate
    off_track_tolerance_m: 0.5
  generator:                    # --track generated:SEED, kart tracks (tall kart cones)
    length_m: 434.2
    min_width_m: 4.0
    max_width_m: 7.0
    min_radius_m: 5.0
    cone_spacing_m: 2.0           # each track draws its spacing in [cone_spacing_m, cone_spacing_max_m]
    cone_spacing_max_m: 5.0
    hairpins: 2
  generator_fs:                 # --track generated-fs:SEED, Formula Student rules (small 0.325 m cones)
    length_m: 350.0
    min_width_m: 3.0
    max_width_m: 5.0
    min_radius_m: 3.0             # a 3 m wide hairpin is then 9 m across its outer boundary
    cone_spacing_m: 3.0
    cone_spacing_max_m: 5.0
    hairpins: 2
