# The planning/control participant (kart planner) and `kart plan`. Units in the key names; see
# include/kart/planning/planner_params.hpp for the reason behind each default.
# The values below are tuned on the simulated kart (profiles/kart/sim.yaml); the structs in the headers keep
# the conservative library defaults the unit tests pin.
planner:
  start_cell: grid_centre        # grid_centre (the paper: the LiDAR at the grid centre) or base_origin
  max_grid_age_s: 0.25           # never command from a grid older than this (2.5 LiDAR periods)
  max_state_age_s: 0.25
  max_clock_skew_s: 0.05         # stamps this far in the future are still accepted
  expansion:
    check_width_cells: 15        # 1.5 m window at 0.1 m cells: half = 7 cells sideways per row
    max_expansions: 190          # 19 m ahead at 0.1 m cells (the grid sees 20 m ahead of the LiDAR)
    tie_rule: lower_neighbourhood  # lower_neighbourhood | previous_step | start_column
    unknown_cost: 100            # cost of unknown (-1) cells: as bad as an obstacle
    follow_turns: true           # fast: the expansion turns its axis with the path (hairpins); false = the paper
    turn_window_cells: 10        # the axis turns when the last 10 steps head
    turn_angle_deg: 55.0         # more than 55 deg away from it,
    turn_probe_cells: 30         # or when the next 3 m straight on cost more than
    turn_probe_ratio: 0.5        # twice the next 3 m to one side
    u_turn_min_cells: 25         # a turn back (a hairpin) only after 2.5 m sideways
  pure_pursuit:
    lookahead: speed_scheduled   # goal (the paper: pursue the goal point) | speed_scheduled
    lookahead_gain_s: 1.0          # lookahead = 1 s of travel: long enough to damp the steering lag
    min_lookahead_m: 4.0
    max_lookahead_m: 9.0
  speed:
    mode: fast                   # paper (constant speed) | fast (curvature, cost, accel limits)
    constant_speed_mps: 6.85     # the paper's average speed
    max_speed_mps: 12.0
    lat_accel_margin: 0.75       # fraction of vehicle.max_lat_accel_mps2 used in turns: room for a grip 25 % below it
    min_turn_speed_mps: 2.0
    curvature_window_m: 5.0      # half-width of the local fit that gives the path's curvature
    free_cost: 60                # the valley floor (walls ~15, valley term ~20) does not slow the kart
    slow_cost: 80
    slow_cost_speed_factor: 0.4
    decel_mps2: 5.0              # planning and controlled-stop braking (vehicle limit 6.0)
    control_period_s: 0.1
    brake_for_horizon: true      # always able to stop before the end of the seen path
    near_turn_from_steering: true  # up to the lookahead: the pursuit arc's curvature, not the path's first metres
  safety:
    blocked_cost_threshold: 80
    stop_margin_m: 0.5
    resume_margin_m: 1.0
    resume_clear_frames: 3       # 0.3 s of clear grids at 10 Hz before driving again
    min_boundary_cost: 50          # no cell this costly anywhere: no track boundary in view, stop
    max_unknown_fraction: 0.5
    forward_region_half_width_m: 3.0
  footprint_guard:               # the kart's body swept along the steering's arc, up to the pursuit's lookahead
    enabled: true
    obstacle_cost: 100           # perception's marks: a cone's cells and the line joining two cones of a boundary
    clearance_m: 0.05            # the 1.8 x 1.2 m body grown by this on every side
    step_m: 0.1
    min_horizon_m: 2.0
    steering_candidates: 21      # angles tried across the steering range where the pursuit's arc would touch
    max_deviation_rad: 1.0       # at most this far from the pursuit's angle (1 rad: the whole steering range)
    stop_margin_m: 0.2           # the speed stops the body this short of what is left in the way
    steering_dynamics: false     # true: sweep from the measured wheel angle with the steering's delay, lag and rate (docs/results.md)
    min_dynamics_speed_mps: 0.5
