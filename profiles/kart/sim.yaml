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
    seed: 1
  ground:
    height_m: 0.0
    slope_x_deg: 0.0
    slope_y_deg: 0.0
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
